#pragma once
// Helpers shared by the synth unit tests.
#include <Eigen/Geometry>

#include <vector>

namespace cogmap::synth::testing {

// A straight drive along +z (camera looking forward), `n` poses `step` m apart.
inline std::vector<Eigen::Isometry3d> StraightRoute(int n, double step) {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0, 0, step * i);
    poses.push_back(T);
  }
  return poses;
}

}  // namespace cogmap::synth::testing
