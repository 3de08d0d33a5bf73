// Evidence for the local view cells on a KITTI-layout dataset with ground truth:
// precision and recall of re-activations, and the number of view cells, for one or more match
// thresholds. A re-activation is correct when the matched cell was created within --radius
// metres of the current frame; recall counts the frames within --radius of a frame at least
// --gap frames earlier (revisits), split into same-direction (heading within 90 degrees) ones.
//
//   localview_evidence --dataset DIR [--frames N] [--config FILE] [--thresholds 0.06,0.08]
//                      [--csv FILE]
#include <cogmap/io/kitti.h>
#include <cogmap/localview/local_view_cells.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

namespace {

using cogmap::localview::LocalViewCells;
using cogmap::localview::LocalViewOptions;
using cogmap::localview::ViewTemplate;

struct Frame {
  double x = 0, z = 0, heading = 0;  // ground plane position and heading of the left camera
  bool valid = false;
  ViewTemplate view;
  bool revisit = false;       // within radius of a frame >= gap earlier
  bool revisit_same = false;  // ... of one seen in the same direction
};

double Distance(const Frame& a, const Frame& b) { return std::hypot(a.x - b.x, a.z - b.z); }

double AngleDiff(double a, double b) {
  double d = std::fmod(std::abs(a - b), 2 * M_PI);
  return d > M_PI ? 2 * M_PI - d : d;
}

void MarkRevisits(std::vector<Frame>* frames, int gap, double radius) {
  for (std::size_t i = 0; i < frames->size(); ++i) {
    Frame& f = (*frames)[i];
    for (std::size_t j = 0; j + gap <= i; ++j) {
      const Frame& g = (*frames)[j];
      if (Distance(f, g) > radius) continue;
      f.revisit = true;
      if (AngleDiff(f.heading, g.heading) < M_PI / 2) f.revisit_same = true;
    }
  }
}

struct Result {
  double threshold = 0;
  std::size_t cells = 0, reactivations = 0, correct = 0;
  std::size_t revisits = 0, revisits_same = 0, recalled = 0, recalled_same = 0;
  double ms_mean = 0, ms_max = 0;
};

Result Run(const std::vector<Frame>& frames, LocalViewOptions o, double threshold, double radius,
           std::ostream* csv) {
  o.match_threshold = threshold;
  LocalViewCells cells(o);
  std::vector<std::size_t> cell_frame;  // view id -> frame index
  Result r;
  r.threshold = threshold;
  double ms_total = 0;
  std::size_t n_valid = 0;
  if (csv)
    *csv << "frame,valid,view_id,novel,score,second_score,matched_frame,distance_m,revisit\n";
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const Frame& f = frames[i];
    r.revisits += f.revisit;
    r.revisits_same += f.revisit_same;
    if (!f.valid) {
      if (csv) *csv << i << ",0,,,,,,," << f.revisit << "\n";
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const cogmap::ViewActivation a = cells.StepTemplate(i, 0, f.view);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ms_total += ms;
    r.ms_max = std::max(r.ms_max, ms);
    ++n_valid;
    double dist = -1;
    long matched = -1;
    if (a.novel) {
      cell_frame.push_back(i);
    } else {
      matched = static_cast<long>(cell_frame.at(a.view_id));
      dist = Distance(f, frames[matched]);
      ++r.reactivations;
      const bool ok = dist <= radius;
      r.correct += ok;
      r.recalled += ok && f.revisit;
      r.recalled_same += ok && f.revisit_same;
    }
    if (csv)
      *csv << i << ",1," << a.view_id << "," << a.novel << "," << a.score << "," << a.second_score
           << "," << matched << "," << dist << "," << f.revisit << "\n";
  }
  r.cells = cells.size();
  r.ms_mean = n_valid ? ms_total / n_valid : 0;
  return r;
}

// Score (best over shifts) between frame i and frame i + k for all i: how fast the view changes
// with distance travelled, i.e. how close a revisit must pass to be recognised.
void PrintOffsetCurve(const std::vector<Frame>& frames, const LocalViewOptions& o, int max_k) {
  std::printf("%6s %10s %10s %10s %10s\n", "offset", "mean_dist", "min_score", "mean_score",
              "max_score");
  for (int k = 1; k <= max_k; ++k) {
    double dsum = 0, ssum = 0, smin = 1e9, smax = 0;
    int count = 0;
    for (std::size_t i = 0; i + k < frames.size(); ++i) {
      if (!frames[i].valid || !frames[i + k].valid) continue;
      const double s = cogmap::localview::MatchShifted(frames[i + k].view, frames[i].view,
                                                       o.max_shift, o.shift_step, 2.0)
                           .score;
      dsum += Distance(frames[i], frames[i + k]);
      ssum += s;
      smin = std::min(smin, s);
      smax = std::max(smax, s);
      ++count;
    }
    if (count)
      std::printf("%6d %9.2fm %10.4f %10.4f %10.4f\n", k, dsum / count, smin, ssum / count, smax);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Precision/recall of local view cell re-activations against ground truth"};
  std::string dataset, config_file, csv_file, thresholds_arg;
  std::size_t max_frames = 0;
  int gap = 300;
  int offset_curve = 0;
  double radius = 10.0;
  app.add_option("--dataset", dataset, "KITTI-layout folder with poses.txt")->required();
  app.add_option("--frames", max_frames, "use the first N frames (0 = all)");
  app.add_option("--config", config_file, "localview options YAML (default: built-in defaults)");
  app.add_option("--thresholds", thresholds_arg, "comma-separated match thresholds to sweep");
  app.add_option("--csv", csv_file, "per-frame CSV of the first threshold");
  app.add_option("--gap", gap, "frames between a revisit and the earlier visit");
  app.add_option("--radius", radius, "metres within which a re-activation is correct");
  app.add_option("--offset-curve", offset_curve,
                 "also print the template score between frames k apart, k = 1..K, vs distance");
  CLI11_PARSE(app, argc, argv);
  try {
    const LocalViewOptions o = config_file.empty()
                                   ? LocalViewOptions{}
                                   : cogmap::config::ParseFile<LocalViewOptions>(config_file);
    std::vector<double> thresholds;
    std::stringstream ss(thresholds_arg);
    for (std::string item; std::getline(ss, item, ',');)
      if (!item.empty()) thresholds.push_back(std::stod(item));
    if (thresholds.empty()) thresholds.push_back(o.match_threshold);

    cogmap::io::KittiDataset ds(dataset);
    if (!ds.has_poses()) throw std::runtime_error(dataset + ": no poses.txt (ground truth needed)");
    const std::size_t n = max_frames ? std::min(max_frames, ds.size()) : ds.size();
    std::vector<Frame> frames(n);
    std::size_t invalid = 0;
    double template_ms = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Mat left = ds.Load(i).left;
      const Eigen::Isometry3d& T_w_c = ds.poses()[i];
      const Eigen::Vector3d fwd = T_w_c.linear() * Eigen::Vector3d::UnitZ();
      frames[i].x = T_w_c.translation().x();
      frames[i].z = T_w_c.translation().z();
      frames[i].heading = std::atan2(fwd.x(), fwd.z());
      const auto t0 = std::chrono::steady_clock::now();
      const cv::Mat crop = left(cogmap::localview::CropRect(left.size(), o));
      frames[i].valid =
          cogmap::localview::CheckImage(crop, o) == cogmap::localview::ImageQuality::kOk;
      if (frames[i].valid) frames[i].view = cogmap::localview::MakeTemplate(left, o);
      template_ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      invalid += !frames[i].valid;
    }
    MarkRevisits(&frames, gap, radius);
    std::printf(
        "dataset %s: %zu frames (%zu refused as bad images), template extraction %.2f ms/frame\n",
        dataset.c_str(), n, invalid, template_ms / std::max<std::size_t>(n, 1));
    if (offset_curve > 0) PrintOffsetCurve(frames, o, offset_curve);
    std::printf("%9s %6s %7s %8s %9s %8s %8s %11s %8s %8s\n", "threshold", "cells", "react",
                "correct", "precision", "revisits", "recall", "recall_same", "ms_mean", "ms_max");
    for (std::size_t k = 0; k < thresholds.size(); ++k) {
      std::ofstream csv;
      if (k == 0 && !csv_file.empty()) csv.open(csv_file);
      const Result r = Run(frames, o, thresholds[k], radius, csv.is_open() ? &csv : nullptr);
      const double precision = r.reactivations ? double(r.correct) / r.reactivations : 1.0;
      const double recall = r.revisits ? double(r.recalled) / r.revisits : 0.0;
      const double recall_same = r.revisits_same ? double(r.recalled_same) / r.revisits_same : 0.0;
      std::printf("%9.4f %6zu %7zu %8zu %8.2f%% %8zu %7.2f%% %10.2f%% %8.3f %8.3f\n", r.threshold,
                  r.cells, r.reactivations, r.correct, 100 * precision, r.revisits, 100 * recall,
                  100 * recall_same, r.ms_mean, r.ms_max);
      if (k == 0)
        std::printf(
            "          (revisit frames: %zu, of which seen before in the same direction: %zu)\n",
            r.revisits, r.revisits_same);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "localview_evidence: %s\n", e.what());
    return 1;
  }
  return 0;
}
