#pragma once
// A small PNG plotting helper on OpenCV drawing: one set of axes per figure with ticks, labels,
// title, legend, lines, scatter (plain or colour-mapped with a colour bar) and segments.
// Data are collected first; limits are computed at Render() (optionally equal aspect).
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace cogmap::plot {

// BGR colours.
inline const cv::Scalar kBlack(0, 0, 0), kGrey(170, 170, 170), kRed(40, 40, 220),
    kBlue(200, 90, 30), kGreen(60, 160, 60), kOrange(0, 140, 255), kPurple(160, 60, 140);

// Jet-like colour of t in [0, 1] (OpenCV COLORMAP_JET: blue = 0 ... red = 1, as in the paper).
cv::Scalar Colormap(double t);
// How HeatMap maps a float array to the jet scale and to pixels.
struct HeatMapOptions {
  enum class Range {
    kMinMax,   // the array's own min (blue) .. max (red)
    kZeroMax,  // 0 .. the array's max (an activity's absolute level; below 0 saturates to blue)
    kFixed,    // lo .. hi below (one colour scale shared by several panels)
  };
  Range range = Range::kMinMax;
  double lo = 0.0, hi = 1.0;  // kFixed only
  // Data row 0 drawn at the bottom (a y-up axis, as in the paper's panels).
  bool flip_vertical = false;
  int cell_width = 1, cell_height = 1;  // pixels per cell
};
// `data` [rows][cols] colour-mapped (jet); a range with hi <= lo (a flat array) is all blue.
cv::Mat HeatMap(const float* data, int rows, int cols, const HeatMapOptions& options);
// The default options: own min..max, each cell scale x scale pixels.
cv::Mat HeatMap(const float* data, int rows, int cols, int scale = 1);
// Tick positions "nice" for [lo, hi] with about `target` ticks.
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

class Figure {
 public:
  Figure(int width, int height, std::string title = "");
  void XLabel(const std::string& s) { xlabel_ = s; }
  void YLabel(const std::string& s) { ylabel_ = s; }
  void EqualAspect(bool on = true) { equal_ = on; }
  // Fixes the limits instead of taking them from the data.
  void Limits(double x0, double x1, double y0, double y1);

  void Line(const std::vector<double>& x, const std::vector<double>& y, const cv::Scalar& color,
            int thickness = 1, const std::string& label = "");
  void Scatter(const std::vector<double>& x, const std::vector<double>& y, const cv::Scalar& color,
               int radius = 2, const std::string& label = "");
  // Colour-mapped scatter; values are normalised to [vmin, vmax] and a colour bar is drawn.
  void ScatterMapped(const std::vector<double>& x, const std::vector<double>& y,
                     const std::vector<double>& values, double vmin, double vmax, int radius = 2,
                     const std::string& bar_label = "");
  // Independent segments (x0,y0)-(x1,y1).
  void Segments(const std::vector<cv::Vec4d>& segments, const cv::Scalar& color, int thickness = 1,
                const std::string& label = "");

  cv::Mat Render() const;
  // Writes a PNG; throws std::runtime_error naming the file on failure.
  void Save(const std::string& path) const;

 private:
  enum class Kind { kLine, kScatter, kMapped, kSegments };
  struct Series {
    Kind kind;
    std::vector<double> x, y, v;
    cv::Scalar color;
    int size = 1;
    std::string label;
  };
  void DataLimits(double* x0, double* x1, double* y0, double* y1) const;

  int width_, height_;
  std::string title_, xlabel_, ylabel_;
  bool equal_ = false;
  bool fixed_ = false;
  double fx0_ = 0, fx1_ = 1, fy0_ = 0, fy1_ = 1;
  std::vector<Series> series_;
  bool has_bar_ = false;
  double vmin_ = 0, vmax_ = 1;
  std::string bar_label_;
};

}  // namespace cogmap::plot
