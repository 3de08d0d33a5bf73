#pragma once
// Online estimate of the stereo rig's vertical rectification error: the row offset dv of the
// right image, L(u, v) = R(u - d, v + dv) for every static-stereo match. Matching along the
// wrong row biases the disparity of every oblique edge (synthetic highway with a 0.3 px
// offset: t_err 0.25 -> 0.71 %); the estimate feeds StereoOptions::vertical_offset.
#include <opencv2/core.hpp>

#include <vector>

namespace cogmap::vo {

struct RowOffsetOptions {
  int patch_radius = 3;     ///< (2r+1)^2 patch around every match
  int iterations = 6;       ///< joint Gauss-Newton steps (all disparities and dv)
  float max_rms = 12.0f;    ///< grey levels; patches with a larger rms are down-weighted
  float max_offset = 2.0f;  ///< px; |dv| is clamped to this
  /// px, Gaussian sigma applied to both images first. A point-sampled (aliased) edge does not
  /// move by a fraction of a pixel like the bilinear model does: on the synthetic highway
  /// rendered with a 0.3 px offset (one ray per pixel) the estimate reads -0.06 unsmoothed,
  /// -0.14 at sigma 1 (-0.17 with motion blur); a bilinear 0.3 px shift reads -0.31 unsmoothed.
  double smoothing = 1.0;
};

struct StereoMatch {
  float u = 0, v = 0;   ///< left pixel
  float disparity = 0;  ///< px, photometric: the match is at u - disparity in the right image
};

struct RowOffsetEstimate {
  double offset = 0;       ///< px, dv
  double information = 0;  ///< sum of the matches' dv information (0: not observable)
  int matches = 0;         ///< matches that contributed
};

// Joint Gauss-Newton over the shared dv and every match's disparity (eliminated per match, so
// matches on vertical edges, whose row is not observable, carry no weight: the aperture
// problem that made a per-match median read ~0). Each match's patch gain/offset is solved in
// closed form per step; the shift is split half/half between the images so both get the same
// interpolation blur. `left`, `right`: the rectified pair (CV_8UC1), `right` not row-shifted.
RowOffsetEstimate EstimateRowOffset(const cv::Mat& left, const cv::Mat& right,
                                    const std::vector<StereoMatch>& matches, double start,
                                    const RowOffsetOptions& options);

}  // namespace cogmap::vo
