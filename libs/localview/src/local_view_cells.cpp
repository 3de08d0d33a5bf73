#include "cogmap/localview/local_view_cells.h"

#include <proto/localview.pb.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace cogmap::localview {

void ReadOptions(config::Reader& r, LocalViewOptions* o) {
  r.Get("crop_left", &o->crop_left, 0.0, 1.0);
  r.Get("crop_right", &o->crop_right, 0.0, 1.0);
  r.Get("crop_top", &o->crop_top, 0.0, 1.0);
  r.Get("crop_bottom", &o->crop_bottom, 0.0, 1.0);
  r.Get("template_width", &o->template_width, 8, 1024);
  r.Get("template_height", &o->template_height, 1, 256);
  r.Get("smoothing_sigma", &o->smoothing_sigma, 0.0, 8.0);
  r.Get("patch_radius", &o->patch_radius, 0, 32);
  r.Get("max_shift", &o->max_shift, 0, 512);
  r.Get("shift_step", &o->shift_step, 1, 64);
  r.Get("match_threshold", &o->match_threshold, 0.0, 1.0);
  r.Get("max_score_ratio", &o->max_score_ratio, 0.0, 1.0);
  r.Get("min_rematch_frames", &o->min_rematch_frames, 0, 1000000);
  r.Get("competitor_exclusion_frames", &o->competitor_exclusion_frames, 0, 1000000);
  r.Get("min_image_stddev", &o->min_image_stddev, 0.0, 128.0);
  r.Get("saturated_level", &o->saturated_level, 1, 255);
  r.Get("max_saturated_fraction", &o->max_saturated_fraction, 0.0, 1.0);
  r.Get("dark_level", &o->dark_level, 0, 254);
  r.Get("max_dark_fraction", &o->max_dark_fraction, 0.0, 1.0);
  if (o->crop_right <= o->crop_left) r.Fail("crop_right", "must be greater than crop_left");
  if (o->crop_bottom <= o->crop_top) r.Fail("crop_bottom", "must be greater than crop_top");
  if (2 * o->max_shift >= o->template_width)
    r.Fail("max_shift", "must be less than half of template_width (the overlap would vanish)");
}

LocalViewCells::LocalViewCells(const LocalViewOptions& options) : options_(options) {
  if (2 * options_.max_shift >= options_.template_width || options_.template_height < 1 ||
      options_.shift_step < 1)
    throw std::invalid_argument("LocalViewOptions: max_shift must be < template_width / 2");
}

bool LocalViewCells::Eligible(const ViewCell& c, std::uint64_t frame_seq) const {
  if (c.previous_session || frame_seq < c.frame_seq) return true;
  return frame_seq - c.frame_seq >= static_cast<std::uint64_t>(options_.min_rematch_frames);
}

bool LocalViewCells::Competes(const ViewCell& c, const ViewCell& best) const {
  if (c.id == best.id) return false;
  if (c.previous_session != best.previous_session) return true;
  const std::uint64_t d =
      c.frame_seq > best.frame_seq ? c.frame_seq - best.frame_seq : best.frame_seq - c.frame_seq;
  return d > static_cast<std::uint64_t>(options_.competitor_exclusion_frames);
}

void LocalViewCells::FindBest(const ViewTemplate& current, std::uint64_t frame_seq, Candidate* best,
                              Candidate* second) const {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  const std::uint32_t npos = std::numeric_limits<std::uint32_t>::max();
  *best = {npos, kNone, 0};
  *second = {npos, kNone, 0};
  // Pass 1: the best eligible template, pruning every template that is already worse than the
  // best so far. Pruned templates keep a lower bound of their score.
  std::vector<ShiftMatch> matches(cells_.size());
  std::vector<std::uint32_t> eligible;
  eligible.reserve(cells_.size());
  for (std::uint32_t i = 0; i < cells_.size(); ++i) {
    if (!Eligible(cells_[i], frame_seq)) continue;
    eligible.push_back(i);
    matches[i] =
        MatchShifted(current, cells_[i].view, options_.max_shift, options_.shift_step, best->score);
    if (matches[i].exact && matches[i].score < best->score)
      *best = {i, matches[i].score, matches[i].shift};
  }
  if (best->index == npos) return;
  // Pass 2: the best competitor (another place: created far in time from the best). Exact scores
  // from pass 1 first, then pruned ones in order of their lower bound until none can be better.
  const ViewCell& b = cells_[best->index];
  std::vector<std::uint32_t> pruned;
  for (std::uint32_t i : eligible) {
    if (!Competes(cells_[i], b)) continue;
    if (matches[i].exact) {
      if (matches[i].score < second->score) *second = {i, matches[i].score, matches[i].shift};
    } else if (matches[i].score < second->score) {
      pruned.push_back(i);
    }
  }
  std::stable_sort(pruned.begin(), pruned.end(), [&](std::uint32_t x, std::uint32_t y) {
    return matches[x].score < matches[y].score;
  });
  for (std::uint32_t i : pruned) {
    if (matches[i].score >= second->score) break;
    const ShiftMatch m = MatchShifted(current, cells_[i].view, options_.max_shift,
                                      options_.shift_step, second->score);
    if (m.exact && m.score < second->score) *second = {i, m.score, m.shift};
  }
}

ViewActivation LocalViewCells::Evaluate(std::uint64_t frame_seq, std::int64_t t_ns,
                                        const cv::Mat& left, ViewTemplate* current,
                                        ImageQuality* quality, int* shift) const {
  ViewActivation out;
  out.frame_seq = frame_seq;
  out.t_ns = t_ns;
  out.score = 1.0;
  out.second_score = 1.0;
  if (!left.empty() && left.type() != CV_8UC1)
    throw std::invalid_argument("LocalViewCells::Step: the left image must be CV_8UC1");
  *quality = left.empty() ? ImageQuality::kEmpty
                          : CheckImage(left(CropRect(left.size(), options_)), options_);
  *shift = 0;
  if (*quality != ImageQuality::kOk) {
    out.valid = false;
    return out;
  }
  *current = MakeTemplate(left, options_);
  return Decide(frame_seq, t_ns, *current, shift);
}

ViewActivation LocalViewCells::Decide(std::uint64_t frame_seq, std::int64_t t_ns,
                                      const ViewTemplate& current, int* shift) const {
  ViewActivation out;
  out.frame_seq = frame_seq;
  out.t_ns = t_ns;
  out.score = 1.0;
  out.second_score = 1.0;
  Candidate best, second;
  FindBest(current, frame_seq, &best, &second);
  if (std::isfinite(best.score)) out.score = best.score;
  if (std::isfinite(second.score)) out.second_score = second.score;
  *shift = best.shift;
  // A place is recognised when its template is close enough and (optionally) clearly closer
  // than any other place's: the ratio test rejects matches in look-alike streets.
  const bool distinct = options_.max_score_ratio >= 1.0 || !std::isfinite(second.score) ||
                        best.score < options_.max_score_ratio * second.score;
  if (std::isfinite(best.score) && best.score < options_.match_threshold && distinct) {
    out.view_id = cells_[best.index].id;
    out.novel = false;
  } else {
    out.view_id = static_cast<std::uint32_t>(cells_.size());
    out.novel = true;
  }
  return out;
}

ViewActivation LocalViewCells::Peek(std::uint64_t frame_seq, std::int64_t t_ns,
                                    const cv::Mat& left) const {
  ViewTemplate current;
  ImageQuality quality;
  int shift;
  return Evaluate(frame_seq, t_ns, left, &current, &quality, &shift);
}

ViewActivation LocalViewCells::Step(std::uint64_t frame_seq, std::int64_t t_ns,
                                    const cv::Mat& left) {
  ViewTemplate current;
  const ViewActivation out =
      Evaluate(frame_seq, t_ns, left, &current, &last_quality_, &last_shift_);
  if (out.novel) cells_.push_back({out.view_id, frame_seq, t_ns, false, std::move(current)});
  return out;
}

ViewActivation LocalViewCells::StepTemplate(std::uint64_t frame_seq, std::int64_t t_ns,
                                            ViewTemplate current) {
  if (current.width != options_.template_width || current.height != options_.template_height)
    throw std::invalid_argument("LocalViewCells::StepTemplate: template size differs from options");
  last_quality_ = ImageQuality::kOk;
  const ViewActivation out = Decide(frame_seq, t_ns, current, &last_shift_);
  if (out.novel) cells_.push_back({out.view_id, frame_seq, t_ns, false, std::move(current)});
  return out;
}

void LocalViewCells::AddCellForTesting(std::uint64_t frame_seq, ViewTemplate view) {
  const auto id = static_cast<std::uint32_t>(cells_.size());
  cells_.push_back({id, frame_seq, 0, false, std::move(view)});
}

std::string LocalViewCells::SerializeState() const {
  proto::LocalViewState state;
  state.set_version(1);
  state.set_template_width(static_cast<std::uint32_t>(options_.template_width));
  state.set_template_height(static_cast<std::uint32_t>(options_.template_height));
  const std::size_t n =
      static_cast<std::size_t>(options_.template_width) * options_.template_height;
  for (const ViewCell& c : cells_) {
    proto::ViewCell* p = state.add_cells();
    p->set_id(c.id);
    p->set_frame_seq(c.frame_seq);
    p->set_t_ns(c.t_ns);
    p->set_previous_session(c.previous_session);
    p->set_pixels(reinterpret_cast<const char*>(c.view.pixels.data()), n);
  }
  return state.SerializeAsString();
}

void LocalViewCells::DeserializeState(const std::string& bytes, bool new_session) {
  proto::LocalViewState state;
  if (!state.ParseFromString(bytes))
    throw std::runtime_error("localview state: not a valid LocalViewState protobuf");
  if (state.version() != 1)
    throw std::runtime_error("localview state: unsupported version " +
                             std::to_string(state.version()) + " (expected 1)");
  const int w = static_cast<int>(state.template_width());
  const int h = static_cast<int>(state.template_height());
  if (w != options_.template_width || h != options_.template_height)
    throw std::runtime_error("localview state: templates are " + std::to_string(w) + "x" +
                             std::to_string(h) + " but the options ask for " +
                             std::to_string(options_.template_width) + "x" +
                             std::to_string(options_.template_height));
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<ViewCell> cells;
  cells.reserve(state.cells_size());
  for (int i = 0; i < state.cells_size(); ++i) {
    const proto::ViewCell& p = state.cells(i);
    if (p.id() != static_cast<std::uint32_t>(i))
      throw std::runtime_error("localview state: cell " + std::to_string(i) + " has id " +
                               std::to_string(p.id()) + " (ids must be 0, 1, 2, ...)");
    if (p.pixels().size() != n)
      throw std::runtime_error("localview state: cell " + std::to_string(i) + " has " +
                               std::to_string(p.pixels().size()) + " pixels, expected " +
                               std::to_string(n));
    ViewCell c{p.id(), p.frame_seq(), p.t_ns(), p.previous_session() || new_session, {}};
    c.view.width = w;
    c.view.height = h;
    c.view.pixels.assign(n + 16, 0);
    std::copy(p.pixels().begin(), p.pixels().end(), c.view.pixels.begin());
    cells.push_back(std::move(c));
  }
  cells_ = std::move(cells);
}

}  // namespace cogmap::localview
