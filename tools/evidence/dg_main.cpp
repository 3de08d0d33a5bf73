// Evidence for the model dentate gyrus along a KITTI ground-truth trajectory: achieved sparsity,
// code overlap against ground-truth distance, overlap at revisits and at far places, firing-rate
// maps of one place unit and one grid unit (paper Fig. 8 B, C), learned vs fly hash.
//
// Input (--grid): `ideal` = idealised grid sheets (IdealGridStates) at the true planar position of
// every frame; `real` = the three libs/grid attractor modules driven by cogmap::oracle odometry
// and the true heading, no views.
// Overlap everywhere = CosineOverlap = |A n B| / sqrt(|A| |B|) of the active sets.
#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "cogmap/config/reader.h"
#include "cogmap/core/code_overlap.h"
#include "cogmap/core/planar.h"
#include "cogmap/core/revisits.h"
#include "cogmap/dg/dentate_gyrus.h"
#include "cogmap/dg/ideal_grid.h"
#include "cogmap/evidence/evidence.h"
#include "cogmap/grid/grid_module.h"
#include "cogmap/io/kitti.h"
#include "cogmap/oracle/oracle_odometry.h"
#include "cogmap/plot/figure.h"

namespace cogmap::dg {
namespace {

// A revisit here is a code revisit: within kCodeRevisitRadiusM (3 m) of a frame at least
// kRevisitMinGapFrames earlier (core/revisits.h). A best earlier match is correct within the
// place revisit radius (kPlaceRevisitRadiusM, 10 m).
constexpr int kRevisitLag = kRevisitMinGapFrames;
constexpr double kFarDistance = 20.0;    // m
constexpr double kNearPairRange = 30.0;  // m: all pairs closer than this are measured

struct Xy {
  double x = 0.0, y = 0.0;
};
double Dist(const Xy& a, const Xy& b) { return std::hypot(a.x - b.x, a.y - b.y); }

struct Pair {
  int i = 0, j = 0;
  double d = 0.0;
};

// Frames within `radius` of each other, via a hash grid of cell size `radius`.
std::vector<Pair> PairsWithin(const std::vector<Xy>& p, double radius) {
  std::unordered_map<std::int64_t, std::vector<int>> cells;
  auto key = [radius](double x, double y) {
    return (static_cast<std::int64_t>(std::floor(x / radius)) << 32) ^
           (static_cast<std::int64_t>(std::floor(y / radius)) & 0xffffffff);
  };
  for (int i = 0; i < static_cast<int>(p.size()); ++i) cells[key(p[i].x, p[i].y)].push_back(i);
  std::vector<Pair> out;
  for (int j = 0; j < static_cast<int>(p.size()); ++j) {
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        auto it = cells.find(key(p[j].x + dx * radius, p[j].y + dy * radius));
        if (it == cells.end()) continue;
        for (int i : it->second) {
          if (i >= j) continue;
          const double d = Dist(p[i], p[j]);
          if (d < radius) out.push_back({i, j, d});
        }
      }
    }
  }
  return out;
}

struct Stats {
  double mean = 0.0, min = 0.0, max = 0.0, median = 0.0, p99 = 0.0;
  std::size_t n = 0;
};
Stats Summarise(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  s.min = v.front();
  s.max = v.back();
  s.median = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(0.99 * v.size()))];
  return s;
}
double FractionAtLeast(const std::vector<double>& v, double t) {
  if (v.empty()) return 0.0;
  return double(std::count_if(v.begin(), v.end(), [t](double x) { return x >= t; })) / v.size();
}

// ---- the run ----

struct Run {
  std::string name;
  std::vector<PlaceCode> codes;
  double seconds = 0.0;
  double weight_change = 0.0;  // ||W_end - W_0||_F / ||W_0||_F (learned)
  int winners = 0;
};

using FrameInput = std::vector<GridState>;  // the three modules of one frame, sheets only

std::vector<FrameInput> IdealInputs(const IdealGridOptions& grid, const std::vector<Xy>& xy) {
  std::vector<FrameInput> in;
  for (std::size_t f = 0; f < xy.size(); ++f)
    in.push_back(IdealGridStates(grid, xy[f].x, xy[f].y, f));
  return in;
}

std::vector<FrameInput> RealGridInputs(const io::Poses& poses, const std::vector<double>& times,
                                       const std::string& grid_config) {
  const grid::GridOptions go =
      grid_config.empty() ? grid::GridOptions{} : config::ParseFile<grid::GridOptions>(grid_config);
  std::vector<grid::GridModule> modules;
  for (int k = 0; k < static_cast<int>(go.modules.size()); ++k) modules.emplace_back(go, k);
  const auto odo = oracle::OracleSequence(poses, times, oracle::OracleOptions{});
  std::vector<FrameInput> in;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t f = 0; f < poses.size(); ++f) {
    const double heading = PlanarFromCamera(poses[f]).yaw;  // true heading (HD not in the loop)
    FrameInput frame;
    for (auto& m : modules) {
      GridState g = m.Step(odo[f], heading, nullptr);
      g.activity.clear();  // 19,600 floats per module: not needed by the DG
      g.activity.shrink_to_fit();
      frame.push_back(std::move(g));
    }
    in.push_back(std::move(frame));
  }
  std::cout << "real grid modules: " << poses.size() << " frames in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
            << " s\n";
  return in;
}

Run RunDg(const std::string& name, const DgOptions& options, const std::vector<FrameInput>& in) {
  Run run;
  run.name = name;
  DentateGyrus dg(options);
  const WeightMatrix w0 = dg.weights();
  run.winners = dg.winners();
  const auto t0 = std::chrono::steady_clock::now();
  for (const FrameInput& grids : in) {
    std::vector<const GridState*> ptrs;
    for (const auto& g : grids) ptrs.push_back(&g);
    run.codes.push_back(dg.Step(ptrs));
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (w0.size() > 0) run.weight_change = (dg.weights() - w0).norm() / w0.norm();
  return run;
}

// ---- metrics ----

struct Metrics {
  Stats sparsity, mean_rate, active, near_1m, revisit, far, band_20_30;
  double sparsity_max_dev = 0.0;  // max |s - a| / a
  double revisit_frac50 = 0.0, far_frac50 = 0.0;
  double revisit_best_match_correct = 0.0;  // best earlier match (>= lag) within 10 m
  double revisit_distance_mean = 0.0;
  int units_ever_active = 0;
  std::vector<double> curve_centre, curve_mean, curve_p10, curve_p90;
};

struct Bin {
  double lo, hi;
};
std::vector<Bin> DistanceBins() {
  std::vector<Bin> b;
  for (double d = 0.0; d < 30.0; d += 1.0) b.push_back({d, d + 1.0});
  for (double d = 30.0; d < 200.0; d += 10.0) b.push_back({d, d + 10.0});
  return b;
}

// For each frame j with earlier frames (>= lag), the earlier frame with the largest overlap,
// via an inverted index (cell -> frames where it fired).
std::vector<int> BestEarlierMatch(const std::vector<PlaceCode>& codes) {
  const int n = static_cast<int>(codes.size());
  const std::uint32_t M = codes.empty() ? 0 : codes.front().n_cells;
  std::vector<std::vector<int>> frames_of(M);
  std::vector<int> best(n, -1), common(n, 0);
  for (int j = 0; j < n; ++j) {
    const int visible = j - kRevisitLag;  // frames 0..visible are candidates
    if (visible >= 0) {
      for (std::uint32_t id : codes[visible].ids) frames_of[id].push_back(visible);
      std::fill(common.begin(), common.begin() + visible + 1, 0);
      for (std::uint32_t id : codes[j].ids)
        for (int f : frames_of[id]) ++common[f];
      double best_score = 0.0;
      for (int f = 0; f <= visible; ++f) {
        if (common[f] == 0) continue;
        const double s = common[f] / std::sqrt(double(codes[f].ids.size()) * codes[j].ids.size());
        if (s > best_score) best_score = s, best[j] = f;
      }
    }
  }
  return best;
}

Metrics Measure(const Run& run, const std::vector<Xy>& xy, const std::vector<Pair>& near_pairs,
                const std::vector<Pair>& random_pairs, double a, bool threshold_linear) {
  Metrics m;
  const auto& codes = run.codes;
  std::vector<double> sp, mr, act;
  std::vector<char> ever(codes.front().n_cells, 0);
  for (const auto& c : codes) {
    sp.push_back(c.sparsity);
    mr.push_back(c.mean);
    act.push_back(static_cast<double>(c.ids.size()));
    if (threshold_linear)
      m.sparsity_max_dev = std::max(m.sparsity_max_dev, std::abs(c.sparsity - a) / a);
    for (auto id : c.ids) ever[id] = 1;
  }
  m.units_ever_active = std::accumulate(ever.begin(), ever.end(), 0);
  m.sparsity = Summarise(sp);
  m.mean_rate = Summarise(mr);
  m.active = Summarise(act);

  // Overlap against distance: all pairs closer than kNearPairRange plus random pairs.
  const auto bins = DistanceBins();
  std::vector<std::vector<double>> per_bin(bins.size());
  std::vector<double> near1, far;
  // Bins below kNearPairRange use every pair (near_pairs); above, the uniform random pairs. The
  // far mean uses only the uniform random pairs, so it is the mean over all pairs >= 20 m apart.
  std::vector<double> band;
  auto bin = [&](const Pair& p, double o) {
    for (std::size_t b = 0; b < bins.size(); ++b)
      if (p.d >= bins[b].lo && p.d < bins[b].hi) per_bin[b].push_back(o);
  };
  for (const auto& p : near_pairs) {
    const double o = CosineOverlap(codes[p.i].ids, codes[p.j].ids);
    bin(p, o);
    if (p.d < 1.0 && p.j - p.i < kRevisitLag) near1.push_back(o);
    if (p.d >= kFarDistance) band.push_back(o);
  }
  for (const auto& p : random_pairs) {
    const double o = CosineOverlap(codes[p.i].ids, codes[p.j].ids);
    if (p.d >= kNearPairRange) bin(p, o);
    if (p.d >= kFarDistance) far.push_back(o);
  }
  m.band_20_30 = Summarise(band);
  for (std::size_t b = 0; b < bins.size(); ++b) {
    if (per_bin[b].size() < 20) continue;
    auto v = per_bin[b];
    std::sort(v.begin(), v.end());
    m.curve_centre.push_back(0.5 * (bins[b].lo + bins[b].hi));
    m.curve_mean.push_back(std::accumulate(v.begin(), v.end(), 0.0) / v.size());
    m.curve_p10.push_back(v[v.size() / 10]);
    m.curve_p90.push_back(v[v.size() * 9 / 10]);
  }
  m.near_1m = Summarise(near1);
  m.far = Summarise(far);
  m.far_frac50 = FractionAtLeast(far, 0.5);

  // Code revisits: frame j and the nearest frame i <= j - lag within kCodeRevisitRadiusM.
  std::vector<double> rev;
  double dist_sum = 0.0;
  int correct = 0;
  const std::vector<int> best = BestEarlierMatch(codes);
  std::vector<Pose2> planar;
  for (const Xy& p : xy) planar.push_back({p.x, p.y, 0.0});
  const std::vector<int> nearest = NearestEarlierWithin(planar, kRevisitLag, kCodeRevisitRadiusM);
  for (std::size_t j = 0; j < nearest.size(); ++j) {
    if (nearest[j] < 0) continue;
    const int i = nearest[j];
    rev.push_back(CosineOverlap(codes[i].ids, codes[j].ids));
    dist_sum += Dist(xy[i], xy[j]);
    if (best[j] >= 0 && Dist(xy[best[j]], xy[j]) <= kPlaceRevisitRadiusM) ++correct;
  }
  m.revisit = Summarise(rev);
  m.revisit_frac50 = FractionAtLeast(rev, 0.5);
  m.revisit_distance_mean = rev.empty() ? 0.0 : dist_sum / rev.size();
  m.revisit_best_match_correct = rev.empty() ? 0.0 : double(correct) / rev.size();
  return m;
}

// ---- drawing (OpenCV) ----

void PutText(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.5,
             cv::Scalar colour = cv::Scalar(0, 0, 0)) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

std::string Fmt(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

void DrawOverlapCurve(const std::vector<std::pair<std::string, Metrics>>& runs,
                      const std::string& path, const std::string& subtitle) {
  const int W = 1000, H = 600, L = 80, R = 30, T = 60, B = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const double xmax = 200.0;
  auto X = [&](double d) { return int(L + (W - L - R) * std::sqrt(d / xmax)); };  // sqrt axis
  auto Y = [&](double o) { return int(H - B - (H - T - B) * o); };
  cv::rectangle(img, {L, T}, {W - R, H - B}, cv::Scalar(0, 0, 0));
  for (double o = 0.0; o <= 1.0001; o += 0.1) {
    cv::line(img, {L, Y(o)}, {W - R, Y(o)}, cv::Scalar(225, 225, 225));
    PutText(img, Fmt(o, 1), {L - 40, Y(o) + 5});
  }
  for (double d : {0.0, 1.0, 3.0, 5.0, 10.0, 20.0, 30.0, 50.0, 100.0, 150.0, 200.0}) {
    cv::line(img, {X(d), T}, {X(d), H - B}, cv::Scalar(225, 225, 225));
    PutText(img, Fmt(d, 0), {X(d) - 10, H - B + 20});
  }
  cv::line(img, {L, Y(0.05)}, {W - R, Y(0.05)}, cv::Scalar(0, 0, 200));
  cv::line(img, {L, Y(0.5)}, {W - R, Y(0.5)}, cv::Scalar(0, 150, 0));
  cv::line(img, {X(kFarDistance), T}, {X(kFarDistance), H - B}, cv::Scalar(0, 0, 200));
  PutText(img, "ground-truth distance between frames (m, sqrt scale)", {W / 2 - 220, H - 25});
  PutText(img, "overlap |A n B|/sqrt(|A||B|)", {10, T - 15});
  PutText(img, "Dentate gyrus code overlap vs distance, KITTI 00 ground truth", {L + 150, 25}, 0.6);
  PutText(img, subtitle, {L + 150, 45}, 0.45, cv::Scalar(80, 80, 80));
  PutText(img, "5% (far bar)", {W - R - 110, Y(0.05) - 5}, 0.4, cv::Scalar(0, 0, 200));
  PutText(img, "50% (revisit bar)", {W - R - 140, Y(0.5) - 5}, 0.4, cv::Scalar(0, 150, 0));
  const cv::Scalar colours[] = {cv::Scalar(200, 80, 0), cv::Scalar(0, 140, 255),
                                cv::Scalar(120, 0, 160)};
  int r = 0;
  for (const auto& [name, m] : runs) {
    const cv::Scalar c = colours[r % 3];
    for (std::size_t k = 0; k + 1 < m.curve_centre.size(); ++k) {
      cv::line(img, {X(m.curve_centre[k]), Y(m.curve_mean[k])},
               {X(m.curve_centre[k + 1]), Y(m.curve_mean[k + 1])}, c, 2, cv::LINE_AA);
      cv::line(img, {X(m.curve_centre[k]), Y(m.curve_p90[k])},
               {X(m.curve_centre[k + 1]), Y(m.curve_p90[k + 1])}, c, 1, cv::LINE_AA);
    }
    cv::line(img, {W - R - 300, T + 25 + 22 * r}, {W - R - 260, T + 25 + 22 * r}, c, 2);
    PutText(img, name + " (thick: mean, thin: 90th pct)", {W - R - 250, T + 30 + 22 * r}, 0.45);
    ++r;
  }
  cv::imwrite(path, img);
}

struct MapFrame {
  double minx, maxx, miny, maxy, scale;
  int size, margin;
  cv::Point operator()(const Xy& p) const {
    return {int(margin + (p.x - minx) * scale), int(size - margin - (p.y - miny) * scale)};
  }
};
MapFrame FrameOf(const std::vector<Xy>& xy, int size) {
  MapFrame f{1e18, -1e18, 1e18, -1e18, 1.0, size, 50};
  for (const auto& p : xy) {
    f.minx = std::min(f.minx, p.x), f.maxx = std::max(f.maxx, p.x);
    f.miny = std::min(f.miny, p.y), f.maxy = std::max(f.maxy, p.y);
  }
  f.scale = (size - 2 * f.margin) / std::max(f.maxx - f.minx, f.maxy - f.miny);
  return f;
}

// Trajectory in grey; frames where the unit fires as dots coloured by rate (jet, 0..max).
void DrawRateMap(const std::vector<Xy>& xy, const std::vector<double>& rate,
                 const std::string& title, const std::string& path) {
  const int S = 900;
  cv::Mat img(S, S, CV_8UC3, cv::Scalar(255, 255, 255));
  const MapFrame f = FrameOf(xy, S);
  for (std::size_t k = 1; k < xy.size(); ++k)
    cv::line(img, f(xy[k - 1]), f(xy[k]), cv::Scalar(200, 200, 200), 2, cv::LINE_AA);
  const double peak = *std::max_element(rate.begin(), rate.end());
  std::vector<std::size_t> order(xy.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return rate[a] < rate[b]; });
  for (std::size_t k : order) {
    if (rate[k] <= 0.0 || peak <= 0.0) continue;
    cv::circle(img, f(xy[k]), 4, plot::Colormap(rate[k] / peak), cv::FILLED, cv::LINE_AA);
  }
  PutText(img, title, {20, 30}, 0.6);
  PutText(img, "peak rate " + Fmt(peak, 3) + " (jet: 0 blue .. peak red; grey: not firing)",
          {20, 55}, 0.45);
  const int bar = static_cast<int>(100.0 * f.scale);
  cv::line(img, {S - 60 - bar, S - 30}, {S - 60, S - 30}, cv::Scalar(0, 0, 0), 2);
  PutText(img, "100 m", {S - 60 - bar / 2 - 20, S - 40}, 0.45);
  cv::imwrite(path, img);
}

std::vector<double> UnitRates(const std::vector<PlaceCode>& codes, std::uint32_t unit) {
  std::vector<double> r(codes.size(), 0.0);
  for (std::size_t f = 0; f < codes.size(); ++f) {
    auto it = std::lower_bound(codes[f].ids.begin(), codes[f].ids.end(), unit);
    if (it != codes[f].ids.end() && *it == unit) r[f] = codes[f].rates[it - codes[f].ids.begin()];
  }
  return r;
}

// The paper's unit 100 if it fires, else the next unit id that fires on >= 5 frames.
std::uint32_t PickPlaceUnit(const std::vector<PlaceCode>& codes) {
  std::vector<int> count(codes.front().n_cells, 0);
  for (const auto& c : codes)
    for (auto id : c.ids) ++count[id];
  for (std::uint32_t u = 100; u < count.size(); ++u)
    if (count[u] >= 5) return u;
  return 100;
}

std::string Row(const std::string& label, const std::vector<std::string>& cells) {
  std::string s = "| " + label + " |";
  for (const auto& c : cells) s += " " + c + " |";
  return s + "\n";
}

}  // namespace
}  // namespace cogmap::dg

int main(int argc, char** argv) {
  using namespace cogmap;
  using namespace cogmap::dg;
  CLI::App app{"Dentate-gyrus evidence along a KITTI ground-truth trajectory"};
  std::string poses_path, config_path, out_dir = "docs";
  int frames = 0, n_random = 300000;
  double learning_rate = -1.0, sparsity = -1.0;
  int connections = 0;
  IdealGridOptions grid;
  std::string grid_source = "ideal", grid_config;
  app.add_option("--poses", poses_path, "KITTI pose file (default: shared kitti/poses/00.txt)");
  app.add_option("--config", config_path, "dg options YAML (default: built-in defaults)");
  app.add_option("--out-dir", out_dir, "where the dg_*.png / dg_evidence.md go");
  app.add_option("--frames", frames, "first N frames only (0 = all)");
  app.add_option("--random-pairs", n_random, "random frame pairs for the overlap curve");
  app.add_option("--learning-rate", learning_rate, "override epsilon of the learned code");
  app.add_option("--sparsity", sparsity, "override the sparsity a");
  app.add_option("--connections", connections, "override flyhash.connections");
  app.add_option("--sigma", grid.sigma_cells, "idealised bump std-dev, fraction of lattice cell");
  app.add_option("--amplitude", grid.amplitude, "idealised bump peak");
  app.add_option("--grid", grid_source, "ideal | real (libs/grid modules, oracle odometry)")
      ->check(CLI::IsMember({"ideal", "real"}));
  app.add_option("--grid-config", grid_config, "grid options YAML for --grid real");
  CLI11_PARSE(app, argc, argv);

  if (poses_path.empty()) poses_path = evidence::SharedKitti00().poses;
  if (poses_path.empty()) {
    std::cerr << "no --poses and no shared data dir\n";
    return 2;
  }
  DgOptions learned_opts;
  if (!config_path.empty()) learned_opts = config::ParseFile<DgOptions>(config_path);
  learned_opts.impl = dg::DgImpl::kLearned;
  if (learning_rate >= 0.0) learned_opts.learning_rate = learning_rate;
  if (sparsity > 0.0) learned_opts.sparsity = sparsity;
  if (connections > 0) learned_opts.flyhash.connections = connections;
  DgOptions fly_opts = learned_opts;
  fly_opts.impl = dg::DgImpl::kFlyhash;

  io::Poses poses = io::ReadKittiPoses(poses_path);
  if (frames > 0 && static_cast<std::size_t>(frames) < poses.size()) poses.resize(frames);
  std::vector<Xy> xy;
  for (const auto& T : poses) {
    const Pose2 p = PlanarFromCamera(T);
    xy.push_back({p.x, p.y});
  }
  std::cout << "poses: " << poses_path << ", frames used: " << xy.size() << "\n";
  std::vector<FrameInput> inputs;
  std::string source_label;
  const std::string suffix = grid_source == "real" ? "_realgrid" : "";
  if (grid_source == "ideal") {
    inputs = IdealInputs(grid, xy);
    source_label = "idealised grid sheets (sigma " + Fmt(grid.sigma_cells, 2) + " cell)";
  } else {
    const std::string times_path =
        poses_path.substr(0, poses_path.rfind("/poses/")) + "/sequences/00/times.txt";
    std::vector<double> times;
    if (poses_path.find("/poses/00.txt") != std::string::npos) times = io::ReadTimes(times_path);
    inputs = RealGridInputs(poses, times, grid_config);
    source_label = "libs/grid modules, oracle odometry + true heading, no views";
  }

  const auto near_pairs = PairsWithin(xy, kNearPairRange);
  std::vector<Pair> random_pairs;
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(xy.size()) - 1);
  for (int k = 0; k < n_random; ++k) {
    int i = pick(rng), j = pick(rng);
    if (i == j) continue;
    if (i > j) std::swap(i, j);
    random_pairs.push_back({i, j, Dist(xy[i], xy[j])});
  }

  std::vector<Run> runs;
  runs.push_back(RunDg("learned", learned_opts, inputs));
  // The fly hash gets the learned code's median active count, measured on the same frames.
  std::vector<std::size_t> counts;
  for (const auto& c : runs[0].codes) counts.push_back(c.ids.size());
  std::nth_element(counts.begin(), counts.begin() + counts.size() / 2, counts.end());
  if (fly_opts.flyhash.winners == 0)
    fly_opts.flyhash.winners = static_cast<int>(counts[counts.size() / 2]);
  std::cout << "fly hash winners = learned median active count = " << fly_opts.flyhash.winners
            << " (Gaussian-input model would give " << FlyHashWinners(learned_opts) << ")\n";
  runs.push_back(RunDg("flyhash", fly_opts, inputs));

  std::vector<std::pair<std::string, Metrics>> metrics;
  for (const auto& r : runs) {
    metrics.push_back({r.name, Measure(r, xy, near_pairs, random_pairs, learned_opts.sparsity,
                                       r.name == "learned")});
  }
  const std::string subtitle = source_label + ", " + std::to_string(xy.size()) +
                               " frames, a = " + Fmt(learned_opts.sparsity, 4) +
                               ", eps = " + Fmt(learned_opts.learning_rate * 1e6, 2) + "e-6";
  DrawOverlapCurve(metrics, out_dir + "/dg_overlap" + suffix + ".png", subtitle);

  // Firing-rate maps (paper Fig. 8 B, C).
  const std::string tag = grid_source == "real" ? ", real grid modules" : ", idealised grid";
  const std::uint32_t unit = PickPlaceUnit(runs[0].codes);
  DrawRateMap(xy, UnitRates(runs[0].codes, unit),
              "learned place unit " + std::to_string(unit) + " over KITTI 00" + tag,
              out_dir + "/dg_place_unit" + suffix + ".png");
  const std::uint32_t fly_unit = PickPlaceUnit(runs[1].codes);
  DrawRateMap(xy, UnitRates(runs[1].codes, fly_unit),
              "fly-hash unit " + std::to_string(fly_unit) + " over KITTI 00" + tag,
              out_dir + "/dg_place_unit_flyhash" + suffix + ".png");
  {
    const int gx = 5, gy = 5;  // module 0 (spacing 20.24 m)
    std::vector<double> g;
    for (const auto& frame : inputs) g.push_back(frame[0].sheet[gy * frame[0].n_theta + gx]);
    DrawRateMap(xy, g, "grid unit (5,5) of module 0 (spacing ~20 m) over KITTI 00" + tag,
                out_dir + "/dg_grid_unit" + suffix + ".png");
  }

  // Table.
  std::ostringstream t;
  t << "# Dentate gyrus evidence\n\n"
    << "Generated by `"
    << (grid_source == "real" ? "cogmap-evidence-dg --grid real" : "cogmap-evidence-dg")
    << "` (tools/evidence/dg_main.cpp). Input: " << subtitle << ", along " << poses_path
    << " (ground truth, planar x/y).\n"
    << "Overlap = cosine overlap |A n B| / sqrt(|A| |B|) of the active sets (not the experience "
       "map's max-norm overlap). Revisit = code revisit: a frame and the nearest frame >= "
    << kRevisitLag << " frames earlier within " << Fmt(kCodeRevisitRadiusM, 0)
    << " m. Far = uniformly drawn frame pairs >= 20 m apart "
       "(from "
    << random_pairs.size()
    << " random pairs); the overlap curve uses every pair below 30 m and "
       "the random pairs above.\n\n";
  t << "| metric | learned | flyhash |\n|---|---|---|\n";
  auto cells = [&](auto fn) {
    std::vector<std::string> c;
    for (std::size_t k = 0; k < runs.size(); ++k) c.push_back(fn(runs[k], metrics[k].second));
    return c;
  };
  t << Row("sparsity mean / min / max", cells([](const Run&, const Metrics& m) {
             return Fmt(m.sparsity.mean, 5) + " / " + Fmt(m.sparsity.min, 5) + " / " +
                    Fmt(m.sparsity.max, 5);
           }));
  t << Row("max abs(sparsity - a)/a", cells([&](const Run& r, const Metrics& m) {
             return r.name == "learned" ? Fmt(m.sparsity_max_dev * 100, 5) + " %"
                                        : std::string("n/a (binary k/M)");
           }));
  t << Row("mean rate mean",
           cells([](const Run&, const Metrics& m) { return Fmt(m.mean_rate.mean, 5); }));
  t << Row("active cells mean / min / max", cells([](const Run&, const Metrics& m) {
             return Fmt(m.active.mean, 1) + " / " + Fmt(m.active.min, 0) + " / " +
                    Fmt(m.active.max, 0);
           }));
  t << Row("units ever active (of M)",
           cells([](const Run&, const Metrics& m) { return std::to_string(m.units_ever_active); }));
  t << Row("overlap, same pass < 1 m (mean)", cells([](const Run&, const Metrics& m) {
             return Fmt(m.near_1m.mean) + " (n=" + std::to_string(m.near_1m.n) + ")";
           }));
  t << Row("revisit overlap mean / median (bar >= 0.5)", cells([](const Run&, const Metrics& m) {
             return Fmt(m.revisit.mean) + " / " + Fmt(m.revisit.median);
           }));
  t << Row("revisits with overlap >= 0.5", cells([](const Run&, const Metrics& m) {
             return Fmt(100 * m.revisit_frac50, 1) + " % of " + std::to_string(m.revisit.n) +
                    " (mean dist " + Fmt(m.revisit_distance_mean, 2) + " m)";
           }));
  t << Row("revisits whose best earlier match is <= " + Fmt(kPlaceRevisitRadiusM, 0) + " m away",
           cells([](const Run&, const Metrics& m) {
             return Fmt(100 * m.revisit_best_match_correct, 1) + " %";
           }));
  t << Row("far (>= 20 m) overlap mean (bar <= 0.05)", cells([](const Run&, const Metrics& m) {
             return Fmt(m.far.mean, 4) + " (n=" + std::to_string(m.far.n) + ")";
           }));
  t << Row("overlap at 20-30 m, all such pairs (mean / p99)",
           cells([](const Run&, const Metrics& m) {
             return Fmt(m.band_20_30.mean, 4) + " / " + Fmt(m.band_20_30.p99) +
                    " (n=" + std::to_string(m.band_20_30.n) + ")";
           }));
  t << Row("far overlap 99th pct / max / share >= 0.5", cells([](const Run&, const Metrics& m) {
             return Fmt(m.far.p99) + " / " + Fmt(m.far.max) + " / " + Fmt(100 * m.far_frac50, 3) +
                    " %";
           }));
  t << Row("step time per frame (whole run, wall)", cells([](const Run& r, const Metrics&) {
             return Fmt(1e3 * r.seconds / r.codes.size(), 2) + " ms";
           }));
  t << Row("relative weight change over the run", cells([](const Run& r, const Metrics&) {
             return r.name == "learned" ? Fmt(r.weight_change, 6) : std::string("n/a");
           }));
  t << "\nPlace unit shown: learned " << unit << ", fly hash " << fly_unit
    << "; fly-hash winners k = " << fly_opts.flyhash.winners
    << " (the learned code's median active count on these frames), connections = "
    << fly_opts.flyhash.connections << ".\n";
  std::cout << t.str();
  std::ofstream(out_dir + "/dg_evidence" + suffix + ".md") << t.str();
  return 0;
}
