#pragma once
// Deterministic synthetic images for the local view tests and benchmarks.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>

namespace cogmap::localview::testing {

// A smooth random texture (a "place"): low-pass filtered uniform noise, contrast stretched.
inline cv::Mat RandomScene(std::uint64_t seed, cv::Size size = {620, 188}) {
  cv::RNG rng(seed);
  cv::Mat coarse(size.height / 8 + 1, size.width / 8 + 1, CV_8UC1);
  rng.fill(coarse, cv::RNG::UNIFORM, 0, 256);
  cv::Mat img;
  cv::resize(coarse, img, size, 0, 0, cv::INTER_CUBIC);
  cv::normalize(img, img, 20, 235, cv::NORM_MINMAX);
  return img;
}

// `img` with additive Gaussian noise (std-dev sigma grey levels), gain and offset.
inline cv::Mat Perturb(const cv::Mat& img, std::uint64_t seed, double sigma, double gain = 1.0,
                       double offset = 0.0) {
  cv::RNG rng(seed);
  cv::Mat noise(img.size(), CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat f;
  img.convertTo(f, CV_32F, gain, offset);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

// `img` moved right by dx pixels (border replicated): a small yaw or lateral offset.
inline cv::Mat ShiftRight(const cv::Mat& img, int dx) {
  cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, 0);
  cv::Mat out;
  cv::warpAffine(img, out, m, img.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace cogmap::localview::testing
