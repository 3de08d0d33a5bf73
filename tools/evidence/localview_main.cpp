// Evidence for the local view cells on a KITTI-layout dataset with ground truth:
// precision and recall of re-activations, and the number of view cells, for one or more match
// thresholds. A re-activation is correct when the matched cell was created within --radius
// metres of the current frame; recall counts the frames within --radius of a frame at least
// --gap frames earlier (revisits), split into same-direction (heading within 90 degrees) ones.
//
// The default --radius is the place revisit radius (kPlaceRevisitRadiusM, core/revisits.h).
//
//   cogmap-evidence-localview --dataset DIR [--frames N] [--config FILE]
//                             [--thresholds 0.06,0.08] [--csv FILE]
#include <cogmap/core/planar.h>
#include <cogmap/core/revisits.h>
#include <cogmap/evidence/evidence.h>
#include <cogmap/io/kitti.h>
#include <cogmap/localview/local_view_cells.h>
#include <local_view_cells_internal.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

namespace {

using cogmap::localview::LocalViewCells;
using cogmap::localview::LocalViewCellsAccess;
using cogmap::localview::LocalViewOptions;
using cogmap::localview::ViewTemplate;

struct Frame {
  std::size_t index = 0;             // frame number in the dataset
  double x = 0, z = 0, heading = 0;  // ground plane position and heading of the left camera
  bool valid = false;
  ViewTemplate view;
  bool revisit = false;       // within radius of a frame >= gap earlier
  bool revisit_same = false;  // ... of one seen in the same direction
  int stretch = -1;           // index of the revisit stretch it belongs to
};

// A run of revisit frames (evidence::RevisitStretches) with its counts.
struct Stretch {
  std::size_t first = 0, last = 0;  // frame numbers
  std::size_t frames = 0, same = 0;
};

std::vector<Stretch> MarkStretches(std::vector<Frame>* frames) {
  std::vector<std::size_t> revisits;
  for (const Frame& f : *frames)
    if (f.revisit) revisits.push_back(f.index);
  std::vector<Stretch> out;
  for (const auto& s : cogmap::evidence::RevisitStretches(revisits, cogmap::evidence::kStretchGap))
    out.push_back({s.first, s.last});
  std::size_t k = 0;
  for (Frame& f : *frames) {
    if (!f.revisit) continue;
    while (f.index > out[k].last) ++k;
    ++out[k].frames;
    out[k].same += f.revisit_same;
    f.stretch = static_cast<int>(k);
  }
  return out;
}

double Distance(const Frame& a, const Frame& b) { return std::hypot(a.x - b.x, a.z - b.z); }

double AngleDiff(double a, double b) {
  double d = std::fmod(std::abs(a - b), 2 * M_PI);
  return d > M_PI ? 2 * M_PI - d : d;
}

// The shared revisit definition (core/revisits.h) on the planar (z, -x) camera positions, by
// frame number (the frames may have gaps); same direction: heading within 90 degrees.
void MarkRevisits(std::vector<Frame>* frames, int gap, double radius) {
  std::vector<cogmap::Pose2> planar;
  std::vector<std::size_t> number;
  for (const Frame& f : *frames) {
    planar.push_back({f.z, -f.x, 0.0});
    number.push_back(f.index);
  }
  cogmap::ForEachRevisit(planar, number, gap, radius, [&](std::size_t i, std::size_t j, double) {
    Frame& f = (*frames)[i];
    f.revisit = true;
    if (AngleDiff(f.heading, (*frames)[j].heading) < M_PI / 2) f.revisit_same = true;
  });
}

struct Result {
  double threshold = 0;
  std::size_t cells = 0, reactivations = 0, correct = 0, by_sequence = 0;
  std::size_t revisits = 0, revisits_same = 0, recalled = 0, recalled_same = 0;
  std::vector<std::size_t> stretch_same, stretch_opp;  // recalled per stretch and direction
  std::vector<std::string> wrong;                      // "frame->matched (distance)"
  double ms_mean = 0, ms_max = 0;
};

Result Run(const std::vector<Frame>& frames, std::size_t n_stretches, LocalViewOptions o,
           double radius, std::ostream* csv) {
  LocalViewCells cells(o);
  std::vector<std::size_t> cell_frame;  // view id -> frame index
  Result r;
  r.threshold = o.match_threshold;
  r.stretch_same.assign(n_stretches, 0);
  r.stretch_opp.assign(n_stretches, 0);
  double ms_total = 0;
  std::size_t n_valid = 0;
  if (csv)
    *csv << "frame,valid,view_id,novel,score,second_score,sequence_score,by_sequence,"
            "matched_frame,distance_m,revisit\n";
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const Frame& f = frames[i];
    r.revisits += f.revisit;
    r.revisits_same += f.revisit_same;
    if (!f.valid) {
      if (csv) *csv << f.index << ",0,,,,,,,,," << f.revisit << "\n";
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const cogmap::ViewActivation a = LocalViewCellsAccess::StepTemplate(&cells, f.index, 0, f.view);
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
      r.by_sequence += cells.last_by_sequence();
      if (ok && f.stretch >= 0) ++(f.revisit_same ? r.stretch_same : r.stretch_opp)[f.stretch];
      if (!ok) {
        char buf[96];
        std::snprintf(buf, sizeof(buf), "%zu->%zu (%.0f m, %.4f%s)", f.index, frames[matched].index,
                      dist, a.score, cells.last_by_sequence() ? " seq" : "");
        r.wrong.push_back(buf);
      }
    }
    if (csv)
      *csv << f.index << ",1," << a.view_id << "," << a.novel << "," << a.score << ","
           << a.second_score << "," << cells.last_sequence_score() << ","
           << cells.last_by_sequence() << "," << (matched < 0 ? -1L : long(frames[matched].index))
           << "," << dist << "," << f.revisit << "\n";
  }
  r.cells = cells.size();
  r.ms_mean = n_valid ? ms_total / n_valid : 0;
  return r;
}

// Precision/recall of the single-frame test for every threshold from one run that creates a
// cell on every frame (threshold 0): the best candidate of each frame and whether it is within
// radius. Approximate (a real run stores no cell on re-activated frames), but it ranks
// descriptors without a run per threshold.
void PrintPrCurve(const std::vector<Frame>& frames, LocalViewOptions o, double radius) {
  o.match_threshold = 0.0;
  o.sequence_length = 1;
  LocalViewCells cells(o);
  std::vector<std::size_t> cell_frame;
  struct Best {
    double score;
    bool correct, revisit;
  };
  std::vector<Best> best;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i].valid) continue;
    const cogmap::ViewActivation a =
        LocalViewCellsAccess::StepTemplate(&cells, frames[i].index, 0, frames[i].view);
    if (LocalViewCellsAccess::LastBestId(cells) >= 0) {
      const Frame& m = frames[cell_frame.at(LocalViewCellsAccess::LastBestId(cells))];
      best.push_back({a.score, Distance(frames[i], m) <= radius, frames[i].revisit});
    }
    if (a.novel) cell_frame.push_back(i);
  }
  std::size_t revisits = 0;
  for (const Frame& f : frames) revisits += f.revisit;
  std::sort(best.begin(), best.end(),
            [](const Best& a, const Best& b) { return a.score < b.score; });
  std::printf("PR curve (single frame, approximate): %8s %9s %8s\n", "threshold", "precision",
              "recall");
  std::size_t correct = 0, recalled = 0, best_recalled = 0;
  double best_t = 0;
  for (std::size_t k = 0; k < best.size(); ++k) {
    correct += best[k].correct;
    recalled += best[k].correct && best[k].revisit;
    const double precision = double(correct) / (k + 1);
    if (precision >= 0.995 && recalled > best_recalled)
      best_recalled = recalled, best_t = best[k].score;
    if ((k + 1) % 100 == 0 && k < 2000)
      std::printf("%38.4f %8.2f%% %7.2f%%\n", best[k].score, 100 * precision,
                  100.0 * recalled / std::max<std::size_t>(1, revisits));
  }
  std::printf("best recall at precision >= 99.5%%: %.2f%% (threshold %.4f)\n",
              100.0 * best_recalled / std::max<std::size_t>(1, revisits), best_t);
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
      if (frames[i + k].index != frames[i].index + k) continue;  // a gap
      const double s = cogmap::localview::MatchShifted(frames[i + k].view, frames[i].view,
                                                       o.max_shift, o.shift_step, 2.0, o.max_vshift)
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

std::string LeftPath(const std::string& dir, std::size_t i) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06zu.png", i);
  for (const char* sub : {"image_0", "image_l"}) {
    const std::filesystem::path p = std::filesystem::path(dir) / sub / name;
    if (std::filesystem::is_directory(p.parent_path())) return p.string();
  }
  return (std::filesystem::path(dir) / "image_0" / name).string();
}

std::vector<double> ParseList(const std::string& arg, double fallback) {
  std::vector<double> values;
  std::stringstream ss(arg);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) values.push_back(std::stod(item));
  if (values.empty()) values.push_back(fallback);
  return values;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Precision/recall of local view cell re-activations against ground truth"};
  std::string dataset, config_file, csv_file, thresholds_arg, ratios_arg, seq_arg;
  bool stretches = false, pr_curve = false;
  std::size_t max_frames = 0;
  int gap = cogmap::kRevisitMinGapFrames;
  int offset_curve = 0;
  double radius = cogmap::kPlaceRevisitRadiusM;
  bool allow_gaps = false;
  app.add_option("--dataset", dataset, "KITTI-layout folder with poses.txt")->required();
  app.add_option("--frames", max_frames, "use the first N frames (0 = all)");
  app.add_option("--config", config_file, "localview options YAML (default: built-in defaults)");
  app.add_option("--thresholds", thresholds_arg, "comma-separated match thresholds to sweep");
  app.add_option("--ratios", ratios_arg, "comma-separated max_score_ratio values to sweep");
  app.add_option("--seq-thresholds", seq_arg,
                 "comma-separated sequence_threshold values to sweep (0 = sequence test off)");
  app.add_flag("--pr-curve", pr_curve,
               "precision/recall of the single-frame test for all thresholds (one run)");
  app.add_flag("--stretches", stretches,
               "per configuration: recall per revisit stretch and direction, wrong matches");
  app.add_option("--csv", csv_file, "per-frame CSV of the first configuration");
  app.add_option("--gap", gap, "frames between a revisit and the earlier visit");
  app.add_option("--radius", radius, "metres within which a re-activation is correct");
  app.add_option("--offset-curve", offset_curve,
                 "also print the template score between frames k apart, k = 1..K, vs distance");
  app.add_flag("--allow-gaps", allow_gaps,
               "use only the frames whose image_0/NNNNNN.png exists (a dataset still being "
               "rendered); frame numbers and ground truth stay those of the full sequence");
  CLI11_PARSE(app, argc, argv);
  // A dataset still being rendered loses files between listing and reading: skip them quietly.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  return cogmap::evidence::ReportErrors("cogmap-evidence-localview", [&] {
    const LocalViewOptions o = config_file.empty()
                                   ? LocalViewOptions{}
                                   : cogmap::config::ParseFile<LocalViewOptions>(config_file);
    const std::vector<double> thresholds = ParseList(thresholds_arg, o.match_threshold);
    const std::vector<double> ratios = ParseList(ratios_arg, o.max_score_ratio);
    const std::vector<double> seqs = ParseList(seq_arg, o.sequence_threshold);

    cogmap::io::KittiDataset ds(dataset);
    if (!ds.has_poses()) throw std::runtime_error(dataset + ": no poses.txt (ground truth needed)");
    // The dataset may trim poses to its image count; with gaps read the whole ground truth.
    const cogmap::io::Poses gt =
        allow_gaps ? cogmap::io::ReadKittiPoses(dataset + "/poses.txt") : ds.poses();
    const std::size_t n_all = gt.size();
    std::vector<std::size_t> indices;
    if (allow_gaps) {
      for (std::size_t i = 0; i < n_all && (!max_frames || i < max_frames); ++i)
        if (std::filesystem::exists(LeftPath(dataset, i))) indices.push_back(i);
    } else {
      const std::size_t n = max_frames ? std::min(max_frames, ds.size()) : ds.size();
      for (std::size_t i = 0; i < n; ++i) indices.push_back(i);
    }
    std::vector<Frame> frames;
    std::size_t invalid = 0;
    double template_ms = 0;
    for (std::size_t i : indices) {
      // With gaps the dataset's sorted file list does not match frame numbers: load by name.
      const cv::Mat left =
          allow_gaps ? cv::imread(LeftPath(dataset, i), cv::IMREAD_GRAYSCALE) : ds.Load(i).left;
      if (left.empty()) continue;  // a file still being written
      Frame f;
      f.index = i;
      const Eigen::Isometry3d& T_w_c = gt[i];
      const Eigen::Vector3d fwd = T_w_c.linear() * Eigen::Vector3d::UnitZ();
      f.x = T_w_c.translation().x();
      f.z = T_w_c.translation().z();
      f.heading = std::atan2(fwd.x(), fwd.z());
      const auto t0 = std::chrono::steady_clock::now();
      const cv::Mat crop = left(cogmap::localview::CropRect(left.size(), o));
      f.valid = cogmap::localview::CheckImage(crop, o) == cogmap::localview::ImageQuality::kOk;
      if (f.valid) f.view = cogmap::localview::MakeTemplate(left, o);
      template_ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      invalid += !f.valid;
      frames.push_back(std::move(f));
    }
    const std::size_t n = frames.size();
    MarkRevisits(&frames, gap, radius);
    const std::vector<Stretch> st = MarkStretches(&frames);
    std::printf(
        "dataset %s: %zu frames (%zu refused as bad images), template extraction %.2f ms/frame\n",
        dataset.c_str(), n, invalid, template_ms / std::max<std::size_t>(n, 1));
    std::printf("revisit stretches (frames within %.0f m of a frame >= %d earlier):\n", radius,
                gap);
    for (std::size_t s = 0; s < st.size(); ++s)
      std::printf("  #%zu frames %zu-%zu: %zu revisit frames, %zu same direction, %zu opposite\n",
                  s, st[s].first, st[s].last, st[s].frames, st[s].same, st[s].frames - st[s].same);
    if (offset_curve > 0) PrintOffsetCurve(frames, o, offset_curve);
    if (pr_curve) PrintPrCurve(frames, o, radius);
    std::printf("%6s %9s %7s %6s %7s %8s %9s %8s %8s %11s %10s %7s %8s\n", "ratio", "threshold",
                "seq_thr", "cells", "react", "correct", "precision", "revisits", "recall",
                "recall_same", "recall_opp", "by_seq", "ms_mean");
    // --pr-curve alone: no sweep.
    const std::size_t combos =
        pr_curve && thresholds_arg.empty() ? 0 : thresholds.size() * ratios.size() * seqs.size();
    for (std::size_t k = 0; k < combos; ++k) {
      std::ofstream csv;
      if (k == 0 && !csv_file.empty()) csv.open(csv_file);
      LocalViewOptions ok = o;
      ok.sequence_threshold = seqs[k % seqs.size()];
      ok.max_score_ratio = ratios[(k / seqs.size()) % ratios.size()];
      ok.match_threshold = thresholds[k / (seqs.size() * ratios.size())];
      const Result r = Run(frames, st.size(), ok, radius, csv.is_open() ? &csv : nullptr);
      const double precision = r.reactivations ? double(r.correct) / r.reactivations : 1.0;
      const double recall = r.revisits ? double(r.recalled) / r.revisits : 0.0;
      const double recall_same = r.revisits_same ? double(r.recalled_same) / r.revisits_same : 0.0;
      const std::size_t opp = r.revisits - r.revisits_same;
      const double recall_opp = opp ? double(r.recalled - r.recalled_same) / opp : 0.0;
      std::printf(
          "%6.2f %9.4f %7.4f %6zu %7zu %8zu %8.2f%% %8zu %7.2f%% %10.2f%% %9.2f%% %7zu %8.3f\n",
          ok.max_score_ratio, ok.match_threshold, ok.sequence_threshold, r.cells, r.reactivations,
          r.correct, 100 * precision, r.revisits, 100 * recall, 100 * recall_same, 100 * recall_opp,
          r.by_sequence, r.ms_mean);
      if (!stretches) continue;
      for (std::size_t s = 0; s < st.size(); ++s) {
        const std::size_t so = st[s].frames - st[s].same;
        std::printf(
            "    stretch #%zu %zu-%zu: same %zu/%zu (%.1f%%), opposite %zu/%zu (%.1f%%)%s\n", s,
            st[s].first, st[s].last, r.stretch_same[s], st[s].same,
            st[s].same ? 100.0 * r.stretch_same[s] / st[s].same : 0.0, r.stretch_opp[s], so,
            so ? 100.0 * r.stretch_opp[s] / so : 0.0,
            r.stretch_same[s] + r.stretch_opp[s] ? "" : "  NOT CLOSED");
      }
      std::printf("    wrong re-activations (%zu):", r.wrong.size());
      for (std::size_t w = 0; w < r.wrong.size() && w < 20; ++w)
        std::printf(" %s", r.wrong[w].c_str());
      std::printf("\n");
    }
    return 0;
  });
}
