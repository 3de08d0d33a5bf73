#pragma once
// Plain structs exchanged between region libraries (no middleware). Services convert these
// to and from the IDL types in idl/. Every struct carries frame_seq and t_ns (dataset time).
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace cogmap {

enum class OdometryStatus : std::uint8_t {
  kOk = 0,            ///< tracking good
  kInitialising = 1,  ///< first frame or re-initialised from stereo: velocities are zero
  kDegraded = 2,      ///< tracked, but with a poor residual or few points
  kLost = 3,          ///< tracking failed: velocities are not trustworthy (zero published)
  kBadInput = 4,      ///< black/saturated/mismatched images: frame skipped
};

struct Odometry {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  double dt = 0.0;     ///< s since the previous frame
  double v = 0.0;      ///< forward speed, m/s (paper's velocity formula)
  double omega = 0.0;  ///< yaw rate, rad/s, positive = turning left (CCW seen from above)
  Eigen::Isometry3d T_prev_cur = Eigen::Isometry3d::Identity();  ///< camera motion, camera frame
  OdometryStatus status = OdometryStatus::kOk;
  double quality = 1.0;  ///< 0..1
  bool oracle = false;   ///< derived from ground truth, not from images
};

struct ViewActivation {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  std::uint32_t view_id = 0;
  bool novel = false;         ///< a new view cell was created on this frame
  double score = 0.0;         ///< match error of view_id (lower is better)
  double second_score = 0.0;  ///< error of the best competing template
  bool valid = true;          ///< false on blank/saturated images: no view, no calibration
  // Geometric verification of a re-activation (novel = false): the stored view's stereo
  // keypoints registered to this frame (PnP + RANSAC, then refinement). A re-activation is
  // always verified; the fields are zero on novel and invalid frames.
  bool verified = false;
  std::uint64_t view_frame_seq = 0;  ///< frame that created view_id (== frame_seq when novel)
  /// Current camera pose in the camera frame of view_frame_seq (x right, y down, z forward).
  Eigen::Isometry3d T_view_cur = Eigen::Isometry3d::Identity();
  std::uint32_t inliers = 0;  ///< RANSAC inliers of the registration
  /// Covariance of T_view_cur: [t_x, t_y, t_z, r_x, r_y, r_z] (translation in the view's
  /// camera frame, m; rotation vector of a right perturbation, rad).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

// The planar part of a verified view measurement (cogmap/core/planar.h frame of the view's
// frame: x forward, y left, yaw CCW), with scalar standard deviations for the graph.
struct PlanarViewMeasurement {
  double x = 0.0, y = 0.0, yaw = 0.0;  ///< current frame in the view frame's planar frame
  double dz = 0.0;                     ///< height gain from the view frame to this one, m (up)
  double sigma_xy = 0.0;               ///< m, largest std-dev of the horizontal translation
  double sigma_yaw = 0.0;              ///< rad
};

// A place recognised by its boundaries (the BVC region, cogmap-bvc): where this frame stands
// in the level planar frame of an earlier frame of the same session, from a registration of
// the two boundary maps.
struct BoundaryMatch {
  std::uint64_t frame_seq = 0;
  bool matched = false;
  std::uint64_t match_frame_seq = 0;   ///< the earlier frame whose boundary code matched
  double x = 0.0, y = 0.0, yaw = 0.0;  ///< this frame in match_frame_seq's planar frame
  double dz = 0.0;                     ///< height gain from that frame (VO), m (up)
  /// The translation's uncertainty as the registration measured it: its least-determined
  /// axis, as an angle in match_frame_seq's planar frame (rad, in (-pi/2, pi/2]; on a street,
  /// the street's direction), and the spread of the poses that fit about as well along that
  /// axis and across it (m; a floor of ~0.06 m, the field pixel / sqrt(12), when none does).
  /// Not a calibrated covariance: same-direction matches on synthetic 00 / city / synthetic 06
  /// were all within max(0.5 m, 2 sigma) on both axes (cogmap-report consistent_within_own_sigma).
  double along_yaw = 0.0;
  double sigma_along_m = 0.0, sigma_across_m = 0.0;
};

struct HdState {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  double heading = 0.0;  ///< rad, readout psi
  double omega = 0.0;    ///< rad/s, readout V = tan(phi)/tau
  int n_theta = 0, n_nu = 0;
  std::vector<float> activity;  ///< row-major [nu][theta]
  bool calibrated = false;      ///< a stored snapshot was injected on this frame
};

struct GridState {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  int module = 0;
  double phase_x = 0.0, phase_y = 0.0;  ///< rad, lattice phase readout
  int n_theta = 0, n_nu = 0;            ///< spatial side (20) and velocity side (7)
  std::vector<float> sheet;             ///< grid sheet m(theta) = sum over nu, [ty][tx]
  std::vector<float> activity;          ///< full conjunctive [nuy][nux][ty][tx]
  bool calibrated = false;
};

struct PlaceCode {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  std::vector<std::uint32_t> ids;  ///< active granule cells, ascending
  std::vector<float> rates;        ///< their rates
  double sparsity = 0.0;           ///< achieved <p>^2/<p^2>
  double mean = 0.0;               ///< achieved mean activity
  std::uint32_t n_cells = 0;       ///< M
};

// The sheet a place code of n cells is drawn on: the most nearly square rows x cols that holds
// every cell (80 x 80 for the paper's 6400 granule cells; the size comes from dg.n_cells).
struct SheetShape {
  int rows = 0, cols = 0;
};
inline SheetShape PlaceSheet(std::uint32_t n_cells) {
  const int cols =
      std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n_cells)))));
  return {static_cast<int>((n_cells + cols - 1) / cols), cols};
}

}  // namespace cogmap
