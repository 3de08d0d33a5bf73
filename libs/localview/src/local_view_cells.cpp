#include "cogmap/localview/local_view_cells.h"

#include <proto/localview.pb.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "template_index.h"

namespace cogmap::localview {

void ReadOptions(config::Reader& r, TemplateIndexOptions* o) {
  r.Get("min_templates", &o->min_templates, 0, 100000000);
  r.Get("neighbours", &o->neighbours, 1, 100000);
  r.Get("ef_search", &o->ef_search, 1, 100000);
  r.Get("ef_construction", &o->ef_construction, 1, 100000);
  r.Get("links", &o->links, 2, 1000);
  r.Get("seed", &o->seed, 0, 1000000000);
}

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
  r.Get("max_vshift", &o->max_vshift, 0, 64);
  r.Get("vshift_candidates", &o->vshift_candidates, 0, 1000000);
  r.Get("match_threshold", &o->match_threshold, 0.0, 1.0);
  r.Get("max_score_ratio", &o->max_score_ratio, 0.0, 1.0);
  r.Get("min_rematch_frames", &o->min_rematch_frames, 0, 1000000);
  r.Get("competitor_exclusion_frames", &o->competitor_exclusion_frames, 0, 1000000);
  r.Get("min_image_stddev", &o->min_image_stddev, 0.0, 128.0);
  r.Get("saturated_level", &o->saturated_level, 1, 255);
  r.Get("max_saturated_fraction", &o->max_saturated_fraction, 0.0, 1.0);
  r.Get("dark_level", &o->dark_level, 0, 254);
  r.Get("max_dark_fraction", &o->max_dark_fraction, 0.0, 1.0);
  r.Get("sequence_length", &o->sequence_length, 1, 100);
  r.Get("sequence_threshold", &o->sequence_threshold, 0.0, 1.0);
  r.Get("sequence_max_ratio", &o->sequence_max_ratio, 0.0, 1.0);
  r.Get("sequence_speeds", &o->sequence_speeds);
  r.Get("score_cap", &o->score_cap, 0.0, 1.0);
  config::Reader geometry = r.Child("geometry");
  ReadOptions(geometry, &o->geometry);
  config::Reader index = r.Child("index");
  ReadOptions(index, &o->index);
  for (double v : o->sequence_speeds)
    if (!(v > 0.0 && v <= 10.0)) r.Fail("sequence_speeds", "every speed must be in (0, 10]");
  if (o->sequence_speeds.empty()) r.Fail("sequence_speeds", "needs at least one speed");
  if (o->crop_right <= o->crop_left) r.Fail("crop_right", "must be greater than crop_left");
  if (o->crop_bottom <= o->crop_top) r.Fail("crop_bottom", "must be greater than crop_top");
  if (2 * o->max_vshift >= o->template_height)
    r.Fail("max_vshift", "must be less than half of template_height (the overlap would vanish)");
  if (2 * o->max_shift >= o->template_width)
    r.Fail("max_shift", "must be less than half of template_width (the overlap would vanish)");
}

LocalViewCells::LocalViewCells(const LocalViewOptions& options) : options_(options) {
  if (2 * options_.max_shift >= options_.template_width || options_.template_height < 1 ||
      2 * options_.max_vshift >= options_.template_height || options_.shift_step < 1)
    throw std::invalid_argument("LocalViewOptions: max_shift must be < template_width / 2");
  if (options_.sequence_length < 1 || options_.sequence_speeds.empty())
    throw std::invalid_argument("LocalViewOptions: sequence_length >= 1 and a sequence speed");
}

LocalViewCells::~LocalViewCells() = default;
LocalViewCells::LocalViewCells(LocalViewCells&&) noexcept = default;
LocalViewCells& LocalViewCells::operator=(LocalViewCells&&) noexcept = default;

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
                              Candidate* second, Row* row) const {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  const std::uint32_t npos = std::numeric_limits<std::uint32_t>::max();
  *best = {npos, kNone, 0};
  *second = {npos, kNone, 0};
  // With a row to fill or a cascade to rank, every score below score_cap must be exact (a
  // pruned template's lower bound says nothing about its rank); otherwise prune hard.
  const bool cascade = options_.max_vshift > 0 && options_.vshift_candidates > 0;
  const double cap = row || cascade ? options_.score_cap : 0.0;
  if (row) {
    row->frame_seq = frame_seq;
    row->scores.assign(cells_.size(), static_cast<float>(options_.score_cap));
  }
  // Pass 1: the best eligible template, pruning every template that is already worse than the
  // best so far (and than the cap). Pruned templates keep a lower bound of their score.
  // matches[p] belongs to cell ids[p] (ascending ids).
  const std::vector<std::uint32_t> ids = SearchSet(current, frame_seq);
  std::vector<ShiftMatch> matches(ids.size());
  for (std::size_t p = 0; p < ids.size(); ++p) {
    matches[p] = MatchShifted(current, cells_[ids[p]].view, options_.max_shift, options_.shift_step,
                              std::max(cap, best->score));
    if (matches[p].exact && matches[p].score < best->score)
      *best = {ids[p], matches[p].score, matches[p].shift};
  }
  // Cascade: the vertical shift search (camera pitch and height differ between visits) only for
  // the vshift_candidates cells that scored best without it; the cost stays that of pass 1.
  if (cascade && !ids.empty()) {
    std::vector<std::uint32_t> order(ids.size());
    std::iota(order.begin(), order.end(), 0u);
    const std::size_t k =
        std::min(order.size(), static_cast<std::size_t>(options_.vshift_candidates));
    std::partial_sort(order.begin(), order.begin() + k, order.end(),
                      [&](std::uint32_t x, std::uint32_t y) {
                        return matches[x].score < matches[y].score ||
                               (matches[x].score == matches[y].score && x < y);
                      });
    std::sort(order.begin(), order.begin() + k);  // in id order: ties go to the lowest id
    for (std::size_t n = 0; n < k; ++n) {
      const std::uint32_t p = order[n];
      const ShiftMatch m = MatchShifted(current, cells_[ids[p]].view, options_.max_shift,
                                        options_.shift_step, 2.0, options_.max_vshift);
      if (!matches[p].exact || m.score < matches[p].score) matches[p] = m;
    }
    for (std::size_t p = 0; p < ids.size(); ++p)
      if (matches[p].exact && (matches[p].score < best->score ||
                               (matches[p].score == best->score && ids[p] < best->index)))
        *best = {ids[p], matches[p].score, matches[p].shift};
  }
  if (row)
    for (std::size_t p = 0; p < ids.size(); ++p)
      row->scores[ids[p]] = static_cast<float>(std::min(matches[p].score, cap));
  if (best->index == npos) return;
  // Pass 2: the best competitor (another place: created far in time from the best). Exact scores
  // from pass 1 first, then pruned ones in order of their lower bound until none can be better.
  const ViewCell& b = cells_[best->index];
  std::vector<std::uint32_t> pruned;  // positions in ids
  for (std::size_t p = 0; p < ids.size(); ++p) {
    if (!Competes(cells_[ids[p]], b)) continue;
    if (matches[p].exact) {
      if (matches[p].score < second->score) *second = {ids[p], matches[p].score, matches[p].shift};
    } else if (matches[p].score < second->score) {
      pruned.push_back(static_cast<std::uint32_t>(p));
    }
  }
  std::stable_sort(pruned.begin(), pruned.end(), [&](std::uint32_t x, std::uint32_t y) {
    return matches[x].score < matches[y].score;
  });
  for (std::uint32_t p : pruned) {
    if (matches[p].score >= second->score) break;
    const ShiftMatch m = MatchShifted(current, cells_[ids[p]].view, options_.max_shift,
                                      options_.shift_step, second->score);
    if (m.exact && m.score < second->score) *second = {ids[p], m.score, m.shift};
  }
}

std::vector<std::uint32_t> LocalViewCells::SearchSet(const ViewTemplate& current,
                                                     std::uint64_t frame_seq) const {
  std::vector<std::uint32_t> ids;
  const TemplateIndexOptions& io = options_.index;
  if (io.min_templates > 0 && cells_.size() > static_cast<std::size_t>(io.min_templates)) {
    if (!index_) {
      index_ = std::make_unique<TemplateIndex>(options_.template_width, options_.template_height,
                                               options_.max_shift, io);
      indexed_ = 0;
    }
    // Cells are stored in creation order, so the eligible ones not yet indexed are a prefix of
    // the rest (eligibility only grows with the frame number).
    while (indexed_ < cells_.size() && Eligible(cells_[indexed_], frame_seq))
      index_->Add(cells_[indexed_++].view);
    for (std::uint32_t i : index_->Candidates(current))
      if (Eligible(cells_[i], frame_seq)) ids.push_back(i);
    return ids;
  }
  ids.reserve(cells_.size());
  for (std::uint32_t i = 0; i < cells_.size(); ++i)
    if (Eligible(cells_[i], frame_seq)) ids.push_back(i);
  return ids;
}

double LocalViewCells::SequenceScore(const Row& row, std::uint32_t j, double v) const {
  const int length = options_.sequence_length;
  const ViewCell& cj = cells_[j];
  double sum = row.scores[j];
  for (int k = 1; k < length; ++k) {
    const long offset = std::lround(k * v);
    if (offset > static_cast<long>(j)) return std::numeric_limits<double>::infinity();
    const ViewCell& c = cells_[j - offset];
    // The aligned cells must be one stretch of one drive: consecutive frames, allowing a few
    // frames that created no cell (re-activations, refused images) in between.
    if (c.previous_session != cj.previous_session || c.frame_seq > cj.frame_seq ||
        cj.frame_seq - c.frame_seq > static_cast<std::uint64_t>(2 * offset + 2))
      return std::numeric_limits<double>::infinity();
    const Row& h = history_[history_.size() - k];
    sum += c.id < h.scores.size() ? h.scores[c.id] : options_.score_cap;
  }
  return sum / length;
}

void LocalViewCells::FindSequence(const Row& row, Candidate* best, Candidate* second) const {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  const std::uint32_t npos = std::numeric_limits<std::uint32_t>::max();
  *best = {npos, kNone, 0};
  *second = {npos, kNone, 0};
  const std::size_t need = static_cast<std::size_t>(options_.sequence_length - 1);
  if (options_.sequence_length < 2 || history_.size() < need) return;
  // The query frames must be consecutive too (a gap breaks the sequence).
  std::uint64_t next = row.frame_seq;
  for (std::size_t k = 1; k <= need; ++k) {
    const std::uint64_t f = history_[history_.size() - k].frame_seq;
    if (f >= next || next - f > 2) return;
    next = f;
  }
  // Only cells the current frame itself resembles (score below the cap) can end a sequence.
  std::vector<std::pair<std::uint32_t, double>> per_cell;
  for (std::uint32_t j = 0; j < row.scores.size(); ++j) {
    if (row.scores[j] >= options_.score_cap) continue;
    double s = kNone;
    for (double v : options_.sequence_speeds) s = std::min(s, SequenceScore(row, j, v));
    if (!std::isfinite(s)) continue;
    per_cell.emplace_back(j, s);
    if (s < best->score) *best = {j, s, 0};
  }
  if (best->index == npos) return;
  const ViewCell& b = cells_[best->index];
  for (const auto& [j, s] : per_cell)
    if (s < second->score && Competes(cells_[j], b)) *second = {j, s, 0};
}

bool LocalViewCells::Evaluate(std::uint64_t frame_seq, std::int64_t t_ns, const cv::Mat& left,
                              ViewTemplate* current, ImageQuality* quality, Decision* d) const {
  if (!left.empty() && left.type() != CV_8UC1)
    throw std::invalid_argument("LocalViewCells::Step: the left image must be CV_8UC1");
  *quality = left.empty() ? ImageQuality::kEmpty
                          : CheckImage(left(CropRect(left.size(), options_)), options_);
  if (*quality != ImageQuality::kOk) {
    *d = Decision{};
    d->out.frame_seq = frame_seq;
    d->out.t_ns = t_ns;
    d->out.score = 1.0;
    d->out.second_score = 1.0;
    d->out.valid = false;
    return false;
  }
  *current = MakeTemplate(left, options_);
  *d = Decide(frame_seq, t_ns, *current);
  return true;
}

LocalViewCells::Decision LocalViewCells::Decide(std::uint64_t frame_seq, std::int64_t t_ns,
                                                const ViewTemplate& current) const {
  Decision d;
  ViewActivation& out = d.out;
  out.frame_seq = frame_seq;
  out.t_ns = t_ns;
  out.score = 1.0;
  out.second_score = 1.0;
  const bool sequences = options_.sequence_length > 1;
  Candidate best, second;
  FindBest(current, frame_seq, &best, &second, sequences ? &d.row : nullptr);
  if (std::isfinite(best.score)) {
    out.score = best.score;
    d.best_id = static_cast<long>(cells_[best.index].id);
  }
  if (std::isfinite(second.score)) out.second_score = second.score;
  d.shift = best.shift;
  out.view_id = static_cast<std::uint32_t>(cells_.size());
  out.novel = true;
  // A place is recognised when its template is close enough and (optionally) clearly closer
  // than any other place's: the ratio test rejects matches in look-alike streets.
  const bool distinct = options_.max_score_ratio >= 1.0 || !std::isfinite(second.score) ||
                        best.score < options_.max_score_ratio * second.score;
  if (std::isfinite(best.score) && best.score < options_.match_threshold && distinct) {
    out.view_id = cells_[best.index].id;
    out.novel = false;
  }
  if (!sequences) return d;
  // Otherwise the frame may still be recognised as the end of a sequence of frames that all
  // resemble a stretch of the first visit: averaging over the sequence cuts the frame-to-frame
  // noise of the scores, so a looser threshold keeps the same precision.
  Candidate sbest, ssecond;
  FindSequence(d.row, &sbest, &ssecond);
  if (!std::isfinite(sbest.score)) return d;
  d.sequence_score = sbest.score;
  if (!out.novel) return d;
  const bool sdistinct = options_.sequence_max_ratio >= 1.0 || !std::isfinite(ssecond.score) ||
                         sbest.score < options_.sequence_max_ratio * ssecond.score;
  if (sbest.score < options_.sequence_threshold && sdistinct) {
    // Reported in sequence terms: the mean score of the aligned sequence and of the best
    // sequence of another place.
    out.view_id = cells_[sbest.index].id;
    out.novel = false;
    out.score = sbest.score;
    out.second_score = std::isfinite(ssecond.score) ? ssecond.score : 1.0;
    d.by_sequence = true;
  }
  return d;
}

long LocalViewCells::NearestWithKeypoints(std::uint32_t index) const {
  // Cells are created at most one per frame, so those within store_every frames of the match
  // lie within store_every places of it in the list.
  const long n = static_cast<long>(cells_.size()), k = options_.geometry.store_every;
  long best = -1;
  std::uint64_t best_gap = 0;
  for (long j = std::max(0L, static_cast<long>(index) - k);
       j <= std::min(n - 1, static_cast<long>(index) + k); ++j) {
    if (cells_[j].features.size() < static_cast<std::size_t>(options_.geometry.min_inliers)) {
      continue;
    }
    const std::uint64_t a = cells_[j].frame_seq, b = cells_[index].frame_seq;
    const std::uint64_t gap = a > b ? a - b : b - a;
    if (gap > static_cast<std::uint64_t>(k)) continue;
    if (best < 0 || gap < best_gap) best = j, best_gap = gap;
  }
  return best;
}

void LocalViewCells::Verify(const ViewFeatures& current, const io::StereoCalib& camera,
                            Decision* d) {
  ViewActivation& out = d->out;
  // The template names the place; the neighbouring cell that kept keypoints is the one whose
  // frame the measurement (and the networks' snapshots of that cell) refer to.
  const long j = NearestWithKeypoints(out.view_id);
  if (j < 0) {
    last_registration_ = Registration{};
    last_registration_.reason = "no stored keypoints near the matched cell";
  } else {
    last_registration_ = Register(cells_[j].features, current, camera, options_.geometry);
  }
  if (j >= 0 && last_registration_.ok) {
    out.view_id = cells_[j].id;
    out.verified = true;
    out.view_frame_seq = cells_[j].frame_seq;
    out.T_view_cur = last_registration_.T_view_cur;
    out.inliers = static_cast<std::uint32_t>(last_registration_.inliers);
    out.covariance = last_registration_.covariance;
    return;
  }
  // Recognised by appearance, refused by geometry: a new place as far as the circuit knows.
  out.view_id = static_cast<std::uint32_t>(cells_.size());
  out.novel = true;
}

bool LocalViewCells::StoresKeypoints(std::uint64_t frame_seq) const {
  for (auto it = cells_.rbegin(); it != cells_.rend(); ++it) {
    if (it->previous_session || frame_seq < it->frame_seq) break;
    if (frame_seq - it->frame_seq >= static_cast<std::uint64_t>(options_.geometry.store_every)) {
      break;
    }
    if (!it->features.pixels.empty() || !it->features.points.empty()) return false;
  }
  return true;
}

ViewActivation LocalViewCells::Step(const StereoView& frame) {
  ViewTemplate current;
  Decision d;
  Evaluate(frame.frame_seq, frame.t_ns, frame.left, &current, &last_quality_, &d);
  last_registration_ = Registration{};
  last_registration_.reason = "not tried";
  ViewFeatures features;
  const bool verify = d.out.valid && options_.geometry.verify;
  const bool stores = verify && StoresKeypoints(frame.frame_seq);
  // Keypoints are the expensive part: only for a match to verify or a cell that keeps them.
  if (verify && (!d.out.novel || stores)) {
    if (!d.out.novel && options_.geometry.quick_levels > 0) {
      // Most matches verify with the quick keypoints; one they refuse is tried again with all.
      const ViewActivation match = d.out;
      Verify(ExtractQuickFeatures(frame.left, options_.geometry), frame.camera, &d);
      if (!d.out.verified) d.out = match;
    }
    ViewFeatures all;
    if (!d.out.verified) all = ExtractFeatures(frame.left, options_.geometry);
    if (!d.out.novel && !d.out.verified) Verify(all, frame.camera, &d);
    if (d.out.novel && stores) {
      features = StoredFeatures(all, frame.left, frame.right, frame.camera, options_.geometry);
    }
  }
  if (d.out.valid && d.out.novel) d.out.view_frame_seq = frame.frame_seq;
  const ViewActivation out = d.out;
  Commit(std::move(d), std::move(current), std::move(features));
  return out;
}

void LocalViewCells::Commit(Decision&& d, ViewTemplate&& current, ViewFeatures&& features) {
  last_shift_ = d.shift;
  last_sequence_score_ = d.sequence_score;
  last_by_sequence_ = d.by_sequence;
  last_best_id_ = d.best_id;
  const std::size_t keep = static_cast<std::size_t>(std::max(0, options_.sequence_length - 1));
  if (!d.out.valid) {
    history_.clear();  // a refused image breaks every sequence
    return;
  }
  if (d.out.novel)
    cells_.push_back({d.out.view_id, d.out.frame_seq, d.out.t_ns, false, std::move(current),
                      std::move(features)});
  if (keep == 0) return;
  history_.push_back(std::move(d.row));
  if (history_.size() > keep) history_.erase(history_.begin());
}

ViewActivation LocalViewCells::Step(std::uint64_t frame_seq, std::int64_t t_ns,
                                    const cv::Mat& left) {
  ViewTemplate current;
  Decision d;
  Evaluate(frame_seq, t_ns, left, &current, &last_quality_, &d);
  const ViewActivation out = d.out;
  Commit(std::move(d), std::move(current));
  return out;
}

std::string LocalViewCells::SerializeState() const {
  proto::LocalViewState state;
  state.set_version(2);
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
    FeaturesToBytes(c.features, p->mutable_points(), p->mutable_descriptors());
  }
  return state.SerializeAsString();
}

void LocalViewCells::DeserializeState(const std::string& bytes, bool new_session) {
  proto::LocalViewState state;
  if (!state.ParseFromString(bytes))
    throw std::runtime_error("localview state: not a valid LocalViewState protobuf");
  // Version 1 (before geometric verification) has no keypoints: its cells can still be
  // recognised by template but never verified.
  if (state.version() != 1 && state.version() != 2)
    throw std::runtime_error("localview state: unsupported version " +
                             std::to_string(state.version()) + " (expected 1 or 2)");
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
    ViewCell c{p.id(), p.frame_seq(), p.t_ns(), p.previous_session() || new_session, {}, {}};
    try {
      c.features = FeaturesFromBytes(p.points(), p.descriptors());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("localview state: cell " + std::to_string(i) + ": " + e.what());
    }
    c.view.width = w;
    c.view.height = h;
    c.view.pixels.assign(n + 16, 0);
    std::copy(p.pixels().begin(), p.pixels().end(), c.view.pixels.begin());
    cells.push_back(std::move(c));
  }
  cells_ = std::move(cells);
  history_.clear();
  index_.reset();  // rebuilt from the templates, in id order, at the next search that needs it
  indexed_ = 0;
}

}  // namespace cogmap::localview
