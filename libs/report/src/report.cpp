#include "cogmap/report/report.h"

#include <cogmap/core/code_overlap.h>
#include <cogmap/core/revisits.h>
#include <cogmap/eval/metrics.h>
#include <cogmap/io/kitti.h>
#include <cogmap/plot/figure.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <optional>
#include <sstream>

namespace cogmap::report {
namespace fs = std::filesystem;

void ReadOptions(config::Reader& r, ReportOptions* o) {
  r.Get("loop_correct_m", &o->loop_correct_m, 0.0, 1000.0);
  r.Get("revisit_min_gap_frames", &o->revisit_min_gap_frames, 1, 1000000);
  r.Get("revisit_radius_m", &o->revisit_radius_m, 0.0, 1000.0);
  r.Get("stretch_merge_gap_frames", &o->stretch_merge_gap_frames, 1, 100000);
  r.Get("code_far_m", &o->code_far_m, 0.0, 10000.0);
  r.Get("code_pair_stride", &o->code_pair_stride, 1, 100000);
  r.Get("code_tuning_max_frames", &o->code_tuning_max_frames, 1, 100000);
  r.Get("hd_preferred_rad", &o->hd_preferred_rad, -10.0, 10.0);
  r.Get("hd_kappa", &o->hd_kappa, 0.01, 1000.0);
  r.Get("grid_module", &o->grid_module, 0, 2);
  r.Get("grid_preferred_x", &o->grid_preferred_x, -10.0, 10.0);
  r.Get("grid_preferred_y", &o->grid_preferred_y, -10.0, 10.0);
  r.Get("grid_kappa", &o->grid_kappa, 0.01, 1000.0);
  r.Get("place_unit", &o->place_unit, std::int64_t{-1}, std::int64_t{1} << 32);
  r.Get("figures", &o->figures);
  r.Get("link_ok_m", &o->link_ok_m, 0.0, 1000.0);
  r.Get("link_ok_deg", &o->link_ok_deg, 0.0, 180.0);
  r.Get("injection_far_m", &o->injection_far_m, 0.0, 1000.0);
  config::Reader bvc = r.Child("bvc");
  ReadOptions(bvc, &o->bvc);
}

namespace {

double Dist(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

std::vector<Pose2> Planar(const io::Poses& poses) {
  std::vector<Pose2> out;
  for (const auto& T : poses) out.push_back(PlanarFromCamera(T));
  return out;
}

void Xy(const std::vector<Pose2>& p, std::vector<double>* x, std::vector<double>* y) {
  for (const auto& q : p) {
    x->push_back(q.x);
    y->push_back(q.y);
  }
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Max(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

double RmsDeg(const std::vector<double>& rad) {
  double sum = 0.0;
  for (double e : rad) sum += e * e;
  return rad.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(rad.size())) * 180.0 / M_PI;
}

constexpr double kDegPerRad = 180.0 / M_PI;

}  // namespace

LinkScore ScoreLoopLinks(const std::vector<expmap::LoopEvent>& loops, const std::vector<Pose2>& gt,
                         const ReportOptions& o) {
  LinkScore s;
  std::vector<double> trans, yaw;
  for (const auto& e : loops) {
    if (e.vertex_frame >= gt.size() || e.matched_frame >= gt.size()) continue;
    const Pose2 truth = expmap::Between(gt[e.vertex_frame], gt[e.matched_frame]);
    LinkError le{e.frame, e.vertex_frame, e.matched_frame,
                 std::hypot(e.link.x - truth.x, e.link.y - truth.y),
                 std::abs(WrapAngle(e.link.yaw - truth.yaw)) * kDegPerRad};
    s.within += le.trans_m <= o.link_ok_m && le.yaw_deg <= o.link_ok_deg ? 1 : 0;
    trans.push_back(le.trans_m);
    yaw.push_back(le.yaw_deg);
    s.links.push_back(le);
  }
  s.trans_median_m = Median(trans);
  s.trans_max_m = Max(trans);
  s.yaw_median_deg = Median(yaw);
  s.yaw_max_deg = Max(yaw);
  return s;
}

InjectionScore ScoreInjections(const std::vector<expmap::TraceRow>& trace,
                               const std::vector<Pose2>& gt, Network network,
                               const ReportOptions& o) {
  InjectionScore s;
  for (const auto& t : trace) {
    const bool injected = network == Network::kHd ? t.hd_calibrated : t.grid_calibrated > 0;
    if (!injected) continue;
    ++s.injections;
    if (t.frame >= gt.size() || t.view_frame >= gt.size()) continue;
    const double d = Dist(gt[t.frame], gt[t.view_frame]);
    s.distance_m.push_back(d);
    s.far += d > o.injection_far_m ? 1 : 0;
  }
  s.median_m = Median(s.distance_m);
  s.max_m = Max(s.distance_m);
  return s;
}

HeadingScore ScoreHeading(const std::vector<expmap::TraceRow>& trace,
                          const std::vector<Pose2>& gt) {
  HeadingScore s;
  std::vector<double> err;
  double c = 0.0, sn = 0.0;
  for (const auto& t : trace) {
    if (t.frame >= gt.size()) continue;
    const double e = WrapAngle(t.hd_heading - gt[t.frame].yaw);
    err.push_back(e);
    c += std::cos(e);
    sn += std::sin(e);
  }
  if (err.empty()) return s;
  // The circular mean: a constant offset is a choice of the heading's zero, not an error.
  const double offset = std::atan2(sn, c);
  std::vector<double> centred, abs_err;
  for (double e : err) {
    centred.push_back(WrapAngle(e - offset));
    abs_err.push_back(std::abs(e));
  }
  s.frames = static_cast<int>(err.size());
  s.rms_deg = RmsDeg(err);
  s.max_deg = Max(abs_err) * kDegPerRad;
  s.offset_deg = offset * kDegPerRad;
  s.rms_offset_removed_deg = RmsDeg(centred);
  return s;
}

LoopScore ScoreLoops(const std::vector<expmap::LoopEvent>& loops, const std::vector<Pose2>& gt,
                     double radius_m) {
  LoopScore s;
  for (const auto& e : loops) {
    if (e.frame >= gt.size() || e.matched_frame >= gt.size()) continue;
    ++s.total;
    const double d = Dist(gt[e.frame], gt[e.matched_frame]);
    if (d <= radius_m) {
      ++s.correct;
    } else {
      s.incorrect.emplace_back(e, d);
    }
  }
  return s;
}

RevisitScore ScoreRevisits(const std::vector<Pose2>& gt,
                           const std::vector<std::int64_t>& vertex_of_frame,
                           const std::vector<expmap::LoopEvent>& loops, const ReportOptions& o) {
  RevisitScore s;
  const int n = static_cast<int>(gt.size());
  s.revisit_of = NearestEarlierWithin(gt, o.revisit_min_gap_frames, o.revisit_radius_m);
  // A vertex was created on the first frame that reports it.
  std::map<std::int64_t, int> created;
  for (int i = 0; i < static_cast<int>(vertex_of_frame.size()); ++i) {
    created.emplace(vertex_of_frame[static_cast<std::size_t>(i)], i);
  }
  std::vector<bool> closed(static_cast<std::size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    if (s.revisit_of[static_cast<std::size_t>(i)] < 0) continue;
    ++s.revisit_frames;
    if (i < static_cast<int>(vertex_of_frame.size())) {
      const auto it = created.find(vertex_of_frame[static_cast<std::size_t>(i)]);
      if (it != created.end() && it->second <= i - o.revisit_min_gap_frames &&
          Dist(gt[static_cast<std::size_t>(i)], gt[static_cast<std::size_t>(it->second)]) <=
              o.revisit_radius_m) {
        closed[static_cast<std::size_t>(i)] = true;
        ++s.closed_frames;
      }
    }
  }
  s.frame_closed = closed;
  std::vector<bool> loop_at(static_cast<std::size_t>(n), false);
  for (const auto& e : loops) {
    if (e.frame < static_cast<std::uint64_t>(n)) loop_at[e.frame] = true;
  }
  int last = -1000000;
  int same_direction_votes = 0;
  const auto finish = [&] {
    if (s.stretch_list.empty()) return;
    RevisitStretch& st = s.stretch_list.back();
    st.closed = st.loops > 0 || st.closed_frames > 0;
    st.same_direction = 2 * same_direction_votes >= st.frames;
  };
  for (int i = 0; i < n; ++i) {
    const int j = s.revisit_of[static_cast<std::size_t>(i)];
    if (j < 0) continue;
    if (i - last > o.stretch_merge_gap_frames) {
      finish();
      s.stretch_list.push_back({i, i, j, j});
      same_direction_votes = 0;
    }
    RevisitStretch& st = s.stretch_list.back();
    // Loop events between the previous and this revisit frame belong to the stretch too.
    for (int k = std::max(last + 1, i - o.stretch_merge_gap_frames); k <= i; ++k) {
      st.loops += loop_at[static_cast<std::size_t>(k)] ? 1 : 0;
    }
    st.last_frame = i;
    st.first_revisited = std::min(st.first_revisited, j);
    st.last_revisited = std::max(st.last_revisited, j);
    ++st.frames;
    st.closed_frames += closed[static_cast<std::size_t>(i)] ? 1 : 0;
    const double turn =
        WrapAngle(gt[static_cast<std::size_t>(i)].yaw - gt[static_cast<std::size_t>(j)].yaw);
    same_direction_votes += std::abs(turn) < M_PI / 2 ? 1 : 0;
    last = i;
  }
  finish();
  return s;
}

std::vector<TuningBin> CodeTuning(const std::vector<expmap::CodeRow>& codes,
                                  const std::vector<Pose2>& gt, const ReportOptions& o) {
  const std::size_t n = std::min(codes.size(), gt.size());
  std::vector<TuningBin> bins(static_cast<std::size_t>(std::max(1.0, std::ceil(o.code_far_m))));
  std::vector<double> sum(bins.size(), 0.0);
  const auto stride = static_cast<std::size_t>(o.code_pair_stride);
  const auto window = static_cast<std::size_t>(o.code_tuning_max_frames);
  for (std::size_t a = 0; a < n; a += stride) {
    for (std::size_t b = a + 1; b < n && b <= a + window; ++b) {
      const auto bin = static_cast<std::size_t>(Dist(gt[a], gt[b]));
      if (bin >= bins.size()) continue;
      ++bins[bin].pairs;
      sum[bin] += MaxNormOverlap(codes[a].ids, codes[b].ids);
    }
  }
  for (std::size_t k = 0; k < bins.size(); ++k) {
    bins[k].from_m = static_cast<double>(k);
    bins[k].mean_overlap = bins[k].pairs ? sum[k] / bins[k].pairs : 0.0;
  }
  return bins;
}

eval::Json CodeStats(const std::vector<expmap::CodeRow>& codes, const std::vector<Pose2>& gt,
                     const RevisitScore& revisits, const std::vector<TuningBin>& tuning,
                     const ReportOptions& o) {
  eval::Json j = eval::Json::object();
  const std::size_t n = std::min(codes.size(), gt.size());
  if (n == 0) return j;
  std::vector<double> active;
  std::uint32_t max_id = 0;
  for (std::size_t i = 0; i < n; ++i) {
    active.push_back(static_cast<double>(codes[i].ids.size()));
    for (auto id : codes[i].ids) max_id = std::max(max_id, id);
  }
  const auto mean = [](const std::vector<double>& v) {
    return v.empty() ? 0.0
                     : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  j["frames"] = static_cast<int>(n);
  j["active_mean"] = mean(active);
  j["active_min"] = *std::min_element(active.begin(), active.end());
  j["active_max"] = *std::max_element(active.begin(), active.end());
  j["max_unit_id"] = static_cast<int>(max_id);
  std::vector<double> consecutive;
  for (std::size_t i = 1; i < n; ++i)
    consecutive.push_back(MaxNormOverlap(codes[i - 1].ids, codes[i].ids));
  j["overlap_consecutive_mean"] = mean(consecutive);
  std::vector<double> far;
  const auto stride = static_cast<std::size_t>(o.code_pair_stride);
  for (std::size_t a = 0; a < n; a += stride) {
    for (std::size_t b = a + stride; b < n; b += stride) {
      if (Dist(gt[a], gt[b]) >= o.code_far_m)
        far.push_back(MaxNormOverlap(codes[a].ids, codes[b].ids));
    }
  }
  j["overlap_far_pairs"] = static_cast<int>(far.size());
  j["overlap_far_mean"] = mean(far);
  j["overlap_far_max"] = far.empty() ? 0.0 : *std::max_element(far.begin(), far.end());
  std::vector<double> rev;
  for (std::size_t i = 0; i < n && i < revisits.revisit_of.size(); ++i) {
    const int k = revisits.revisit_of[i];
    if (k >= 0) rev.push_back(MaxNormOverlap(codes[i].ids, codes[static_cast<std::size_t>(k)].ids));
  }
  j["overlap_revisit_frames"] = static_cast<int>(rev.size());
  j["overlap_revisit_mean"] = mean(rev);
  j["far_m"] = o.code_far_m;
  eval::Json by_distance = eval::Json::array();
  for (const TuningBin& b : tuning) {
    eval::Json e = eval::Json::object();
    e["from_m"] = b.from_m;
    e["pairs"] = b.pairs;
    e["mean_overlap"] = b.mean_overlap;
    by_distance.push_back(e);
  }
  j["overlap_by_distance"] = by_distance;
  return j;
}

namespace {

// The evaluation of `est` as JSON; its SE(3) ATE RMSE in *ate_m (negative when not scored).
eval::Json EvalOrNote(const io::Poses& gt, const io::Poses& est, const std::string& name,
                      double* ate_m) {
  eval::Json j;
  *ate_m = -1.0;
  if (est.size() != gt.size()) {
    j["error"] = name + " has " + std::to_string(est.size()) + " poses, ground truth " +
                 std::to_string(gt.size());
    return j;
  }
  const eval::EvalResult r = eval::Evaluate(gt, est);
  *ate_m = r.ate_se3.rmse;
  return eval::ToJson(r);
}

// Whether the CSV file's header names `column` (older run folders lack the metric columns).
bool HeaderHas(const fs::path& csv, const std::string& column) {
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  std::stringstream ss(header);
  for (std::string c; std::getline(ss, c, ',');) {
    if (c == column) return true;
  }
  return false;
}

eval::Json LinkJson(const LinkScore& s, const ReportOptions& o) {
  eval::Json j = eval::Json::object();
  j["scored"] = static_cast<int>(s.links.size());
  j["within"] = s.within;
  j["within_definition"] = "translation error <= " + std::to_string(o.link_ok_m) +
                           " m and yaw error <= " + std::to_string(o.link_ok_deg) + " deg";
  j["trans_median_m"] = s.trans_median_m;
  j["trans_max_m"] = s.trans_max_m;
  j["yaw_median_deg"] = s.yaw_median_deg;
  j["yaw_max_deg"] = s.yaw_max_deg;
  eval::Json list = eval::Json::array();
  for (const LinkError& e : s.links) {
    eval::Json l = eval::Json::object();
    l["frame"] = e.frame;
    l["vertex_frame"] = e.vertex_frame;
    l["matched_frame"] = e.matched_frame;
    l["trans_m"] = e.trans_m;
    l["yaw_deg"] = e.yaw_deg;
    list.push_back(l);
  }
  j["list"] = list;
  return j;
}

eval::Json InjectionJson(const InjectionScore& s, const ReportOptions& o) {
  eval::Json j = eval::Json::object();
  j["injections"] = s.injections;
  j["scored"] = static_cast<int>(s.distance_m.size());
  j["distance_median_m"] = s.median_m;
  j["distance_max_m"] = s.max_m;
  j["far"] = s.far;
  j["far_definition"] =
      "snapshot stored > " + std::to_string(o.injection_far_m) + " m (GT) from the injecting frame";
  return j;
}

// The metric behaviour at a glance: ATE ratio, loop-link errors, calibration distances, HD
// heading error. Keys of parts that could not be scored are left out.
void FillSummary(double vo_ate, double map_ate, const LinkScore* links, const InjectionScore* hd,
                 const InjectionScore* grid, const HeadingScore* heading, eval::Json* j) {
  eval::Json& s = *j;
  if (vo_ate >= 0) s["vo_ate_se3_m"] = vo_ate;
  if (map_ate >= 0) s["map_ate_se3_m"] = map_ate;
  if (vo_ate > 0 && map_ate >= 0) s["map_ate_over_vo_ate"] = map_ate / vo_ate;
  if (links) {
    s["loop_links"] = static_cast<int>(links->links.size());
    s["loop_links_within"] = links->within;
    s["loop_link_trans_median_m"] = links->trans_median_m;
    s["loop_link_trans_max_m"] = links->trans_max_m;
    s["loop_link_yaw_median_deg"] = links->yaw_median_deg;
    s["loop_link_yaw_max_deg"] = links->yaw_max_deg;
  }
  for (const auto& [name, inj] : {std::make_pair("hd", hd), std::make_pair("grid", grid)}) {
    if (!inj) continue;
    const std::string p = std::string(name) + "_injections";
    s[p] = inj->injections;
    s[p + "_distance_median_m"] = inj->median_m;
    s[p + "_distance_max_m"] = inj->max_m;
    s[p + "_far"] = inj->far;
  }
  if (heading) {
    s["hd_heading_rms_deg"] = heading->rms_deg;
    s["hd_heading_rms_offset_removed_deg"] = heading->rms_offset_removed_deg;
  }
}

eval::Json HeadingJson(const HeadingScore& s) {
  eval::Json j = eval::Json::object();
  j["frames"] = s.frames;
  j["rms_deg"] = s.rms_deg;
  j["max_deg"] = s.max_deg;
  j["offset_deg"] = s.offset_deg;
  j["rms_offset_removed_deg"] = s.rms_offset_removed_deg;
  return j;
}

// A top view of the ground-truth route, in the planar frame of the first pose.
plot::Figure RouteFigure(const std::string& title, const std::vector<Pose2>& gt,
                         const cv::Scalar& color, int thickness, const std::string& label) {
  plot::Figure f(900, 800, title);
  f.XLabel("x [m] (forward at frame 0)");
  f.YLabel("y [m] (left)");
  f.EqualAspect();
  std::vector<double> x, y;
  Xy(gt, &x, &y);
  f.Line(x, y, color, thickness, label);
  return f;
}

void TrajectoryFigure(const std::string& path, const std::vector<Pose2>& gt,
                      const std::vector<Pose2>& vo, const std::vector<Pose2>& map) {
  plot::Figure f =
      RouteFigure("Map vs ground truth (top view)", gt, plot::kBlack, 2, "ground truth");
  std::vector<double> x, y;
  if (!vo.empty()) {
    x.clear(), y.clear();
    Xy(vo, &x, &y);
    f.Line(x, y, plot::kBlue, 1, "visual odometry");
  }
  if (!map.empty()) {
    x.clear(), y.clear();
    Xy(map, &x, &y);
    f.Line(x, y, plot::kRed, 1, "experience map");
  }
  f.Save(path);
}

// How near the stretch comes to the frames it revisits, and how alike their place codes are
// (compare with place_codes.overlap_by_distance at that distance).
void AddStretchDistances(const RevisitStretch& st, const std::vector<int>& revisit_of,
                         const std::vector<Pose2>& gt, const std::vector<expmap::CodeRow>& codes,
                         eval::Json* e) {
  double min_d = 1e300, sum_d = 0.0, sum_overlap = 0.0;
  int n = 0;
  for (int i = st.first_frame; i <= st.last_frame; ++i) {
    const int j = revisit_of[static_cast<std::size_t>(i)];
    if (j < 0) continue;
    const double d = Dist(gt[static_cast<std::size_t>(i)], gt[static_cast<std::size_t>(j)]);
    min_d = std::min(min_d, d);
    sum_d += d;
    if (static_cast<std::size_t>(i) < codes.size()) {
      sum_overlap += MaxNormOverlap(codes[static_cast<std::size_t>(i)].ids,
                                    codes[static_cast<std::size_t>(j)].ids);
    }
    ++n;
  }
  if (n == 0) return;
  (*e)["distance_min_m"] = min_d;
  (*e)["distance_mean_m"] = sum_d / n;
  if (!codes.empty()) (*e)["code_overlap_mean"] = sum_overlap / n;
}

void TuningFigure(const std::string& path, const std::vector<TuningBin>& bins,
                  const ReportOptions& o) {
  plot::Figure f(700, 450,
                 "Place-code overlap vs distance (frames <= " +
                     std::to_string(o.code_tuning_max_frames) + " apart)");
  f.XLabel("ground-truth distance [m]");
  f.YLabel("mean max-norm overlap |A n B| / max(|A|, |B|)");
  std::vector<double> x, y;
  for (const TuningBin& b : bins) {
    if (b.pairs == 0) continue;
    x.push_back(b.from_m + 0.5);
    y.push_back(b.mean_overlap);
  }
  f.Limits(0.0, std::max(1.0, o.code_far_m), 0.0, 1.0);
  f.Line(x, y, plot::kRed, 2, "overlap");
  f.Scatter(x, y, plot::kRed, 4, "");
  f.Save(path);
}

// Where the revisits are and which were closed: the route in grey, revisit frames on a
// first-pass vertex green, the rest of a closed stretch orange, unclosed stretches red.
void RevisitFigure(const std::string& path, const std::vector<Pose2>& gt, const RevisitScore& rs,
                   double radius_m) {
  char title[96];
  std::snprintf(title, sizeof title, "Place revisits (ground truth, within %.0f m)", radius_m);
  plot::Figure f = RouteFigure(title, gt, plot::kGrey, 1, "route");
  std::vector<double> on_x, on_y, off_x, off_y, open_x, open_y;
  for (const RevisitStretch& st : rs.stretch_list) {
    for (int i = st.first_frame; i <= st.last_frame; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (rs.revisit_of[k] < 0) continue;
      const bool on = k < rs.frame_closed.size() && rs.frame_closed[k];
      std::vector<double>& px = !st.closed ? open_x : on ? on_x : off_x;
      std::vector<double>& py = !st.closed ? open_y : on ? on_y : off_y;
      px.push_back(gt[k].x);
      py.push_back(gt[k].y);
    }
  }
  f.Scatter(on_x, on_y, plot::kGreen, 3, "revisit frame on a first-pass vertex");
  f.Scatter(off_x, off_y, plot::kOrange, 3, "other frame of a closed stretch");
  f.Scatter(open_x, open_y, plot::kRed, 3, "stretch not closed");
  f.Save(path);
}

void GraphFigure(const std::string& path, const std::vector<Pose2>& map,
                 const std::vector<std::int64_t>& vertex_of_frame,
                 const std::vector<expmap::LoopEvent>& loops, const std::vector<Pose2>& gt,
                 double radius) {
  plot::Figure f(900, 800, "Experience graph and loop closures");
  f.XLabel("x [m]");
  f.YLabel("y [m]");
  f.EqualAspect();
  // Vertices: the map pose of the frame that created them (offset zero there).
  std::map<std::int64_t, std::size_t> created;
  for (std::size_t i = 0; i < vertex_of_frame.size() && i < map.size(); ++i)
    created.emplace(vertex_of_frame[i], i);
  std::vector<cv::Vec4d> edges;
  for (std::size_t i = 1; i < vertex_of_frame.size() && i < map.size(); ++i) {
    const auto a = created.find(vertex_of_frame[i - 1]), b = created.find(vertex_of_frame[i]);
    if (a->first == b->first) continue;
    edges.emplace_back(map[a->second].x, map[a->second].y, map[b->second].x, map[b->second].y);
  }
  f.Segments(edges, plot::kGrey, 1, "links");
  std::vector<double> vx, vy;
  for (const auto& [v, frame] : created) {
    vx.push_back(map[frame].x);
    vy.push_back(map[frame].y);
  }
  f.Scatter(vx, vy, plot::kBlue, 2, "vertices");
  std::vector<double> ok_x, ok_y, bad_x, bad_y;
  for (const auto& e : loops) {
    if (e.frame >= map.size() || e.matched_frame >= map.size()) continue;
    const bool ok = e.frame < gt.size() && e.matched_frame < gt.size() &&
                    Dist(gt[e.frame], gt[e.matched_frame]) <= radius;
    (ok ? ok_x : bad_x).push_back(map[e.frame].x);
    (ok ? ok_y : bad_y).push_back(map[e.frame].y);
  }
  f.Scatter(ok_x, ok_y, plot::kGreen, 5, "loop closure (correct)");
  if (!bad_x.empty()) f.Scatter(bad_x, bad_y, plot::kRed, 6, "loop closure (wrong)");
  f.Save(path);
}

void RateFigure(const std::string& path, const std::string& title, const std::vector<Pose2>& gt,
                const std::vector<double>& rate, const std::string& bar) {
  plot::Figure f(900, 800, title);
  f.XLabel("x [m]");
  f.YLabel("y [m]");
  f.EqualAspect();
  std::vector<double> x, y;
  Xy(gt, &x, &y);
  f.Line(x, y, plot::kGrey, 1);
  const std::size_t n = std::min(gt.size(), rate.size());
  // Low rates first so that the firing fields sit on top.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return rate[a] < rate[b]; });
  std::vector<double> sx, sy, sv;
  for (const auto i : order) {
    sx.push_back(gt[i].x);
    sy.push_back(gt[i].y);
    sv.push_back(rate[i]);
  }
  f.ScatterMapped(sx, sy, sv, 0.0, 1.0, 3, bar);
  f.Save(path);
}

}  // namespace

eval::Json WriteRunReport(const std::string& run_dir, const std::string& gt_path,
                          const ReportOptions& o) {
  const fs::path dir(run_dir);
  if (!fs::is_directory(dir)) throw std::runtime_error(run_dir + ": not a directory");
  io::Poses gt = io::ReadKittiPoses(gt_path);
  eval::Json j = eval::Json::object();
  // First in metrics.json and in cogmap-report's output; filled once everything is scored.
  j["summary"] = eval::Json::object();
  j["run"] = run_dir;
  j["gt"] = gt_path;
  eval::Json missing = eval::Json::array();
  const auto has = [&](const char* name) {
    const bool ok = fs::exists(dir / name);
    if (!ok) missing.push_back(name);
    return ok;
  };
  io::Poses vo, map;
  if (has("vo_poses.txt")) vo = io::ReadKittiPoses((dir / "vo_poses.txt").string());
  if (has("map_poses.txt")) map = io::ReadKittiPoses((dir / "map_poses.txt").string());
  std::vector<expmap::LoopEvent> loops;
  std::vector<expmap::TraceRow> trace;
  std::vector<expmap::CodeRow> codes;
  if (has("loops.csv")) loops = expmap::ReadLoopsCsv((dir / "loops.csv").string());
  if (has("trace.csv")) trace = expmap::ReadTraceCsv((dir / "trace.csv").string());
  if (has("codes.csv")) codes = expmap::ReadCodesCsv((dir / "codes.csv").string());
  for (auto& c : codes) std::sort(c.ids.begin(), c.ids.end());  // overlaps need ascending ids
  // A run over the first N frames is scored against the first N ground-truth poses.
  const std::size_t frames = std::max(vo.size(), map.size());
  if (frames > gt.size()) {
    throw std::runtime_error(gt_path + ": " + std::to_string(gt.size()) +
                             " ground-truth poses for a run of " + std::to_string(frames) +
                             " frames");
  }
  if (frames > 0 && frames < gt.size()) {
    gt.resize(frames);
    j["gt_truncated_to"] = static_cast<int>(frames);
  }
  j["frames"] = static_cast<int>(gt.size());
  j["missing"] = missing;
  double vo_ate = -1.0, map_ate = -1.0;
  if (!vo.empty()) j["vo"] = EvalOrNote(gt, vo, "vo_poses.txt", &vo_ate);
  if (!map.empty()) j["map"] = EvalOrNote(gt, map, "map_poses.txt", &map_ate);

  const std::vector<Pose2> gt2 = Planar(gt);
  const LoopScore ls = ScoreLoops(loops, gt2, o.loop_correct_m);
  eval::Json& jl = j["loops"];
  jl["total"] = ls.total;
  jl["correct"] = ls.correct;
  jl["incorrect"] = ls.total - ls.correct;
  jl["correct_within_m"] = o.loop_correct_m;
  eval::Json wrong = eval::Json::array();
  for (const auto& [e, d] : ls.incorrect) {
    eval::Json w = eval::Json::object();
    w["frame"] = e.frame;
    w["matched_frame"] = e.matched_frame;
    w["gt_distance_m"] = d;
    wrong.push_back(w);
  }
  jl["incorrect_list"] = wrong;
  const bool has_links = !loops.empty() && HeaderHas(dir / "loops.csv", "link_dx");
  const LinkScore links = has_links ? ScoreLoopLinks(loops, gt2, o) : LinkScore{};
  if (has_links) j["loop_links"] = LinkJson(links, o);
  const bool has_calib = !trace.empty() && HeaderHas(dir / "trace.csv", "hd_calibrated");
  const InjectionScore hd_inj =
      has_calib ? ScoreInjections(trace, gt2, Network::kHd, o) : InjectionScore{};
  const InjectionScore grid_inj =
      has_calib ? ScoreInjections(trace, gt2, Network::kGrid, o) : InjectionScore{};
  if (has_calib) {
    j["calibration"]["hd"] = InjectionJson(hd_inj, o);
    j["calibration"]["grid"] = InjectionJson(grid_inj, o);
  }
  const HeadingScore heading = ScoreHeading(trace, gt2);
  if (!trace.empty()) j["hd_heading"] = HeadingJson(heading);
  FillSummary(vo_ate, map_ate, has_links ? &links : nullptr, has_calib ? &hd_inj : nullptr,
              has_calib ? &grid_inj : nullptr, trace.empty() ? nullptr : &heading, &j["summary"]);
  if (!trace.empty() && vo.size() == gt.size()) {
    // The same score for VO's own yaw: the HD network integrates it, so it is the floor.
    std::vector<expmap::TraceRow> vo_yaw(vo.size());
    const std::vector<Pose2> vo2 = Planar(vo);
    for (std::size_t i = 0; i < vo.size(); ++i) {
      vo_yaw[i].frame = i;
      vo_yaw[i].hd_heading = vo2[i].yaw;
    }
    const HeadingScore vs = ScoreHeading(vo_yaw, gt2);
    j["hd_heading"]["vo_yaw_rms_deg"] = vs.rms_deg;
    j["hd_heading"]["vo_yaw_rms_offset_removed_deg"] = vs.rms_offset_removed_deg;
    j["summary"]["vo_yaw_rms_deg"] = vs.rms_deg;
  }

  std::vector<std::int64_t> vertex_of_frame;
  for (const auto& t : trace) vertex_of_frame.push_back(t.vertex);
  const RevisitScore rs = ScoreRevisits(gt2, vertex_of_frame, loops, o);
  eval::Json& jr = j["revisits"];
  jr["definition"] = "frame within " + std::to_string(o.revisit_radius_m) +
                     " m (GT) of a frame >= " + std::to_string(o.revisit_min_gap_frames) +
                     " frames earlier";
  jr["frames"] = rs.revisit_frames;
  jr["frames_closed"] = rs.closed_frames;
  jr["frames_closed_fraction"] =
      rs.revisit_frames ? static_cast<double>(rs.closed_frames) / rs.revisit_frames : 0.0;
  jr["stretches"] = rs.stretches();
  jr["stretches_closed"] = rs.closed_stretches();
  jr["stretches_closed_fraction"] =
      rs.stretches() ? static_cast<double>(rs.closed_stretches()) / rs.stretches() : 0.0;
  eval::Json list = eval::Json::array();
  for (const RevisitStretch& st : rs.stretch_list) {
    eval::Json e = eval::Json::object();
    e["frames"] = std::to_string(st.first_frame) + "-" + std::to_string(st.last_frame);
    e["revisits_frames"] =
        std::to_string(st.first_revisited) + "-" + std::to_string(st.last_revisited);
    e["revisit_frames"] = st.frames;
    e["closed_frames"] = st.closed_frames;
    e["loop_closures"] = st.loops;
    e["direction"] = st.same_direction ? "same" : "opposite";
    e["closed"] = st.closed;
    AddStretchDistances(st, rs.revisit_of, gt2, codes, &e);
    list.push_back(e);
  }
  jr["stretch_list"] = list;
  const std::vector<TuningBin> tuning =
      codes.empty() ? std::vector<TuningBin>{} : CodeTuning(codes, gt2, o);
  if (!codes.empty()) j["place_codes"] = CodeStats(codes, gt2, rs, tuning, o);
  // The BVC region's retrieval (bvc.csv: every registration of a stored frame).
  std::optional<BvcScore> bvc;
  if (fs::exists(dir / "bvc.csv")) {
    bvc = ScoreBvc(bvc::ReadBvcCsv((dir / "bvc.csv").string()), gt2, o.bvc);
    j["bvc"] = BvcJson(*bvc, o.bvc);
    j["summary"]["bvc_precision"] = bvc->operating.precision;
    j["summary"]["bvc_recall"] = bvc->operating.recall;
  }
  // The bars of docs/architecture.md §11 for the experience map.
  eval::Json& bars = j["design_bars"];
  if (bvc) bars["bvc_precision_100pct"] = bvc->operating.correct == bvc->operating.accepted;
  if (!map.empty() && map.size() == gt.size()) {
    bars["map_ate_se3_le_5m"] =
        eval::AbsoluteTrajectoryError(gt, map, eval::AlignMode::kSe3).rmse <= 5.0;
  }
  bars["all_loop_closures_correct"] = ls.total == ls.correct;
  bars["revisit_stretches_closed_ge_90pct"] =
      rs.stretches() > 0 && rs.closed_stretches() >= 0.9 * rs.stretches();

  if (o.figures) {
    const fs::path out = dir / "report";
    fs::create_directories(out);
    eval::Json figs = eval::Json::array();
    const auto save = [&](const std::string& name) {
      figs.push_back(name);
      return (out / name).string();
    };
    TrajectoryFigure(save("map_vs_gt.png"), gt2, Planar(vo), Planar(map));
    if (!rs.stretch_list.empty()) RevisitFigure(save("revisits.png"), gt2, rs, o.revisit_radius_m);
    if (!map.empty() && map.size() == gt.size() && !trace.empty()) {
      GraphFigure(save("experience_graph.png"), Planar(map), vertex_of_frame, loops, gt2,
                  o.loop_correct_m);
    }
    if (!trace.empty()) {
      std::vector<double> hd, grid;
      const auto m = static_cast<std::size_t>(o.grid_module);
      for (const auto& t : trace) {
        hd.push_back(std::exp(o.hd_kappa * (std::cos(t.hd_heading - o.hd_preferred_rad) - 1.0)));
        grid.push_back(
            std::exp(o.grid_kappa * (std::cos(t.grid_px[m] - o.grid_preferred_x) +
                                     std::cos(t.grid_py[m] - o.grid_preferred_y) - 2.0)));
      }
      RateFigure(
          save("rate_hd_unit.png"),
          "HD unit, preferred direction " +
              std::to_string(static_cast<int>(std::lround(o.hd_preferred_rad * 180 / M_PI))) +
              " deg",
          gt2, hd, "rate");
      RateFigure(save("rate_grid_unit.png"), "Grid unit, module " + std::to_string(o.grid_module),
                 gt2, grid, "rate");
    }
    if (!codes.empty()) {
      std::int64_t unit = o.place_unit;
      if (unit < 0) {
        std::map<std::uint32_t, int> count;
        for (const auto& c : codes)
          for (auto id : c.ids) ++count[id];
        int best = 0;
        for (const auto& [id, k] : count)
          if (k > best) best = k, unit = id;
      }
      std::vector<double> rate;
      for (const auto& c : codes) {
        rate.push_back(
            std::binary_search(c.ids.begin(), c.ids.end(),
                               static_cast<std::uint32_t>(std::max<std::int64_t>(unit, 0)))
                ? 1.0
                : 0.0);
      }
      RateFigure(save("rate_place_unit.png"), "Place unit " + std::to_string(unit), gt2, rate,
                 "active");
      TuningFigure(save("place_code_tuning.png"), tuning, o);
      j["place_unit_plotted"] = unit;
    }
    if (bvc) BvcPrFigure(save("bvc_precision_recall.png"), *bvc);
    if (fs::exists(dir / "bvc_codes.csv")) {
      const auto bvc_codes = bvc::ReadBvcCodesCsv((dir / "bvc_codes.csv").string());
      if (!bvc_codes.empty()) {
        BvcRateFigures(save("rate_bvc_cells.png"), save("rate_bvc_place_cells.png"), bvc_codes, gt2,
                       o.bvc);
      }
    }
    j["figures"] = figs;
  }
  std::ofstream mj(dir / "metrics.json");
  if (!mj) throw std::runtime_error((dir / "metrics.json").string() + ": cannot write");
  mj << eval::DumpJson(j) << "\n";
  return j;
}

}  // namespace cogmap::report
