#include "cogmap/vo/image.h"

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
  auto& d = level->data;
  for (int y = 0; y < h; ++y) {
    const int ym = y > 0 ? y - 1 : y;
    const int yp = y < h - 1 ? y + 1 : y;
    for (int x = 0; x < w; ++x) {
      const int xm = x > 0 ? x - 1 : x;
      const int xp = x < w - 1 ? x + 1 : x;
      d[y * w + x][1] = 0.5f * (d[y * w + xp][0] - d[y * w + xm][0]);
      d[y * w + x][2] = 0.5f * (d[yp * w + x][0] - d[ym * w + x][0]);
    }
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
