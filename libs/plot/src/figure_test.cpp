#include "cogmap/plot/figure.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>

namespace cogmap::plot {
namespace {

TEST(Plot, NiceTicksCoverRangeWithRoundSteps) {
  const auto t = NiceTicks(-3.2, 47.0, 5);
  ASSERT_GE(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t[1] - t[0], 10.0);
  EXPECT_DOUBLE_EQ(t.front(), 0.0);
  EXPECT_TRUE(NiceTicks(1.0, 1.0).empty());
}

TEST(Plot, ColormapRunsBlueToRed) {
  const cv::Scalar lo = Colormap(0.0), hi = Colormap(1.0);
  EXPECT_GT(lo[0], lo[2]);  // blue > red at 0 (BGR)
  EXPECT_GT(hi[2], hi[0]);  // red > blue at 1
}

TEST(Plot, DrawsDataInsideAxesAndSavesPng) {
  Figure f(400, 300, "test");
  f.XLabel("x [m]");
  f.YLabel("y [m]");
  std::vector<double> x, y, v;
  for (int i = 0; i <= 100; ++i) {
    x.push_back(i);
    y.push_back(std::sin(i * 0.1) * 10);
    v.push_back(i / 100.0);
  }
  f.Line(x, y, kRed, 2, "sine");
  f.ScatterMapped(x, y, v, 0.0, 1.0, 2, "rate");
  const cv::Mat img = f.Render();
  ASSERT_EQ(img.cols, 400);
  ASSERT_EQ(img.rows, 300);
  // Somewhere in the plot there must be a non-white, non-grey (coloured) pixel.
  int coloured = 0;
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
      coloured += std::abs(p[0] - p[2]) > 80;
    }
  }
  EXPECT_GT(coloured, 200);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("cogmap_plot_" + std::to_string(::getpid()) + ".png"))
                               .string();
  f.Save(path);
  const cv::Mat back = cv::imread(path);
  EXPECT_EQ(back.cols, 400);
  std::filesystem::remove(path);
  EXPECT_THROW(f.Save("/nonexistent-dir/x.png"), std::runtime_error);
}

}  // namespace
}  // namespace cogmap::plot
