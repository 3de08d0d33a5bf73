#pragma once
// Trajectory metrics: KITTI devkit segment errors (evaluate_odometry.cpp), absolute trajectory
// error with Umeyama SE(3)/Sim(3) alignment, and relative pose error with evo's semantics.
// Trajectories are T_w_c per frame in one common world frame; gt and est must be equally long.
#include <Eigen/Geometry>

#include <stdexcept>
#include <string>
#include <vector>

#include "cogmap/eval/json.h"

namespace cogmap::eval {

using Poses = std::vector<Eigen::Isometry3d>;

// Thrown on unusable input (length mismatch, too few poses), with a message naming the sizes.
class EvalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ---- KITTI devkit ----
struct KittiLengthError {
  double length_m = 0.0;          ///< segment length L
  int segments = 0;               ///< number of segments of this length
  double t_err_pct = 0.0;         ///< mean t/L * 100
  double r_err_deg_per_100m = 0;  ///< mean r/L in deg per 100 m
};

struct KittiErrors {
  int segments = 0;                          ///< all segments of all lengths
  double t_err_pct = 0.0;                    ///< mean over all segments of t/L, in %
  double r_err_deg_per_100m = 0.0;           ///< mean over all segments of r/L, deg/100 m
  std::vector<KittiLengthError> per_length;  ///< L = 100, 200, ..., 800 m
};

// The devkit's score: segments start every `step` frames, lengths 100..800 m measured on the
// ground truth path, no alignment. Returns segments = 0 (and zero errors) for a short path.
KittiErrors KittiDevkitErrors(const Poses& gt, const Poses& est, int step = 10);

// ---- alignment + ATE ----
enum class AlignMode { kNone, kSe3, kSim3 };

struct Alignment {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
};

// Least-squares dst ≈ s R src + t (Umeyama 1991); scale fixed at 1 unless with_scale.
Alignment UmeyamaAlignment(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                           bool with_scale);

struct AteResult {
  int poses = 0;
  double rmse = 0.0;  ///< m, translation part
  double mean = 0.0;
  double median = 0.0;
  double max = 0.0;
  Alignment alignment;  ///< est -> gt
};
// APE translation (evo `evo_ape kitti gt est [-a | -as]`): est positions aligned onto gt.
AteResult AbsoluteTrajectoryError(const Poses& gt, const Poses& est, AlignMode mode);

// ---- RPE ----
struct RpeOptions {
  double delta_m = 10.0;              ///< path length between the poses of a pair, m
  bool pairs_from_reference = false;  ///< measure the path on gt instead of est (evo default)
};
struct RpeResult {
  int pairs = 0;
  double trans_rmse = 0.0;  ///< m, ||t(E)||
  double trans_mean = 0.0;
  double trans_max = 0.0;
  double rot_rmse_deg = 0.0;  ///< deg, |log R(E)|
};
// Consecutive pairs, a new id whenever the path since the previous id reaches delta (evo's
// filter_pairs_by_path); E = (G_i^-1 G_j)^-1 (P_i^-1 P_j).
RpeResult RelativePoseError(const Poses& gt, const Poses& est, const RpeOptions& options);
// The index pairs RelativePoseError uses (exposed for tests and plots).
std::vector<std::pair<int, int>> RpePairsByPath(const Poses& poses, double delta_m);

// ---- everything at once ----
struct EvalResult {
  int poses = 0;
  double gt_length_m = 0.0;
  KittiErrors kitti;
  AteResult ate_se3;
  AteResult ate_sim3;
  RpeResult rpe;
  RpeOptions rpe_options;
};
EvalResult Evaluate(const Poses& gt, const Poses& est, const RpeOptions& rpe = {});

double PathLength(const Poses& poses);
Json ToJson(const EvalResult& r);
std::string ToText(const EvalResult& r);

}  // namespace cogmap::eval
