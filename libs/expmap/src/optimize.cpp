// Pose-graph optimisation of the experience map with Ceres: SE(2) relative-pose residuals on
// every link, odometric and loop links weighted by their own standard deviations.
#include <ceres/ceres.h>

#include <numeric>

#include "cogmap/expmap/experience_map.h"

namespace cogmap::expmap {
namespace {

template <typename T>
T NormalizeAngle(const T& a) {
  const T two_pi(2.0 * M_PI);
  return a - two_pi * ceres::floor((a + T(M_PI)) / two_pi);
}

struct RelativePoseResidual {
  RelativePoseResidual(const Pose2& m, double sigma_xy, double sigma_yaw)
      : m_(m), w_xy_(1.0 / sigma_xy), w_yaw_(1.0 / sigma_yaw) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T c = ceres::cos(a[2]), s = ceres::sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    r[0] = (c * dx + s * dy - T(m_.x)) * T(w_xy_);
    r[1] = (-s * dx + c * dy - T(m_.y)) * T(w_xy_);
    r[2] = NormalizeAngle(b[2] - a[2] - T(m_.yaw)) * T(w_yaw_);
    return true;
  }
  Pose2 m_;
  double w_xy_, w_yaw_;
};

std::uint32_t FindRoot(std::vector<std::uint32_t>* parent, std::uint32_t v) {
  while ((*parent)[v] != v) v = (*parent)[v] = (*parent)[(*parent)[v]];
  return v;
}

}  // namespace

double ExperienceMap::Optimize(int max_iterations) {
  if (links_.empty()) return 0.0;
  std::vector<std::array<double, 3>> x(vertices_.size());
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    x[i] = {vertices_[i].pose.x, vertices_[i].pose.y, vertices_[i].pose.yaw};
  }
  ceres::Problem problem;
  for (const Link& l : links_) {
    const double sxy = l.loop ? options_.loop_sigma_xy : options_.odom_sigma_xy;
    const double syaw = l.loop ? options_.loop_sigma_yaw : options_.odom_sigma_yaw;
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseResidual, 3, 3, 3>(
        new RelativePoseResidual(l.delta, sxy, syaw));
    ceres::LossFunction* loss = nullptr;
    if (l.loop && options_.loop_cauchy_scale > 0) {
      loss = new ceres::CauchyLoss(options_.loop_cauchy_scale);
    }
    problem.AddResidualBlock(cost, loss, x[l.from].data(), x[l.to].data());
  }
  // Gauge: hold the first vertex of every connected component where it is.
  std::vector<std::uint32_t> parent(vertices_.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (const Link& l : links_) {
    const std::uint32_t a = FindRoot(&parent, l.from), b = FindRoot(&parent, l.to);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  for (std::uint32_t v = 0; v < vertices_.size(); ++v) {
    if (FindRoot(&parent, v) == v && problem.HasParameterBlock(x[v].data())) {
      problem.SetParameterBlockConstant(x[v].data());
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    vertices_[i].pose = {x[i][0], x[i][1], WrapAngle(x[i][2])};
  }
  return summary.final_cost;
}

}  // namespace cogmap::expmap
