#include "cogmap/eval/metrics.h"

#include <cogmap/io/kitti.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace cogmap::eval {
namespace {

// Relative difference, for "4 significant digits" checks.
double Rel(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

Poses Circle(int n, double radius) {
  Poses p;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(radius * (1 - std::cos(a)), 0.0, radius * std::sin(a));
    p.push_back(T);
  }
  return p;
}

TEST(Metrics, IdenticalTrajectoriesHaveZeroError) {
  const Poses gt = Circle(2000, 200.0);
  const auto r = Evaluate(gt, gt);
  EXPECT_GT(r.kitti.segments, 0);
  EXPECT_NEAR(r.kitti.t_err_pct, 0.0, 1e-9);
  EXPECT_NEAR(r.ate_se3.rmse, 0.0, 1e-9);
  EXPECT_NEAR(r.ate_sim3.alignment.scale, 1.0, 1e-9);
  EXPECT_NEAR(r.rpe.trans_rmse, 0.0, 1e-9);
}

TEST(Metrics, Sim3RecoversScaleAndRigidMotion) {
  const Poses gt = Circle(500, 50.0);
  Eigen::Isometry3d T_a_w = Eigen::Isometry3d::Identity();
  T_a_w.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T_a_w.translation() = Eigen::Vector3d(5, -2, 7);
  Poses est;
  for (const auto& T : gt) {
    Eigen::Isometry3d S = T_a_w * T;
    S.translation() = T_a_w.linear() * (2.0 * T.translation()) + T_a_w.translation();
    est.push_back(S);
  }
  const auto sim3 = AbsoluteTrajectoryError(gt, est, AlignMode::kSim3);
  EXPECT_NEAR(sim3.rmse, 0.0, 1e-6);
  EXPECT_NEAR(sim3.alignment.scale, 0.5, 1e-9);
  const auto se3 = AbsoluteTrajectoryError(gt, est, AlignMode::kSe3);
  EXPECT_GT(se3.rmse, 1.0);
  const auto none = AbsoluteTrajectoryError(gt, est, AlignMode::kNone);
  EXPECT_GT(none.rmse, se3.rmse);
}

TEST(Metrics, ScaledEstimateGivesKnownKittiError) {
  // est = gt with translations scaled by 1.01: every segment's error is 1 % of its length
  // along a straight line.
  Poses gt, est;
  for (int i = 0; i < 1500; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0, 0, i * 1.0);
    gt.push_back(T);
    T.translation() *= 1.01;
    est.push_back(T);
  }
  const auto k = KittiDevkitErrors(gt, est);
  EXPECT_NEAR(k.t_err_pct, 1.0, 0.02);
  EXPECT_NEAR(k.r_err_deg_per_100m, 0.0, 1e-9);
  // 100 m segments end at the first frame with dist > first + 100, i.e. 101 m of GT.
  EXPECT_EQ(k.per_length[0].segments, static_cast<int>((1500 - 101 + 9) / 10));
}

TEST(Metrics, RpePairsFollowPathOfChosenTrajectory) {
  Poses p;
  for (int i = 0; i < 101; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0, 0, i * 0.5);
    p.push_back(T);
  }
  const auto pairs = RpePairsByPath(p, 10.0);
  // ids at path 10, 20, ..., 50 m = frames 20, 40, ..., 100 -> 4 pairs.
  ASSERT_EQ(pairs.size(), 4u);
  EXPECT_EQ(pairs[0], std::make_pair(20, 40));
  EXPECT_EQ(pairs[3], std::make_pair(80, 100));
}

TEST(Metrics, MismatchedLengthsAreReported) {
  const Poses a = Circle(100, 10.0), b = Circle(99, 10.0);
  try {
    Evaluate(a, b);
    FAIL() << "no error";
  } catch (const EvalError& e) {
    EXPECT_NE(std::string(e.what()).find("100"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("99"), std::string::npos);
  }
}

TEST(Metrics, JsonHasAllMetrics) {
  const Poses gt = Circle(300, 30.0);
  const std::string s = DumpJson(ToJson(Evaluate(gt, gt)));
  for (const char* key :
       {"t_err_pct", "r_err_deg_per_100m", "ate_se3", "ate_sim3", "rpe", "per_length", "pairs"}) {
    EXPECT_NE(s.find(key), std::string::npos) << key;
  }
}

TEST(Metrics, ReproducesReferenceValuesOnKitti00Orb) {
  const auto shared = io::SharedDataDir();
  if (!shared) GTEST_SKIP() << "shared data (../shared/data) not found";
  const std::string dir = *shared + "/kitti/";
  const Poses gt = io::ReadKittiPoses(dir + "poses/00.txt");
  const Poses est = io::ReadKittiPoses(dir + "KITTI_00_ORB.txt");
  ASSERT_EQ(gt.size(), 4541u);
  const auto r = Evaluate(gt, est);
  EXPECT_EQ(r.kitti.segments, 3283);
  EXPECT_LT(Rel(r.kitti.t_err_pct, 0.6997), 5e-4) << r.kitti.t_err_pct;
  EXPECT_LT(Rel(r.kitti.r_err_deg_per_100m, 0.2536), 5e-4) << r.kitti.r_err_deg_per_100m;
  EXPECT_LT(Rel(r.ate_se3.rmse, 1.3034), 5e-4) << r.ate_se3.rmse;
  EXPECT_LT(Rel(r.ate_sim3.rmse, 0.9377), 5e-4) << r.ate_sim3.rmse;
  EXPECT_LT(Rel(r.ate_sim3.alignment.scale, 1.00470), 5e-5) << r.ate_sim3.alignment.scale;
  EXPECT_EQ(r.rpe.pairs, 353);
  EXPECT_LT(Rel(r.rpe.trans_rmse, 0.22626), 5e-4) << r.rpe.trans_rmse;
  const int counts[] = {445, 431, 424, 416, 408, 399, 385, 375};
  const double t_len[] = {1.009, 0.874, 0.781, 0.719, 0.655, 0.572, 0.493, 0.416};
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(r.kitti.per_length[k].segments, counts[k]);
    EXPECT_NEAR(r.kitti.per_length[k].t_err_pct, t_len[k], 0.0006);
  }
  RpeOptions from_ref;
  from_ref.pairs_from_reference = true;
  const auto rpe_ref = RelativePoseError(gt, est, from_ref);
  EXPECT_EQ(rpe_ref.pairs, 356);
  EXPECT_LT(Rel(rpe_ref.trans_rmse, 0.2181), 5e-4) << rpe_ref.trans_rmse;
}

}  // namespace
}  // namespace cogmap::eval
