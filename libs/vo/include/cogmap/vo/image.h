#pragma once
// Float image pyramids with interleaved intensity and gradient, the data layout direct image
// alignment reads: one bilinear lookup gives (I, dI/du, dI/dv) from one cache line.
#include <cogmap/io/kitti.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

namespace cogmap::vo {

// Pinhole intrinsics of one pyramid level.
struct PinholeCamera {
  float fx = 0, fy = 0, cx = 0, cy = 0;
  // Level l of a camera: pixel centres of a 2x2 average sit at (u + 0.5) / 2 - 0.5.
  PinholeCamera Scaled(int level) const;
};

struct ImageLevel {
  int width = 0;
  int height = 0;
  PinholeCamera camera;
  std::vector<Eigen::Vector3f> data;  ///< (I, dI/du, dI/dv) row-major

  const Eigen::Vector3f& At(int x, int y) const { return data[y * width + x]; }
  // True when (u, v) leaves `margin` pixels to every border (gradients and bilinear taps valid).
  bool Inside(float u, float v, float margin) const {
    return u >= margin && v >= margin && u < width - 1 - margin && v < height - 1 - margin;
  }
  // Bilinear lookup; the caller guarantees Inside(u, v, 1).
  Eigen::Vector3f Interpolate(float u, float v) const {
    const int x = static_cast<int>(u);
    const int y = static_cast<int>(v);
    const float dx = u - x;
    const float dy = v - y;
    const Eigen::Vector3f* p = &data[y * width + x];
    return (1 - dy) * ((1 - dx) * p[0] + dx * p[1]) +
           dy * ((1 - dx) * p[width] + dx * p[width + 1]);
  }
  // Intensity only.
  float InterpolateIntensity(float u, float v) const {
    const int x = static_cast<int>(u);
    const int y = static_cast<int>(v);
    const float dx = u - x;
    const float dy = v - y;
    const Eigen::Vector3f* p = &data[y * width + x];
    return (1 - dy) * ((1 - dx) * p[0][0] + dx * p[1][0]) +
           dy * ((1 - dx) * p[width][0] + dx * p[width + 1][0]);
  }
};

using Pyramid = std::vector<ImageLevel>;

PinholeCamera CameraFromCalib(const io::StereoCalib& calib);
// Builds `levels` levels (2x2 averaging) from an 8-bit grey image, with central-difference
// gradients on every level.
Pyramid BuildPyramid(const cv::Mat& grey8, const PinholeCamera& camera, int levels);

// The 8-point pattern of DSO (pattern 8: a diamond of radius 2 around the point).
constexpr int kPatternSize = 8;
constexpr int kPattern[kPatternSize][2] = {{0, -2}, {-1, -1}, {1, -1}, {-2, 0},
                                           {0, 0},  {2, 0},   {-1, 1}, {0, 2}};

}  // namespace cogmap::vo
