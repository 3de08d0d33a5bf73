#include "cogmap/hd/hd_network.h"

#include "hd_network_internal.h"

#include <cogmap/core/planar.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace cogmap::hd {
namespace {

constexpr double kDeg = M_PI / 180.0;

HdOptions RandomStart(std::uint64_t seed) {
  HdOptions o;
  o.init_bump_at_zero = false;
  o.settle_time = 0.0;
  o.seed = seed;
  return o;
}

// |first Fourier coefficient| / mean of m(theta): about 1/sqrt(N) for noise, order 1 for a bump.
double BumpContrast(const std::vector<float>& profile) {
  double c = 0, s = 0, sum = 0;
  for (std::size_t j = 0; j < profile.size(); ++j) {
    const double theta = 2.0 * M_PI * j / profile.size();
    c += profile[j] * std::cos(theta);
    s += profile[j] * std::sin(theta);
    sum += profile[j];
  }
  return std::hypot(c, s) / sum;
}

// Number of separate runs of theta above half the maximum of m(theta), around the circle.
int CountBumps(const std::vector<float>& profile) {
  const float peak = *std::max_element(profile.begin(), profile.end());
  const int n = static_cast<int>(profile.size());
  int ups = 0;
  for (int j = 0; j < n; ++j) {
    const bool above = profile[j] > 0.5f * peak;
    const bool prev_above = profile[(j + n - 1) % n] > 0.5f * peak;
    ups += above && !prev_above;
  }
  return ups;
}

// Unwrapped heading change while integrating `seconds` at V, in frames of `frame` s.
double Rotation(HdNetwork& net, double V, double seconds, double frame = 0.1) {
  double total = 0.0;
  double psi = net.Heading();
  const int frames = static_cast<int>(std::lround(seconds / frame));
  for (int i = 0; i < frames; ++i) {
    HdNetworkAccess::Integrate(&net, frame, V);
    const double now = net.Heading();
    total += WrapAngle(now - psi);
    psi = now;
  }
  return total;
}

Odometry Odo(std::uint64_t seq, double dt, double omega,
             OdometryStatus status = OdometryStatus::kOk) {
  Odometry o;
  o.frame_seq = seq;
  o.t_ns = static_cast<std::int64_t>(seq) * 100'000'000;
  o.dt = dt;
  o.omega = omega;
  o.status = status;
  return o;
}

TEST(HdNetwork, BumpFormsFromRandomStartsAtRandomPlaces) {
  std::vector<double> places;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    HdNetwork net(RandomStart(seed));
    EXPECT_LT(BumpContrast(net.ThetaProfile()), 0.1) << "a random start is not a bump";
    HdNetworkAccess::Integrate(&net, 0.5, 0.0);
    const std::vector<float> p = net.ThetaProfile();
    EXPECT_EQ(CountBumps(p), 1) << "seed " << seed;
    std::cout << "seed " << seed << ": contrast " << BumpContrast(p) << " at " << net.Heading()
              << "\n";
    EXPECT_GT(BumpContrast(p), 0.5) << "seed " << seed;
    // ... and it is centred on nu = 0 at V = 0.
    EXPECT_NEAR(net.VelocityReadout(), 0.0, 0.01) << "seed " << seed;
    places.push_back(net.Heading());
  }
  std::sort(places.begin(), places.end());
  EXPECT_GT(places.back() - places.front(), 1.0) << "bumps should form at different places";
}

TEST(HdNetwork, DefaultStartIsABumpAtZero) {
  HdNetwork net(HdOptions{});
  EXPECT_EQ(CountBumps(net.ThetaProfile()), 1);
  EXPECT_NEAR(WrapAngle(net.Heading()), 0.0, 1e-4);
  EXPECT_NEAR(net.VelocityReadout(), 0.0, 1e-3);
}

TEST(HdNetwork, DriftWithoutInputOver60Seconds) {
  for (std::uint64_t seed : {3u, 4u}) {
    HdNetwork net(RandomStart(seed));
    HdNetworkAccess::Integrate(&net, 1.0, 0.0);  // form the bump
    const double drift = Rotation(net, 0.0, 60.0, 1.0);
    std::cout << "seed " << seed << ": drift over 60 s at V = 0: " << drift << " rad\n";
    EXPECT_LT(std::abs(drift), 0.01) << "seed " << seed;
    EXPECT_EQ(CountBumps(net.ThetaProfile()), 1);
  }
}

TEST(HdNetwork, SpeedLawWithinOnePercent) {
  HdNetwork net(HdOptions{});
  for (double V : {0.02, -0.05, 0.1, -0.2, 0.4, 0.7, -1.0, 1.0}) {
    HdNetworkAccess::Integrate(&net, 0.5, V);  // let the bump settle on its nu row
    const double seconds = std::max(2.0, 0.5 / std::abs(V));
    const double speed = Rotation(net, V, seconds) / seconds;
    std::cout << "V " << V << " rad/s: measured " << speed << " (ratio " << speed / V
              << "), readout " << net.VelocityReadout() << "\n";
    EXPECT_NEAR(speed / V, 1.0, 0.01) << "V = " << V;
    EXPECT_NEAR(net.VelocityReadout() / V, 1.0, 0.02) << "V = " << V;
  }
}

// A varying turn rate, as a car's, over 8 s in 100 ms frames: the heading trajectory.
std::vector<double> Trajectory(double max_substep) {
  HdOptions o;
  o.max_substep = max_substep;
  HdNetwork net(o);
  std::vector<double> psi;
  double unwrapped = 0.0, prev = net.Heading();
  for (int i = 0; i < 80; ++i) {
    const double omega = 0.8 * std::sin(0.5 * i * 0.1) + 0.3 * std::sin(1.7 * i * 0.1);
    HdNetworkAccess::Integrate(&net, 0.1, omega);
    unwrapped += WrapAngle(net.Heading() - prev);
    prev = net.Heading();
    psi.push_back(unwrapped);
  }
  return psi;
}

double MaxDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

TEST(HdNetwork, SubstepConvergence) {
  const auto t5 = Trajectory(0.005);
  const auto t25 = Trajectory(0.0025);
  const auto t125 = Trajectory(0.00125);
  const double d1 = MaxDifference(t5, t25), d2 = MaxDifference(t25, t125);
  std::cout << "max heading difference 5 ms vs 2.5 ms: " << d1 << " rad; 2.5 vs 1.25 ms: " << d2
            << " rad (total rotation " << t5.back() << " rad)\n";
  EXPECT_LT(d1, 0.1 * kDeg);  // the 5 ms step is converged to well under the 2 deg budget
  EXPECT_LT(d2, d1);          // and the differences shrink with the step
}

TEST(HdNetwork, OptionsRejectTooLargeSubstep) {
  EXPECT_THROW(config::ParseString<HdOptions>("max_substep: 0.008\n"), config::ConfigError);
  HdOptions o;
  o.max_substep = 0.008;
  EXPECT_THROW(HdNetwork net(o), std::invalid_argument);
  const auto ok =
      config::ParseString<HdOptions>("max_substep: 0.007\ninjection: {strength: 0.2, frames: 3}\n");
  EXPECT_DOUBLE_EQ(ok.injection.strength, 0.2);
  EXPECT_EQ(ok.injection.frames, 3);
}

TEST(HdNetwork, DefaultConfigFileMatchesDefaults) {
  const char* src = std::getenv("COGMAP_SOURCE_DIR");
  const std::string path = std::string(src ? src : ".") + "/config/hd.yaml";
  if (!std::ifstream(path)) GTEST_SKIP() << path << " not found";
  const HdOptions file = config::ParseFile<HdOptions>(path);
  const HdOptions def;
  EXPECT_EQ(file.n_theta, def.n_theta);
  EXPECT_EQ(file.n_nu, def.n_nu);
  EXPECT_DOUBLE_EQ(file.J0, def.J0);
  EXPECT_DOUBLE_EQ(file.J1, def.J1);
  EXPECT_DOUBLE_EQ(file.lambda, def.lambda);
  EXPECT_DOUBLE_EQ(file.sigma_r, def.sigma_r);
  EXPECT_DOUBLE_EQ(file.max_substep, def.max_substep);
  EXPECT_DOUBLE_EQ(file.injection.strength, def.injection.strength);
  EXPECT_EQ(file.injection.frames, def.injection.frames);
  EXPECT_DOUBLE_EQ(file.injection.max_distance_m, def.injection.max_distance_m);
  EXPECT_DOUBLE_EQ(file.injection.max_yaw_deg, def.injection.max_yaw_deg);
}

TEST(HdNetwork, StepTracksYawCounterClockwise) {
  HdNetwork net(HdOptions{});
  for (int i = 1; i <= 20; ++i) net.Step(Odo(i, 0.1, 0.5), nullptr);
  // 2 s at +0.5 rad/s: +1 rad, minus the ~12 ms lag of the bump (~0.006 rad).
  EXPECT_NEAR(WrapAngle(net.Heading()), 1.0, 0.02);
  for (int i = 21; i <= 40; ++i) net.Step(Odo(i, 0.1, -0.5), nullptr);
  EXPECT_NEAR(WrapAngle(net.Heading()), 0.0, 0.02);
}

TEST(HdNetwork, LostOrZeroDtFramesRelaxWithoutVelocity) {
  HdNetwork net(HdOptions{});
  net.Step(Odo(1, 0.1, 0.5), nullptr);
  const double before = net.Heading();
  for (int i = 2; i < 12; ++i) net.Step(Odo(i, 0.1, 3.0, OdometryStatus::kLost), nullptr);
  // Only the residual motion of the bump's nu offset after a turn: well under a degree.
  EXPECT_NEAR(WrapAngle(net.Heading() - before), 0.0, 0.5 * kDeg);
  EXPECT_NEAR(net.VelocityReadout(), 0.0, 0.01);
  Odometry nan_rate = Odo(12, 0.1, std::nan(""));
  net.Step(nan_rate, nullptr);
  EXPECT_TRUE(std::isfinite(net.Heading()));

  // dt = 0 (first frame): the network still relaxes, so a random start forms its bump.
  HdNetwork fresh(RandomStart(5));
  for (int i = 0; i < 5; ++i) fresh.Step(Odo(i, 0.0, 1.0, OdometryStatus::kInitialising), nullptr);
  EXPECT_EQ(CountBumps(fresh.ThetaProfile()), 1);
}

// Rotates the activity of every nu row by `shift` theta samples.
std::vector<float> Rotated(const std::vector<float>& m, int n_theta, int shift) {
  std::vector<float> out(m.size());
  const int n_nu = static_cast<int>(m.size()) / n_theta;
  for (int k = 0; k < n_nu; ++k) {
    for (int j = 0; j < n_theta; ++j) {
      out[k * n_theta + (j + shift) % n_theta] = m[k * n_theta + j];
    }
  }
  return out;
}

TEST(HdNetwork, CalibrationReturnsDisplacedBumpLikeFig6) {
  HdNetwork net(HdOptions{});
  for (int i = 1; i <= 10; ++i) net.Step(Odo(i, 0.1, 0.3), nullptr);
  ViewActivation novel;
  novel.view_id = 42;
  novel.novel = true;
  const HdState stored_state = net.Step(Odo(11, 0.1, 0.0), &novel);
  ASSERT_EQ(net.snapshots().size(), 1u);
  EXPECT_FALSE(stored_state.calibrated);
  for (int i = 12; i < 20; ++i) net.Step(Odo(i, 0.1, 0.0), nullptr);
  const double stored = net.Heading();

  // Path-integration error: the bump displaced by 90 degrees.
  HdNetworkAccess::SetActivity(
      &net, Rotated(net.activity(), net.options().n_theta, net.options().n_theta / 4));
  ASSERT_NEAR(std::abs(WrapAngle(net.Heading() - stored)), 90 * kDeg, 1 * kDeg);
  HdNetwork control = net;

  // The view recurs on three consecutive frames, as when a car passes a known place.
  ViewActivation seen;
  seen.view_id = 42;
  seen.verified = true;  // measured at the stored pose
  const HdState s1 = net.Step(Odo(20, 0.1, 0.0), &seen);
  EXPECT_TRUE(s1.calibrated);
  EXPECT_EQ(net.injection_frames_left(), net.options().injection.frames - 1);
  const double after_one = WrapAngle(net.Heading() - stored);
  net.Step(Odo(21, 0.1, 0.0), &seen);
  net.Step(Odo(22, 0.1, 0.0), &seen);
  const double after_three = WrapAngle(net.Heading() - stored);
  std::cout << "error after 1 frame of injection " << after_one / kDeg << " deg, after 3 "
            << after_three / kDeg << " deg\n";
  EXPECT_NEAR(after_one, 0.0, 2 * kDeg);
  EXPECT_NEAR(after_three, 0.0, 0.1 * kDeg);
  EXPECT_EQ(CountBumps(net.ThetaProfile()), 1);
  for (int i = 23; i < 23 + net.options().injection.frames; ++i)
    net.Step(Odo(i, 0.1, 0.0), nullptr);
  EXPECT_EQ(net.injection_frames_left(), 0);
  EXPECT_FALSE(net.Step(Odo(30, 0.1, 0.0), nullptr).calibrated);
  EXPECT_NEAR(WrapAngle(net.Heading() - stored), 0.0, 0.1 * kDeg);

  // Control: an invalid view, or an unknown one, does not calibrate.
  ViewActivation invalid = seen;
  invalid.valid = false;
  ViewActivation unknown = seen;
  unknown.view_id = 7;
  EXPECT_FALSE(control.Step(Odo(20, 0.1, 0.0), &invalid).calibrated);
  EXPECT_FALSE(control.Step(Odo(21, 0.1, 0.0), &unknown).calibrated);
  EXPECT_NEAR(std::abs(WrapAngle(control.Heading() - stored)), 90 * kDeg, 1 * kDeg);
}

// A verified recurrence at pose B of a view stored at pose A, turned by yaw since.
ViewActivation SeenFrom(std::uint32_t id, double x, double y, double yaw) {
  ViewActivation v;
  v.view_id = id;
  v.verified = true;
  v.T_view_cur = CameraFromPlanar({x, y, yaw});
  return v;
}

// Store at A, turn on by a fractional number of theta samples to B, then inject A's snapshot
// rotated by the true A -> B yaw: the bump stays where integration put it. Unrotated (the old
// behaviour, identity measurement) the injection pulls it back towards A.
TEST(HdNetwork, CalibrationRotatesSnapshotByMeasuredYaw) {
  HdNetwork net(HdOptions{});
  for (int i = 1; i <= 5; ++i) net.Step(Odo(i, 0.1, 0.2), nullptr);
  ViewActivation novel;
  novel.view_id = 3;
  novel.novel = true;
  net.Step(Odo(6, 0.1, 0.0), &novel);
  for (int i = 7; i < 10; ++i) net.Step(Odo(i, 0.1, 0.0), nullptr);
  const double at_a = net.Heading();
  for (int i = 10; i < 14; ++i) net.Step(Odo(i, 0.1, 1.0), nullptr);  // ~0.4 rad: 16.3 samples
  for (int i = 14; i < 17; ++i) net.Step(Odo(i, 0.1, 0.0), nullptr);  // let the bump settle
  const double yaw = WrapAngle(net.Heading() - at_a);                 // the true A -> B turn
  ASSERT_NEAR(yaw, 0.4, 0.02);
  HdNetwork unrotated = net, control = net;
  const ViewActivation measured = SeenFrom(3, 1.0, 0.5, yaw), identity = SeenFrom(3, 1, 0.5, 0);
  const HdState s = net.Step(Odo(17, 0.1, 0.0), &measured);
  ASSERT_TRUE(s.calibrated);
  ASSERT_TRUE(net.last_calibration().has_value());
  EXPECT_NEAR(net.last_calibration()->measurement.yaw, yaw, 1e-9);
  const HdState u = unrotated.Step(Odo(17, 0.1, 0.0), &identity);
  ASSERT_TRUE(u.calibrated);
  control.Step(Odo(17, 0.1, 0.0), nullptr);
  const double kept = WrapAngle(net.Heading() - control.Heading());
  const double pulled = WrapAngle(unrotated.Heading() - control.Heading());
  std::cout << "rotated injection moved the bump " << kept / kDeg << " deg, unrotated "
            << pulled / kDeg << " deg\n";
  EXPECT_LT(std::abs(kept), 0.1 * kDeg);
  EXPECT_LT(pulled, -10 * kDeg);  // towards A
  EXPECT_EQ(CountBumps(net.ThetaProfile()), 1);
}

// Only a verified, near, small-turn measurement calibrates (calib::InjectionOptions gate).
TEST(HdNetwork, CalibrationGate) {
  HdNetwork net(HdOptions{});
  ViewActivation novel;
  novel.view_id = 3;
  novel.novel = true;
  net.Step(Odo(1, 0.1, 0.0), &novel);
  ViewActivation unverified = SeenFrom(3, 0, 0, 0);
  unverified.verified = false;
  EXPECT_FALSE(net.Step(Odo(2, 0.1, 0.0), &unverified).calibrated);
  const ViewActivation far = SeenFrom(3, 2.0, 1.6, 0);     // 2.56 m > 2.5 m
  const ViewActivation turned = SeenFrom(3, 0, 0, 0.6);    // 34 deg > 30 deg
  const ViewActivation near = SeenFrom(3, 2.0, 1.4, 0.5);  // 2.44 m, 29 deg
  EXPECT_FALSE(net.Step(Odo(3, 0.1, 0.0), &far).calibrated);
  EXPECT_FALSE(net.Step(Odo(4, 0.1, 0.0), &turned).calibrated);
  EXPECT_FALSE(net.last_calibration().has_value());
  EXPECT_TRUE(net.Step(Odo(5, 0.1, 0.0), &near).calibrated);
  EXPECT_EQ(net.last_calibration()->view_id, 3u);
}

TEST(HdNetwork, SerializeRoundTripContinuesBitIdentically) {
  HdOptions o;
  o.injection.frames = 3;
  HdNetwork a(o);
  ViewActivation v;
  for (int i = 1; i <= 30; ++i) {
    v.view_id = static_cast<std::uint32_t>(i % 7);
    v.novel = i < 7;
    v.verified = !v.novel;
    a.Step(Odo(i, 0.1, 0.4 * std::sin(0.2 * i)), &v);
  }
  ASSERT_GT(a.injection_frames_left(), 0);  // checkpoint in the middle of an injection
  const std::string bytes = a.SerializeState();

  HdOptions ob = RandomStart(99);
  ob.injection.frames = 3;
  HdNetwork b(ob);
  b.DeserializeState(bytes);
  EXPECT_EQ(b.SerializeState(), bytes);
  for (int i = 31; i <= 60; ++i) {
    v.view_id = static_cast<std::uint32_t>(i % 9);
    v.novel = i % 9 == 8;
    v.verified = !v.novel;
    v.T_view_cur = CameraFromPlanar({0.5, 0.2, 0.01 * (i % 5)});
    const HdState sa = a.Step(Odo(i, 0.1, 0.6 * std::cos(0.1 * i)), &v);
    const HdState sb = b.Step(Odo(i, 0.1, 0.6 * std::cos(0.1 * i)), &v);
    ASSERT_EQ(sa.activity.size(), sb.activity.size());
    ASSERT_EQ(std::memcmp(sa.activity.data(), sb.activity.data(), sa.activity.size() * 4), 0)
        << "frame " << i;
    ASSERT_EQ(sa.heading, sb.heading);
    ASSERT_EQ(sa.calibrated, sb.calibrated);
  }
}

TEST(HdNetwork, CorruptStateThrowsAndLeavesNetworkUnchanged) {
  HdNetwork a(HdOptions{});
  const std::string before = a.SerializeState();
  EXPECT_THROW(a.DeserializeState("\xff\xff\xff garbage"), std::runtime_error);
  EXPECT_THROW(a.DeserializeState(""), std::runtime_error);
  HdOptions small;
  small.n_theta = 128;
  EXPECT_THROW(a.DeserializeState(HdNetwork(small).SerializeState()), std::runtime_error);
  std::string truncated = before.substr(0, before.size() / 2);
  EXPECT_THROW(a.DeserializeState(truncated), std::runtime_error);
  EXPECT_EQ(a.SerializeState(), before);
}

TEST(HdNetwork, DeterministicForSameSeed) {
  HdNetwork a(RandomStart(11)), b(RandomStart(11)), c(RandomStart(12));
  for (int i = 0; i < 5; ++i) {
    a.Step(Odo(i, 0.1, 0.2), nullptr);
    b.Step(Odo(i, 0.1, 0.2), nullptr);
    c.Step(Odo(i, 0.1, 0.2), nullptr);
  }
  EXPECT_EQ(a.activity(), b.activity());
  EXPECT_NE(a.activity(), c.activity());
}

}  // namespace
}  // namespace cogmap::hd
