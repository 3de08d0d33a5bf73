#include <cogmap/synth/city_route.h>
#include <cogmap/synth/dataset_writer.h>
#include <cogmap/synth/renderer.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "test_util.h"

namespace cogmap::synth {
namespace {

io::StereoCalib SmallCalib() {
  io::StereoCalib c;
  c.fx = c.fy = 300.0;
  c.cx = 160.3;
  c.cy = 60.7;
  c.baseline = 0.53716;
  c.width = 320;
  c.height = 120;
  return c;
}

PhotometricOptions Clean() {
  PhotometricOptions p;
  p.noise = false;
  p.vignette = false;
  p.exposure = false;
  return p;
}

// Disparity at (u, v) by SSD block matching along the row: integer search, then a 0.02 px
// search on the linearly interpolated right image (a parabola fit is biased on sharp edges).
double MatchDisparity(const cv::Mat& left, const cv::Mat& right, int u, int v, int max_d) {
  const int r = 5;
  auto cost = [&](double d) {
    double c = 0;
    for (int dv = -r; dv <= r; ++dv) {
      for (int du = -r; du <= r; ++du) {
        const double x = u + du - d;
        const int x0 = static_cast<int>(std::floor(x));
        const double t = x - x0;
        const double rv =
            (1 - t) * right.at<uchar>(v + dv, x0) + t * right.at<uchar>(v + dv, x0 + 1);
        c += std::pow(left.at<uchar>(v + dv, u + du) - rv, 2);
      }
    }
    return c;
  };
  int best = 0;
  double best_cost = 1e300;
  for (int d = 0; d <= max_d && u - d - r - 1 >= 0; ++d) {
    const double c = cost(d);
    if (c < best_cost) {
      best_cost = c;
      best = d;
    }
  }
  double refined = best;
  for (double d = best - 1.0; d <= best + 1.0; d += 0.02) {
    if (u - d - r - 1 < 0) break;
    const double c = cost(d);
    if (c < best_cost) {
      best_cost = c;
      refined = d;
    }
  }
  return refined;
}

// A textured wall facing the camera, near face at z = 8, and nothing else.
std::shared_ptr<const World> WallWorld() {
  Shape wall;
  wall.cx = 0;
  wall.cz = 9;
  wall.half_x = 10;
  wall.half_z = 1;
  wall.y_top = -10;
  wall.y_bottom = 2;
  wall.style = 12345;
  WorldOptions o;
  o.building_density = o.tree_density = o.car_density = 0;
  o.pole_spacing = 1000;
  return std::make_shared<const World>(testing::StraightRoute(2, 0.5), o, std::vector<Shape>{wall});
}

// Median over textured wall pixels of the measured disparity minus f*b/8.
double MedianWallDisparityError(const StereoFrame& f) {
  std::vector<double> err;
  for (int v = 8; v < 112; v += 4) {
    for (int u = 60; u < 310; u += 5) {
      cv::Scalar mean, sd;
      cv::meanStdDev(f.left(cv::Rect(u - 5, v - 5, 11, 11)), mean, sd);
      if (sd[0] < 4) continue;
      err.push_back(MatchDisparity(f.left, f.right, u, v, 40) - 300.0 * 0.53716 / 8.0);
    }
  }
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  return err.empty() ? 1e9 : err[err.size() / 2];
}

TEST(Renderer, DisparityOfAFrontoParallelWallIsFxBOverZ) {
  const StereoRenderer renderer(WallWorld(), SmallCalib(), Clean());
  const StereoFrame f = renderer.Render(0, Eigen::Isometry3d::Identity(), true);
  const double expected = 300.0 * 0.53716 / 8.0;
  if (const char* dbg = std::getenv("SYNTH_TEST_DUMP")) {
    cv::imwrite(std::string(dbg) + "/wall.png", f.left);
    cv::imwrite(std::string(dbg) + "/wall_r.png", f.right);
  }
  int checked = 0;
  for (int v = 8; v < 112; v += 4) {
    for (int u = 60; u < 310; u += 5) {
      ASSERT_NEAR(f.depth.at<float>(v, u), 8.0f, 1e-3f) << u << "," << v;
      cv::Scalar mean, sd;
      cv::meanStdDev(f.left(cv::Rect(u - 5, v - 5, 11, 11)), mean, sd);
      if (sd[0] < 4) continue;  // block matching needs texture
      EXPECT_NEAR(MatchDisparity(f.left, f.right, u, v, 40), expected, 0.5) << u << "," << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 60);
}

// A horizontal rectification error of the right camera is a constant disparity bias.
TEST(Renderer, RightCameraHorizontalOffsetBiasesEveryDisparity) {
  PhotometricOptions p = Clean();
  const double exact = MedianWallDisparityError(
      StereoRenderer(WallWorld(), SmallCalib(), p).Render(0, Eigen::Isometry3d::Identity(), false));
  p.right_u_offset = 0.4;
  const double shifted = MedianWallDisparityError(
      StereoRenderer(WallWorld(), SmallCalib(), p).Render(0, Eigen::Isometry3d::Identity(), false));
  EXPECT_NEAR(exact, 0.0, 0.05);
  EXPECT_NEAR(shifted - exact, 0.4, 0.05);
}

TEST(Renderer, StereoGeometryOfTheGeneratedWorldIsExact) {
  // The right camera sees every left-camera point X at u_r = u - fx b / Z with the same depth
  // (checked with the renderer's own depth, away from depth edges), and block matching of the
  // textured images recovers fx b / Z.
  const Route city = MakeCityRoute(CityOptions{}, 1.65);
  auto world = std::make_shared<const World>(city.poses, WorldOptions{});
  io::StereoCalib c = SmallCalib();
  c.width = 640;
  c.height = 200;
  c.fx = c.fy = 500.0;
  c.cx = 320.2;
  c.cy = 90.6;
  const StereoRenderer renderer(world, c, Clean());
  const Eigen::Isometry3d T_w_c = city.poses[200];
  const StereoFrame f = renderer.Render(0, T_w_c, true);
  if (const char* dbg = std::getenv("SYNTH_TEST_DUMP"))
    cv::imwrite(std::string(dbg) + "/city200.png", f.left);
  Eigen::Isometry3d T_w_r = T_w_c;
  T_w_r.translation() += T_w_c.linear() * Eigen::Vector3d(c.baseline, 0, 0);
  cv::Mat depth_r;
  renderer.RenderView(0, 1, T_w_r, &depth_r);
  int geometric = 0, matched = 0, good = 0;
  for (int v = 8; v < c.height - 8; v += 3) {
    for (int u = 90; u < c.width - 8; u += 3) {
      const float z = f.depth.at<float>(v, u);
      if (z <= 0 || z > 40) continue;
      // Smooth depth around the pixel: no occlusion edge.
      bool smooth = true;
      for (int k = -6; k <= 6 && smooth; ++k)
        smooth = std::abs(f.depth.at<float>(v, u + k) - z) < 0.05f * z;
      if (!smooth) continue;
      const double disparity = c.fx * c.baseline / z;
      const double u_r = u - disparity;
      if (u_r < 8) continue;
      const float z_r = depth_r.at<float>(v, static_cast<int>(std::lround(u_r)));
      EXPECT_NEAR(z_r, z, 0.05f * z) << u << "," << v;
      ++geometric;
      // Block matching needs texture and a near-constant disparity across its window.
      cv::Mat win = f.left(cv::Rect(u - 5, v - 5, 11, 11));
      cv::Scalar mean, sd;
      cv::meanStdDev(win, mean, sd);
      if (sd[0] < 4 || disparity > 80) continue;
      bool flat = true;
      for (int dv = -5; dv <= 5 && flat; ++dv)
        for (int du = -5; du <= 5 && flat; ++du) {
          const float zz = f.depth.at<float>(v + dv, u + du);
          flat = zz > 0 && std::abs(c.fx * c.baseline / zz - disparity) < 0.6;
        }
      if (!flat) continue;
      ++matched;
      good += std::abs(MatchDisparity(f.left, f.right, u, v, 90) - disparity) < 0.5;
    }
  }
  std::printf("stereo check: %d pixels geometric, %d block-matched, %d within 0.5 px\n", geometric,
              matched, good);
  EXPECT_GT(geometric, 500);
  ASSERT_GT(matched, 50);
  EXPECT_GT(static_cast<double>(good) / matched, 0.9) << good << " of " << matched;
}

TEST(Renderer, SameInputsAndSeedGiveIdenticalBytes) {
  const Route city = MakeCityRoute(CityOptions{}, 1.65);
  auto render = [&](std::uint64_t world_seed, std::uint64_t noise_seed) {
    WorldOptions wo;
    wo.seed = world_seed;
    PhotometricOptions po;
    po.seed = noise_seed;
    auto world = std::make_shared<const World>(city.poses, wo);
    return StereoRenderer(world, SmallCalib(), po).Render(17, city.poses[300]);
  };
  const StereoFrame a = render(1, 1), b = render(1, 1), c = render(1, 2), d = render(2, 1);
  EXPECT_EQ(EncodePng(a.left, 1), EncodePng(b.left, 1));
  EXPECT_EQ(EncodePng(a.right, 1), EncodePng(b.right, 1));
  EXPECT_GT(cv::norm(a.left, c.left, cv::NORM_L1), 0.0);                   // other sensor noise
  EXPECT_GT(cv::norm(a.left, d.left, cv::NORM_L1) / a.left.total(), 5.0);  // other world
}

TEST(DatasetWriter, PngIsLosslessAtEveryLevel) {
  const Route city = MakeCityRoute(CityOptions{}, 1.65);
  auto world = std::make_shared<const World>(city.poses, WorldOptions{});
  const cv::Mat image =
      StereoRenderer(world, SmallCalib(), PhotometricOptions{}).Render(3, city.poses[40]).left;
  cv::Mat odd(7, 5, CV_8UC1);  // tiny, every byte value step including the wrap-around
  for (int i = 0; i < 35; ++i) odd.data[i] = static_cast<std::uint8_t>(i * 97 + (i % 2) * 255);
  for (const cv::Mat& m : {image, odd}) {
    for (int level : {0, 1, 3, 6, 9}) {
      const std::vector<std::uint8_t> png = EncodePng(m, level);
      const cv::Mat back = cv::imdecode(png, cv::IMREAD_UNCHANGED);
      ASSERT_EQ(back.type(), CV_8UC1) << "level " << level;
      ASSERT_EQ(back.size(), m.size());
      EXPECT_EQ(cv::norm(back, m, cv::NORM_INF), 0.0) << "level " << level;
    }
  }
  // Compressed levels are smaller than the stored (level 0) image.
  EXPECT_LT(EncodePng(image, 1).size(), EncodePng(image, 0).size() * 3 / 4);
}

TEST(Renderer, BytesDoNotDependOnTheThreadCount) {
  // Rows are rendered as parallel tasks; every pixel must be a pure function of its inputs.
  const Route city = MakeCityRoute(CityOptions{}, 1.65);
  auto world = std::make_shared<const World>(city.poses, WorldOptions{});
  const StereoRenderer renderer(world, SmallCalib(), PhotometricOptions{});
  auto render = [&](std::size_t threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    std::vector<cv::Mat> images;
    for (std::size_t i : {40, 900, 2100}) {
      const StereoFrame f = renderer.Render(i, city.poses[i], true);
      images.insert(images.end(), {f.left, f.right, f.depth});
    }
    return images;
  };
  const std::vector<cv::Mat> one = render(1), two = render(2), four = render(4);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t k = 0; k < one.size(); ++k) {
    const std::size_t bytes = one[k].total() * one[k].elemSize();
    EXPECT_EQ(std::memcmp(one[k].data, two[k].data, bytes), 0) << "image " << k;
    EXPECT_EQ(std::memcmp(one[k].data, four[k].data, bytes), 0) << "image " << k;
  }
}

TEST(Renderer, PhotometricEffectsAreSwitchable) {
  auto world = std::make_shared<const World>(testing::StraightRoute(50, 1.0), WorldOptions{});
  const PhotometricOptions clean = Clean();
  PhotometricOptions noisy = clean, vignetted = clean, exposed = clean;
  noisy.noise = true;
  vignetted.vignette = true;
  exposed.exposure = true;
  const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const cv::Mat base = StereoRenderer(world, SmallCalib(), clean).Render(5, T).left;
  const cv::Mat n = StereoRenderer(world, SmallCalib(), noisy).Render(5, T).left;
  const cv::Mat v = StereoRenderer(world, SmallCalib(), vignetted).Render(5, T).left;
  cv::Mat diff;
  cv::absdiff(base, n, diff);
  EXPECT_NEAR(cv::mean(diff)[0], 1.5 * 0.8, 0.4);  // E|N(0, 1.5)| = 1.2
  // Vignetting darkens the corners, not the centre.
  EXPECT_LT(cv::mean(v(cv::Rect(0, 0, 20, 20)))[0], cv::mean(base(cv::Rect(0, 0, 20, 20)))[0] - 5);
  EXPECT_NEAR(v.at<uchar>(60, 160), base.at<uchar>(60, 160), 1);
  // Exposure drifts slowly: neighbouring frames almost equal, far frames different.
  const StereoRenderer er(world, SmallCalib(), exposed);
  EXPECT_NEAR(er.ExposureAt(100).gain, er.ExposureAt(101).gain, 0.005);
  float spread = 0;
  for (int k = 0; k < 300; k += 10)
    spread = std::max(spread, std::abs(er.ExposureAt(k).gain - 1.0f));
  EXPECT_GT(spread, 0.03f);
}

TEST(Renderer, RevisitedPlaceLooksTheSameAndDistantPlacesDoNot) {
  const Route city = MakeCityRoute(CityOptions{}, 1.65);
  auto world = std::make_shared<const World>(city.poses, WorldOptions{});
  const StereoRenderer renderer(world, SmallCalib(), Clean());
  // Pairs of frames from different passes at (nearly) the same pose, same direction.
  std::vector<std::pair<std::size_t, std::size_t>> revisits;
  for (std::size_t i = 0; i < city.poses.size() && revisits.size() < 3; i += 150) {
    for (std::size_t j = i + 600; j < city.poses.size(); ++j) {
      const double dist = (city.poses[i].translation() - city.poses[j].translation()).norm();
      const double c = city.poses[i].linear().col(2).dot(city.poses[j].linear().col(2));
      if (dist < 0.3 && c > 0.999) {
        revisits.push_back({i, j});
        break;
      }
    }
  }
  ASSERT_GE(revisits.size(), 2u);
  for (const auto& [i, j] : revisits) {
    // 50 m further along the route from frame i.
    std::size_t k = i;
    while (k + 1 < city.poses.size() &&
           (city.poses[k].translation() - city.poses[i].translation()).norm() < 50)
      ++k;
    const cv::Mat a = renderer.Render(i, city.poses[i]).left;
    const cv::Mat b = renderer.Render(j, city.poses[j]).left;
    const cv::Mat far = renderer.Render(k, city.poses[k]).left;
    const double same = cv::norm(a, b, cv::NORM_L1) / a.total();
    const double other = cv::norm(a, far, cv::NORM_L1) / a.total();
    EXPECT_LT(same, 0.4 * other) << "frames " << i << " / " << j << " vs " << k;
    EXPECT_LT(same, 12.0);
  }
}

}  // namespace
}  // namespace cogmap::synth
