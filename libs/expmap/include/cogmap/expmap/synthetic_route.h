#pragma once
// A synthetic drive with known revisits, for tests and the relaxation-vs-Ceres comparison:
// a car follows waypoints; odometry has a scale error, a yaw bias and noise; place codes come
// from a hash of the ground-truth position cell (with per-frame dropout), so a revisit gives
// an overlapping code and distant places share nothing. A view cell per code cell: its first
// frame creates it; a revisit re-activates it, verified, with the exact ground-truth pose of the
// frame in the view's frame (stated standard deviations view_sigma_xy / view_sigma_yaw).
#include <cogmap/core/planar.h>
#include <cogmap/core/types.h>
#include <cogmap/expmap/experience_map.h>

#include <array>
#include <cstdint>
#include <vector>

namespace cogmap::expmap {

struct SyntheticRouteOptions {
  std::vector<std::array<double, 2>> waypoints;  ///< empty: the built-in block route
  double step_m = 1.0;                           ///< distance per frame
  double dt = 0.1;                               ///< s per frame
  double max_turn_per_m = 0.08;                  ///< rad/m steering limit (12.5 m turning radius)
  double scale_error = 0.01;     ///< odometry distance = (1 + scale_error) * true distance
  double yaw_bias_per_m = 3e-4;  ///< rad/m systematic heading drift
  double yaw_noise = 1e-3;       ///< rad per frame, std-dev
  double cell_m = 4.0;           ///< side of the square cells the place code hashes
  int code_size = 20;            ///< active units per code
  std::uint32_t n_cells = 6400;  ///< place units
  double code_dropout = 0.2;     ///< share of a frame's units replaced by random ones
  std::uint64_t seed = 7;
  double view_sigma_xy = 0.1;    ///< m, stated in the views' covariance
  double view_sigma_yaw = 0.01;  ///< rad
};

struct SyntheticRoute {
  std::vector<Pose2> gt;              ///< true planar poses
  std::vector<Pose2> dead_reckoning;  ///< integrated odometry
  std::vector<Odometry> odometry;
  std::vector<PlaceCode> codes;
  std::vector<ViewActivation> views;
  std::vector<HdState> hd;
};

SyntheticRoute MakeSyntheticRoute(const SyntheticRouteOptions& options);

// The map's options with the shipped refinements off (closure on the first agreeing frame, no
// closure by agreement with the map, no path following, frame poses not smoothed), so that a
// test sees one mechanism at a time; it turns on what it tests.
ExpMapOptions SingleMechanismOptions();

}  // namespace cogmap::expmap
