// Pose-graph optimisation of the experience map with Ceres: SE(2)-plus-height relative-pose
// residuals on every link, each weighted by the link's own standard deviations (odometric ones
// grow with the link's length, loop ones come from the view measurement), with a robust loss on
// loop links so that a wrong closure cannot bend the whole map.
#include <ceres/ceres.h>

#include <array>
#include <deque>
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
  return Solve(std::vector<char>(vertices_.size(), 1), max_iterations);
}

double ExperienceMap::OptimizeAround(std::uint32_t a, std::uint32_t b, int max_vertices,
                                     int max_iterations) {
  if (max_vertices <= 0 || static_cast<std::size_t>(max_vertices) >= vertices_.size())
    return Optimize(max_iterations);
  // Breadth-first from both ends at once, links in the order they were made: the free
  // vertices are a deterministic function of the graph.
  std::vector<char> free(vertices_.size(), 0);
  std::deque<std::uint32_t> queue;
  int taken = 0;
  for (const std::uint32_t v : {a, b}) {
    if (v < vertices_.size() && !free[v] && taken < max_vertices) {
      free[v] = 1;
      ++taken;
      queue.push_back(v);
    }
  }
  while (!queue.empty() && taken < max_vertices) {
    const std::uint32_t v = queue.front();
    queue.pop_front();
    for (const std::uint32_t id : links_of_[v]) {
      const std::uint32_t w = links_[id].from == v ? links_[id].to : links_[id].from;
      if (free[w] || taken >= max_vertices) continue;
      free[w] = 1;
      ++taken;
      queue.push_back(w);
    }
  }
  return Solve(free, max_iterations);
}

double ExperienceMap::Solve(const std::vector<char>& free, int max_iterations) {
  if (links_.empty()) return 0.0;
  // Only the links touching a free vertex; their other ends, when not free, are held.
  std::vector<std::uint32_t> used;
  for (std::uint32_t i = 0; i < links_.size(); ++i)
    if (free[links_[i].from] || free[links_[i].to]) used.push_back(i);
  if (used.empty()) return 0.0;
  // One parameter block per vertex in the problem, in id order in one array (Ceres orders
  // blocks of equal rank by address: the same order as the full problem's).
  std::vector<int> slot(vertices_.size(), -1);
  for (const std::uint32_t i : used) slot[links_[i].from] = slot[links_[i].to] = 0;
  std::vector<std::uint32_t> in_problem;
  for (std::uint32_t v = 0; v < vertices_.size(); ++v) {
    if (slot[v] < 0) continue;
    slot[v] = static_cast<int>(in_problem.size());
    in_problem.push_back(v);
  }
  std::vector<std::array<double, 4>> x(in_problem.size());
  for (std::size_t k = 0; k < in_problem.size(); ++k) {
    const Vertex& v = vertices_[in_problem[k]];
    x[k] = {v.pose.x, v.pose.y, v.pose.yaw, v.z};
  }
  auto block = [&](std::uint32_t v) { return x[static_cast<std::size_t>(slot[v])].data(); };
  ceres::Problem problem;
  for (const std::uint32_t i : used) {
    const Link& l = links_[i];
    auto* cost =
        new ceres::AutoDiffCostFunction<RelativePoseResidual, 4, 4, 4>(new RelativePoseResidual(l));
    double* from = block(l.from);
    double* to = block(l.to);
    problem.AddResidualBlock(cost, l.loop ? LoopLossFunction(options_) : nullptr, from, to);
    for (const std::uint32_t v : {l.from, l.to})
      if (!free[v]) problem.SetParameterBlockConstant(block(v));
  }
  // Gauge: hold the first vertex of every connected component where it is, unless a vertex
  // outside the free set (a local problem's held border) anchors the component already.
  std::vector<std::uint32_t> parent(vertices_.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (const std::uint32_t i : used) {
    const Link& l = links_[i];
    const std::uint32_t ra = FindRoot(&parent, l.from), rb = FindRoot(&parent, l.to);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  }
  std::vector<char> anchored(vertices_.size(), 0);
  for (const std::uint32_t v : in_problem)
    if (!free[v]) anchored[FindRoot(&parent, v)] = 1;
  for (const std::uint32_t v : in_problem)
    if (FindRoot(&parent, v) == v && !anchored[v]) problem.SetParameterBlockConstant(block(v));
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (std::size_t k = 0; k < in_problem.size(); ++k) {
    const std::uint32_t i = in_problem[k];
    if (!free[i]) continue;
    vertices_[i].pose = {x[k][0], x[k][1], WrapAngle(x[k][2])};
    vertices_[i].z = x[k][3];
  }
  return summary.final_cost;
}

}  // namespace cogmap::expmap
