#include "cogmap/vo/window_optimizer.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace cogmap::vo {
namespace {

// px; a rectified rig off by more than this is not a rectification error the window can fix.
constexpr double kMaxDisparityOffsetPx = 2.0;

Eigen::Isometry3d Exp6(const double* d) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w(d[3], d[4], d[5]);
  const double angle = w.norm();
  if (angle > 1e-12) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  T.translation() = Eigen::Vector3d(d[0], d[1], d[2]);
  return T;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

struct HostPatch {
  Eigen::Vector3d bearing;  ///< ((u-cx)/fx, (v-cy)/fy, 1), level 0
  double intensity[kPatternSize];
  double sqrt_weight[kPatternSize];
};

HostPatch MakePatch(const ImageLevel& img, const KeyframePoint& p, double c) {
  HostPatch h;
  h.bearing = {(p.u - img.camera.cx) / img.camera.fx, (p.v - img.camera.cy) / img.camera.fy, 1.0};
  for (int k = 0; k < kPatternSize; ++k) {
    const Eigen::Vector3f s = img.Interpolate(p.u + kPattern[k][0], p.v + kPattern[k][1]);
    h.intensity[k] = s[0];
    h.sqrt_weight[k] = std::sqrt(c * c / (c * c + s[1] * s[1] + s[2] * s[2]));
  }
  return h;
}

template <int Cols>
using PatternJacobian = Eigen::Matrix<double, kPatternSize, Cols>;

// Samples the pattern around (u, v) in `img`; fills residual rows and the photometric
// derivative dr/d(X) = sw * grad I * dpi/dX for the 3-D point X of the observing camera.
// `u_shift` px is added to the projected column (the right camera's disparity offset).
bool SamplePattern(const ImageLevel& img, const Eigen::Vector3d& X, const HostPatch& h,
                   double scale, double offset, double sqrt_lambda, double u_shift,
                   double* residuals, PatternJacobian<3>* dr_dX) {
  if (X.z() <= 1e-3) return false;
  const double iz = 1.0 / X.z();
  const double u = img.camera.fx * X.x() * iz + img.camera.cx + u_shift;
  const double v = img.camera.fy * X.y() * iz + img.camera.cy;
  if (!img.Inside(static_cast<float>(u), static_cast<float>(v), 3)) return false;
  Eigen::Matrix<double, 2, 3> dpi;
  dpi << img.camera.fx * iz, 0, -img.camera.fx * X.x() * iz * iz, 0, img.camera.fy * iz,
      -img.camera.fy * X.y() * iz * iz;
  for (int k = 0; k < kPatternSize; ++k) {
    const Eigen::Vector3f s = img.Interpolate(static_cast<float>(u + kPattern[k][0]),
                                              static_cast<float>(v + kPattern[k][1]));
    const double sw = sqrt_lambda * h.sqrt_weight[k];
    residuals[k] = sw * (s[0] - offset - scale * h.intensity[k]);
    if (dr_dX) dr_dX->row(k) = sw * (Eigen::Vector2d(s[1], s[2]).transpose() * dpi);
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// The residual model, shared by both solvers.

// Temporal residual of a host point observed in target keyframe t, with its derivatives by the
// host's and the target's pose perturbations (T_w_k exp(delta), translation first), their
// affine brightness (a, b) and the point's inverse depth.
struct TemporalJacobians {
  PatternJacobian<6> host, target;
  PatternJacobian<2> ab_host, ab_target;
  PatternJacobian<1> idepth;
};

// False (and no residual) when the point has no valid projection into the target.
bool TemporalResidual(const HostPatch& host, const Eigen::Isometry3d& T_t_h,
                      const ImageLevel& target, const double* ab_h, const double* ab_t, double id,
                      double* r, TemporalJacobians* J) {
  if (!(id > 1e-6)) return false;
  const Eigen::Vector3d X_h = host.bearing / id;
  const Eigen::Vector3d X_t = T_t_h * X_h;
  const double e = std::exp(ab_t[0] - ab_h[0]);
  // I_t - b_t = e (I_h - b_h)  <=>  I_t - (b_t - e b_h) - e I_h = 0.
  PatternJacobian<3> dr_dX;
  if (!SamplePattern(target, X_t, host, e, ab_t[1] - e * ab_h[1], 1.0, 0.0, r,
                     J ? &dr_dX : nullptr)) {
    return false;
  }
  if (!J) return true;
  const Eigen::Matrix3d R_th = T_t_h.linear();
  Eigen::Matrix<double, 3, 6> dX_h, dX_t;
  dX_h << R_th, -R_th * Skew(X_h);
  dX_t << -Eigen::Matrix3d::Identity(), Skew(X_t);
  J->host.noalias() = dr_dX * dX_h;
  J->target.noalias() = dr_dX * dX_t;
  J->idepth.noalias() = dr_dX * (R_th * (-host.bearing / (id * id)));
  for (int k = 0; k < kPatternSize; ++k) {
    const double sw = host.sqrt_weight[k];
    const double c = host.intensity[k] - ab_h[1];
    J->ab_host.row(k) << sw * e * c, sw * e;
    J->ab_target.row(k) << -sw * e * c, -sw;
  }
  return true;
}

// Static stereo residual: host left pattern against the host's right image, with derivatives
// by the right camera's affine w.r.t. the left (a_lr, b_lr), its disparity offset (px, the
// right pixel is at the projection + offset) and the inverse depth.
struct StereoJacobians {
  PatternJacobian<2> ab_lr;
  PatternJacobian<1> offset, idepth;
};

bool StereoResidual(const HostPatch& host, double baseline, double sqrt_lambda,
                    const ImageLevel& right, const double* ab_lr, double du, double id, double* r,
                    StereoJacobians* J) {
  if (!(id > 1e-6)) return false;
  const Eigen::Vector3d X_r = host.bearing / id - Eigen::Vector3d(baseline, 0, 0);
  const double e = std::exp(ab_lr[0]);
  PatternJacobian<3> dr_dX;
  if (!SamplePattern(right, X_r, host, e, ab_lr[1], sqrt_lambda, du, r, J ? &dr_dX : nullptr))
    return false;
  if (!J) return true;
  // dr/du = sw * dI/du; dr_dX's first column is sw * dI/du * fx / z.
  J->offset = dr_dX.col(0) * (X_r.z() / right.camera.fx);
  J->idepth.noalias() = dr_dX * (-host.bearing / (id * id));
  for (int k = 0; k < kPatternSize; ++k) {
    const double sw = sqrt_lambda * host.sqrt_weight[k];
    J->ab_lr.row(k) << -sw * e * host.intensity[k], -sw;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// The problem: which points enter, where they are seen, and the state the solvers move.

struct WindowPoint {
  int host;
  int index;  ///< in the host's points
  HostPatch patch;
  double idepth;
  int first_observation;  ///< its targets: observations[first_observation, next point's)
};

struct WindowProblem {
  std::vector<WindowPoint> points;
  std::vector<int> targets;  ///< target keyframe of every temporal residual, grouped by point
  double temporal_huber = 0;
  double stereo_huber = 0;
  double sqrt_lambda = 1;
  int ObservationEnd(std::size_t p) const {
    return p + 1 < points.size() ? points[p + 1].first_observation
                                 : static_cast<int>(targets.size());
  }
};

bool ProjectsInto(const Keyframe& target, const Eigen::Isometry3d& T_t_h,
                  const Eigen::Vector3d& X_h) {
  const Eigen::Vector3d X = T_t_h * X_h;
  if (X.z() <= 0.1) return false;
  const ImageLevel& img = target.left[0];
  const double u = img.camera.fx * X.x() / X.z() + img.camera.cx;
  const double v = img.camera.fy * X.y() / X.z() + img.camera.cy;
  return img.Inside(static_cast<float>(u), static_cast<float>(v), 4);
}

// Points evenly spread over each host's points (stored in raster order) that have a stereo
// depth (far points have none to refine: their stereo residual would pin a guess) and project
// into at least one other keyframe.
WindowProblem BuildProblem(const std::deque<std::shared_ptr<Keyframe>>& window,
                           const WindowOptions& options) {
  WindowProblem problem;
  problem.temporal_huber = options.huber * std::sqrt(static_cast<double>(kPatternSize));
  problem.sqrt_lambda = std::sqrt(options.stereo_weight);
  problem.stereo_huber = problem.temporal_huber * problem.sqrt_lambda;
  const int n = static_cast<int>(window.size());
  for (int h = 0; h < n; ++h) {
    const Keyframe& host = *window[h];
    const int count = static_cast<int>(host.points.size());
    const int wanted = std::min(count, options.points_per_keyframe);
    for (int j = 0; j < wanted; ++j) {
      const int i = static_cast<int>((static_cast<long>(j) * count) / wanted);
      const KeyframePoint& p = host.points[i];
      if (!(p.idepth > 0 && p.idepth_stereo > 0)) continue;
      WindowPoint wp{h, i, MakePatch(host.left[0], p, options.gradient_c), p.idepth,
                     static_cast<int>(problem.targets.size())};
      const Eigen::Vector3d X_h = wp.patch.bearing / wp.idepth;
      for (int t = 0; t < n; ++t) {
        if (t != h && ProjectsInto(*window[t], window[t]->T_w_c.inverse() * host.T_w_c, X_h))
          problem.targets.push_back(t);
      }
      if (static_cast<int>(problem.targets.size()) > wp.first_observation)
        problem.points.push_back(wp);
    }
  }
  return problem;
}

// What the solvers move. Poses and affine brightness of every keyframe (the oldest `fixed`
// stay), the right camera's affine and disparity offset, the points' inverse depths.
struct WindowState {
  std::vector<Eigen::Isometry3d> T_w_c;
  std::vector<std::array<double, 2>> ab;
  std::array<double, 2> ab_lr{0, 0};
  double disparity_offset = 0;
  std::vector<double> idepth;
};

// T_t_h of every keyframe pair, at index t * n + h: the residuals of thousands of points share
// these n^2 poses, so both solvers compute them once per evaluation point.
void PairwiseRelativePoses(const std::vector<Eigen::Isometry3d>& T_w_c,
                           std::vector<Eigen::Isometry3d>* T_t_h) {
  const std::size_t n = T_w_c.size();
  T_t_h->resize(n * n);
  for (std::size_t t = 0; t < n; ++t) {
    const Eigen::Isometry3d T_t_w = T_w_c[t].inverse();
    for (std::size_t h = 0; h < n; ++h) (*T_t_h)[t * n + h] = T_t_w * T_w_c[h];
  }
}

struct SolveResult {
  WindowState state;
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  bool usable = false;
};

int FixedKeyframes(const WindowOptions& options, int n) {
  return std::min(n, std::max(1, options.fixed));
}

double Huber(double squared_norm, double delta) {
  return squared_norm <= delta * delta ? squared_norm
                                       : 2 * delta * std::sqrt(squared_norm) - delta * delta;
}

// ---------------------------------------------------------------------------------------------
// Ceres: the baseline. Pose parameters are perturbations of the start poses.

// The relative poses T_t_h = (T0_w_t exp(delta_t))^-1 T0_w_h exp(delta_h) of every keyframe
// pair at Ceres' current evaluation point, computed once per evaluation instead of once per
// residual block (thousands of blocks share the n^2 pairs).
class RelativePoses : public ceres::EvaluationCallback {
 public:
  RelativePoses(const std::vector<Eigen::Isometry3d>& T0, const std::vector<double*>& deltas)
      : T0_(T0), deltas_(deltas) {
    PrepareForEvaluation(false, true);
  }
  void PrepareForEvaluation(bool /*evaluate_jacobians*/, bool new_evaluation_point) override {
    if (!new_evaluation_point) return;
    std::vector<Eigen::Isometry3d> T_w_c(T0_.size());
    for (std::size_t k = 0; k < T0_.size(); ++k) T_w_c[k] = T0_[k] * Exp6(deltas_[k]);
    PairwiseRelativePoses(T_w_c, &T_t_h_);
  }
  const Eigen::Isometry3d* Pair(int t, int h) const { return &T_t_h_[t * T0_.size() + h]; }

 private:
  const std::vector<Eigen::Isometry3d>& T0_;
  const std::vector<double*>& deltas_;
  std::vector<Eigen::Isometry3d> T_t_h_;
};

template <int Cols>
void PutJacobian(const PatternJacobian<Cols>& J, double* out) {
  constexpr int kLayout = Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor;
  using Layout = Eigen::Matrix<double, kPatternSize, Cols, kLayout>;
  if (out) Eigen::Map<Layout>{out} = J;
}

void ZeroOut(double* residuals, double** jacobians, const std::vector<int>& sizes) {
  for (int k = 0; k < kPatternSize; ++k) residuals[k] = 0;
  if (!jacobians) return;
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    if (jacobians[b]) std::fill(jacobians[b], jacobians[b] + kPatternSize * sizes[b], 0.0);
  }
}

// Parameters: host pose perturbation (6), target pose perturbation (6), host (a, b),
// target (a, b), inverse depth.
class TemporalCost : public ceres::SizedCostFunction<kPatternSize, 6, 6, 2, 2, 1> {
 public:
  TemporalCost(const HostPatch* host, const Eigen::Isometry3d* T_t_h, const ImageLevel* target)
      : host_(host), T_t_h_(T_t_h), target_(target) {}

  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    TemporalJacobians J;
    if (!TemporalResidual(*host_, *T_t_h_, *target_, p[2], p[3], p[4][0], residuals,
                          jacobians ? &J : nullptr)) {
      ZeroOut(residuals, jacobians, {6, 6, 2, 2, 1});
      return true;
    }
    if (!jacobians) return true;
    PutJacobian(J.host, jacobians[0]);
    PutJacobian(J.target, jacobians[1]);
    PutJacobian(J.ab_host, jacobians[2]);
    PutJacobian(J.ab_target, jacobians[3]);
    PutJacobian(J.idepth, jacobians[4]);
    return true;
  }

 private:
  const HostPatch* host_;
  const Eigen::Isometry3d* T_t_h_;
  const ImageLevel* target_;
};

// Parameters: (a_lr, b_lr), disparity offset, inverse depth.
class StereoCost : public ceres::SizedCostFunction<kPatternSize, 2, 1, 1> {
 public:
  StereoCost(const HostPatch* host, double baseline, double sqrt_lambda, const ImageLevel* right)
      : host_(host), baseline_(baseline), sqrt_lambda_(sqrt_lambda), right_(right) {}

  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    StereoJacobians J;
    if (!StereoResidual(*host_, baseline_, sqrt_lambda_, *right_, p[0], p[1][0], p[2][0], residuals,
                        jacobians ? &J : nullptr)) {
      ZeroOut(residuals, jacobians, {2, 1, 1});
      return true;
    }
    if (!jacobians) return true;
    PutJacobian(J.ab_lr, jacobians[0]);
    PutJacobian(J.offset, jacobians[1]);
    PutJacobian(J.idepth, jacobians[2]);
    return true;
  }

 private:
  const HostPatch* host_;
  double baseline_, sqrt_lambda_;
  const ImageLevel* right_;
};

SolveResult SolveWithCeres(const std::deque<std::shared_ptr<Keyframe>>& window,
                           const WindowProblem& wp, const WindowOptions& options, double baseline,
                           const WindowState& start) {
  const int n = static_cast<int>(window.size());
  // All keyframe parameters in one array, in window order: Ceres orders blocks of a group by
  // address, so one allocation keeps the elimination order (and the result) deterministic.
  std::vector<double> params(8 * n + 3, 0.0);
  std::vector<double*> deltas(n), ab(n);
  for (int k = 0; k < n; ++k) {
    deltas[k] = &params[8 * k];
    ab[k] = &params[8 * k + 6];
    ab[k][0] = start.ab[k][0];
    ab[k][1] = start.ab[k][1];
  }
  double* ab_lr = &params[8 * n];
  ab_lr[0] = start.ab_lr[0];
  ab_lr[1] = start.ab_lr[1];
  double* disparity_offset = &params[8 * n + 2];
  *disparity_offset = start.disparity_offset;
  std::vector<double> idepth = start.idepth;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  RelativePoses relative_poses(start.T_w_c, deltas);
  problem_options.evaluation_callback = &relative_poses;
  ceres::Problem problem(problem_options);
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (std::size_t p = 0; p < wp.points.size(); ++p) {
    const WindowPoint& pt = wp.points[p];
    for (int o = pt.first_observation; o < wp.ObservationEnd(p); ++o) {
      const int t = wp.targets[o];
      problem.AddResidualBlock(
          new TemporalCost(&pt.patch, relative_poses.Pair(t, pt.host), &window[t]->left[0]),
          new ceres::HuberLoss(wp.temporal_huber), deltas[pt.host], deltas[t], ab[pt.host], ab[t],
          &idepth[p]);
    }
    problem.AddResidualBlock(
        new StereoCost(&pt.patch, baseline, wp.sqrt_lambda, &window[pt.host]->right),
        new ceres::HuberLoss(wp.stereo_huber), ab_lr, disparity_offset, &idepth[p]);
    ordering->AddElementToGroup(&idepth[p], 0);
  }
  if (options.estimate_disparity_offset) {
    problem.SetParameterLowerBound(disparity_offset, 0, -kMaxDisparityOffsetPx);
    problem.SetParameterUpperBound(disparity_offset, 0, kMaxDisparityOffsetPx);
  } else {
    problem.SetParameterBlockConstant(disparity_offset);
  }
  for (int k = 0; k < FixedKeyframes(options, n); ++k) {
    if (problem.HasParameterBlock(deltas[k])) problem.SetParameterBlockConstant(deltas[k]);
    if (problem.HasParameterBlock(ab[k])) problem.SetParameterBlockConstant(ab[k]);
  }
  for (int k = 0; k < n; ++k) {
    if (problem.HasParameterBlock(deltas[k])) ordering->AddElementToGroup(deltas[k], 1);
    if (problem.HasParameterBlock(ab[k])) ordering->AddElementToGroup(ab[k], 1);
  }
  ordering->AddElementToGroup(ab_lr, 1);
  ordering->AddElementToGroup(disparity_offset, 1);
  ceres::Solver::Options so;
  if (options.linear_solver == LinearSolver::kSparseNormalCholesky) {
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    delete ordering;
  } else {
    so.linear_solver_type = options.linear_solver == LinearSolver::kSparseSchur
                                ? ceres::SPARSE_SCHUR
                                : ceres::DENSE_SCHUR;
    so.linear_solver_ordering.reset(ordering);
  }
  so.max_num_iterations = options.iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (std::getenv("COGMAP_VO_CERES_REPORT"))
    std::fprintf(stderr, "%s\n", summary.FullReport().c_str());
  SolveResult result;
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.iterations = static_cast<int>(summary.iterations.size());
  result.usable = summary.IsSolutionUsable();
  result.state = start;
  for (int k = 0; k < n; ++k) {
    result.state.T_w_c[k] = start.T_w_c[k] * Exp6(deltas[k]);
    result.state.ab[k] = {ab[k][0], ab[k][1]};
  }
  result.state.ab_lr = {ab_lr[0], ab_lr[1]};
  result.state.disparity_offset = *disparity_offset;
  result.state.idepth = idepth;
  return result;
}

// ---------------------------------------------------------------------------------------------
// Native: Levenberg-Marquardt with Ceres' trust-region schedule, iteratively reweighted Huber
// (DSO's), the inverse depths eliminated by the Schur complement (each point's block is 1x1),
// the reduced system (8 per free keyframe + the right camera's 2 or 3) solved densely. Poses
// are relinearised at every accepted step (T <- T exp(delta)), so the Jacobians are exact.

class NativeSolver {
 public:
  NativeSolver(const std::deque<std::shared_ptr<Keyframe>>& window, const WindowProblem& wp,
               const WindowOptions& options, double baseline)
      : window_(window),
        wp_(wp),
        options_(options),
        baseline_(baseline),
        n_(static_cast<int>(window.size())),
        fixed_(FixedKeyframes(options, n_)),
        lr_(8 * (n_ - fixed_)),
        offset_(options.estimate_disparity_offset ? lr_ + 2 : -1),
        dim_(lr_ + (offset_ >= 0 ? 3 : 2)) {}

  SolveResult Solve(const WindowState& start) {
    SolveResult result;
    result.state = start;
    Linearize(result.state);
    result.initial_cost = result.final_cost = cost_;
    result.iterations = 1;
    double radius = 1e4, v = 2;  // Ceres' defaults
    for (int it = 0; it < options_.iterations; ++it) {
      ++result.iterations;
      Eigen::VectorXd dx_f, dx_p;
      const double predicted = SolveDamped(1.0 / radius, &dx_f, &dx_p);
      if (!(predicted > 0) || !dx_f.allFinite() || !dx_p.allFinite()) {
        radius /= v;
        v *= 2;
        continue;
      }
      WindowState candidate = Apply(result.state, dx_f, dx_p);
      const double new_cost = Cost(candidate);
      const double rho = (result.final_cost - new_cost) / predicted;
      if (!(rho > 1e-3)) {
        radius /= v;
        v *= 2;
        continue;
      }
      const double decrease = result.final_cost - new_cost;
      result.state = std::move(candidate);
      result.final_cost = new_cost;
      radius /= std::max(1.0 / 3.0, 1.0 - std::pow(2 * rho - 1, 3));
      v = 2;
      if (decrease <= 1e-6 * new_cost) break;  // Ceres' function tolerance
      if (it + 1 < options_.iterations) Linearize(result.state);
    }
    result.usable = std::isfinite(result.final_cost);
    return result;
  }

 private:
  // Column of keyframe k's parameter block (6 pose + 2 affine), -1 when held fixed.
  int Block(int k) const { return k < fixed_ ? -1 : 8 * (k - fixed_); }

  // Calls on_temporal(p, t, r, J) and on_stereo(p, r, Js) for every valid residual block at
  // `s`, point by point; the Jacobians are filled only when `jacobians`. Cost and Linearize
  // share it, so the cost the steps are judged by is the one they were built from.
  template <typename OnTemporal, typename OnStereo>
  void ForEachResidual(const WindowState& s, bool jacobians, OnTemporal on_temporal,
                       OnStereo on_stereo) const {
    std::vector<Eigen::Isometry3d> T_t_h;
    PairwiseRelativePoses(s.T_w_c, &T_t_h);
    double r[kPatternSize];
    TemporalJacobians J;
    StereoJacobians Js;
    for (std::size_t p = 0; p < wp_.points.size(); ++p) {
      const WindowPoint& pt = wp_.points[p];
      for (int o = pt.first_observation; o < wp_.ObservationEnd(p); ++o) {
        const int t = wp_.targets[o];
        if (TemporalResidual(pt.patch, T_t_h[t * n_ + pt.host], window_[t]->left[0],
                             s.ab[pt.host].data(), s.ab[t].data(), s.idepth[p], r,
                             jacobians ? &J : nullptr))
          on_temporal(p, t, r, J);
      }
      if (StereoResidual(pt.patch, baseline_, wp_.sqrt_lambda, window_[pt.host]->right,
                         s.ab_lr.data(), s.disparity_offset, s.idepth[p], r,
                         jacobians ? &Js : nullptr))
        on_stereo(p, r, Js);
    }
  }

  double Cost(const WindowState& s) const {
    double cost = 0;
    ForEachResidual(
        s, false,
        [&](std::size_t, int, const double* r, const TemporalJacobians&) {
          cost += Huber(SquaredNorm(r), wp_.temporal_huber);
        },
        [&](std::size_t, const double* r, const StereoJacobians&) {
          cost += Huber(SquaredNorm(r), wp_.stereo_huber);
        });
    return 0.5 * cost;
  }

  static double SquaredNorm(const double* r) {
    return Eigen::Map<const Eigen::Matrix<double, kPatternSize, 1>>(r).squaredNorm();
  }

  // Adds one residual block: w J^T J and w J^T r over the frame columns `cols` (-1: fixed),
  // the coupling to the point's inverse depth, and the point's own terms.
  template <int Cols>
  void Accumulate(const Eigen::Matrix<double, kPatternSize, Cols>& J_f,
                  const std::array<int, Cols>& cols, const PatternJacobian<1>& J_d, const double* r,
                  double delta, std::size_t p) {
    const Eigen::Map<const Eigen::Matrix<double, kPatternSize, 1>> res(r);
    const double s = res.squaredNorm();
    cost_ += Huber(s, delta);
    const double w = s <= delta * delta ? 1.0 : delta / std::sqrt(s);
    const Eigen::Matrix<double, Cols, Cols> hessian = w * (J_f.transpose() * J_f);
    const Eigen::Matrix<double, Cols, 1> gradient = w * (J_f.transpose() * res);
    const Eigen::Matrix<double, Cols, 1> coupling = w * (J_f.transpose() * J_d);
    for (int i = 0; i < Cols; ++i) {
      if (cols[i] < 0) continue;
      for (int j = 0; j < Cols; ++j) {
        if (cols[j] >= 0) H_ff_(cols[i], cols[j]) += hessian(i, j);
      }
      b_f_[cols[i]] += gradient[i];
      H_fp_(cols[i], p) += coupling[i];
    }
    H_pp_[p] += w * J_d.squaredNorm();
    b_p_[p] += w * J_d.dot(res);
  }

  void Linearize(const WindowState& s) {
    const std::size_t points = wp_.points.size();
    H_ff_.setZero(dim_, dim_);
    b_f_.setZero(dim_);
    H_fp_.setZero(dim_, points);
    H_pp_.setZero(points);
    b_p_.setZero(points);
    cost_ = 0;
    ForEachResidual(
        s, true,
        [&](std::size_t p, int t, const double* r, const TemporalJacobians& J) {
          Eigen::Matrix<double, kPatternSize, 16> J_f;
          J_f << J.host, J.ab_host, J.target, J.ab_target;
          std::array<int, 16> cols;
          const int h0 = Block(wp_.points[p].host), t0 = Block(t);
          for (int i = 0; i < 8; ++i) {
            cols[i] = h0 < 0 ? -1 : h0 + i;
            cols[8 + i] = t0 < 0 ? -1 : t0 + i;
          }
          Accumulate<16>(J_f, cols, J.idepth, r, wp_.temporal_huber, p);
        },
        [&](std::size_t p, const double* r, const StereoJacobians& Js) {
          Eigen::Matrix<double, kPatternSize, 3> J_f;
          J_f << Js.ab_lr, Js.offset;
          Accumulate<3>(J_f, {lr_, lr_ + 1, offset_}, Js.idepth, r, wp_.stereo_huber, p);
        });
    cost_ *= 0.5;
  }

  // Solves (H + mu diag(H)) dx = -b with the points eliminated; returns the decrease the
  // undamped quadratic model predicts.
  double SolveDamped(double mu, Eigen::VectorXd* dx_f, Eigen::VectorXd* dx_p) const {
    auto damped = [mu](double d) { return d + mu * std::clamp(d, 1e-6, 1e32); };
    Eigen::MatrixXd S = H_ff_;
    for (int i = 0; i < dim_; ++i) S(i, i) = damped(H_ff_(i, i));
    Eigen::VectorXd inv_pp(H_pp_.size());
    for (Eigen::Index p = 0; p < H_pp_.size(); ++p) inv_pp[p] = 1.0 / damped(H_pp_[p]);
    const Eigen::MatrixXd H_fp_scaled = H_fp_ * inv_pp.asDiagonal();
    S.noalias() -= H_fp_scaled * H_fp_.transpose();
    const Eigen::VectorXd rhs = b_f_ - H_fp_scaled * b_p_;
    *dx_f = -S.ldlt().solve(rhs);
    *dx_p = -(inv_pp.array() * (b_p_ + H_fp_.transpose() * *dx_f).array()).matrix();
    const double gradient_step = b_f_.dot(*dx_f) + b_p_.dot(*dx_p);
    const double curvature = dx_f->dot(H_ff_ * *dx_f) + 2 * dx_f->dot(H_fp_ * *dx_p) +
                             (H_pp_.array() * dx_p->array().square()).sum();
    return -(gradient_step + 0.5 * curvature);
  }

  WindowState Apply(const WindowState& s, const Eigen::VectorXd& dx_f,
                    const Eigen::VectorXd& dx_p) const {
    WindowState next = s;
    for (int k = fixed_; k < n_; ++k) {
      const int b = Block(k);
      next.T_w_c[k] = s.T_w_c[k] * Exp6(dx_f.data() + b);
      next.ab[k][0] += dx_f[b + 6];
      next.ab[k][1] += dx_f[b + 7];
    }
    next.ab_lr[0] += dx_f[lr_];
    next.ab_lr[1] += dx_f[lr_ + 1];
    if (offset_ >= 0) {
      next.disparity_offset = std::clamp(next.disparity_offset + dx_f[offset_],
                                         -kMaxDisparityOffsetPx, kMaxDisparityOffsetPx);
    }
    for (std::size_t p = 0; p < next.idepth.size(); ++p) next.idepth[p] += dx_p[p];
    return next;
  }

  const std::deque<std::shared_ptr<Keyframe>>& window_;
  const WindowProblem& wp_;
  const WindowOptions& options_;
  const double baseline_;
  const int n_, fixed_, lr_, offset_, dim_;
  Eigen::MatrixXd H_ff_, H_fp_;
  Eigen::VectorXd b_f_, H_pp_, b_p_;
  double cost_ = 0;
};

}  // namespace

WindowStats WindowOptimizer::Optimize(std::deque<std::shared_ptr<Keyframe>>* window_ptr) {
  WindowStats stats;
  auto& window = *window_ptr;
  const int n = static_cast<int>(window.size());
  if (!options_.enabled || n < 2) return stats;
  const WindowProblem problem = BuildProblem(window, options_);
  stats.points = stats.stereo_residuals = static_cast<int>(problem.points.size());
  stats.temporal_residuals = static_cast<int>(problem.targets.size());
  if (stats.temporal_residuals == 0) return stats;
  WindowState start;
  for (const auto& kf : window) {
    start.T_w_c.push_back(kf->T_w_c);
    start.ab.push_back({kf->a, kf->b});
  }
  start.ab_lr = {ab_lr_[0], ab_lr_[1]};
  start.disparity_offset = disparity_offset_;
  for (const WindowPoint& p : problem.points) start.idepth.push_back(p.idepth);
  const auto t0 = std::chrono::steady_clock::now();
  const SolveResult result = options_.solver == WindowSolver::kCeres
                                 ? SolveWithCeres(window, problem, options_, baseline_, start)
                                 : NativeSolver(window, problem, options_, baseline_).Solve(start);
  stats.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  stats.iterations = result.iterations;
  stats.initial_cost = result.initial_cost;
  stats.final_cost = result.final_cost;
  if (!result.usable) return stats;
  for (int k = 0; k < n; ++k) {
    Eigen::Isometry3d T = result.state.T_w_c[k];
    T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
    window[k]->T_w_c = T;
    window[k]->a = result.state.ab[k][0];
    window[k]->b = result.state.ab[k][1];
  }
  ab_lr_[0] = result.state.ab_lr[0];
  ab_lr_[1] = result.state.ab_lr[1];
  if (options_.estimate_disparity_offset) {
    // One window's estimate scatters by ~0.07 px (synthetic 00); the rig's offset is a constant.
    ++offset_windows_;
    disparity_offset_ += (result.state.disparity_offset - disparity_offset_) / offset_windows_;
  }
  for (std::size_t i = 0; i < problem.points.size(); ++i) {
    const WindowPoint& wp = problem.points[i];
    KeyframePoint& p = window[wp.host]->points[wp.index];
    const double idepth = result.state.idepth[i];
    const double change = std::abs(idepth - p.idepth) / p.idepth;
    if (idepth > 0 && change < options_.max_idepth_change) p.idepth = static_cast<float>(idepth);
  }
  return stats;
}

}  // namespace cogmap::vo
