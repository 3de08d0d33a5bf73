#include "cogmap/calib/injection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

namespace cogmap::calib {
namespace {

ViewActivation Recurrence(double x, double y, double yaw) {
  ViewActivation v;
  v.view_id = 4;
  v.novel = false;
  v.verified = true;
  v.T_view_cur = CameraFromPlanar({x, y, yaw});
  return v;
}

TEST(Injection, GatePassesOnlyNearVerifiedRecurrences) {
  const InjectionOptions o;  // 2.5 m, 30 deg
  const auto m = GatedMeasurement(Recurrence(1.5, -1.0, 0.2), o);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->x, 1.5, 1e-12);
  EXPECT_NEAR(m->y, -1.0, 1e-12);
  EXPECT_NEAR(m->yaw, 0.2, 1e-12);
  EXPECT_FALSE(GatedMeasurement(Recurrence(2.0, 1.6, 0.0), o));   // 2.56 m
  EXPECT_FALSE(GatedMeasurement(Recurrence(0.0, 0.0, -0.6), o));  // 34 deg
  ViewActivation unverified = Recurrence(0, 0, 0);
  unverified.verified = false;
  EXPECT_FALSE(GatedMeasurement(unverified, o));
  ViewActivation novel = Recurrence(0, 0, 0);
  novel.novel = true;
  EXPECT_FALSE(GatedMeasurement(novel, o));
  ViewActivation invalid = Recurrence(0, 0, 0);
  invalid.valid = false;
  EXPECT_FALSE(GatedMeasurement(invalid, o));
}

TEST(Injection, OptionsParse) {
  const auto o = config::ParseString<InjectionOptions>(
      "strength: 0.3\nframes: 2\nmax_distance_m: 4\nmax_yaw_deg: 10\n");
  EXPECT_DOUBLE_EQ(o.strength, 0.3);
  EXPECT_EQ(o.frames, 2);
  EXPECT_DOUBLE_EQ(o.max_distance_m, 4.0);
  EXPECT_DOUBLE_EQ(o.max_yaw_deg, 10.0);
  EXPECT_THROW(config::ParseString<InjectionOptions>("max_yaw_deg: 200\n"), config::ConfigError);
}

double Centroid(const std::vector<float>& ring) {
  double c = 0, s = 0;
  const double n = static_cast<double>(ring.size());
  for (std::size_t j = 0; j < ring.size(); ++j) {
    c += ring[j] * std::cos(2 * M_PI * j / n);
    s += ring[j] * std::sin(2 * M_PI * j / n);
  }
  return std::atan2(s, c) * n / (2 * M_PI);
}

TEST(Injection, RingShiftMovesByFractionsKeepsSum) {
  std::vector<float> ring(64);
  for (int j = 0; j < 64; ++j) ring[j] = std::exp(-0.5f * std::pow((j - 10) / 4.f, 2));
  const double sum = std::accumulate(ring.begin(), ring.end(), 0.0);
  for (double shift : {0.0, 0.25, 3.5, -7.3, 60.6, -130.2}) {
    const auto out = ShiftRing(ring, shift);
    EXPECT_NEAR(std::accumulate(out.begin(), out.end(), 0.0), sum, 1e-4) << shift;
    EXPECT_NEAR(std::remainder(Centroid(out) - Centroid(ring) - shift, 64.0), 0.0, 0.01) << shift;
    for (float v : out) EXPECT_GE(v, 0.f);
  }
  EXPECT_EQ(ShiftRing(ring, 5.0)[15], ring[10]);  // whole samples are exact
}

TEST(Injection, TorusShiftMovesBothAxes) {
  const int n = 20;
  std::vector<float> sheet(n * n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      sheet[y * n + x] = std::exp(-0.5f * ((x - 4) * (x - 4) + (y - 12) * (y - 12)) / 2.f);
  const auto out = ShiftTorus(sheet, n, 2.5, -3.25);
  double sum_in = 0, sum_out = 0, mx = 0, my = 0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      sum_in += sheet[y * n + x];
      sum_out += out[y * n + x];
      mx += out[y * n + x] * x;
      my += out[y * n + x] * y;
    }
  }
  EXPECT_NEAR(sum_out, sum_in, 1e-4);
  EXPECT_NEAR(mx / sum_out, 6.5, 0.02);
  EXPECT_NEAR(my / sum_out, 8.75, 0.02);
  EXPECT_THROW(ShiftTorus(sheet, 19, 0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace cogmap::calib
