#include "cogmap/localview/view_template.h"

#include <cogmap/localview/local_view_cells.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sad_sse2.h"

namespace cogmap::localview {

const char* ToString(ImageQuality q) {
  switch (q) {
    case ImageQuality::kOk:
      return "ok";
    case ImageQuality::kEmpty:
      return "empty";
    case ImageQuality::kUniform:
      return "uniform";
    case ImageQuality::kSaturated:
      return "saturated";
    case ImageQuality::kDark:
      return "dark";
  }
  return "?";
}

cv::Rect CropRect(cv::Size size, const LocalViewOptions& o) {
  const int x0 = static_cast<int>(std::floor(o.crop_left * size.width));
  const int x1 = static_cast<int>(std::ceil(o.crop_right * size.width));
  const int y0 = static_cast<int>(std::floor(o.crop_top * size.height));
  const int y1 = static_cast<int>(std::ceil(o.crop_bottom * size.height));
  const int x = std::clamp(x0, 0, std::max(size.width - 1, 0));
  const int y = std::clamp(y0, 0, std::max(size.height - 1, 0));
  return {x, y, std::max(1, std::min(x1, size.width) - x),
          std::max(1, std::min(y1, size.height) - y)};
}

ImageQuality CheckImage(const cv::Mat& cropped, const LocalViewOptions& o) {
  if (cropped.empty()) return ImageQuality::kEmpty;
  // One pass: a grey-level histogram gives the saturated and dark fractions and the contrast.
  std::uint64_t hist[256] = {};
  for (int y = 0; y < cropped.rows; ++y) {
    const std::uint8_t* p = cropped.ptr<std::uint8_t>(y);
    for (int x = 0; x < cropped.cols; ++x) ++hist[p[x]];
  }
  const double n = static_cast<double>(cropped.total());
  std::uint64_t saturated = 0, dark = 0;
  double sum = 0, sum_sq = 0;
  for (int v = 0; v < 256; ++v) {
    if (v >= o.saturated_level) saturated += hist[v];
    if (v <= o.dark_level) dark += hist[v];
    sum += static_cast<double>(v) * hist[v];
    sum_sq += static_cast<double>(v) * v * hist[v];
  }
  if (saturated / n > o.max_saturated_fraction) return ImageQuality::kSaturated;
  if (dark / n > o.max_dark_fraction) return ImageQuality::kDark;
  const double mean = sum / n;
  const double stddev = std::sqrt(std::max(0.0, sum_sq / n - mean * mean));
  if (stddev < o.min_image_stddev) return ImageQuality::kUniform;
  return ImageQuality::kOk;
}

ViewTemplate MakeTemplate(const cv::Mat& left, const LocalViewOptions& o) {
  const cv::Mat crop = left(CropRect(left.size(), o));
  cv::Mat small;
  cv::resize(crop, small, cv::Size(o.template_width, o.template_height), 0, 0, cv::INTER_AREA);
  cv::Mat f;
  small.convertTo(f, CV_32F);
  // Area averaging alone aliases: a scene moved by half a template column changes many values
  // by half their range. A little blur makes the score degrade smoothly with sub-column shifts.
  if (o.smoothing_sigma > 0)
    cv::GaussianBlur(f, f, cv::Size(0, 0), o.smoothing_sigma, o.smoothing_sigma,
                     cv::BORDER_REFLECT);
  ViewTemplate t;
  t.width = o.template_width;
  t.height = o.template_height;
  t.pixels.assign(static_cast<std::size_t>(t.width) * t.height + 16, 0);
  if (o.patch_radius <= 0) {
    for (int y = 0; y < t.height; ++y)
      for (int x = 0; x < t.width; ++x)
        t.pixels[y * t.width + x] = cv::saturate_cast<std::uint8_t>(f.at<float>(y, x));
    return t;
  }
  // Patch normalisation: each pixel relative to the mean and spread of its neighbourhood, which
  // removes illumination gradients and exposure changes between visits.
  const cv::Size patch(2 * o.patch_radius + 1, 2 * o.patch_radius + 1);
  cv::Mat mean, mean_sq;
  cv::boxFilter(f, mean, CV_32F, patch, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::boxFilter(f.mul(f), mean_sq, CV_32F, patch, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  for (int y = 0; y < t.height; ++y) {
    const float* pf = f.ptr<float>(y);
    const float* pm = mean.ptr<float>(y);
    const float* pq = mean_sq.ptr<float>(y);
    for (int x = 0; x < t.width; ++x) {
      const float var = std::max(0.0f, pq[x] - pm[x] * pm[x]);
      const float sd = std::sqrt(var);
      // A flat patch carries no structure: map it to the middle of the range.
      const float z = sd > 0.5f ? (pf[x] - pm[x]) / sd : 0.0f;
      const float v = std::clamp((z + 3.0f) / 6.0f, 0.0f, 1.0f) * 255.0f;
      t.pixels[y * t.width + x] = static_cast<std::uint8_t>(std::lround(v));
    }
  }
  return t;
}

namespace {

#if defined(__SSE2__)
// Byte masks keeping the first k lanes of a 16-byte vector.
struct TailMasks {
  alignas(16) std::uint8_t m[17][16];
  TailMasks() {
    for (int k = 0; k <= 16; ++k)
      for (int i = 0; i < 16; ++i) m[k][i] = i < k ? 0xFF : 0x00;
  }
};
const TailMasks kTailMasks;
#endif

}  // namespace

std::uint32_t ShiftedSad(const ViewTemplate& current, const ViewTemplate& stored, int shift,
                         std::uint32_t bound, int vshift) {
  const int w = current.width;
  const int n = w - std::abs(shift);
  const int a_off = std::max(shift, 0);
  const int b_off = std::max(-shift, 0);
  const int rows = current.height - std::abs(vshift);
  const int a_row = std::max(vshift, 0);
  const int b_row = std::max(-vshift, 0);
  std::uint32_t sum = 0;
#if defined(__SSE2__)
  const int full = n / 16;
  const __m128i mask = _mm_load_si128(reinterpret_cast<const __m128i*>(kTailMasks.m[n % 16]));
  const bool has_tail = (n % 16) != 0;
  __m128i acc = _mm_setzero_si128();
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* a = current.row(y + a_row) + a_off;
    const std::uint8_t* b = stored.row(y + b_row) + b_off;
    acc = AccumulateSad(acc, a, b, full);
    if (has_tail) {
      // Reads up to 15 bytes past the row: the next row or the buffer's padding, masked off.
      const __m128i va =
          _mm_and_si128(mask, _mm_loadu_si128(reinterpret_cast<const __m128i*>(a + 16 * full)));
      const __m128i vb =
          _mm_and_si128(mask, _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + 16 * full)));
      acc = _mm_add_epi64(acc, _mm_sad_epu8(va, vb));
    }
    if ((y & 1) == 1) {  // early termination every 2 rows
      sum = SadTotal(acc);
      if (sum > bound) return sum;
    }
  }
  sum = SadTotal(acc);
#else
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* a = current.row(y + a_row) + a_off;
    const std::uint8_t* b = stored.row(y + b_row) + b_off;
    for (int x = 0; x < n; ++x) sum += static_cast<std::uint32_t>(std::abs(int(a[x]) - int(b[x])));
    if ((y & 1) == 1 && sum > bound) return sum;
  }
#endif
  return sum;
}

ShiftMatch MatchShifted(const ViewTemplate& current, const ViewTemplate& stored, int max_shift,
                        int shift_step, double bound_score, int max_vshift) {
  ShiftMatch best;
  best.score = std::numeric_limits<double>::infinity();
  best.exact = false;
  double lower_bound = std::numeric_limits<double>::infinity();
  double bound = bound_score;
  // Shift 0 first, then outwards: the true shift is usually small, so the bound tightens early.
  for (int dy = 0; dy <= max_vshift; ++dy) {
    for (int vsign : {1, -1}) {
      if (dy == 0 && vsign < 0) continue;
      const int vshift = vsign * dy;
      for (int k = 0; k <= max_shift; k += shift_step) {
        for (int sign : {1, -1}) {
          if (k == 0 && sign < 0) continue;
          const int shift = sign * k;
          const double norm = 255.0 * OverlapPixels(current, shift, vshift);
          const double sad_bound = bound * norm;
          const std::uint32_t bound_int = sad_bound >= 4.0e9
                                              ? std::numeric_limits<std::uint32_t>::max()
                                              : static_cast<std::uint32_t>(sad_bound);
          const std::uint32_t sad = ShiftedSad(current, stored, shift, bound_int, vshift);
          const double score = sad / norm;
          if (sad <= bound_int) {
            if (!best.exact || score < best.score) {
              best.score = score;
              best.shift = shift;
              best.vshift = vshift;
              best.exact = true;
              bound = std::min(bound, score);
            }
          } else {
            lower_bound = std::min(lower_bound, score);
          }
        }
      }
    }
  }
  if (!best.exact) best.score = lower_bound;
  return best;
}

}  // namespace cogmap::localview
