#pragma once
// The 2-D frame of the networks and the map, from KITTI's camera-0 world frame
// (x right, y down, z forward): X = z (forward at frame 0), Y = -x (left), yaw CCW from above.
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

}  // namespace cogmap
