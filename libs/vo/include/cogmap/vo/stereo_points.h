#pragma once
// Candidate point selection (adaptive gradient threshold in image blocks, as DSO's pixel
// selector) and static stereo matching along the rectified epipolar line.
#include <cogmap/vo/image.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace cogmap::vo {

struct SelectionOptions {
  int target_points = 1500;  ///< wanted number of candidate points per keyframe
  int block_size = 32;       ///< px, blocks for the adaptive (median + offset) gradient threshold
  float grad_offset = 7.0f;  ///< grey levels added to the block's median gradient
  int border = 8;            ///< px kept free at the image border
};

// Pixels whose gradient magnitude beats the smoothed per-block threshold, at most one per cell;
// the cell size adapts (two passes) so that about target_points are returned.
std::vector<Eigen::Vector2i> SelectPoints(const ImageLevel& image, const SelectionOptions& o);

enum class Subpixel { kParabola, kAffine };  ///< config: parabola | affine

struct StereoOptions {
  int patch_radius = 2;          ///< matching window (2r+1)^2, zero-mean SSD
  float min_disparity = 0.5f;    ///< px, farther points are dropped (depth not observable)
  float max_disparity = 160.0f;  ///< px, about 2.4 m at KITTI's f*b
  float uniqueness = 0.85f;      ///< best cost must be below this fraction of the runner-up
  float max_rms_error = 14.0f;   ///< grey levels, rms of the zero-mean patch difference
  /// Sub-pixel refinement of the integer best match: parabola through the three costs
  /// (biased towards whole pixels, "pixel locking"), or affine: Gauss-Newton on the
  /// disparity with the patch gain and offset solved per step, both images shifted by half
  /// the fraction (the same interpolation smoothing on both sides cancels its bias).
  Subpixel subpixel = Subpixel::kParabola;
  float disparity_offset = 0.0f;  ///< px added to every measured disparity (rig calibration)
  /// px, vertical rectification error of the right camera: the right image is resampled by it
  /// (ShiftRows) before matching and for the window's stereo residuals. The start value of the
  /// online estimate when estimate_vertical_offset is on.
  float vertical_offset = 0.0f;
  /// Estimate vertical_offset from the static-stereo matches of the first keyframes
  /// (EstimateRowOffset, median over vertical_offset_keyframes keyframes, then fixed).
  bool estimate_vertical_offset = true;
  int vertical_offset_keyframes = 5;
  /// px; an estimate closer than this to the configured value is not applied (resampling the
  /// right image blurs it, and a smaller offset moves no disparity measurably).
  float vertical_offset_deadband = 0.05f;
  double vertical_offset_smoothing = 1.0;  ///< px, RowOffsetOptions::smoothing
  int subpixel_iterations = 4;
  /// Keep points whose unique match lies below min_disparity (sky, far hills) as "far points":
  /// MatchDisparity returns 0 for them and the keyframe gives them the inverse depth of
  /// far_disparity. They fix the rotation (their flow is rotation only) where near texture is
  /// scarce; they carry no stereo depth (idepth_stereo = 0), so the window and the rig-offset
  /// estimates leave them out.
  bool far_points = false;
  float far_disparity = 0.1f;  ///< px
};

// Disparity (subpixel, px) of left pixel (u, v) in the right image, or a negative value when
// the match is ambiguous, too weak or out of range; 0 for a unique match below min_disparity
// when o.far_points (else negative). Both images CV_8UC1, rectified.
float MatchDisparity(const cv::Mat& left, const cv::Mat& right, int u, int v,
                     const StereoOptions& o);

// `img` resampled by dv rows (bilinear): row y of the result is row y + dv of `img`. Applied to
// the right image it undoes a vertical rectification error dv of the right camera.
cv::Mat ShiftRows(const cv::Mat& img, float dv);

// Inverse depth (1/m) of a rectified left/right match with disparity d = u_left - u_right.
inline double IdepthFromDisparity(double disparity, double fx, double baseline) {
  return disparity / (fx * baseline);
}
// 3-D point in the left camera of a rectified match (x right, y down, z forward).
inline Eigen::Vector3d TriangulateRectified(const PinholeCamera& cam, double baseline,
                                            double u_left, double v_left, double u_right) {
  const double idepth = IdepthFromDisparity(u_left - u_right, cam.fx, baseline);
  return Eigen::Vector3d((u_left - cam.cx) / cam.fx, (v_left - cam.cy) / cam.fy, 1.0) / idepth;
}
// Pixel of a left-camera point in the left (right = false) or right camera of the rig.
inline Eigen::Vector2d ProjectRectified(const PinholeCamera& cam, double baseline,
                                        const Eigen::Vector3d& X_left, bool right) {
  const Eigen::Vector3d X =
      right ? Eigen::Vector3d(X_left - Eigen::Vector3d(baseline, 0, 0)) : X_left;
  return {cam.fx * X.x() / X.z() + cam.cx, cam.fy * X.y() / X.z() + cam.cy};
}

}  // namespace cogmap::vo
