#include "snapshot.h"

#include <cogmap/plot/figure.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace cogmap::services {
namespace {

constexpr int kPanel = 240;  // px, height of every panel

// A float array [rows][cols] as a colour-mapped panel of height kPanel with a title.
cv::Mat Panel(const std::vector<float>& data, int rows, int cols, const std::string& title,
              int width) {
  const std::vector<float> zeros(static_cast<std::size_t>(rows) * cols, 0.0f);
  const bool shaped = static_cast<int>(data.size()) == rows * cols;
  cv::Mat big;
  cv::resize(plot::HeatMap(shaped ? data.data() : zeros.data(), rows, cols), big,
             cv::Size(width, kPanel), 0, 0, cv::INTER_NEAREST);
  cv::Mat framed(kPanel + 24, width, CV_8UC3, cv::Scalar(255, 255, 255));
  big.copyTo(framed(cv::Rect(0, 24, width, kPanel)));
  cv::putText(framed, title, {4, 17}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  return framed;
}

}  // namespace

void WriteNeuralSnapshot(const std::string& path, const HdState& hd,
                         const std::vector<GridState>& grids, const PlaceCode& code) {
  std::vector<cv::Mat> panels;
  panels.push_back(Panel(hd.activity, hd.n_nu, hd.n_theta, "HD activity (nu x theta)", 480));
  for (const auto& g : grids) {
    panels.push_back(Panel(g.sheet, g.n_theta, g.n_theta,
                           "grid " + std::to_string(g.module) + " sheet", kPanel));
  }
  const SheetShape sheet = PlaceSheet(code.n_cells);
  std::vector<float> place(static_cast<std::size_t>(sheet.rows) * sheet.cols, 0.0f);
  for (std::size_t i = 0; i < code.ids.size(); ++i) {
    if (code.ids[i] < place.size()) place[code.ids[i]] = code.rates[i];
  }
  panels.push_back(Panel(
      place, sheet.rows, sheet.cols,
      "DG place code (" + std::to_string(sheet.rows) + " x " + std::to_string(sheet.cols) + ")",
      kPanel));
  cv::Mat row;
  cv::hconcat(panels, row);
  cv::Mat out(row.rows + 24, row.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  row.copyTo(out(cv::Rect(0, 24, row.cols, row.rows)));
  cv::putText(out, "frame " + std::to_string(hd.frame_seq), {4, 17}, cv::FONT_HERSHEY_SIMPLEX, 0.55,
              {0, 0, 0}, 1, cv::LINE_AA);
  cv::imwrite(path, out);
}

}  // namespace cogmap::services
