#pragma once
// Report for one run folder with ground truth: metrics.json (VO and map metrics, loop-closure
// correctness, revisits closed, place-code statistics) and report/*.png (map vs ground truth,
// the experience graph with loop closures, firing-rate maps of an HD, a grid and a place unit
// over the trajectory, after the paper's Fig. 8).
#include <cogmap/config/reader.h>
#include <cogmap/core/planar.h>
#include <cogmap/eval/json.h>
#include <cogmap/expmap/experience_map.h>
#include <cogmap/expmap/outputs.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace cogmap::report {

struct ReportOptions {
  double loop_correct_m = 10.0;       ///< a loop closure is correct within this GT distance
  int revisit_min_gap_frames = 300;   ///< a revisit: near a frame at least this much earlier
  double revisit_radius_m = 10.0;     ///< ... within this GT distance
  int stretch_merge_gap_frames = 10;  ///< revisit frames this close form one stretch
  double code_far_m = 20.0;           ///< code pairs at least this far apart are "distant"
  int code_pair_stride = 7;           ///< frame stride when sampling distant code pairs
  int code_tuning_max_frames = 40;    ///< tuning curve: pairs at most this many frames apart
                                      ///< (seconds, so path-integration drift plays no part)
  double hd_preferred_rad = 0.0;      ///< preferred direction of the plotted HD unit
  double hd_kappa = 4.0;              ///< von-Mises concentration of its tuning
  int grid_module = 0;                ///< grid module of the plotted grid unit
  double grid_preferred_x = 0.0;      ///< preferred lattice phase of the grid unit, rad
  double grid_preferred_y = 0.0;
  double grid_kappa = 2.0;       ///< concentration of the grid unit's phase tuning
  std::int64_t place_unit = -1;  ///< plotted place unit (-1: the one most often active)
  bool figures = true;           ///< write report/*.png
};
void ReadOptions(config::Reader& r, ReportOptions* o);

struct LoopScore {
  int total = 0;
  int correct = 0;
  std::vector<std::pair<expmap::LoopEvent, double>> incorrect;  ///< with their GT distance
};
LoopScore ScoreLoops(const std::vector<expmap::LoopEvent>& loops, const std::vector<Pose2>& gt,
                     double radius_m);

struct RevisitStretch {
  int first_frame = 0;  ///< first and last revisit frame of the stretch
  int last_frame = 0;
  int first_revisited = 0;  ///< earlier frames they revisit (min and max)
  int last_revisited = 0;
  int frames = 0;
  int closed_frames = 0;
  int loops = 0;               ///< loop closures inside the stretch
  bool same_direction = true;  ///< heading within 90 deg of the visit it revisits (majority)
  bool closed = false;
};

struct RevisitScore {
  int revisit_frames = 0;
  int closed_frames = 0;           ///< the frame's vertex was made near it, >= gap frames earlier
  std::vector<int> revisit_of;     ///< per frame: the nearest earlier frame it revisits, or -1
  std::vector<bool> frame_closed;  ///< per frame: a revisit frame counted in closed_frames
  std::vector<RevisitStretch> stretch_list;
  int stretches() const { return static_cast<int>(stretch_list.size()); }
  int closed_stretches() const {  ///< holding a loop closure or a closed frame
    return static_cast<int>(std::count_if(stretch_list.begin(), stretch_list.end(),
                                          [](const RevisitStretch& s) { return s.closed; }));
  }
};
// `vertex_of_frame` from trace.csv (may be empty: frame-level closure then is not scored).
RevisitScore ScoreRevisits(const std::vector<Pose2>& gt,
                           const std::vector<std::int64_t>& vertex_of_frame,
                           const std::vector<expmap::LoopEvent>& loops, const ReportOptions& o);

// Place-code overlap against ground-truth distance, 1 m bins from 0 to code_far_m, from frame
// pairs at most code_tuning_max_frames apart: the DG's spatial tuning without drift.
struct TuningBin {
  double from_m = 0.0;
  int pairs = 0;
  double mean_overlap = 0.0;
};
std::vector<TuningBin> CodeTuning(const std::vector<expmap::CodeRow>& codes,
                                  const std::vector<Pose2>& gt, const ReportOptions& o);

// Place-code statistics from codes.csv, with the tuning curve of CodeTuning().
eval::Json CodeStats(const std::vector<expmap::CodeRow>& codes, const std::vector<Pose2>& gt,
                     const RevisitScore& revisits, const std::vector<TuningBin>& tuning,
                     const ReportOptions& o);

// Reads DIR/{vo_poses.txt,map_poses.txt,loops.csv,trace.csv,codes.csv} (each optional) and
// the ground truth, writes DIR/metrics.json and DIR/report/*.png, returns the metrics.
// Throws std::runtime_error naming the file on unreadable input.
eval::Json WriteRunReport(const std::string& run_dir, const std::string& gt_path,
                          const ReportOptions& options);

}  // namespace cogmap::report
