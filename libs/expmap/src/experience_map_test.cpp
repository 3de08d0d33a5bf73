#include "cogmap/expmap/experience_map.h"

#include <cogmap/eval/metrics.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "cogmap/expmap/synthetic_route.h"

namespace cogmap::expmap {
namespace {

std::vector<Eigen::Isometry3d> ToCamera(const std::vector<Pose2>& p) {
  std::vector<Eigen::Isometry3d> out;
  for (const auto& x : p) out.push_back(CameraFromPlanar(x));
  return out;
}

ExperienceMap RunRoute(const ExpMapOptions& o, const SyntheticRoute& route) {
  ExperienceMap map(o);
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  map.Finish();
  return map;
}

Odometry Forward(std::uint64_t frame, double metres, double yaw = 0.0) {
  Odometry o;
  o.frame_seq = frame;
  o.dt = 0.1;
  o.v = metres / 0.1;
  o.omega = yaw / 0.1;
  o.T_prev_cur = CameraFromPlanar({metres, 0.0, yaw});
  return o;
}

PlaceCode Code(std::uint64_t frame, std::vector<std::uint32_t> ids) {
  PlaceCode c;
  c.frame_seq = frame;
  c.ids = std::move(ids);
  return c;
}

TEST(PlanarAlgebra, ComposeAndBetweenAreInverse) {
  const Pose2 a{1.0, -2.0, 0.7}, b{-3.0, 0.5, -2.9};
  const Pose2 c = Compose(a, Between(a, b));
  EXPECT_NEAR(c.x, b.x, 1e-12);
  EXPECT_NEAR(c.y, b.y, 1e-12);
  EXPECT_NEAR(c.yaw, b.yaw, 1e-12);
}

TEST(PlanarAlgebra, VelocityAndTransformMotionAgreeOnAnArc) {
  Odometry o;
  o.dt = 0.1;
  o.v = 10.0;
  o.omega = 1.0;  // 1 m along an arc of radius 10 m, 0.1 rad
  const Pose2 arc{10.0 * std::sin(0.1), 10.0 * (1 - std::cos(0.1)), 0.1};
  o.T_prev_cur = CameraFromPlanar(arc);
  const Pose2 a = PlanarMotion(o, true), b = PlanarMotion(o, false);
  EXPECT_NEAR(a.x, arc.x, 1e-9);
  EXPECT_NEAR(a.y, arc.y, 1e-9);
  EXPECT_NEAR(b.x, arc.x, 1e-9);
  EXPECT_NEAR(b.yaw, 0.1, 1e-9);
}

TEST(CodeOverlap, SharedShareOfTheLargerCode) {
  EXPECT_DOUBLE_EQ(CodeOverlap({1, 2, 3, 4}, {3, 4, 5}), 0.5);
  EXPECT_DOUBLE_EQ(CodeOverlap({1, 2}, {}), 0.0);
  EXPECT_DOUBLE_EQ(CodeOverlap({7, 9}, {7, 9}), 1.0);
}

TEST(ExperienceMap, NewVertexByDistanceAndByCodeChange) {
  ExpMapOptions o;
  o.vertex_distance_m = 2.5;
  o.loop_min_active = 2;
  ExperienceMap map(o);
  const std::vector<std::uint32_t> a{1, 2, 3, 4}, b{10, 11, 12, 13};
  std::vector<FrameResult> r;
  for (std::uint64_t f = 0; f < 4; ++f) r.push_back(map.Step(Forward(f, 1.0), Code(f, a), {}, {}));
  // Frame 0 makes vertex 0; after 3 m (frame 3) the distance rule makes vertex 1.
  EXPECT_TRUE(r[0].new_vertex);
  EXPECT_FALSE(r[2].new_vertex);
  EXPECT_TRUE(r[3].new_vertex);
  const auto code_change = map.Step(Forward(4, 0.1), Code(4, b), {}, {});
  EXPECT_TRUE(code_change.new_vertex);
  EXPECT_EQ(map.vertices().size(), 3u);
  EXPECT_EQ(map.links().size(), 2u);
  EXPECT_NEAR(map.vertices()[1].pose.x, 3.0, 1e-9);
}

TEST(ExperienceMap, RecentVerticesAreNeverLoopCandidates) {
  ExpMapOptions o;
  o.vertex_distance_m = 1.0;
  o.loop_exclude_recent = 100;
  o.loop_min_active = 1;
  ExperienceMap map(o);
  // Driving up and down a 5 m corridor with the same code everywhere.
  for (std::uint64_t f = 0; f < 60; ++f) {
    map.Step(Forward(f, (f / 5) % 2 ? -1.5 : 1.5), Code(f, {5, 6, 7}), {}, {});
  }
  EXPECT_TRUE(map.loops().empty());
}

TEST(ExperienceMap, RequiringTheViewBlocksClosuresWithOtherViews) {
  SyntheticRouteOptions ro;
  ro.waypoints = {{100, 0}, {100, 60}, {0, 60}, {0, 0}, {100, 0}};
  const SyntheticRoute route = MakeSyntheticRoute(ro);
  ExpMapOptions o;
  o.loop_require_view = true;
  ExperienceMap map(o);
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    ViewActivation v = route.views[i];
    v.view_id = static_cast<std::uint32_t>(1000000 + i);  // a view never seen before
    map.Step(route.odometry[i], route.codes[i], v, route.hd[i]);
  }
  EXPECT_TRUE(map.loops().empty());
  EXPECT_FALSE(RunRoute(o, route).loops().empty());
}

class SyntheticRouteTest : public ::testing::TestWithParam<std::string> {};

TEST_P(SyntheticRouteTest, EveryClosureCorrectAndMapBeatsOdometry) {
  const SyntheticRoute route = MakeSyntheticRoute({});
  ASSERT_GT(route.gt.size(), 1500u);
  ExpMapOptions o;
  o.optimizer = GetParam();
  const ExperienceMap map = RunRoute(o, route);
  ASSERT_GE(map.loops().size(), 20u);
  for (const LoopEvent& e : map.loops()) {
    const Pose2& a = route.gt[e.frame];
    const Pose2& b = route.gt[e.matched_frame];
    EXPECT_LE(std::hypot(a.x - b.x, a.y - b.y), 10.0) << "frame " << e.frame;
    EXPECT_GE(e.frame, e.matched_frame + 100);
  }
  ASSERT_EQ(map.frames().size(), route.gt.size());
  const auto gt = ToCamera(route.gt);
  const double odo_ate =
      eval::AbsoluteTrajectoryError(gt, ToCamera(route.dead_reckoning), eval::AlignMode::kSe3).rmse;
  const double map_ate =
      eval::AbsoluteTrajectoryError(gt, ToCamera(map.FramePoses()), eval::AlignMode::kSe3).rmse;
  EXPECT_LT(map_ate, 0.75 * odo_ate) << "odometry " << odo_ate << " m, map " << map_ate << " m";
}

INSTANTIATE_TEST_SUITE_P(Optimizers, SyntheticRouteTest, ::testing::Values("relaxation", "ceres"));

TEST(ExperienceMap, DeterministicAndStateRoundTrip) {
  SyntheticRouteOptions ro;
  ro.waypoints = {{100, 0}, {100, 60}, {0, 60}, {0, 0}, {100, 0}};
  const SyntheticRoute route = MakeSyntheticRoute(ro);
  ExperienceMap a, b;
  const std::size_t half = route.gt.size() / 2;
  for (std::size_t i = 0; i < half; ++i) {
    a.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
    b.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  const std::string state = a.SerializeState();
  EXPECT_EQ(state, b.SerializeState());
  ExperienceMap restored;
  restored.DeserializeState(state);
  EXPECT_EQ(restored.SerializeState(), state);
  // The restored map continues exactly as the original.
  for (std::size_t i = half; i < route.gt.size(); ++i) {
    a.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
    restored.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  EXPECT_EQ(restored.SerializeState(), a.SerializeState());
  EXPECT_FALSE(a.loops().empty());
}

TEST(ExperienceMap, NewSessionInAStoredMapJoinsItsFrame) {
  // Two laps of a block; the first lap is the stored map, the second session starts on the
  // block's second side, so its own odometry frame is 90 degrees and 100 m off the map's.
  SyntheticRouteOptions ro;
  ro.waypoints = {{100, 0}, {100, 60}, {0, 60}, {0, 0}, {100, 0}, {100, 60}, {0, 60}};
  ro.scale_error = 0.0;
  ro.yaw_bias_per_m = 0.0;
  const SyntheticRoute route = MakeSyntheticRoute(ro);
  std::size_t lap = 0;  // first frame of the second lap's second side
  for (std::size_t i = 300; i < route.gt.size() && lap == 0; ++i) {
    if (route.gt[i].x > 99.0 && route.gt[i].y > 5.0) lap = i;
  }
  ASSERT_GT(lap, 0u);
  ExperienceMap stored;
  for (std::size_t i = 0; i + 5 < lap; ++i) {
    stored.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  stored.Finish();
  ExperienceMap map;
  map.DeserializeState(stored.SerializeState());
  map.BeginSession();
  std::size_t first_loop = 0;
  for (std::size_t i = lap; i < route.gt.size(); ++i) {
    const FrameResult r = map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
    if (r.loop && first_loop == 0) first_loop = i;
  }
  ASSERT_GT(first_loop, 0u) << "the second session never closed into the stored map";
  EXPECT_LT(first_loop, lap + 60) << "closure came late";
  // Every frame of the session, before and after its first closure, is now in the map's frame.
  const std::vector<Pose2> poses = map.FramePoses();
  ASSERT_EQ(poses.size(), route.gt.size() - lap);
  double worst = 0.0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Pose2& g = route.gt[lap + k];
    worst = std::max(worst, std::hypot(poses[k].x - g.x, poses[k].y - g.y));
  }
  EXPECT_LT(worst, 8.0);
}

// Second lap of a block whose views are recognised only along the first 20 m of its second
// side (the camera sees something else later): returns, for each second-lap frame, whether it
// stands on a first-lap vertex within 6 m of its true position, and counts the wrong ones.
struct SecondLap {
  int frames = 0;
  int on_first_lap = 0;
  int wrong = 0;
};
SecondLap DriveSecondLap(int follow_hops) {
  SyntheticRouteOptions ro;
  ro.waypoints = {{100, 0}, {100, 60}, {0, 60}, {0, 0}, {100, 0}, {100, 60}, {0, 60}, {0, 0}};
  // A closure keeps the frame's heading and following does not correct it: with the route's
  // default yaw bias (0.1 rad per lap) the frame leaves the old path sideways after ~30 m. VO
  // drifts ~0.05 deg per 100 m (synthetic 00), so the test drives with a scale error only.
  ro.yaw_bias_per_m = 0.0;
  const SyntheticRoute route = MakeSyntheticRoute(ro);
  std::size_t lap = 0;  // first frame of the second lap's second side (the first one's start
                        // differs: lap 1 starts at rest, lap 2 out of a corner)
  for (std::size_t i = 300; i < route.gt.size() && lap == 0; ++i) {
    if (route.gt[i].x > 99.0 && route.gt[i].y > 5.0) lap = i;
  }
  ExpMapOptions o;
  o.loop_require_view = true;
  o.loop_confirm_frames = 6;
  o.follow_hops = follow_hops;
  ExperienceMap map(o);
  SecondLap s;
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    ViewActivation v = route.views[i];
    if (i >= lap + 20) {  // a view never seen before
      v.view_id = static_cast<std::uint32_t>(1000000 + i);
      v.novel = true;
    }
    const FrameResult r = map.Step(route.odometry[i], route.codes[i], v, route.hd[i]);
    if (i < lap + 30) continue;  // the closure needs a few frames
    ++s.frames;
    const std::uint64_t made = map.vertices()[r.vertex].frame_seq;
    if (made >= lap) continue;
    ++s.on_first_lap;
    const Pose2& a = route.gt[i];
    const Pose2& b = route.gt[made];
    s.wrong += std::hypot(a.x - b.x, a.y - b.y) > 6.0 ? 1 : 0;
  }
  return s;
}

TEST(ExperienceMap, FollowingAKnownPathStaysLocalisedBetweenViewMatches) {
  const SecondLap follow = DriveSecondLap(2);
  const SecondLap no_follow = DriveSecondLap(0);
  ASSERT_GT(follow.frames, 150);
  // Without following, a frame leaves the old path at the first vertex after the last view match.
  EXPECT_LT(no_follow.on_first_lap, follow.frames / 10);
  EXPECT_GT(follow.on_first_lap, follow.frames * 9 / 10);
  EXPECT_EQ(follow.wrong, 0);
}

TEST(ExperienceMap, CorruptStateThrowsAndLeavesMapUnchanged) {
  ExperienceMap map;
  for (std::uint64_t f = 0; f < 20; ++f) map.Step(Forward(f, 1.0), Code(f, {1, 2, 3, 4}), {}, {});
  const std::string before = map.SerializeState();
  std::string bad = before;
  bad.resize(bad.size() / 2);
  EXPECT_THROW(map.DeserializeState(bad), std::runtime_error);
  EXPECT_THROW(map.DeserializeState("\xff\xff\xff garbage"), std::runtime_error);
  EXPECT_EQ(map.SerializeState(), before);
}

TEST(ExperienceMap, OptionsFromYaml) {
  const auto o = config::ParseString<ExpMapOptions>(
      "optimizer: ceres\nloop_overlap: 0.6\nloop_require_view: true\n");
  EXPECT_EQ(o.optimizer, "ceres");
  EXPECT_DOUBLE_EQ(o.loop_overlap, 0.6);
  EXPECT_TRUE(o.loop_require_view);
  EXPECT_THROW(config::ParseString<ExpMapOptions>("optimiser: ceres\n"), config::ConfigError);
  EXPECT_THROW(config::ParseString<ExpMapOptions>("loop_overlap: 2\n"), config::ConfigError);
}

}  // namespace
}  // namespace cogmap::expmap

namespace cogmap::expmap {
namespace {
TEST(ExperienceMap, DefaultConfigFileParses) {
  const char* src = std::getenv("COGMAP_SOURCE_DIR");
  if (!src) GTEST_SKIP() << "COGMAP_SOURCE_DIR not set";
  const auto o = config::ParseFile<ExpMapOptions>(std::string(src) + "/config/expmap.yaml");
  const ExpMapOptions defaults;
  EXPECT_EQ(o.optimizer, defaults.optimizer);
  EXPECT_DOUBLE_EQ(o.loop_overlap, defaults.loop_overlap);
  EXPECT_EQ(o.loop_heading, defaults.loop_heading);
}
}  // namespace
}  // namespace cogmap::expmap
