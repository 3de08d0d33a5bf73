#include <cogmap/synth/city_route.h>
#include <gtest/gtest.h>

#include <cmath>

namespace cogmap::synth {
namespace {

TEST(CityRoute, SeveralMinutesAtKittiSpeedsWithSmoothMotion) {
  const Route r = MakeCityRoute(CityOptions{}, 1.65);
  ASSERT_EQ(r.poses.size(), r.times.size());
  EXPECT_GT(r.times.back(), 180.0);  // several minutes
  EXPECT_LT(r.poses.size(), 5000u);
  EXPECT_TRUE(r.poses.front().isApprox(Eigen::Isometry3d::Identity(), 1e-9));
  double v_max = 0, v_sum = 0, a_max = 0, prev_v = -1;
  for (std::size_t i = 1; i < r.poses.size(); ++i) {
    const double dt = r.times[i] - r.times[i - 1];
    const double v = (r.poses[i].translation() - r.poses[i - 1].translation()).norm() / dt;
    v_max = std::max(v_max, v);
    v_sum += v;
    if (prev_v >= 0) a_max = std::max(a_max, std::abs(v - prev_v) / dt);
    prev_v = v;
    EXPECT_TRUE(r.poses[i].linear().isUnitary(1e-9));
  }
  EXPECT_LE(v_max, 14.0);
  EXPECT_GE(v_sum / (r.poses.size() - 1), 7.0);
  EXPECT_LT(a_max, 2.5);
}

TEST(CityRoute, RevisitsInBothDirections) {
  const Route r = MakeCityRoute(CityOptions{}, 1.65);
  int same = 0, opposite = 0;
  for (std::size_t i = 0; i < r.poses.size(); i += 10) {
    for (std::size_t j = i + 600; j < r.poses.size(); j += 3) {
      if ((r.poses[i].translation() - r.poses[j].translation()).norm() > 1.5) continue;
      const double c = r.poses[i].linear().col(2).dot(r.poses[j].linear().col(2));
      same += c > 0.95;
      opposite += c < -0.95;
    }
  }
  EXPECT_GT(same, 20);
  EXPECT_GT(opposite, 20);
}

}  // namespace
}  // namespace cogmap::synth
