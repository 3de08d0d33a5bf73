#pragma once
// Report for one run folder with ground truth: metrics.json (VO and map metrics, loop-closure
// correctness, revisits closed, place-code statistics) and report/*.png (map vs ground truth,
// the experience graph with loop closures, firing-rate maps of an HD, a grid and a place unit
// over the trajectory, after the paper's Fig. 8).
#include <cogmap/config/reader.h>
#include <cogmap/core/planar.h>
#include <cogmap/core/revisits.h>
#include <cogmap/eval/json.h>
#include <cogmap/expmap/experience_map.h>
#include <cogmap/expmap/outputs.h>
#include <cogmap/report/bvc_report.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace cogmap::report {

struct ReportOptions {
  double loop_correct_m = 10.0;  ///< a loop closure is correct within this GT distance
  /// A (place) revisit: within revisit_radius_m GT distance of a frame at least this much earlier
  int revisit_min_gap_frames = kRevisitMinGapFrames;
  double revisit_radius_m = kPlaceRevisitRadiusM;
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
  double link_ok_m = 0.5;        ///< a loop link is metric within this translation error, m
  double link_ok_deg = 1.0;      ///< ... and this yaw error, deg
  double injection_far_m = 3.0;  ///< a calibration from a snapshot stored farther is counted
  BvcReportOptions bvc;          ///< section bvc: the BVC region's bvc.csv and bvc_codes.csv
};
void ReadOptions(config::Reader& r, ReportOptions* o);

struct LoopScore {
  int total = 0;
  int correct = 0;
  std::vector<std::pair<expmap::LoopEvent, double>> incorrect;  ///< with their GT distance
};
LoopScore ScoreLoops(const std::vector<expmap::LoopEvent>& loops, const std::vector<Pose2>& gt,
                     double radius_m);

// Loop links against ground truth. The link of a closure goes from the vertex created at
// vertex_frame to the vertex created at matched_frame, so its ground-truth counterpart is
// Between(gt[vertex_frame], gt[matched_frame]) (planar frames).
struct LinkError {
  std::uint64_t frame = 0;          ///< frame of the closure
  std::uint64_t vertex_frame = 0;   ///< frame that created the vertex the link leaves
  std::uint64_t matched_frame = 0;  ///< frame that created the matched vertex
  double trans_m = 0.0;             ///< |link translation - gt translation|
  double yaw_deg = 0.0;             ///< |wrap(link yaw - gt yaw)|
};
struct LinkScore {
  std::vector<LinkError> links;  ///< in loops.csv order
  int within = 0;                ///< links within link_ok_m and link_ok_deg
  double trans_median_m = 0.0, trans_max_m = 0.0;
  double yaw_median_deg = 0.0, yaw_max_deg = 0.0;
};
LinkScore ScoreLoopLinks(const std::vector<expmap::LoopEvent>& loops, const std::vector<Pose2>& gt,
                         const ReportOptions& o);

// Calibration injections (trace.csv rows with hd_calibrated, or grid_calibrated > 0): the
// ground-truth distance between the frame and the frame that stored the snapshot (view_frame).
struct InjectionScore {
  int injections = 0;              ///< frames with an injection
  std::vector<double> distance_m;  ///< per injection (frames with ground truth)
  double median_m = 0.0, max_m = 0.0;
  int far = 0;  ///< injections from farther than injection_far_m
};
enum class Network { kHd, kGrid };
InjectionScore ScoreInjections(const std::vector<expmap::TraceRow>& trace,
                               const std::vector<Pose2>& gt, Network network,
                               const ReportOptions& o);

// HD heading (trace.csv hd_heading) against the ground-truth yaw, deg: as is, and with the
// constant offset (the circular mean of the error) removed.
struct HeadingScore {
  int frames = 0;
  double rms_deg = 0.0, max_deg = 0.0;
  double offset_deg = 0.0;
  double rms_offset_removed_deg = 0.0;
};
HeadingScore ScoreHeading(const std::vector<expmap::TraceRow>& trace, const std::vector<Pose2>& gt);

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

// Reads DIR/{vo_poses.txt,map_poses.txt,loops.csv,trace.csv,codes.csv,bvc.csv,bvc_codes.csv}
// (each optional) and the ground truth, writes DIR/metrics.json and DIR/report/*.png, returns
// the metrics.
// Throws std::runtime_error naming the file on unreadable input.
eval::Json WriteRunReport(const std::string& run_dir, const std::string& gt_path,
                          const ReportOptions& options);

}  // namespace cogmap::report
