#include "cogmap/viz/panels.h"

#include <cogmap/core/types.h>
#include <cogmap/plot/figure.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace cogmap::viz {
namespace {

const cv::Scalar kWhite(255, 255, 255);

void Label(cv::Mat* img, const std::string& s, cv::Point p, double scale = 0.45,
           const cv::Scalar& colour = kWhite) {
  cv::putText(*img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(*img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

bool Shaped(std::size_t size, std::uint64_t expected) {
  return expected > 0 && expected < (1u << 26) && size == expected;
}

}  // namespace

cv::Mat Placeholder(int width, int height, const std::string& text) {
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(90, 90, 90));
  Label(&img, text, {10, height / 2});
  return img;
}

cv::Mat CameraPanel(const msg::StereoFrame& f) {
  const std::uint64_t w = f.width(), h = f.height();
  if (!Shaped(f.left().size(), w * h)) return Placeholder(620, 188, "malformed StereoFrame");
  return cv::Mat(static_cast<int>(h), static_cast<int>(w), CV_8U,
                 const_cast<unsigned char*>(f.left().data()))
      .clone();
}

cv::Mat HdPanel(const msg::HdState& s) {
  const std::uint64_t nt = s.n_theta(), nn = s.n_nu();
  if (!Shaped(s.activity().size(), nt * nn)) return Placeholder(480, 200, "malformed HdState");
  const int cols = static_cast<int>(nt), rows = static_cast<int>(nn);
  // Native resolution (the page scales it up, pixelated); row 0 marks the readout heading.
  cv::Mat img(rows + 1, cols, CV_8UC3, cv::Scalar(40, 40, 40));
  plot::HeatMap(s.activity().data(), rows, cols).copyTo(img(cv::Rect(0, 1, cols, rows)));
  const double psi = std::fmod(std::fmod(s.heading(), 2 * M_PI) + 2 * M_PI, 2 * M_PI);
  const int x = std::min(cols - 1, static_cast<int>(psi / (2 * M_PI) * cols));
  img.at<cv::Vec3b>(0, x) = cv::Vec3b(255, 255, 255);
  return img;
}

cv::Mat GridSheetPanel(const msg::GridState& s) {
  const std::uint64_t n = s.n_theta();
  if (!Shaped(s.sheet().size(), n * n)) return Placeholder(200, 200, "malformed GridState");
  return plot::HeatMap(s.sheet().data(), static_cast<int>(n), static_cast<int>(n));
}

std::pair<int, int> PeakVelocitySlice(const msg::GridState& s) {
  const std::uint64_t n = s.n_theta(), v = s.n_nu();
  if (!Shaped(s.activity().size(), v * v * n * n)) return {-1, -1};
  const auto* a = s.activity().data();
  double best = -1;
  std::pair<int, int> at{0, 0};
  for (std::uint64_t k = 0; k < v * v; ++k) {
    const double sum = std::accumulate(a + k * n * n, a + (k + 1) * n * n, 0.0);
    if (sum > best) best = sum, at = {static_cast<int>(k / v), static_cast<int>(k % v)};
  }
  return at;
}

cv::Mat GridConjunctivePanel(const msg::GridState& s) {
  const auto peak = PeakVelocitySlice(s);
  if (peak.first < 0) return Placeholder(200, 200, "malformed GridState");
  const int n = static_cast<int>(s.n_theta()), v = static_cast<int>(s.n_nu());
  const int gap = 1, tile = n;  // native resolution: the page scales it up
  const int side = v * tile + (v - 1) * gap;
  cv::Mat img(side, side, CV_8UC3, cv::Scalar(40, 40, 40));
  // One colour scale over all slices: how activity spreads over velocity is the point.
  const cv::Mat colour = plot::HeatMap(s.activity().data(), v * v * n, n);  // slices stacked
  for (int k = 0; k < v * v; ++k) {
    const int iy = k / v, ix = k % v;
    colour(cv::Rect(0, k * n, n, n))
        .copyTo(img(cv::Rect(ix * (tile + gap), iy * (tile + gap), tile, tile)));
  }
  // Outline in the gap around the peak slice (clipped at the border).
  const cv::Rect r(peak.second * (tile + gap) - 1, peak.first * (tile + gap) - 1, tile + 2,
                   tile + 2);
  cv::rectangle(img, r, kWhite, 1);
  return img;
}

std::vector<std::pair<std::uint32_t, float>> TopUnits(const msg::PlaceCode& c, int k) {
  std::vector<std::pair<std::uint32_t, float>> u;
  for (std::size_t i = 0; i < c.ids().size() && i < c.rates().size(); ++i)
    u.emplace_back(c.ids()[i], c.rates()[i]);
  std::sort(u.begin(), u.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  if (static_cast<int>(u.size()) > k) u.resize(std::max(0, k));
  return u;
}

cv::Mat PlacePanel(const msg::PlaceCode& c, int top_k) {
  constexpr int kSide = 320;
  if (c.ids().size() != c.rates().size()) return Placeholder(kSide, kSide, "malformed PlaceCode");
  const SheetShape shape = PlaceSheet(c.n_cells());
  const int cell = std::max(1, kSide / std::max(shape.rows, shape.cols));
  std::vector<float> sheet(static_cast<std::size_t>(shape.rows) * shape.cols, 0.0f);
  for (std::size_t i = 0; i < c.ids().size(); ++i) {
    if (c.ids()[i] < sheet.size()) sheet[c.ids()[i]] = c.rates()[i];
  }
  cv::Mat img = plot::HeatMap(sheet.data(), shape.rows, shape.cols, cell);
  for (const auto& [id, rate] : TopUnits(c, top_k)) {
    if (id >= sheet.size()) continue;
    const cv::Point centre(static_cast<int>(id % shape.cols) * cell + cell / 2,
                           static_cast<int>(id / shape.cols) * cell + cell / 2);
    cv::circle(img, centre, 7, kWhite, 2, cv::LINE_AA);
  }
  return img;
}

cv::Mat BvcPanel(const msg::BvcActivation& a) {
  constexpr int kSide = 320, kInner = 12;
  const std::uint64_t nd = a.n_directions(), nr = a.n_distances();
  if (!Shaped(a.code().size(), nd * nr)) return Placeholder(kSide, kSide, "malformed BVC code");
  cv::Mat img(kSide, kSide, CV_8UC3, cv::Scalar(40, 40, 40));
  const float top = *std::max_element(a.code().begin(), a.code().end());
  const cv::Point2d c(kSide / 2.0, kSide / 2.0);
  const double ring = (kSide / 2.0 - 4 - kInner) / static_cast<double>(nr);
  const double bin = 2.0 * M_PI / static_cast<double>(nd);
  for (std::uint64_t d = 0; d < nd; ++d) {
    for (std::uint64_t r = 0; r < nr; ++r) {
      const float rate = a.code()[d * nr + r];
      if (rate <= 0.0f || top <= 0.0f) continue;
      // The cell's wedge: direction bin d (centred on d * bin, counter-clockwise from east).
      std::vector<cv::Point> poly;
      const double r0 = kInner + ring * r, r1 = r0 + ring;
      for (int k = 0; k <= 4; ++k) {
        const double t = (d - 0.5 + k / 4.0) * bin;
        poly.emplace_back(cv::Point2d(c.x + r1 * std::cos(t), c.y - r1 * std::sin(t)));
      }
      for (int k = 4; k >= 0; --k) {
        const double t = (d - 0.5 + k / 4.0) * bin;
        poly.emplace_back(cv::Point2d(c.x + r0 * std::cos(t), c.y - r0 * std::sin(t)));
      }
      cv::fillConvexPoly(img, poly, plot::Colormap(rate / top), cv::LINE_AA);
    }
  }
  cv::circle(img, c, 4, kWhite, cv::FILLED, cv::LINE_AA);
  Label(&img, "N", {kSide / 2 - 5, 14});
  Label(&img, "E", {kSide - 14, kSide / 2 + 5});
  return img;
}

cv::Mat MapPanel(const msg::MapUpdate& m) {
  plot::Figure f(640, 560, "frame " + std::to_string(m.header().frame_seq()));
  f.XLabel("x [m]");
  f.YLabel("y [m]");
  f.EqualAspect();
  std::map<std::uint32_t, cv::Point2d> at;
  std::vector<double> vx, vy;
  for (const auto& v : m.vertices()) {
    at[v.id()] = {v.x(), v.y()};
    vx.push_back(v.x());
    vy.push_back(v.y());
  }
  std::vector<cv::Vec4d> links, loops;
  for (const auto& l : m.links()) {
    const auto a = at.find(l.from_vertex()), b = at.find(l.to_vertex());
    if (a == at.end() || b == at.end()) continue;
    (l.loop_closure() ? loops : links)
        .emplace_back(a->second.x, a->second.y, b->second.x, b->second.y);
  }
  f.Segments(links, plot::kGrey, 1, "links");
  f.Scatter(vx, vy, plot::kBlue, 2, "vertices");
  if (!loops.empty()) f.Segments(loops, plot::kRed, 2, "loop-closure links");
  std::vector<double> lx, ly;
  for (const auto& e : m.loops()) {
    const auto v = at.find(e.vertex());
    if (v == at.end()) continue;
    lx.push_back(v->second.x);
    ly.push_back(v->second.y);
  }
  if (!lx.empty()) f.Scatter(lx, ly, plot::kGreen, 5, "loop closures");
  f.Segments({{m.x(), m.y(), m.x() + 5 * std::cos(m.theta()), m.y() + 5 * std::sin(m.theta())}},
             plot::kOrange, 2);
  f.Scatter({m.x()}, {m.y()}, plot::kOrange, 6, "current pose");
  return f.Render();
}

std::vector<unsigned char> EncodeJpeg(const cv::Mat& img) {
  std::vector<unsigned char> out;
  cv::imencode(".jpg", img, out, {cv::IMWRITE_JPEG_QUALITY, 85});
  return out;
}

std::vector<unsigned char> EncodePng(const cv::Mat& img) {
  std::vector<unsigned char> out;
  // Level 1: a fraction of the default's time for slightly larger files (local connection).
  cv::imencode(".png", img, out, {cv::IMWRITE_PNG_COMPRESSION, 1});
  return out;
}

}  // namespace cogmap::viz
