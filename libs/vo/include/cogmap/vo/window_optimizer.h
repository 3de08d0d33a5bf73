#pragma once
// Windowed joint optimisation (Stereo DSO's back end, the paper's joint energy): keyframe poses,
// per-keyframe affine brightness (a, b) and the inverse depths of the keyframes' points, with
// temporal photometric residuals (host keyframe -> every other keyframe in the window) and
// static-stereo residuals (host left -> host right, weight lambda), solved by Levenberg-Marquardt
// with the inverse depths eliminated by a Schur complement: natively (the default) or with Ceres
// (the baseline it replaced, kept for comparison; bench_vo runs both).
//
// Old keyframes leave the window by "fix and drop" instead of marginalisation: the oldest
// `fixed` keyframes are held constant (they fix the gauge and carry the information of
// the dropped past as a hard anchor), and when the window is full the oldest keyframe and the
// points it hosts are dropped. Evidence for the choice is in config/vo.yaml.
#include <cogmap/vo/tracker.h>

#include <deque>
#include <memory>
#include <string>

namespace cogmap::vo {

// config: native | ceres
enum class WindowSolver { kNative, kCeres };
// config: dense_schur | sparse_schur | sparse_normal_cholesky (Ceres only)
enum class LinearSolver { kDenseSchur, kSparseSchur, kSparseNormalCholesky };

struct WindowOptions {
  bool enabled = true;            ///< run the joint optimisation at every new keyframe
  int size = 6;                   ///< keyframes in the active window
  int fixed = 1;                  ///< oldest keyframes held constant in the optimisation
  int points_per_keyframe = 100;  ///< points per host keyframe entering the optimisation
  int iterations = 4;             ///< Levenberg-Marquardt iterations per new keyframe
  double stereo_weight = 1.0;     ///< lambda: static stereo vs temporal residuals
  double huber = 9.0;             ///< grey levels per pixel (applied to each 8-pixel pattern)
  double gradient_c = 50.0;       ///< c of the weight c^2 / (c^2 + |grad I|^2)
  WindowSolver solver = WindowSolver::kNative;             ///< who runs Levenberg-Marquardt
  LinearSolver linear_solver = LinearSolver::kDenseSchur;  ///< Ceres' linear solver
  double max_idepth_change = 0.5;  ///< relative; larger changes are taken as outliers and undone
  /// Estimate a horizontal pixel offset of the right camera (a rectification error: a constant
  /// disparity bias) in every window's stereo residuals; the mean of the windows' estimates
  /// starts the next window and corrects new keyframes' static stereo depths.
  bool estimate_disparity_offset = false;
  /// Run a new keyframe's optimisation at the start of the next frame instead of in the
  /// keyframe's own frame (which already carries stereo matching): the two heavy parts of a
  /// keyframe land on different frames. Deterministic; the keyframe frame reports its tracked
  /// pose and the next frame carries the window's correction.
  bool defer = false;
};

struct WindowStats {
  int temporal_residuals = 0;
  int stereo_residuals = 0;
  int points = 0;
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  double solve_ms = 0;  ///< wall time of the solve (without building the problem)
};

class WindowOptimizer {
 public:
  // disparity_offset: the rig's known one (px, StereoOptions::disparity_offset), the start of
  // the estimate if it is estimated.
  WindowOptimizer(const WindowOptions& options, double baseline, double disparity_offset)
      : options_(options), baseline_(baseline), disparity_offset_(disparity_offset) {}
  // Optimises the window in place (poses, a, b, idepths of the sampled points).
  WindowStats Optimize(std::deque<std::shared_ptr<Keyframe>>* window);
  double right_a() const { return ab_lr_[0]; }
  double right_b() const { return ab_lr_[1]; }
  /// px to add to a measured disparity (u_left - u_right): the known or estimated offset.
  double disparity_offset() const { return disparity_offset_; }

 private:
  WindowOptions options_;
  double baseline_ = 0;          ///< m
  double ab_lr_[2] = {0, 0};     ///< affine of the right camera w.r.t. the left, shared over time
  double disparity_offset_ = 0;  ///< px: a right pixel is at its projection + this
  int offset_windows_ = 0;       ///< windows that estimated the offset so far (its mean)
};

}  // namespace cogmap::vo
