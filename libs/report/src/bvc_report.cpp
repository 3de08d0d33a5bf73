#include "cogmap/report/bvc_report.h"

#include <cogmap/expmap/experience_map.h>
#include <cogmap/plot/figure.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <stdexcept>

namespace cogmap::report {
namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

// One registration against ground truth.
struct Scored {
  double fitness = 0.0, margin = 0.0;
  bool accepted = false, correct = false, correct_loose = false;
  bool consistent = false;  ///< correct within its own sigmas (BvcScore::consistent)
  double error_m = 0.0, error_deg = 0.0, gt_distance_m = 0.0;
  double gt_yaw_deg = 0.0;  ///< |relative yaw| of the two frames
  std::uint64_t candidate = 0;
};
struct Query {
  std::uint64_t frame = 0;
  bool revisit = false;
  std::vector<Scored> attempts;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Ratio(int a, int b, double if_none) { return b ? static_cast<double>(a) / b : if_none; }

// Stored frames in order with their registrations scored, and which are revisit queries.
std::vector<Query> Queries(const std::vector<bvc::BvcRow>& rows, const std::vector<Pose2>& gt,
                           const BvcReportOptions& o, int* opposite) {
  std::vector<double> path(gt.size(), 0.0);
  for (std::size_t i = 1; i < gt.size(); ++i) {
    path[i] = path[i - 1] + std::hypot(gt[i].x - gt[i - 1].x, gt[i].y - gt[i - 1].y);
  }
  std::vector<Query> queries;
  for (const bvc::BvcRow& r : rows) {
    if (r.frame >= gt.size()) continue;
    if (queries.empty() || queries.back().frame != r.frame) queries.push_back({r.frame, false, {}});
    if (r.candidate < 0 || r.attempt.frame_seq >= gt.size()) continue;
    const Pose2& c = gt[r.attempt.frame_seq];
    const Pose2 truth = expmap::Between(c, gt[r.frame]);
    Scored s;
    s.fitness = r.attempt.fitness;
    s.margin = r.attempt.margin;
    s.accepted = r.attempt.accepted;
    s.candidate = r.attempt.frame_seq;
    s.error_m = std::hypot(r.attempt.pose.x - truth.x, r.attempt.pose.y - truth.y);
    s.error_deg = std::abs(WrapAngle(r.attempt.pose.yaw - truth.yaw)) * kDegPerRad;
    s.gt_distance_m = std::hypot(truth.x, truth.y);
    s.gt_yaw_deg = std::abs(truth.yaw) * kDegPerRad;
    s.correct = s.error_m <= o.correct_m && s.error_deg <= o.correct_deg;
    s.correct_loose = s.error_m <= o.loose_m && s.error_deg <= o.loose_deg;
    const double ex = r.attempt.pose.x - truth.x, ey = r.attempt.pose.y - truth.y;
    const double ca = std::cos(r.attempt.along_yaw), sa = std::sin(r.attempt.along_yaw);
    s.consistent =
        s.error_deg <= o.correct_deg &&
        std::abs(ca * ex + sa * ey) <= std::max(o.correct_m, 2.0 * r.attempt.sigma_along_m) &&
        std::abs(-sa * ex + ca * ey) <= std::max(o.correct_m, 2.0 * r.attempt.sigma_across_m);
    queries.back().attempts.push_back(s);
  }
  *opposite = 0;
  for (std::size_t k = 0; k < queries.size(); ++k) {
    const Pose2& q = gt[queries[k].frame];
    double nearest = o.revisit_m;
    int of = -1;
    for (std::size_t j = 0; j < k; ++j) {
      const std::uint64_t f = queries[j].frame;
      const double d = std::hypot(gt[f].x - q.x, gt[f].y - q.y);
      if (path[queries[k].frame] - path[f] > o.exclude_recent_m && d <= nearest) {
        nearest = d;
        of = static_cast<int>(f);
      }
    }
    queries[k].revisit = of >= 0;
    if (of >= 0 && std::abs(WrapAngle(q.yaw - gt[of].yaw)) > M_PI / 2) ++*opposite;
  }
  return queries;
}

// Adds one query's accept (or none) to a precision-recall point.
void Count(const Query& q, const Scored* accepted, BvcPrPoint* p) {
  if (!accepted) return;
  ++p->accepted;
  p->correct += accepted->correct;
  p->revisits_correct += accepted->correct && q.revisit;
}

void Finish(int revisits, BvcPrPoint* p) {
  p->precision = Ratio(p->correct, p->accepted, 1.0);
  p->recall = Ratio(p->revisits_correct, revisits, 0.0);
}

BvcPrPoint Accept(const std::vector<Query>& queries, int revisits, double min_fitness,
                  double min_margin) {
  BvcPrPoint p;
  p.min_fitness = min_fitness;
  p.min_margin = min_margin;
  for (const Query& q : queries) {
    const Scored* best = nullptr;
    for (const Scored& s : q.attempts) {
      if (s.fitness >= min_fitness && s.margin >= min_margin &&
          (!best || s.fitness > best->fitness)) {
        best = &s;
      }
    }
    Count(q, best, &p);
  }
  Finish(revisits, &p);
  return p;
}

// A firing-rate map panel: the ground-truth trajectory and the rate at the stored frames; with
// a centre and zoom_m > 0, only the square of half-width zoom_m around it.
cv::Mat RatePanel(const std::string& title, const std::vector<Pose2>& gt,
                  const std::vector<bvc::BvcCodeRow>& codes, const std::vector<double>& rate,
                  const Pose2* centre, double zoom_m = 0.0) {
  plot::Figure f(620, 540, title);
  f.XLabel("x [m] (ground truth)");
  f.YLabel("y [m]");
  f.EqualAspect();
  const bool zoom = centre && zoom_m > 0.0;
  const auto inside = [&](const Pose2& p) {
    return !zoom || (std::abs(p.x - centre->x) <= zoom_m && std::abs(p.y - centre->y) <= zoom_m);
  };
  if (zoom) {
    f.Limits(centre->x - zoom_m, centre->x + zoom_m, centre->y - zoom_m, centre->y + zoom_m);
  }
  std::vector<double> x, y;
  for (const Pose2& p : gt) {
    if (!inside(p)) continue;
    x.push_back(p.x);
    y.push_back(p.y);
  }
  // Zoomed, the trajectory leaves and re-enters the square: dots, not one line.
  if (zoom) {
    f.Scatter(x, y, plot::kGrey, 1);
  } else {
    f.Line(x, y, plot::kGrey, 1);
  }
  // Under the rates: a black ring around the field centre.
  if (centre) f.Scatter({centre->x}, {centre->y}, plot::kBlack, 9, "field centre (stored frame)");
  std::vector<std::size_t> order(rate.size());
  std::iota(order.begin(), order.end(), 0);
  // Low rates first so that the firing fields sit on top.
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return rate[a] < rate[b]; });
  std::vector<double> sx, sy, sv;
  for (const std::size_t i : order) {
    if (!inside(gt[codes[i].frame])) continue;
    sx.push_back(gt[codes[i].frame].x);
    sy.push_back(gt[codes[i].frame].y);
    sv.push_back(rate[i]);
  }
  f.ScatterMapped(sx, sy, sv, 0.0, 1.0, zoom ? 5 : 3, "rate");
  return f.Render();
}

void SaveGrid(const std::string& path, const std::vector<cv::Mat>& panels, int columns) {
  std::vector<cv::Mat> rows;
  for (std::size_t k = 0; k < panels.size(); k += columns) {
    std::vector<cv::Mat> row(panels.begin() + k,
                             panels.begin() + std::min(panels.size(), k + columns));
    while (static_cast<int>(row.size()) < columns) {
      row.emplace_back(panels[0].size(), panels[0].type(), cv::Scalar(255, 255, 255));
    }
    cv::Mat r;
    cv::hconcat(row, r);
    rows.push_back(r);
  }
  cv::Mat img;
  cv::vconcat(rows, img);
  if (!cv::imwrite(path, img)) throw std::runtime_error(path + ": cannot write PNG");
}

std::vector<double> Normalised(std::vector<double> v) {
  const double hi = v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
  for (double& x : v) x = hi > 0.0 ? x / hi : 0.0;
  return v;
}

}  // namespace

void ReadOptions(config::Reader& r, BvcReportOptions* o) {
  r.Get("correct_m", &o->correct_m, 0.0, 1000.0);
  r.Get("correct_deg", &o->correct_deg, 0.0, 180.0);
  r.Get("revisit_m", &o->revisit_m, 0.0, 1000.0);
  r.Get("exclude_recent_m", &o->exclude_recent_m, 0.0, 100000.0);
  r.Get("loose_m", &o->loose_m, 0.0, 1000.0);
  r.Get("loose_deg", &o->loose_deg, 0.0, 180.0);
  r.Get("min_fitness", &o->min_fitness, 0.0, 1.0);
  r.Get("min_margin", &o->min_margin, 0.0, 1.0);
  r.Get("cell_distance", &o->cell_distance, 0, 1000);
  r.Get("place_cells", &o->place_cells, 0, 100);
  r.Get("place_inputs", &o->place_inputs, 1, 10000);
  r.Get("place_threshold", &o->place_threshold, 0.0, 0.99);
  r.Get("place_zoom_m", &o->place_zoom_m, 1.0, 10000.0);
}

BvcScore ScoreBvc(const std::vector<bvc::BvcRow>& rows, const std::vector<Pose2>& gt,
                  const BvcReportOptions& o) {
  BvcScore s;
  const std::vector<Query> queries = Queries(rows, gt, o, &s.opposite_revisits);
  s.stored = static_cast<int>(queries.size());
  for (const Query& q : queries) s.revisits += q.revisit;
  std::vector<double> err_m, err_deg;
  s.operating.min_fitness = 1.0;
  s.operating.min_margin = 1.0;
  for (const Query& q : queries) {
    const auto it = std::find_if(q.attempts.begin(), q.attempts.end(),
                                 [](const Scored& a) { return a.accepted; });
    const Scored* a = it == q.attempts.end() ? nullptr : &*it;
    Count(q, a, &s.operating);
    if (!a) continue;
    s.operating.min_fitness = std::min(s.operating.min_fitness, a->fitness);
    s.operating.min_margin = std::min(s.operating.min_margin, a->margin);
    s.correct_loose += a->correct_loose;
    err_m.push_back(a->error_m);
    err_deg.push_back(a->error_deg);
    s.opposite_correct += a->correct && a->gt_yaw_deg > 90.0;
    s.opposite_accepted += a->gt_yaw_deg > 90.0;
    s.consistent += a->consistent;
    s.opposite_consistent += a->consistent && a->gt_yaw_deg > 90.0;
    if (!a->correct) {
      s.wrong.push_back({q.frame, a->candidate, a->error_m, a->error_deg, a->gt_distance_m});
    }
  }
  Finish(s.revisits, &s.operating);
  s.error_median_m = Median(err_m);
  s.error_median_deg = Median(err_deg);
  s.error_max_m = err_m.empty() ? 0.0 : *std::max_element(err_m.begin(), err_m.end());
  s.error_max_deg = err_deg.empty() ? 0.0 : *std::max_element(err_deg.begin(), err_deg.end());
  for (int k = 0; k <= 100; ++k) {
    s.curve.push_back(Accept(queries, s.revisits, 0.01 * k, o.min_margin));
    s.curve_no_margin.push_back(Accept(queries, s.revisits, 0.01 * k, -1e9));
  }
  for (int k = 0; k <= 60; ++k) {
    s.curve_margin.push_back(Accept(queries, s.revisits, o.min_fitness, 0.005 * k));
  }
  return s;
}

eval::Json BvcJson(const BvcScore& s, const BvcReportOptions& o) {
  eval::Json j = eval::Json::object();
  char def[256];
  std::snprintf(def, sizeof def,
                "a registration is correct within %.2f m and %.2f deg of the ground-truth "
                "relative pose; a stored frame is a revisit query with an older stored frame "
                "(> %.0f m of travel back) within %.1f m",
                o.correct_m, o.correct_deg, o.exclude_recent_m, o.revisit_m);
  j["definition"] = def;
  j["stored_frames"] = s.stored;
  j["revisit_queries"] = s.revisits;
  j["opposite_direction_revisit_queries"] = s.opposite_revisits;
  const BvcPrPoint& p = s.operating;
  j["accepted"] = p.accepted;
  j["correct"] = p.correct;
  j["wrong"] = p.accepted - p.correct;
  j["precision"] = p.precision;
  j["recall"] = p.recall;
  j["opposite_direction_correct"] = s.opposite_correct;
  j["opposite_direction_accepted"] = s.opposite_accepted;
  j["consistent_within_own_sigma"] = s.consistent;
  j["opposite_direction_consistent"] = s.opposite_consistent;
  j["precision_loose"] = Ratio(s.correct_loose, p.accepted, 1.0);
  j["loose_within_m"] = o.loose_m;
  j["loose_within_deg"] = o.loose_deg;
  j["lowest_accepted_fitness"] = p.min_fitness;
  j["lowest_accepted_margin"] = p.min_margin;
  j["error_median_m"] = s.error_median_m;
  j["error_max_m"] = s.error_max_m;
  j["error_median_deg"] = s.error_median_deg;
  j["error_max_deg"] = s.error_max_deg;
  eval::Json wrong = eval::Json::array();
  for (const auto& w : s.wrong) {
    eval::Json e = eval::Json::object();
    e["frame"] = w.frame;
    e["candidate"] = w.candidate;
    e["error_m"] = w.error_m;
    e["error_deg"] = w.error_deg;
    e["gt_distance_m"] = w.gt_distance_m;
    wrong.push_back(e);
  }
  j["wrong_list"] = wrong;
  // Every 5th point of the curves (the figure has all), and the largest recall at which every
  // accept is still correct.
  BvcPrPoint best_exact;
  best_exact.min_fitness = best_exact.min_margin = 1.0;
  const auto curve = [&](const std::vector<BvcPrPoint>& points) {
    eval::Json a = eval::Json::array();
    for (std::size_t k = 0; k < points.size(); ++k) {
      const BvcPrPoint& c = points[k];
      if (c.accepted > 0 && c.correct == c.accepted && c.recall > best_exact.recall) {
        best_exact = c;
      }
      if (k % 5) continue;
      a.push_back({{"min_fitness", c.min_fitness},
                   {"min_margin", c.min_margin},
                   {"accepted", c.accepted},
                   {"correct", c.correct},
                   {"precision", c.precision},
                   {"recall", c.recall}});
    }
    return a;
  };
  j["curve_fitness"] = curve(s.curve);
  j["curve_margin"] = curve(s.curve_margin);
  j["best_recall_at_precision_1"] = best_exact.recall;
  j["best_recall_at_precision_1_at"] = {{"min_fitness", best_exact.min_fitness},
                                        {"min_margin", best_exact.min_margin}};
  return j;
}

void BvcPrFigure(const std::string& path, const BvcScore& s) {
  plot::Figure f(820, 640, "BVC retrieval: precision vs recall as the thresholds sweep");
  f.XLabel("recall (revisit queries registered correctly)");
  f.YLabel("precision");
  double x1 = 0.05;
  const auto line = [&](const std::vector<BvcPrPoint>& c, const cv::Scalar& color,
                        const std::string& label) {
    std::vector<double> x, y;
    for (const BvcPrPoint& p : c) {
      if (p.accepted == 0) continue;
      x.push_back(p.recall);
      y.push_back(p.precision);
      x1 = std::max(x1, p.recall);
    }
    f.Line(x, y, color, 2, label);
  };
  line(s.curve_no_margin, plot::kGrey, "fitness swept, no ambiguity margin");
  line(s.curve, plot::kBlue, "fitness swept, operating margin");
  line(s.curve_margin, plot::kGreen, "margin swept, operating fitness");
  char op[96];
  std::snprintf(op, sizeof op, "operating point: precision %.1f %%, recall %.1f %%",
                100.0 * s.operating.precision, 100.0 * s.operating.recall);
  f.Scatter({s.operating.recall}, {s.operating.precision}, plot::kRed, 7, op);
  f.Limits(0.0, 1.1 * x1, 0.0, 1.05);
  f.Save(path);
}

void BvcRateFigures(const std::string& bvc_path, const std::string& place_path,
                    const std::vector<bvc::BvcCodeRow>& all_codes, const std::vector<Pose2>& gt,
                    const BvcReportOptions& o) {
  std::vector<bvc::BvcCodeRow> codes;
  for (const auto& c : all_codes)
    if (c.frame < gt.size()) codes.push_back(c);
  if (codes.empty()) return;
  const int nd = codes[0].n_directions, nr = codes[0].n_distances;
  const int dist = std::min(o.cell_distance, nr - 1);
  std::vector<cv::Mat> panels;
  for (int quarter = 0; quarter < 4; ++quarter) {
    const int dir = quarter * nd / 4;
    std::vector<double> rate;
    for (const auto& c : codes) rate.push_back(c.rates[static_cast<std::size_t>(dir * nr + dist)]);
    char title[96];
    std::snprintf(title, sizeof title, "BVC direction %d deg, distance index %d", 90 * quarter,
                  dist);
    panels.push_back(RatePanel(title, gt, codes, Normalised(rate), nullptr));
  }
  SaveGrid(bvc_path, panels, 2);
  panels.clear();
  std::vector<cv::Mat> zoomed;
  // Barry et al. 2006: a place cell fires where the thresholded sum of its BVC inputs is high;
  // its inputs here are the BVCs most active at its centre.
  for (int k = 0; k < o.place_cells; ++k) {
    const std::size_t centre = (2 * k + 1) * codes.size() / (2 * o.place_cells);
    const std::vector<float>& c = codes[centre].rates;
    std::vector<std::size_t> inputs(c.size());
    std::iota(inputs.begin(), inputs.end(), 0);
    const std::size_t n = std::min<std::size_t>(o.place_inputs, inputs.size());
    std::partial_sort(inputs.begin(), inputs.begin() + n, inputs.end(),
                      [&](auto a, auto b) { return c[a] > c[b]; });
    inputs.resize(n);
    const auto sum = [&](const std::vector<float>& r) {
      double s = 0.0;
      for (const std::size_t i : inputs) s += c[i] * r[i];
      return s;
    };
    const double top = sum(c), floor = o.place_threshold * top;
    std::vector<double> rate;
    for (const auto& row : codes) {
      rate.push_back(top > 0.0 ? std::clamp((sum(row.rates) - floor) / (top - floor), 0.0, 1.0)
                               : 0.0);
    }
    char title[112];
    std::snprintf(title, sizeof title, "Place cell: %zu BVCs of frame %lu, threshold %.2f", n,
                  static_cast<unsigned long>(codes[centre].frame), o.place_threshold);
    panels.push_back(RatePanel(title, gt, codes, rate, &gt[codes[centre].frame]));
    std::snprintf(title, sizeof title, "the same, %.0f m around frame %lu", o.place_zoom_m,
                  static_cast<unsigned long>(codes[centre].frame));
    zoomed.push_back(RatePanel(title, gt, codes, rate, &gt[codes[centre].frame], o.place_zoom_m));
  }
  // The whole map on the first row, the fields up close on the second.
  const int columns = static_cast<int>(panels.size());
  panels.insert(panels.end(), zoomed.begin(), zoomed.end());
  if (!panels.empty()) SaveGrid(place_path, panels, columns);
}

}  // namespace cogmap::report
