#pragma once
// Candidate point selection (adaptive gradient threshold in image blocks, as DSO's pixel
// selector) and static stereo matching along the rectified epipolar line.
#include <cogmap/vo/image.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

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

struct StereoOptions {
  int patch_radius = 2;          ///< matching window (2r+1)^2, zero-mean SSD
  float min_disparity = 0.5f;    ///< px, farther points are dropped (depth not observable)
  float max_disparity = 160.0f;  ///< px, about 2.4 m at KITTI's f*b
  float uniqueness = 0.85f;      ///< best cost must be below this fraction of the runner-up
  float max_rms_error = 14.0f;   ///< grey levels, rms of the zero-mean patch difference
};

// Disparity (subpixel, px) of left pixel (u, v) in the right image, or a negative value when
// the match is ambiguous, too weak or out of range. Both images CV_8UC1, rectified.
float MatchDisparity(const cv::Mat& left, const cv::Mat& right, int u, int v,
                     const StereoOptions& o);

}  // namespace cogmap::vo
