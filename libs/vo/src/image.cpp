#include "cogmap/vo/image.h"

#include <cstddef>

namespace cogmap::vo {

PinholeCamera PinholeCamera::Scaled(int level) const {
  const float s = 1.0f / static_cast<float>(1 << level);
  return {fx * s, fy * s, (cx + 0.5f) * s - 0.5f, (cy + 0.5f) * s - 0.5f};
}

PinholeCamera CameraFromCalib(const io::StereoCalib& calib) {
  return {static_cast<float>(calib.fx), static_cast<float>(calib.fy), static_cast<float>(calib.cx),
          static_cast<float>(calib.cy)};
}

namespace {

void ComputeGradients(ImageLevel* level) {
  const int w = level->width;
  const int h = level->height;
  Eigen::Vector3f* d = level->data.data();
  // Central differences; one-sided (clamped) at the border. The interior runs without the
  // clamping branches so that the compiler can vectorise it.
  for (int y = 0; y < h; ++y) {
    Eigen::Vector3f* row = d + static_cast<std::ptrdiff_t>(y) * w;
    const Eigen::Vector3f* up = d + static_cast<std::ptrdiff_t>(y > 0 ? y - 1 : y) * w;
    const Eigen::Vector3f* down = d + static_cast<std::ptrdiff_t>(y < h - 1 ? y + 1 : y) * w;
    for (int x = 0; x < w; ++x) row[x][2] = 0.5f * (down[x][0] - up[x][0]);
    if (w == 1) {
      row[0][1] = 0;
      continue;
    }
    row[0][1] = 0.5f * (row[1][0] - row[0][0]);
    for (int x = 1; x < w - 1; ++x) row[x][1] = 0.5f * (row[x + 1][0] - row[x - 1][0]);
    row[w - 1][1] = 0.5f * (row[w - 1][0] - row[w - 2][0]);
  }
}

}  // namespace

Pyramid BuildPyramid(const cv::Mat& grey8, const PinholeCamera& camera, int levels) {
  Pyramid pyr(levels);
  ImageLevel& base = pyr[0];
  base.width = grey8.cols;
  base.height = grey8.rows;
  base.camera = camera;
  base.data.resize(static_cast<std::size_t>(base.width) * base.height);
  for (int y = 0; y < base.height; ++y) {
    const std::uint8_t* row = grey8.ptr<std::uint8_t>(y);
    for (int x = 0; x < base.width; ++x) base.data[y * base.width + x] = {float(row[x]), 0, 0};
  }
  ComputeGradients(&base);
  for (int l = 1; l < levels; ++l) {
    const ImageLevel& fine = pyr[l - 1];
    ImageLevel& coarse = pyr[l];
    coarse.width = fine.width / 2;
    coarse.height = fine.height / 2;
    coarse.camera = camera.Scaled(l);
    coarse.data.resize(static_cast<std::size_t>(coarse.width) * coarse.height);
    for (int y = 0; y < coarse.height; ++y) {
      const Eigen::Vector3f* r0 = &fine.data[(2 * y) * fine.width];
      const Eigen::Vector3f* r1 = r0 + fine.width;
      for (int x = 0; x < coarse.width; ++x) {
        const float v = 0.25f * (r0[2 * x][0] + r0[2 * x + 1][0] + r1[2 * x][0] + r1[2 * x + 1][0]);
        coarse.data[y * coarse.width + x] = {v, 0, 0};
      }
    }
    ComputeGradients(&coarse);
  }
  return pyr;
}

}  // namespace cogmap::vo
