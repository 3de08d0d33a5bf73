#include "cogmap/vo/stereo_points.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace cogmap::vo {
namespace {

// Per-block threshold on the gradient magnitude: median + offset, smoothed over 3x3 blocks so
// that block borders do not show in the selection.
std::vector<float> BlockThresholds(const std::vector<float>& grad, int w, int h, int block,
                                   float offset, int* bw_out, int* bh_out) {
  const int bw = (w + block - 1) / block;
  const int bh = (h + block - 1) / block;
  std::vector<float> thr(bw * bh);
  std::array<int, 64> hist;
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      hist.fill(0);
      int n = 0;
      for (int y = by * block; y < std::min(h, (by + 1) * block); ++y) {
        for (int x = bx * block; x < std::min(w, (bx + 1) * block); ++x) {
          hist[std::min(63, static_cast<int>(grad[y * w + x]))]++;
          ++n;
        }
      }
      int acc = 0, median = 0;
      while (median < 63 && (acc += hist[median]) < n / 2) ++median;
      thr[by * bw + bx] = static_cast<float>(median) + offset;
    }
  }
  std::vector<float> smooth(thr.size());
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      float sum = 0;
      int n = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = bx + dx, y = by + dy;
          if (x < 0 || y < 0 || x >= bw || y >= bh) continue;
          sum += thr[y * bw + x];
          ++n;
        }
      }
      smooth[by * bw + bx] = sum / n;
    }
  }
  *bw_out = bw;
  *bh_out = bh;
  return smooth;
}

// `passing`: the gradient magnitude where it beats the pixel's block threshold, else 0.
std::vector<Eigen::Vector2i> SelectWithCell(const std::vector<float>& passing, int w, int h,
                                            int cell, const SelectionOptions& o) {
  std::vector<Eigen::Vector2i> out;
  for (int cy = o.border; cy + cell <= h - o.border; cy += cell) {
    for (int cx = o.border; cx + cell <= w - o.border; cx += cell) {
      float best = 0;
      Eigen::Vector2i best_px(-1, -1);
      for (int y = cy; y < cy + cell; ++y) {
        const float* row = &passing[static_cast<std::size_t>(y) * w];
        for (int x = cx; x < cx + cell; ++x) {
          if (row[x] > best) {
            best = row[x];
            best_px = {x, y};
          }
        }
      }
      if (best_px.x() >= 0) out.push_back(best_px);
    }
  }
  return out;
}

// Bilinear value and central-difference gradient (the interpolated integer gradients) of row
// `row` at x0 + f, 0 <= f < 1; the caller keeps x0 - 1 .. x0 + 2 inside the row.
inline void SampleWithGradient(const std::uint8_t* row, int x0, float f, float* value,
                               float* gradient) {
  const float a = row[x0 - 1], b = row[x0], c = row[x0 + 1], d = row[x0 + 2];
  *value = (1 - f) * b + f * c;
  *gradient = 0.5f * ((1 - f) * (c - a) + f * (d - b));
}

// Refines disparity d (within +-1 px of the integer match d_int) by Gauss-Newton on
// sum_k (L(x_k + s/2) - alpha R(x_k - d_int - s/2) - beta)^2, s = d - d_int, with the
// affine (alpha, beta) solved in closed form at every step: a gain difference between the
// cameras does not move the minimum, and splitting the shift between the two images gives
// both the same interpolation blur. Returns a negative value when it does not converge.
float RefineAffine(const cv::Mat& left, const cv::Mat& right, int u, int v, int d_int,
                   float d_start, const StereoOptions& o) {
  const int r = o.patch_radius + 1;  // one more pixel: the shift moves the patch by <= 0.5 px
  if (u - r - 3 < 0 || u + r + 3 >= left.cols || u - d_int - r - 3 < 0 ||
      u - d_int + r + 3 >= right.cols || 2 * r + 1 > 11)
    return d_start;
  float s = d_start - d_int;
  const int n = (2 * r + 1) * (2 * r + 1);
  float L[121], R[121], Lg[121], Rg[121];
  for (int it = 0; it < o.subpixel_iterations; ++it) {
    // All pixels of the patch share the two fractional positions of this step.
    const float xl = u + 0.5f * s, xr = u - d_int - 0.5f * s;
    const int xl0 = static_cast<int>(std::floor(xl)), xr0 = static_cast<int>(std::floor(xr));
    const float fl = xl - xl0, fr = xr - xr0;
    int k = 0;
    double sl = 0, sr = 0, srr = 0, slr = 0;
    for (int dy = -r; dy <= r; ++dy) {
      const std::uint8_t* lrow = left.ptr<std::uint8_t>(v + dy);
      const std::uint8_t* rrow = right.ptr<std::uint8_t>(v + dy);
      for (int dx = -r; dx <= r; ++dx, ++k) {
        SampleWithGradient(lrow, xl0 + dx, fl, &L[k], &Lg[k]);
        SampleWithGradient(rrow, xr0 + dx, fr, &R[k], &Rg[k]);
        sl += L[k];
        sr += R[k];
        srr += R[k] * R[k];
        slr += L[k] * R[k];
      }
    }
    const double var_r = srr - sr * sr / n;
    if (var_r < 1e-3) return -1;
    const double alpha = std::clamp((slr - sl * sr / n) / var_r, 0.5, 2.0);
    const double beta = (sl - alpha * sr) / n;
    // d/ds of the residual L - alpha R - beta: 0.5 (L' + alpha R').
    double jj = 0, jr = 0;
    for (k = 0; k < n; ++k) {
      const double j = 0.5 * (Lg[k] + alpha * Rg[k]);
      const double res = L[k] - alpha * R[k] - beta;
      jj += j * j;
      jr += j * res;
    }
    if (jj < 1e-6) return -1;
    const double step = std::clamp(-jr / jj, -0.5, 0.5);
    s += static_cast<float>(step);
    if (std::abs(s) > 1.0f) return -1;  // left the bracket of the integer match
    if (std::abs(step) < 1e-3) break;
  }
  return d_int + s;
}

}  // namespace

cv::Mat ShiftRows(const cv::Mat& img, float dv) {
  cv::Mat out(img.size(), CV_8UC1);
  const int shift = static_cast<int>(std::floor(dv));
  const float f = dv - shift;
  for (int y = 0; y < img.rows; ++y) {
    const int y0 = std::clamp(y + shift, 0, img.rows - 1);
    const int y1 = std::clamp(y + shift + 1, 0, img.rows - 1);
    const std::uint8_t* a = img.ptr<std::uint8_t>(y0);
    const std::uint8_t* b = img.ptr<std::uint8_t>(y1);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < img.cols; ++x)
      o[x] = static_cast<std::uint8_t>((1 - f) * a[x] + f * b[x] + 0.5f);
  }
  return out;
}

std::vector<Eigen::Vector2i> SelectPoints(const ImageLevel& image, const SelectionOptions& o) {
  const int w = image.width, h = image.height;
  std::vector<float> grad(static_cast<std::size_t>(w) * h);
  for (std::size_t i = 0; i < grad.size(); ++i) {
    grad[i] = std::sqrt(image.data[i][1] * image.data[i][1] + image.data[i][2] * image.data[i][2]);
  }
  int bw = 0, bh = 0;
  const std::vector<float> thr = BlockThresholds(grad, w, h, o.block_size, o.grad_offset, &bw, &bh);
  // The thresholds are positive, so a passing pixel's magnitude is too: 0 marks "fails".
  std::vector<float> passing(grad.size());
  for (int y = 0; y < h; ++y) {
    const float* t = &thr[static_cast<std::size_t>(y / o.block_size) * bw];
    const float* g = &grad[static_cast<std::size_t>(y) * w];
    float* out = &passing[static_cast<std::size_t>(y) * w];
    for (int bx = 0; bx < bw; ++bx) {
      const float tb = t[bx];
      for (int x = bx * o.block_size; x < std::min(w, (bx + 1) * o.block_size); ++x)
        out[x] = g[x] > tb ? g[x] : 0.0f;
    }
  }
  const float area = static_cast<float>((w - 2 * o.border) * (h - 2 * o.border));
  float cell = std::sqrt(area / std::max(1, o.target_points));
  std::vector<Eigen::Vector2i> points;
  for (int pass = 0; pass < 3; ++pass) {
    const int c = std::max(2, static_cast<int>(std::lround(cell)));
    points = SelectWithCell(passing, w, h, c, o);
    const float ratio = static_cast<float>(points.size()) / std::max(1, o.target_points);
    if (ratio > 0.8f && ratio < 1.25f) break;
    // Fewer cells pass the threshold than there are cells: shrink cells by the shortfall.
    cell *= std::sqrt(std::max(0.05f, ratio));
  }
  return points;
}

float MatchDisparity(const cv::Mat& left, const cv::Mat& right, int u, int v,
                     const StereoOptions& o) {
  const int r = o.patch_radius;
  if (v - r < 0 || v + r >= left.rows || u - r < 0 || u + r >= left.cols) return -1;
  const int n = (2 * r + 1) * (2 * r + 1);
  int left_patch[121];
  int sum_l = 0, k = 0;
  for (int dy = -r; dy <= r; ++dy) {
    const std::uint8_t* row = left.ptr<std::uint8_t>(v + dy);
    for (int dx = -r; dx <= r; ++dx) sum_l += (left_patch[k++] = row[u + dx]);
  }
  constexpr int kMaxDisparity = 512;  // the configurable maximum
  const int d_max = std::min({static_cast<int>(o.max_disparity), u - r, kMaxDisparity});
  if (d_max < 1) return -1;
  // SSD and right-patch sum of every disparity, accumulated pixel by pixel of the patch over
  // all disparities at once (index m = d_max - d runs forward through the right row, so the
  // inner loop vectorises); integer sums, so the order does not change them.
  const int m_count = d_max + 1;
  std::array<int, kMaxDisparity + 1> ssd{}, sum_r{};
  k = 0;
  for (int dy = -r; dy <= r; ++dy) {
    const std::uint8_t* row = right.ptr<std::uint8_t>(v + dy) + (u - d_max);
    for (int dx = -r; dx <= r; ++dx) {
      const int lv = left_patch[k++];
      const std::uint8_t* rp = row + dx;
      for (int m = 0; m < m_count; ++m) {
        const int rv = rp[m];
        const int diff = lv - rv;
        ssd[m] += diff * diff;
        sum_r[m] += rv;
      }
    }
  }
  std::array<float, kMaxDisparity + 1> cost;
  float best = std::numeric_limits<float>::max();
  int best_d = -1;
  for (int d = 0; d < m_count; ++d) {
    const int m = d_max - d;
    // Zero-mean SSD: removes a brightness offset between the two cameras.
    const float mean_diff = static_cast<float>(sum_l - sum_r[m]) / n;
    cost[d] = static_cast<float>(ssd[m]) - n * mean_diff * mean_diff;
    if (cost[d] < best) {
      best = cost[d];
      best_d = d;
    }
  }
  float second = std::numeric_limits<float>::max();
  for (int d = 0; d <= d_max; ++d) {
    if (std::abs(d - best_d) > 2) second = std::min(second, cost[d]);
  }
  if (best > o.uniqueness * second) return -1;
  if (best > n * o.max_rms_error * o.max_rms_error) return -1;
  const float far = o.far_points ? 0.0f : -1.0f;  // a unique match at (nearly) infinity
  if (best_d == 0) return far;
  if (best_d >= d_max) return -1;  // no bracket for subpixel refinement
  const float c0 = cost[best_d - 1], c1 = cost[best_d], c2 = cost[best_d + 1];
  const float denom = c0 - 2 * c1 + c2;
  const float offset = denom > 1e-6f ? 0.5f * (c0 - c2) / denom : 0.0f;
  float disparity = best_d + std::clamp(offset, -0.5f, 0.5f);
  if (o.subpixel == Subpixel::kAffine)
    disparity = RefineAffine(left, right, u, v, best_d, disparity, o);
  if (disparity > 0) disparity += o.disparity_offset;
  if (disparity < o.min_disparity) return far;
  return disparity;
}

}  // namespace cogmap::vo
