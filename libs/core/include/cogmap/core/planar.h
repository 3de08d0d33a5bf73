#pragma once
// The 2-D frame of the networks and the map, from KITTI's camera-0 world frame
// (x right, y down, z forward): X = z (forward at frame 0), Y = -x (left), yaw CCW from above.
#include <cogmap/core/types.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>

namespace cogmap {

struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;  ///< rad, CCW seen from above, 0 = facing +X
};

inline double WrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}

inline Pose2 PlanarFromCamera(const Eigen::Isometry3d& T_w_c) {
  const Eigen::Matrix3d R = T_w_c.linear();
  const Eigen::Vector3d t = T_w_c.translation();
  return {t.z(), -t.x(), std::atan2(-R(0, 2), R(2, 2))};
}

inline Eigen::Isometry3d CameraFromPlanar(const Pose2& p) {
  // Rotation about the camera's -y (up) axis by yaw.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(p.yaw, -Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(-p.y, 0.0, p.x);
  return T;
}

// The planar measurement of a verified view (zero when not verified).
inline PlanarViewMeasurement PlanarFromView(const ViewActivation& view) {
  PlanarViewMeasurement m;
  if (!view.verified) return m;
  const Pose2 p = PlanarFromCamera(view.T_view_cur);
  m.x = p.x;
  m.y = p.y;
  m.yaw = p.yaw;
  m.dz = -view.T_view_cur.translation().y();
  // Planar x, y are the camera's z, -x: their covariance block is that of (t_z, t_x) up to sign.
  Eigen::Matrix2d c;
  c << view.covariance(2, 2), view.covariance(2, 0), view.covariance(0, 2), view.covariance(0, 0);
  const double largest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(c).eigenvalues().maxCoeff();
  m.sigma_xy = std::sqrt(std::max(0.0, largest));
  m.sigma_yaw = std::sqrt(std::max(0.0, view.covariance(4, 4)));
  return m;
}

}  // namespace cogmap
