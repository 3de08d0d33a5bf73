#pragma once
// The report's boundary vector cell part, from the BVC region's bvc.csv and bvc_codes.csv:
// retrieval precision and recall against ground truth as the acceptance threshold sweeps (the
// operating point is what the run accepted), and firing-rate maps of a few BVCs and of place
// cells built on them (a thresholded sum of BVCs, Barry et al. 2006).
#include <cogmap/bvc/outputs.h>
#include <cogmap/config/reader.h>
#include <cogmap/core/planar.h>
#include <cogmap/eval/json.h>

#include <string>
#include <vector>

namespace cogmap::report {

struct BvcReportOptions {
  /// A registration is correct when its relative pose is within these of the ground truth's
  /// relative pose of the two frames (the report's bar for a metric loop link).
  double correct_m = 0.5;
  double correct_deg = 1.0;
  /// A stored frame is a revisit query when an earlier stored frame, more than exclude_recent_m
  /// back along the ground-truth path, lies within revisit_m of it (config/bvc.yaml's
  /// match.exclude_recent_m).
  double revisit_m = 10.0;
  double exclude_recent_m = 80.0;
  double loose_m = 1.0;  ///< a second, looser criterion (precision_loose)
  double loose_deg = 2.0;
  /// The operating thresholds (match.min_fitness, match.min_margin): each is held while the
  /// other sweeps.
  double min_fitness = 0.55;
  double min_margin = 0.1;
  int cell_distance = 4;  ///< distance index of the plotted BVCs (4: 5.4 m by default)
  int place_cells = 3;    ///< place cells plotted (centred on evenly spaced stored frames)
  /// A place cell sums the place_inputs BVCs most active at its centre, each weighted by its
  /// rate there (Hebbian), and is silent below place_threshold of that sum at the centre.
  int place_inputs = 40;
  double place_threshold = 0.5;
  double place_zoom_m = 40.0;  ///< half-width of the close-up of each place field
};
void ReadOptions(config::Reader& r, BvcReportOptions* o);

struct BvcPrPoint {
  double min_fitness = 0.0, min_margin = 0.0;
  int accepted = 0, correct = 0;
  int revisits_correct = 0;  ///< correct accepts on revisit queries
  double precision = 1.0;    ///< correct / accepted (1 with nothing accepted)
  double recall = 0.0;       ///< revisits_correct / revisit queries
};

struct BvcScore {
  int stored = 0;             ///< stored frames (queries)
  int revisits = 0;           ///< of them revisit queries
  int opposite_revisits = 0;  ///< revisit queries facing > 90 deg from the place they revisit
  BvcPrPoint operating;       ///< the run's accepts (min_fitness/margin: the lowest accepted)
  int correct_loose = 0;      ///< of the run's accepts, within loose_m and loose_deg
  int opposite_correct = 0;   ///< correct accepts with a relative yaw over 90 deg
  int opposite_accepted = 0;  ///< accepts with a relative yaw over 90 deg
  /// Accepts correct within their own uncertainty: yaw within correct_deg, and the translation
  /// error within max(correct_m, 2 sigma) along the registration's weak axis and across it
  /// (a street's match measures across it and its yaw; along it, only as well as it says).
  int consistent = 0;
  int opposite_consistent = 0;
  struct Wrong {
    std::uint64_t frame = 0, candidate = 0;
    double error_m = 0.0, error_deg = 0.0, gt_distance_m = 0.0;
  };
  std::vector<Wrong> wrong;  ///< the run's wrong accepts
  double error_median_m = 0.0, error_max_m = 0.0, error_median_deg = 0.0, error_max_deg = 0.0;
  /// A query accepts its best-fitness registration that passes both thresholds. Fitness swept
  /// 0 .. 1 in 0.01 steps with the operating margin (curve) and with none (curve_no_margin);
  /// the margin swept 0 .. 0.3 in 0.005 steps with the operating fitness (curve_margin).
  std::vector<BvcPrPoint> curve, curve_no_margin, curve_margin;
};
// `gt`: planar ground truth of every frame. Rows of frames beyond it are ignored.
BvcScore ScoreBvc(const std::vector<bvc::BvcRow>& rows, const std::vector<Pose2>& gt,
                  const BvcReportOptions& o);
eval::Json BvcJson(const BvcScore& s, const BvcReportOptions& o);

// Writes report/bvc_precision_recall.png (into `dir`); the names go to `figures`.
void BvcPrFigure(const std::string& path, const BvcScore& s);
// Firing-rate maps over the ground-truth trajectory at the stored frames: four BVCs (east,
// north, west, south at cell_distance) and place_cells place cells (the whole map, and each
// field up close).
void BvcRateFigures(const std::string& bvc_path, const std::string& place_path,
                    const std::vector<bvc::BvcCodeRow>& codes, const std::vector<Pose2>& gt,
                    const BvcReportOptions& o);

}  // namespace cogmap::report
