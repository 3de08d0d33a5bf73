#include "cogmap/plot/figure.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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

// The jet colour of grey level g, as cv::applyColorMap gives it.
cv::Vec3b Jet(int g) {
  cv::Mat1b v(1, 1, static_cast<unsigned char>(g));
  cv::Mat3b c;
  cv::applyColorMap(v, c, cv::COLORMAP_JET);
  return c(0, 0);
}

TEST(Plot, HeatMapDefaultIsJetOverOwnMinMax) {
  cv::Mat1f m(7, 11);
  cv::randu(m, -3.0f, 5.0f);
  double lo = 0, hi = 0;
  cv::minMaxLoc(m, &lo, &hi);
  cv::Mat grey, want;
  m.convertTo(grey, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  cv::applyColorMap(grey, want, cv::COLORMAP_JET);
  const cv::Mat got = HeatMap(m.ptr<float>(), m.rows, m.cols);
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0.0);
  const cv::Mat big = HeatMap(m.ptr<float>(), m.rows, m.cols, 3);
  ASSERT_EQ(big.size(), cv::Size(33, 21));
  EXPECT_EQ(big.at<cv::Vec3b>(20, 32), want.at<cv::Vec3b>(6, 10));
  const std::vector<float> flat(6, 2.5f);
  const cv::Mat blue = HeatMap(flat.data(), 2, 3);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(blue.at<cv::Vec3b>(i / 3, i % 3), Jet(0));
}

TEST(Plot, HeatMapOptionsRangeFlipAndCells) {
  const std::vector<float> d{1.0f,  2.0f, 4.0f,   // row 0
                             -1.0f, 0.5f, 8.0f};  // row 1
  HeatMapOptions o;
  o.range = HeatMapOptions::Range::kZeroMax;
  cv::Mat img = HeatMap(d.data(), 2, 3, o);
  EXPECT_EQ(img.at<cv::Vec3b>(0, 2), Jet(128));  // 4 / 8 * 255 = 127.5, rounded to even
  EXPECT_EQ(img.at<cv::Vec3b>(1, 0), Jet(0));    // below 0 saturates
  EXPECT_EQ(img.at<cv::Vec3b>(1, 2), Jet(255));
  o.flip_vertical = true;
  o.cell_width = 2;
  o.cell_height = 3;
  img = HeatMap(d.data(), 2, 3, o);
  ASSERT_EQ(img.size(), cv::Size(6, 6));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 5), Jet(255));  // data row 1 now at the top
  EXPECT_EQ(img.at<cv::Vec3b>(5, 4), Jet(128));  // data row 0 at the bottom
  o = HeatMapOptions{};
  o.range = HeatMapOptions::Range::kFixed;
  o.lo = 1.0;
  o.hi = 2.0;
  img = HeatMap(d.data(), 2, 3, o);
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), Jet(0));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 1), Jet(255));
  EXPECT_EQ(img.at<cv::Vec3b>(1, 2), Jet(255));  // above hi saturates
  o.hi = o.lo;                                   // an empty range is all blue
  img = HeatMap(d.data(), 2, 3, o);
  EXPECT_EQ(img.at<cv::Vec3b>(1, 2), Jet(0));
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
