// Pose-graph optimisation of the experience map with Ceres: SE(2)-plus-height relative-pose
// residuals on every link, each weighted by the link's own standard deviations (odometric ones
// grow with the link's length, loop ones come from the view measurement), with a robust loss on
// loop links so that a wrong closure cannot bend the whole map.
#include <ceres/ceres.h>

#include <array>
#include <numeric>

#include "cogmap/expmap/experience_map.h"

namespace cogmap::expmap {
namespace {

template <typename T>
T NormalizeAngle(const T& a) {
  const T two_pi(2.0 * M_PI);
  return a - two_pi * ceres::floor((a + T(M_PI)) / two_pi);
}

// Parameters per vertex: x, y, yaw, z.
struct RelativePoseResidual {
  explicit RelativePoseResidual(const Link& l)
      : m_(l.delta), dz_(l.dz), w_xy_(1.0 / l.sigma_xy), w_yaw_(1.0 / l.sigma_yaw) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T c = ceres::cos(a[2]), s = ceres::sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    r[0] = (c * dx + s * dy - T(m_.x)) * T(w_xy_);
    r[1] = (-s * dx + c * dy - T(m_.y)) * T(w_xy_);
    r[2] = NormalizeAngle(b[2] - a[2] - T(m_.yaw)) * T(w_yaw_);
    r[3] = (b[3] - a[3] - T(dz_)) * T(w_xy_);
    return true;
  }

 private:
  Pose2 m_;
  double dz_, w_xy_, w_yaw_;
};

// The loss on a loop link's whitened residual (scale in standard deviations).
ceres::LossFunction* LoopLossFunction(const ExpMapOptions& o) {
  if (o.loop_loss == LoopLoss::kHuber) return new ceres::HuberLoss(o.loop_loss_scale);
  if (o.loop_loss == LoopLoss::kCauchy) return new ceres::CauchyLoss(o.loop_loss_scale);
  return nullptr;
}

std::uint32_t FindRoot(std::vector<std::uint32_t>* parent, std::uint32_t v) {
  while ((*parent)[v] != v) v = (*parent)[v] = (*parent)[(*parent)[v]];
  return v;
}

}  // namespace

double ExperienceMap::Optimize(int max_iterations) {
  if (links_.empty()) return 0.0;
  std::vector<std::array<double, 4>> x(vertices_.size());
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    const Vertex& v = vertices_[i];
    x[i] = {v.pose.x, v.pose.y, v.pose.yaw, v.z};
  }
  ceres::Problem problem;
  for (const Link& l : links_) {
    auto* cost =
        new ceres::AutoDiffCostFunction<RelativePoseResidual, 4, 4, 4>(new RelativePoseResidual(l));
    problem.AddResidualBlock(cost, l.loop ? LoopLossFunction(options_) : nullptr, x[l.from].data(),
                             x[l.to].data());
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
    vertices_[i].z = x[i][3];
  }
  return summary.final_cost;
}

}  // namespace cogmap::expmap
