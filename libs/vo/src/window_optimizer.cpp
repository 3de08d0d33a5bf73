#include "cogmap/vo/window_optimizer.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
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

// Samples the pattern around (u, v) in `img`; fills residual rows and the photometric
// derivative dr/d(X) = sw * grad I * dpi/dX for the 3-D point X of the observing camera.
// `u_shift` px is added to the projected column (the right camera's disparity offset).
bool SamplePattern(const ImageLevel& img, const Eigen::Vector3d& X, const HostPatch& h,
                   double scale, double offset, double sqrt_lambda, double u_shift,
                   double* residuals, Eigen::Matrix<double, kPatternSize, 3>* dr_dX) {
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

void ZeroOut(double* residuals, double** jacobians, const std::vector<int>& sizes) {
  for (int k = 0; k < kPatternSize; ++k) residuals[k] = 0;
  if (!jacobians) return;
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    if (jacobians[b]) std::fill(jacobians[b], jacobians[b] + kPatternSize * sizes[b], 0.0);
  }
}

// The relative poses T_t_h = (T0_w_t exp(delta_t))^-1 T0_w_h exp(delta_h) of every keyframe
// pair at Ceres' current evaluation point, computed once per evaluation instead of once per
// residual block (thousands of blocks share the n^2 pairs).
class RelativePoses : public ceres::EvaluationCallback {
 public:
  RelativePoses(const std::vector<Eigen::Isometry3d>& T0, const std::vector<double*>& deltas)
      : T0_(T0), deltas_(deltas), T_t_h_(T0.size() * T0.size()) {
    PrepareForEvaluation(false, true);
  }
  void PrepareForEvaluation(bool /*evaluate_jacobians*/, bool new_evaluation_point) override {
    if (!new_evaluation_point) return;
    const std::size_t n = T0_.size();
    std::vector<Eigen::Isometry3d> T_w(n);
    for (std::size_t k = 0; k < n; ++k) T_w[k] = T0_[k] * Exp6(deltas_[k]);
    for (std::size_t t = 0; t < n; ++t) {
      const Eigen::Isometry3d T_t_w = T_w[t].inverse();
      for (std::size_t h = 0; h < n; ++h) T_t_h_[t * n + h] = T_t_w * T_w[h];
    }
  }
  const Eigen::Isometry3d* Pair(int t, int h) const { return &T_t_h_[t * T0_.size() + h]; }

 private:
  const std::vector<Eigen::Isometry3d>& T0_;
  const std::vector<double*>& deltas_;
  std::vector<Eigen::Isometry3d> T_t_h_;
};

// Temporal residual of a host point observed in target keyframe t. Parameters: host pose
// perturbation (6), target pose perturbation (6), host (a, b), target (a, b), inverse depth.
// Poses: T_w_k = T0_w_k * exp(delta_k), translation first; T_t_h at the current deltas comes
// from RelativePoses.
class TemporalCost : public ceres::SizedCostFunction<kPatternSize, 6, 6, 2, 2, 1> {
 public:
  TemporalCost(const HostPatch& host, const Eigen::Isometry3d* T_t_h, const ImageLevel* target)
      : host_(host), T_t_h_(T_t_h), target_(target) {}

  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    const Eigen::Isometry3d& T_t_h = *T_t_h_;
    const double a_h = p[2][0], b_h = p[2][1], a_t = p[3][0], b_t = p[3][1];
    const double id = p[4][0];
    if (!(id > 1e-6)) {
      ZeroOut(residuals, jacobians, {6, 6, 2, 2, 1});
      return true;
    }
    const Eigen::Vector3d X_h = host_.bearing / id;
    const Eigen::Vector3d X_t = T_t_h * X_h;
    const double e = std::exp(a_t - a_h);
    // I_t - b_t = e (I_h - b_h)  <=>  I_t - (b_t - e b_h) - e I_h = 0.
    Eigen::Matrix<double, kPatternSize, 3> dr_dX;
    if (!SamplePattern(*target_, X_t, host_, e, b_t - e * b_h, 1.0, 0.0, residuals,
                       jacobians ? &dr_dX : nullptr)) {
      ZeroOut(residuals, jacobians, {6, 6, 2, 2, 1});
      return true;
    }
    if (!jacobians) return true;
    const Eigen::Matrix3d R_th = T_t_h.linear();
    if (jacobians[0]) {
      Eigen::Matrix<double, 3, 6> dX;
      dX << R_th, -R_th * Skew(X_h);
      Eigen::Map<Eigen::Matrix<double, kPatternSize, 6, Eigen::RowMajor>> J(jacobians[0]);
      J = dr_dX * dX;
    }
    if (jacobians[1]) {
      Eigen::Matrix<double, 3, 6> dX;
      dX << -Eigen::Matrix3d::Identity(), Skew(X_t);
      Eigen::Map<Eigen::Matrix<double, kPatternSize, 6, Eigen::RowMajor>> J(jacobians[1]);
      J = dr_dX * dX;
    }
    for (int k = 0; k < kPatternSize; ++k) {
      const double sw = host_.sqrt_weight[k];
      const double c = host_.intensity[k] - b_h;
      if (jacobians[2]) {
        jacobians[2][2 * k] = sw * e * c;
        jacobians[2][2 * k + 1] = sw * e;
      }
      if (jacobians[3]) {
        jacobians[3][2 * k] = -sw * e * c;
        jacobians[3][2 * k + 1] = -sw;
      }
      if (jacobians[4]) jacobians[4][k] = dr_dX.row(k).dot(R_th * (-host_.bearing / (id * id)));
    }
    return true;
  }

 private:
  HostPatch host_;
  const Eigen::Isometry3d* T_t_h_;
  const ImageLevel* target_;
};

// Static stereo residual: host left pattern against the host's right image. Parameters: the
// right camera's affine w.r.t. the left (a_lr, b_lr), its disparity offset (px, the right
// pixel is at the projection + offset) and the inverse depth.
class StereoCost : public ceres::SizedCostFunction<kPatternSize, 2, 1, 1> {
 public:
  StereoCost(const HostPatch& host, double baseline, double sqrt_lambda, const ImageLevel* right)
      : host_(host), baseline_(baseline), sqrt_lambda_(sqrt_lambda), right_(right) {}

  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    const double a = p[0][0], b = p[0][1], du = p[1][0], id = p[2][0];
    if (!(id > 1e-6)) {
      ZeroOut(residuals, jacobians, {2, 1, 1});
      return true;
    }
    const Eigen::Vector3d X_r = host_.bearing / id - Eigen::Vector3d(baseline_, 0, 0);
    const double e = std::exp(a);
    Eigen::Matrix<double, kPatternSize, 3> dr_dX;
    if (!SamplePattern(*right_, X_r, host_, e, b, sqrt_lambda_, du, residuals,
                       jacobians ? &dr_dX : nullptr)) {
      ZeroOut(residuals, jacobians, {2, 1, 1});
      return true;
    }
    if (!jacobians) return true;
    // dr/du = sw * dI/du; dr_dX's first column is sw * dI/du * fx / z.
    const double du_per_dx = X_r.z() / right_->camera.fx;
    for (int k = 0; k < kPatternSize; ++k) {
      const double sw = sqrt_lambda_ * host_.sqrt_weight[k];
      if (jacobians[0]) {
        jacobians[0][2 * k] = -sw * e * host_.intensity[k];
        jacobians[0][2 * k + 1] = -sw;
      }
      if (jacobians[1]) jacobians[1][k] = dr_dX(k, 0) * du_per_dx;
      if (jacobians[2]) jacobians[2][k] = dr_dX.row(k).dot(-host_.bearing / (id * id));
    }
    return true;
  }

 private:
  HostPatch host_;
  double baseline_, sqrt_lambda_;
  const ImageLevel* right_;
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

}  // namespace

WindowStats WindowOptimizer::Optimize(std::deque<std::shared_ptr<Keyframe>>* window_ptr) {
  WindowStats stats;
  auto& window = *window_ptr;
  const int n = static_cast<int>(window.size());
  if (!options_.enabled || n < 2) return stats;
  // All keyframe parameters in one array, in window order: Ceres orders blocks of a group by
  // address, so one allocation keeps the elimination order (and the result) deterministic.
  std::vector<double> params(8 * n + 3, 0.0);
  std::vector<double*> deltas(n), ab(n);
  std::vector<Eigen::Isometry3d> T0(n);
  for (int k = 0; k < n; ++k) {
    deltas[k] = &params[8 * k];
    ab[k] = &params[8 * k + 6];
    ab[k][0] = window[k]->a;
    ab[k][1] = window[k]->b;
    T0[k] = window[k]->T_w_c;
  }
  double* ab_lr = &params[8 * n];
  ab_lr[0] = ab_lr_[0];
  ab_lr[1] = ab_lr_[1];
  double* disparity_offset = &params[8 * n + 2];
  *disparity_offset = disparity_offset_;
  struct PointRef {
    int host;
    int index;
    double idepth;
  };
  std::vector<PointRef> points;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  RelativePoses relative_poses(T0, deltas);
  problem_options.evaluation_callback = &relative_poses;
  ceres::Problem problem(problem_options);
  const double block_huber = options_.huber * std::sqrt(static_cast<double>(kPatternSize));
  const double sqrt_lambda = std::sqrt(options_.stereo_weight);
  for (int h = 0; h < n; ++h) {
    const Keyframe& host = *window[h];
    const int count = static_cast<int>(host.points.size());
    // Evenly spread over the host's points (they are stored in image raster order).
    const int wanted = std::min(count, options_.points_per_keyframe);
    for (int j = 0; j < wanted; ++j) {
      const int i = static_cast<int>((static_cast<long>(j) * count) / wanted);
      // Far points have no stereo depth to refine (their stereo residual would pin a guess).
      if (host.points[i].idepth > 0 && host.points[i].idepth_stereo > 0)
        points.push_back({h, i, host.points[i].idepth});
    }
  }
  points.shrink_to_fit();
  const double baseline = baseline_;
  for (PointRef& pr : points) {
    const Keyframe& host = *window[pr.host];
    const HostPatch patch = MakePatch(host.left[0], host.points[pr.index], options_.gradient_c);
    const Eigen::Vector3d X_h = patch.bearing / pr.idepth;
    int observations = 0;
    for (int t = 0; t < n; ++t) {
      if (t == pr.host) continue;
      if (!ProjectsInto(*window[t], T0[t].inverse() * T0[pr.host], X_h)) continue;
      problem.AddResidualBlock(
          new TemporalCost(patch, relative_poses.Pair(t, pr.host), &window[t]->left[0]),
          new ceres::HuberLoss(block_huber), deltas[pr.host], deltas[t], ab[pr.host], ab[t],
          &pr.idepth);
      ++observations;
      ++stats.temporal_residuals;
    }
    if (observations == 0) continue;
    problem.AddResidualBlock(new StereoCost(patch, baseline, sqrt_lambda, &host.right),
                             new ceres::HuberLoss(block_huber * sqrt_lambda), ab_lr,
                             disparity_offset, &pr.idepth);
    ++stats.stereo_residuals;
    ++stats.points;
  }
  if (stats.temporal_residuals == 0) return stats;
  const bool estimating = options_.estimate_disparity_offset;
  if (problem.HasParameterBlock(disparity_offset)) {
    if (estimating) {
      problem.SetParameterLowerBound(disparity_offset, 0, -kMaxDisparityOffsetPx);
      problem.SetParameterUpperBound(disparity_offset, 0, kMaxDisparityOffsetPx);
    } else {
      problem.SetParameterBlockConstant(disparity_offset);
    }
  }
  for (int k = 0; k < std::min(n, std::max(1, options_.fixed)); ++k) {
    if (problem.HasParameterBlock(deltas[k])) problem.SetParameterBlockConstant(deltas[k]);
    if (problem.HasParameterBlock(ab[k])) problem.SetParameterBlockConstant(ab[k]);
  }
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (PointRef& pr : points) {
    if (problem.HasParameterBlock(&pr.idepth)) ordering->AddElementToGroup(&pr.idepth, 0);
  }
  for (int k = 0; k < n; ++k) {
    if (problem.HasParameterBlock(deltas[k])) ordering->AddElementToGroup(deltas[k], 1);
    if (problem.HasParameterBlock(ab[k])) ordering->AddElementToGroup(ab[k], 1);
  }
  if (problem.HasParameterBlock(ab_lr)) ordering->AddElementToGroup(ab_lr, 1);
  if (problem.HasParameterBlock(disparity_offset)) ordering->AddElementToGroup(disparity_offset, 1);
  ceres::Solver::Options so;
  if (options_.linear_solver == LinearSolver::kSparseNormalCholesky) {
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    delete ordering;
  } else {
    so.linear_solver_type = options_.linear_solver == LinearSolver::kSparseSchur
                                ? ceres::SPARSE_SCHUR
                                : ceres::DENSE_SCHUR;
    so.linear_solver_ordering.reset(ordering);
  }
  so.max_num_iterations = options_.iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(so, &problem, &summary);
  stats.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  stats.iterations = static_cast<int>(summary.iterations.size());
  if (std::getenv("COGMAP_VO_CERES_REPORT"))
    std::fprintf(stderr, "%s\n", summary.FullReport().c_str());
  stats.initial_cost = summary.initial_cost;
  stats.final_cost = summary.final_cost;
  if (!summary.IsSolutionUsable()) return stats;
  for (int k = 0; k < n; ++k) {
    Eigen::Isometry3d T = T0[k] * Exp6(deltas[k]);
    T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
    window[k]->T_w_c = T;
    window[k]->a = ab[k][0];
    window[k]->b = ab[k][1];
  }
  ab_lr_[0] = ab_lr[0];
  ab_lr_[1] = ab_lr[1];
  if (estimating && problem.HasParameterBlock(disparity_offset)) {
    // One window's estimate scatters by ~0.07 px (synthetic 00); the rig's offset is a constant.
    ++offset_windows_;
    disparity_offset_ += (*disparity_offset - disparity_offset_) / offset_windows_;
  }
  for (const PointRef& pr : points) {
    KeyframePoint& p = window[pr.host]->points[pr.index];
    const double change = std::abs(pr.idepth - p.idepth) / p.idepth;
    if (pr.idepth > 0 && change < options_.max_idepth_change)
      p.idepth = static_cast<float>(pr.idepth);
  }
  return stats;
}

}  // namespace cogmap::vo
