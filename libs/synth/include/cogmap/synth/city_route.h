#pragma once
// The built-in city route: a drive on a 3 x 2 block street grid (4 x 3 intersections) with
// 90-degree turns on rounded corners, that closes several loops and drives most streets in
// both directions. Speeds are KITTI-like (min_speed in turns, cruise up to max_speed on
// straights) with limited acceleration; altitude follows gentle hills (a function of the
// position, so revisits are at the same height), pitch follows the slope and roll the lateral
// acceleration. Poses are T_w_c of KITTI camera 0, the first pose is the identity.
#include <cogmap/synth/options.h>

#include <Eigen/Geometry>

#include <vector>

namespace cogmap::synth {

struct Route {
  std::vector<Eigen::Isometry3d> poses;  ///< T_w_c per frame
  std::vector<double> times;             ///< s, from 0 at options.rate
};

Route MakeCityRoute(const CityOptions& options, double camera_height);

}  // namespace cogmap::synth
