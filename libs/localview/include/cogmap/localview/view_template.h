#pragma once
// View templates (OpenRatSLAM style): crop, downsample, patch normalisation, stored as compact
// uint8 intensity profiles; compared by the mean absolute difference (SAD / overlap) under a
// horizontal shift search. Exposed separately from LocalViewCells for tests and benchmarks.
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace cogmap::localview {

struct LocalViewOptions;

// Why an image was refused (no template, no match).
enum class ImageQuality : std::uint8_t {
  kOk = 0,
  kEmpty = 1,      ///< no pixels
  kUniform = 2,    ///< contrast below min_image_stddev (blank, lens cap, fog)
  kSaturated = 3,  ///< too many pixels at the top of the range (sun, overexposure)
  kDark = 4,       ///< too many pixels at the bottom of the range (night, covered lens)
};
const char* ToString(ImageQuality q);

// Checks the cropped region of a CV_8UC1 image against the bad-input thresholds.
ImageQuality CheckImage(const cv::Mat& cropped, const LocalViewOptions& o);

// The crop rectangle of an image of `size` (fractions in the options, at least 1x1 pixel).
cv::Rect CropRect(cv::Size size, const LocalViewOptions& o);

// A template_width x template_height uint8 image, row-major, plus 16 bytes of padding so that
// 16-byte SIMD loads of a row tail never leave the buffer.
struct ViewTemplate {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  ///< width*height values + 16 padding bytes (zero)
  const std::uint8_t* row(int y) const {
    return pixels.data() + static_cast<std::size_t>(y) * width;
  }
};

// Crop, INTER_AREA downsample, patch normalisation ((I - local mean) / local std mapped from
// [-3, 3] sigma to [0, 255], as OpenRatSLAM maps it to [0, 1]). Deterministic.
ViewTemplate MakeTemplate(const cv::Mat& left, const LocalViewOptions& o);

// Sum of absolute differences between `current` shifted by `shift` columns and `vshift` rows
// and `stored` (current pixel (x + shift, y + vshift) against stored (x, y)), over the overlap.
// Stops as soon as the partial sum exceeds `bound` (returns a value > bound, a lower bound of
// the full SAD).
std::uint32_t ShiftedSad(const ViewTemplate& current, const ViewTemplate& stored, int shift,
                         std::uint32_t bound, int vshift = 0);

// Number of pixels compared at `shift` (columns) and `vshift` (rows).
inline int OverlapPixels(const ViewTemplate& t, int shift, int vshift = 0) {
  return (t.width - (shift < 0 ? -shift : shift)) * (t.height - (vshift < 0 ? -vshift : vshift));
}

struct ShiftMatch {
  double score = 1.0;  ///< mean absolute difference in [0, 1] (1 = as different as possible)
  int shift = 0;       ///< best shift, template columns
  int vshift = 0;      ///< best vertical shift, template rows
  bool exact = true;   ///< false: search stopped early, score is only a lower bound > bound
};

// Best score over shifts -max_shift..max_shift (step shift_step) and vertical shifts
// -max_vshift..max_vshift rows (camera pitch and height differ between visits); stops early
// once every shift is known to be worse than `bound_score`.
ShiftMatch MatchShifted(const ViewTemplate& current, const ViewTemplate& stored, int max_shift,
                        int shift_step, double bound_score, int max_vshift = 0);

}  // namespace cogmap::localview
