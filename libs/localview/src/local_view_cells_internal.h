#pragma once
// Hooks into LocalViewCells for evidence tools and benchmarks only: not the region's contract
// (the service uses the stereo Step and the readouts of local_view_cells.h).
#include <cogmap/localview/local_view_cells.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

namespace cogmap::localview {

struct LocalViewCellsAccess {
  // Step on a template made earlier by MakeTemplate with the cells' options from an image that
  // passed CheckImage (evidence sweeps over thresholds reuse the templates of a whole dataset).
  static ViewActivation StepTemplate(LocalViewCells* cells, std::uint64_t frame_seq,
                                     std::int64_t t_ns, ViewTemplate current) {
    const LocalViewOptions& o = cells->options_;
    if (current.width != o.template_width || current.height != o.template_height)
      throw std::invalid_argument("StepTemplate: template size differs from options");
    cells->last_quality_ = ImageQuality::kOk;
    LocalViewCells::Decision d = cells->Decide(frame_seq, t_ns, current);
    const ViewActivation out = d.out;
    cells->Commit(std::move(d), std::move(current));
    return out;
  }
  // What the left-only Step would return, without storing anything.
  static ViewActivation Peek(const LocalViewCells& cells, std::uint64_t frame_seq,
                             std::int64_t t_ns, const cv::Mat& left) {
    ViewTemplate current;
    ImageQuality quality;
    LocalViewCells::Decision d;
    cells.Evaluate(frame_seq, t_ns, left, &current, &quality, &d);
    return d.out;
  }
  // Best single-frame candidate for `current` on frame_seq (cell id or -1, its score) as Step
  // would find it, without storing anything (brings the coarse index up to date).
  static std::pair<long, double> Best(const LocalViewCells& cells, std::uint64_t frame_seq,
                                      const ViewTemplate& current) {
    const LocalViewCells::Decision d = cells.Decide(frame_seq, 0, current);
    return {d.best_id, d.out.score};
  }
  // The cells the exact search would compare on frame_seq (the index's candidates above
  // index.min_templates cells).
  static std::vector<std::uint32_t> SearchSet(const LocalViewCells& cells, std::uint64_t frame_seq,
                                              const ViewTemplate& current) {
    return cells.SearchSet(current, frame_seq);
  }
  // Appends a cell directly (id = size()).
  static void AddCell(LocalViewCells* cells, std::uint64_t frame_seq, ViewTemplate view) {
    const auto id = static_cast<std::uint32_t>(cells->cells_.size());
    cells->cells_.push_back({id, frame_seq, 0, false, std::move(view), {}});
  }
  // Cell with the best single-frame score for the last frame given to Step, matched or not
  // (-1 when there was no candidate): for precision/recall curves.
  static long LastBestId(const LocalViewCells& cells) { return cells.last_best_id_; }
};

}  // namespace cogmap::localview
