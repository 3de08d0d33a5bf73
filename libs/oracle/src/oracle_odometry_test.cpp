#include "cogmap/oracle/oracle_odometry.h"

#include <cogmap/core/planar.h>
#include <gtest/gtest.h>

namespace cogmap::oracle {
namespace {

TEST(Oracle, CircleGivesConstantSpeedAndYawRate) {
  // Drive a left-hand circle of radius 20 m at 10 m/s: omega = +0.5 rad/s.
  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> times;
  for (int i = 0; i < 50; ++i) {
    const double t = 0.1 * i, yaw = 0.5 * t;
    Pose2 p{20.0 * std::sin(yaw), 20.0 * (1 - std::cos(yaw)), yaw};
    poses.push_back(CameraFromPlanar(p));
    times.push_back(t);
  }
  auto odo = OracleSequence(poses, times, config::ParseString<OracleOptions>(""));
  EXPECT_EQ(odo[0].status, OdometryStatus::kInitialising);
  for (int i = 1; i < 50; ++i) {
    EXPECT_NEAR(odo[i].omega, 0.5, 1e-9);
    EXPECT_NEAR(odo[i].v, 10.0, 0.01);  // chord vs arc
    EXPECT_TRUE(odo[i].oracle);
  }
}

TEST(Oracle, PlanarRoundTrip) {
  Pose2 p{3.0, -4.0, 2.5};
  Pose2 q = PlanarFromCamera(CameraFromPlanar(p));
  EXPECT_NEAR(q.x, 3.0, 1e-12);
  EXPECT_NEAR(q.y, -4.0, 1e-12);
  EXPECT_NEAR(q.yaw, 2.5, 1e-12);
}

TEST(Oracle, NoiseIsSeeded) {
  std::vector<Eigen::Isometry3d> poses(10, Eigen::Isometry3d::Identity());
  std::vector<double> times;
  for (int i = 0; i < 10; ++i) times.push_back(0.1 * i);
  auto o = config::ParseString<OracleOptions>("v_noise: 0.1\nseed: 7\n");
  auto a = OracleSequence(poses, times, o), b = OracleSequence(poses, times, o);
  for (int i = 1; i < 10; ++i) EXPECT_EQ(a[i].v, b[i].v);
  EXPECT_NE(a[3].v, 0.0);
}

}  // namespace
}  // namespace cogmap::oracle
