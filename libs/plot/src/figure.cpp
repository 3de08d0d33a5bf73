#include "cogmap/plot/figure.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace cogmap::plot {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.45;
constexpr int kMarginLeft = 70, kMarginBottom = 50, kMarginTop = 36, kMarginRight = 20;
constexpr int kBarWidth = 70;

std::string TickText(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step)));
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, std::fabs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

void PutText(cv::Mat* img, const std::string& s, cv::Point p, double scale = kFontScale,
             const cv::Scalar& color = kBlack) {
  cv::putText(*img, s, p, kFont, scale, color, 1, cv::LINE_AA);
}

cv::Size TextSize(const std::string& s, double scale = kFontScale) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, 1, &base);
}

}  // namespace

cv::Mat HeatMap(const float* data, int rows, int cols, const HeatMapOptions& options) {
  // applyColorMap rebuilds its 256-entry table on every call (most of the cost of a small
  // panel): build the jet table once and map with cv::LUT.
  static const cv::Mat lut = [] {
    cv::Mat ramp(1, 256, CV_8U), table;
    for (int i = 0; i < 256; ++i) ramp.at<unsigned char>(0, i) = static_cast<unsigned char>(i);
    cv::applyColorMap(ramp, table, cv::COLORMAP_JET);
    return table;
  }();
  const cv::Mat m(rows, cols, CV_32F, const_cast<float*>(data));
  double lo = options.lo, hi = options.hi;
  if (options.range != HeatMapOptions::Range::kFixed) cv::minMaxLoc(m, &lo, &hi);
  if (options.range == HeatMapOptions::Range::kZeroMax) lo = 0.0;
  const double a = hi > lo ? 255.0 / (hi - lo) : 0.0;
  cv::Mat grey, bgr, colour;
  m.convertTo(grey, CV_8U, a, -lo * a);
  if (options.flip_vertical) cv::flip(grey, grey, 0);
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  cv::LUT(bgr, lut, colour);
  const int cw = std::max(1, options.cell_width), ch = std::max(1, options.cell_height);
  if (cw == 1 && ch == 1) return colour;
  cv::Mat big;
  cv::resize(colour, big, cv::Size(cols * cw, rows * ch), 0, 0, cv::INTER_NEAREST);
  return big;
}

cv::Mat HeatMap(const float* data, int rows, int cols, int scale) {
  HeatMapOptions o;
  o.cell_width = o.cell_height = scale;
  return HeatMap(data, rows, cols, o);
}

cv::Scalar Colormap(double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0);
  cv::Mat1b v(1, 1, static_cast<unsigned char>(std::lround(255 * t)));
  cv::Mat3b c;
  cv::applyColorMap(v, c, cv::COLORMAP_JET);
  return cv::Scalar(c(0, 0)[0], c(0, 0)[1], c(0, 0)[2]);
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double r = raw / mag;
  const double step = (r < 1.5 ? 1 : r < 3 ? 2 : r < 7 ? 5 : 10) * mag;
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * step; t += step) ticks.push_back(t);
  return ticks;
}

Figure::Figure(int width, int height, std::string title)
    : width_(width), height_(height), title_(std::move(title)) {}

void Figure::Limits(double x0, double x1, double y0, double y1) {
  fixed_ = true;
  fx0_ = x0, fx1_ = x1, fy0_ = y0, fy1_ = y1;
}

void Figure::Line(const std::vector<double>& x, const std::vector<double>& y,
                  const cv::Scalar& color, int thickness, const std::string& label) {
  series_.push_back({Kind::kLine, x, y, {}, color, thickness, label});
}

void Figure::Scatter(const std::vector<double>& x, const std::vector<double>& y,
                     const cv::Scalar& color, int radius, const std::string& label) {
  series_.push_back({Kind::kScatter, x, y, {}, color, radius, label});
}

void Figure::ScatterMapped(const std::vector<double>& x, const std::vector<double>& y,
                           const std::vector<double>& values, double vmin, double vmax, int radius,
                           const std::string& bar_label) {
  series_.push_back({Kind::kMapped, x, y, values, kBlack, radius, ""});
  has_bar_ = true;
  vmin_ = vmin;
  vmax_ = vmax > vmin ? vmax : vmin + 1.0;
  bar_label_ = bar_label;
}

void Figure::Segments(const std::vector<cv::Vec4d>& segments, const cv::Scalar& color,
                      int thickness, const std::string& label) {
  Series s{Kind::kSegments, {}, {}, {}, color, thickness, label};
  for (const auto& g : segments) {
    s.x.push_back(g[0]);
    s.y.push_back(g[1]);
    s.x.push_back(g[2]);
    s.y.push_back(g[3]);
  }
  series_.push_back(std::move(s));
}

void Figure::DataLimits(double* x0, double* x1, double* y0, double* y1) const {
  if (fixed_) {
    *x0 = fx0_, *x1 = fx1_, *y0 = fy0_, *y1 = fy1_;
    return;
  }
  *x0 = *y0 = std::numeric_limits<double>::infinity();
  *x1 = *y1 = -std::numeric_limits<double>::infinity();
  for (const auto& s : series_) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      *x0 = std::min(*x0, s.x[i]), *x1 = std::max(*x1, s.x[i]);
      *y0 = std::min(*y0, s.y[i]), *y1 = std::max(*y1, s.y[i]);
    }
  }
  if (!std::isfinite(*x0)) *x0 = 0, *x1 = 1, *y0 = 0, *y1 = 1;
  // 4 % padding, and never a zero-width range.
  const double px = std::max((*x1 - *x0) * 0.04, 1e-6), py = std::max((*y1 - *y0) * 0.04, 1e-6);
  *x0 -= px, *x1 += px, *y0 -= py, *y1 += py;
}

cv::Mat Figure::Render() const {
  cv::Mat img(height_, width_, CV_8UC3, cv::Scalar(255, 255, 255));
  const int right = width_ - kMarginRight - (has_bar_ ? kBarWidth : 0);
  const cv::Rect plot(kMarginLeft, kMarginTop, std::max(10, right - kMarginLeft),
                      std::max(10, height_ - kMarginTop - kMarginBottom));
  double x0, x1, y0, y1;
  DataLimits(&x0, &x1, &y0, &y1);
  if (equal_) {
    // Grow the smaller range so one unit has the same length on both axes.
    const double sx = (x1 - x0) / plot.width, sy = (y1 - y0) / plot.height;
    if (sx > sy) {
      const double c = 0.5 * (y0 + y1), h = 0.5 * sx * plot.height;
      y0 = c - h, y1 = c + h;
    } else {
      const double c = 0.5 * (x0 + x1), w = 0.5 * sy * plot.width;
      x0 = c - w, x1 = c + w;
    }
  }
  const auto to_px = [&](double x, double y) {
    return cv::Point(
        static_cast<int>(std::lround(plot.x + (x - x0) / (x1 - x0) * plot.width)),
        static_cast<int>(std::lround(plot.y + plot.height - (y - y0) / (y1 - y0) * plot.height)));
  };
  // Ticks and grid.
  const auto xt = NiceTicks(x0, x1), yt = NiceTicks(y0, y1);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1;
  for (double t : xt) {
    const cv::Point p = to_px(t, y0);
    cv::line(img, {p.x, plot.y}, {p.x, plot.y + plot.height}, cv::Scalar(235, 235, 235));
    cv::line(img, p, {p.x, p.y + 5}, kBlack);
    const std::string s = TickText(t, xstep);
    PutText(&img, s, {p.x - TextSize(s).width / 2, p.y + 20});
  }
  for (double t : yt) {
    const cv::Point p = to_px(x0, t);
    cv::line(img, {plot.x, p.y}, {plot.x + plot.width, p.y}, cv::Scalar(235, 235, 235));
    cv::line(img, p, {p.x - 5, p.y}, kBlack);
    const std::string s = TickText(t, ystep);
    PutText(&img, s, {p.x - 8 - TextSize(s).width, p.y + 5});
  }
  // Data, clipped to the plot area.
  cv::Mat area = img(plot);
  const cv::Point off(plot.x, plot.y);
  for (const auto& s : series_) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    if (s.kind == Kind::kLine) {
      std::vector<cv::Point> pts;
      for (std::size_t i = 0; i < n; ++i) pts.push_back(to_px(s.x[i], s.y[i]) - off);
      if (pts.size() > 1) cv::polylines(area, pts, false, s.color, s.size, cv::LINE_AA);
    } else if (s.kind == Kind::kSegments) {
      for (std::size_t i = 0; i + 1 < n; i += 2) {
        cv::line(area, to_px(s.x[i], s.y[i]) - off, to_px(s.x[i + 1], s.y[i + 1]) - off, s.color,
                 s.size, cv::LINE_AA);
      }
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        const cv::Scalar c = s.kind == Kind::kMapped && i < s.v.size()
                                 ? Colormap((s.v[i] - vmin_) / (vmax_ - vmin_))
                                 : s.color;
        cv::circle(area, to_px(s.x[i], s.y[i]) - off, s.size, c, cv::FILLED, cv::LINE_AA);
      }
    }
  }
  cv::rectangle(img, plot, kBlack);
  // Labels, title, legend.
  if (!title_.empty()) PutText(&img, title_, {plot.x, kMarginTop - 12}, 0.55);
  if (!xlabel_.empty()) {
    PutText(&img, xlabel_, {plot.x + plot.width / 2 - TextSize(xlabel_).width / 2, height_ - 12});
  }
  if (!ylabel_.empty()) {
    // Rotated y label: draw horizontally on a strip, rotate, paste.
    const cv::Size ts = TextSize(ylabel_);
    cv::Mat strip(ts.height + 8, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    PutText(&strip, ylabel_, {2, ts.height + 2});
    cv::Mat rot;
    cv::rotate(strip, rot, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int top = std::clamp(plot.y + plot.height / 2 - rot.rows / 2, 0, height_ - rot.rows);
    if (rot.rows <= height_ && rot.cols <= kMarginLeft)
      rot.copyTo(img(cv::Rect(4, top, rot.cols, rot.rows)));
  }
  int ly = plot.y + 16;
  for (const auto& s : series_) {
    if (s.label.empty()) continue;
    const int lx = plot.x + plot.width - 10 - TextSize(s.label).width - 30;
    if (s.kind == Kind::kScatter) {
      cv::circle(img, {lx + 12, ly - 4}, std::max(3, s.size), s.color, cv::FILLED, cv::LINE_AA);
    } else {
      cv::line(img, {lx, ly - 4}, {lx + 24, ly - 4}, s.color, std::max(2, s.size), cv::LINE_AA);
    }
    PutText(&img, s.label, {lx + 30, ly});
    ly += 18;
  }
  if (has_bar_) {
    const cv::Rect bar(right + 15, plot.y, 16, plot.height);
    for (int r = 0; r < bar.height; ++r) {
      const double t = 1.0 - static_cast<double>(r) / std::max(1, bar.height - 1);
      cv::line(img, {bar.x, bar.y + r}, {bar.x + bar.width - 1, bar.y + r}, Colormap(t));
    }
    cv::rectangle(img, bar, kBlack);
    const auto bt = NiceTicks(vmin_, vmax_, 4);
    const double bstep = bt.size() > 1 ? bt[1] - bt[0] : 1;
    for (double t : bt) {
      const int y = bar.y + bar.height -
                    static_cast<int>(std::lround((t - vmin_) / (vmax_ - vmin_) * bar.height));
      PutText(&img, TickText(t, bstep), {bar.x + bar.width + 3, y + 4}, 0.4);
    }
    if (!bar_label_.empty()) PutText(&img, bar_label_, {bar.x - 10, bar.y - 8}, 0.4);
  }
  return img;
}

void Figure::Save(const std::string& path) const {
  const cv::Mat img = Render();
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write PNG: " + e.what());
  }
  if (!ok) throw std::runtime_error(path + ": cannot write PNG");
}

}  // namespace cogmap::plot
