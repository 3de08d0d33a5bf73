#include "cogmap/expmap/experience_map.h"

#include <cogmap/eval/metrics.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

#include "cogmap/expmap/outputs.h"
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

TEST(MaxNormOverlap, SharedShareOfTheLargerCode) {
  EXPECT_DOUBLE_EQ(MaxNormOverlap({1, 2, 3, 4}, {3, 4, 5}), 0.5);
  EXPECT_DOUBLE_EQ(MaxNormOverlap({1, 2}, {}), 0.0);
  EXPECT_DOUBLE_EQ(MaxNormOverlap({7, 9}, {7, 9}), 1.0);
  EXPECT_DOUBLE_EQ(CosineOverlap({1, 2, 3, 4}, {3, 4, 5}), 2.0 / std::sqrt(12.0));
}

TEST(ExperienceMap, NewVertexByDistanceAndByCodeChange) {
  ExpMapOptions o = SingleMechanismOptions();
  o.vertex_distance_m = 2.5;
  o.loop_min_active = 2;
  ExperienceMap map(o);
  const std::vector<std::uint32_t> a{1, 2, 3, 4}, b{10, 11, 12, 13};
  std::vector<FrameResult> r;
  for (std::uint64_t f = 0; f < 4; ++f) {
    r.push_back(map.Step(Forward(f, f ? 1.0 : 0.0), Code(f, a), {}, {}));
  }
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
  ExpMapOptions o = SingleMechanismOptions();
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

TEST(ExperienceMap, OnlyVerifiedViewsOfTheCandidateClose) {
  SyntheticRouteOptions ro;
  ro.waypoints = {{100, 0}, {100, 60}, {0, 60}, {0, 0}, {100, 0}};
  const SyntheticRoute route = MakeSyntheticRoute(ro);
  const ExpMapOptions o = SingleMechanismOptions();
  ExperienceMap other_views(o), unverified(o);
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    ViewActivation v = route.views[i];
    v.view_id = static_cast<std::uint32_t>(1000000 + i);  // a view never seen before
    other_views.Step(route.odometry[i], route.codes[i], v, route.hd[i]);
    v = route.views[i];
    v.verified = false;  // a template match that failed geometric verification
    unverified.Step(route.odometry[i], route.codes[i], v, route.hd[i]);
  }
  EXPECT_TRUE(other_views.loops().empty());
  EXPECT_TRUE(unverified.loops().empty());
  EXPECT_FALSE(RunRoute(o, route).loops().empty());
}

// A route with hills (slopes up to ~6 %), pitch along the slope, some roll and turns, no
// closure: the map's frames are VO's integrated poses in all six axes.
TEST(ExperienceMap, WithoutClosureMapPosesAreVoPosesInSixAxes) {
  for (const std::string optimizer : {"relaxation", "ceres", "ceres, smoothed"}) {
    ExpMapOptions o = SingleMechanismOptions();
    o.optimizer = optimizer == "relaxation" ? Optimizer::kRelaxation : Optimizer::kCeres;
    o.follow_hops = 2;
    o.frame_smoothing_frames = optimizer == "ceres, smoothed" ? 40.0 : 0.0;
    ExperienceMap map(o);
    std::vector<Eigen::Isometry3d> vo;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (std::uint64_t f = 0; f < 600; ++f) {
      const double s = static_cast<double>(f);
      Odometry odo = Forward(f, f ? 1.0 : 0.0);
      if (f > 0) {
        // Forward 1 m, turning in S bends, pitch and roll varying with the terrain.
        const double yaw = 0.04 * std::sin(s / 40.0);
        const double pitch = 0.06 * std::cos(s / 25.0) - 0.06 * std::cos((s - 1) / 25.0);
        const double roll = 0.02 * std::sin(s / 15.0) - 0.02 * std::sin((s - 1) / 15.0);
        odo.T_prev_cur.linear() = (Eigen::AngleAxisd(yaw, -Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
                                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
                                      .toRotationMatrix();
        odo.T_prev_cur.translation() = Eigen::Vector3d(0.01, -0.03 * std::sin(s / 25.0), 1.0);
      }
      T = T * odo.T_prev_cur;
      vo.push_back(T);
      ViewActivation v;
      v.view_id = static_cast<std::uint32_t>(f);
      v.novel = true;
      map.Step(odo, Code(f, {1, 2, 3, 4, 5}), v, {});
    }
    map.Finish();
    ASSERT_GT(map.vertices().size(), 100u);
    const auto poses = MapPosesCamera(map);
    ASSERT_EQ(poses.size(), vo.size());
    double worst = 0.0, height = 0.0;
    for (std::size_t i = 0; i < vo.size(); ++i) {
      worst = std::max(worst, (poses[i].matrix() - vo[i].matrix()).cwiseAbs().maxCoeff());
      height = std::max(height, std::fabs(vo[i].translation().y()));
    }
    EXPECT_LT(worst, 1e-9) << optimizer;
    EXPECT_GT(height, 5.0);  // the route does climb
  }
}

// A street driven east (frames on y = 0), a detour north and back, then the street again 2 m
// to the left at 5 degrees: the place code and a verified view of each 4 m cell of the street
// recognise it, and the view measures the frame exactly from the ground truth.
struct TwoPasses {
  std::vector<Pose2> gt, dead_reckoning;
  std::vector<Odometry> odometry;
  std::vector<PlaceCode> codes;
  std::vector<ViewActivation> views;
};
TwoPasses MakeTwoPasses(double yaw_bias_per_m, double scale_error) {
  std::vector<std::pair<Pose2, bool>> path;  // pose, on the street
  for (int k = 0; k < 50; ++k) path.push_back({{1.0 * k, 0.0, 0.0}, true});
  for (int j = 1; j <= 10; ++j) path.push_back({{50.0, 2.0 * j, M_PI / 2}, false});
  for (int j = 1; j <= 25; ++j) path.push_back({{50.0 - 2.0 * j, 20.0, M_PI}, false});
  for (int j = 1; j <= 8; ++j) path.push_back({{0.0, 20.0 - 2.0 * j, -M_PI / 2}, false});
  const double a = 5.0 * M_PI / 180.0;
  for (int k = 0; k < 45; ++k) {
    path.push_back({{k * std::cos(a), 2.0 + k * std::sin(a), a}, true});
  }
  TwoPasses t;
  std::map<int, std::uint64_t> view_frame;  // street cell -> frame that created its view
  Pose2 dr;
  for (std::size_t f = 0; f < path.size(); ++f) {
    const Pose2& p = path[f].first;
    Pose2 step = f ? Between(path[f - 1].first, p) : Pose2{};
    step = {step.x * (1 + scale_error), step.y * (1 + scale_error),
            step.yaw + yaw_bias_per_m * std::hypot(step.x, step.y)};
    dr = Compose(dr, step);
    Odometry odo = Forward(f, 0.0);
    odo.T_prev_cur = CameraFromPlanar(step);
    ViewActivation v;
    v.frame_seq = f;
    std::vector<std::uint32_t> ids;
    const int cell = static_cast<int>(std::floor(p.x / 4.0));
    for (std::uint32_t j = 0; j < 8; ++j) {
      ids.push_back(path[f].second ? 100 * static_cast<std::uint32_t>(cell) + j
                                   : 100000 + 8 * static_cast<std::uint32_t>(f) + j);
    }
    if (!path[f].second) {
      v.view_id = 1000 + static_cast<std::uint32_t>(f);
      v.novel = true;
    } else if (view_frame.count(cell) == 0) {
      view_frame[cell] = f;
      v.view_id = static_cast<std::uint32_t>(cell);
      v.novel = true;
    } else {
      v.view_id = static_cast<std::uint32_t>(cell);
      v.verified = true;
      v.view_frame_seq = view_frame[cell];
      v.inliers = 50;
      v.T_view_cur = CameraFromPlanar(Between(path[view_frame[cell]].first, p));
      v.covariance.diagonal() << 0.01, 0.01, 0.01, 1e-4, 1e-4, 1e-4;
    }
    t.gt.push_back(p);
    t.dead_reckoning.push_back(dr);
    t.odometry.push_back(odo);
    t.codes.push_back(Code(f, ids));
    t.views.push_back(v);
  }
  return t;
}

ExperienceMap DriveTwoPasses(const TwoPasses& t, const std::string& optimizer) {
  ExpMapOptions o = SingleMechanismOptions();
  o.optimizer = *config::ValueOf(optimizer, OptimizerNames());
  o.loop_confirm_frames = 3;
  o.loop_exclude_recent = 10;
  ExperienceMap map(o);
  for (std::size_t f = 0; f < t.gt.size(); ++f) {
    map.Step(t.odometry[f], t.codes[f], t.views[f], HdState{});
  }
  map.Finish();
  return map;
}

TEST(ExperienceMap, LoopLinkHoldsTheMeasuredOffset) {
  const TwoPasses t = MakeTwoPasses(0.0, 0.0);
  const ExperienceMap map = DriveTwoPasses(t, "ceres");
  // The second pass stands 2 m off the first one's vertices, so it makes its own and links
  // each to the first pass.
  ASSERT_GE(map.loops().size(), 5u);
  EXPECT_EQ(map.loops()[0].view_frame, 0u);  // the street's first cell
  for (const LoopEvent& e : map.loops()) {
    EXPECT_EQ(e.inliers, 50u);
    EXPECT_EQ(e.vertex_frame, map.vertices()[e.vertex].frame_seq);
    EXPECT_EQ(e.matched_frame, map.vertices()[e.matched_vertex].frame_seq);
    // With exact odometry the link is the true pose of H's frame seen from C's frame (about
    // 2 m to the right and 5 degrees clockwise), not an identity.
    const Pose2 truth = Between(t.gt[e.vertex_frame], t.gt[e.matched_frame]);
    EXPECT_NEAR(e.link.x, truth.x, 1e-9);
    EXPECT_NEAR(e.link.y, truth.y, 1e-9);
    EXPECT_NEAR(e.link.yaw, truth.yaw, 1e-9);
    EXPECT_NEAR(e.link_dz, 0.0, 1e-9);
  }
  EXPECT_NEAR(map.loops()[0].link.yaw, -5.0 * M_PI / 180.0, 1e-9);
  EXPECT_LT(map.loops()[0].link.y, -1.8);
  const auto l =
      std::find_if(map.links().begin(), map.links().end(), [](const Link& k) { return k.loop; });
  ASSERT_NE(l, map.links().end());
  EXPECT_EQ(l->delta.x, map.loops()[0].link.x);
  EXPECT_DOUBLE_EQ(l->sigma_xy, 0.1);                                // measured
  EXPECT_DOUBLE_EQ(l->sigma_yaw, map.options().loop_sigma_yaw_min);  // 0.01 measured, floored
  // The frame stays where the measurement puts it, and every frame is where it truly was.
  const std::vector<Pose2> poses = map.FramePoses();
  for (std::size_t f = 0; f < poses.size(); ++f) {
    EXPECT_NEAR(poses[f].x, t.gt[f].x, 1e-6) << f;
    EXPECT_NEAR(poses[f].y, t.gt[f].y, 1e-6) << f;
    EXPECT_NEAR(WrapAngle(poses[f].yaw - t.gt[f].yaw), 0.0, 1e-6) << f;
  }
}

TEST(ExperienceMap, MeasuredClosureBeatsDriftedOdometry) {
  const TwoPasses t = MakeTwoPasses(2e-3, 0.01);  // 0.3 rad and 1.5 m off at the second pass
  const auto gt = ToCamera(t.gt);
  const double odo_ate =
      eval::AbsoluteTrajectoryError(gt, ToCamera(t.dead_reckoning), eval::AlignMode::kSe3).rmse;
  for (const std::string optimizer : {"relaxation", "ceres"}) {
    const ExperienceMap map = DriveTwoPasses(t, optimizer);
    ASSERT_GE(map.loops().size(), 5u) << optimizer;
    for (const LoopEvent& e : map.loops()) {
      // C's offset is a few metres of drifting odometry; the rest is measured.
      const Pose2 truth = Between(t.gt[e.vertex_frame], t.gt[e.matched_frame]);
      EXPECT_NEAR(e.link.x, truth.x, 0.1) << optimizer;
      EXPECT_NEAR(e.link.y, truth.y, 0.1) << optimizer;
      EXPECT_NEAR(e.link.yaw, truth.yaw, 0.02) << optimizer;
    }
    const double map_ate =
        eval::AbsoluteTrajectoryError(gt, ToCamera(map.FramePoses()), eval::AlignMode::kSe3).rmse;
    EXPECT_LT(map_ate, 0.25 * odo_ate)  // 2.12 m -> 0.18 m (relaxation), 0.19 m (Ceres) <<
                                        // optimizer << ": odometry " << odo_ate << " m, map "
        << map_ate << " m";
  }
}

class SyntheticRouteTest : public ::testing::TestWithParam<std::string> {};

TEST_P(SyntheticRouteTest, EveryClosureCorrectAndMapBeatsOdometry) {
  const SyntheticRoute route = MakeSyntheticRoute({});
  ASSERT_GT(route.gt.size(), 1500u);
  ExpMapOptions o = SingleMechanismOptions();
  o.optimizer = *config::ValueOf(std::string(GetParam()), OptimizerNames());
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

// Largest difference between a frame's step in the map and its odometry's step, m.
double LargestJump(const std::vector<Pose2>& poses, const std::vector<Odometry>& odometry) {
  double worst = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Pose2 map_step = Between(poses[i - 1], poses[i]);
    const Pose2 odo_step = PlanarMotion(odometry[i], false);
    worst = std::max(worst, std::hypot(map_step.x - odo_step.x, map_step.y - odo_step.y));
  }
  return worst;
}

TEST(ExperienceMap, SmoothedFramesMoveAsTheirOdometrySaysAndStayOnTheMap) {
  const SyntheticRoute route = MakeSyntheticRoute({});
  ExpMapOptions o = SingleMechanismOptions();
  o.follow_hops = 2;  // revisits pass from vertex to vertex of the first lap
  const ExperienceMap raw = RunRoute(o, route);
  o.frame_smoothing_frames = 40.0;
  const ExperienceMap smoothed = RunRoute(o, route);
  // A frame that steps onto the next vertex of an older lap jumps by the laps' disagreement.
  const double raw_jump = LargestJump(raw.FramePoses(), route.odometry);
  const double smooth_jump = LargestJump(smoothed.FramePoses(), route.odometry);
  EXPECT_GT(raw_jump, 0.03);  // 0.041 m
  EXPECT_LT(smooth_jump, 0.5 * raw_jump) << raw_jump << " m -> " << smooth_jump << " m";
  const auto gt = ToCamera(route.gt);
  const double raw_ate =
      eval::AbsoluteTrajectoryError(gt, ToCamera(raw.FramePoses()), eval::AlignMode::kSe3).rmse;
  const double smooth_ate =
      eval::AbsoluteTrajectoryError(gt, ToCamera(smoothed.FramePoses()), eval::AlignMode::kSe3)
          .rmse;
  EXPECT_LT(smooth_ate, 1.05 * raw_ate) << raw_ate << " m -> " << smooth_ate << " m";
  EXPECT_EQ(smoothed.FramePlacements().size(), route.gt.size());
}

TEST(ExperienceMap, VelocityOdometryStillMaps) {
  // odometry_source velocity integrates v, omega, dt instead of VO's poses (tilt and height
  // still come from VO); on flat ground both give the same map.
  const SyntheticRoute route = MakeSyntheticRoute({});
  ExpMapOptions o = SingleMechanismOptions();
  const ExperienceMap transform = RunRoute(o, route);
  o.odometry_source = OdometrySource::kVelocity;
  const ExperienceMap velocity = RunRoute(o, route);
  const auto gt = ToCamera(route.gt);
  const double a =
      eval::AbsoluteTrajectoryError(gt, ToCamera(transform.FramePoses()), eval::AlignMode::kSe3)
          .rmse;
  const double b =
      eval::AbsoluteTrajectoryError(gt, ToCamera(velocity.FramePoses()), eval::AlignMode::kSe3)
          .rmse;
  EXPECT_GE(velocity.loops().size(), 20u);
  EXPECT_NEAR(b, a, 0.2 * a) << "transform " << a << " m, velocity " << b << " m";
}

TEST(ExperienceMap, DeterministicAndStateRoundTrip) {
  SyntheticRouteOptions ro;
  ro.waypoints = {{100, 0}, {100, 60}, {0, 60}, {0, 0}, {100, 0}};
  const SyntheticRoute route = MakeSyntheticRoute(ro);
  const ExpMapOptions o = SingleMechanismOptions();
  ExperienceMap a(o), b(o);
  const std::size_t half = route.gt.size() / 2;
  for (std::size_t i = 0; i < half; ++i) {
    a.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
    b.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  const std::string state = a.SerializeState();
  EXPECT_EQ(state, b.SerializeState());
  ExperienceMap restored(o);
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

// Two laps of a block (exact odometry): the first lap is the stored map, the second session
// starts on the block's second side, so its own odometry frame is 90 degrees and 100 m off the
// map's.
SyntheticRoute TwoLaps() {
  SyntheticRouteOptions ro;
  ro.waypoints = {{100, 0}, {100, 60}, {0, 60}, {0, 0}, {100, 0}, {100, 60}, {0, 60}};
  ro.scale_error = 0.0;
  ro.yaw_bias_per_m = 0.0;
  return MakeSyntheticRoute(ro);
}

// First frame of the second lap's second side (0 if none).
std::size_t SecondSessionStart(const SyntheticRoute& route) {
  for (std::size_t i = 300; i < route.gt.size(); ++i) {
    if (route.gt[i].x > 99.0 && route.gt[i].y > 5.0) return i;
  }
  return 0;
}

// The map of the route's frames before `start` (minus a few), loaded into a new session.
ExperienceMap StoredMapNewSession(const SyntheticRoute& route, std::size_t start,
                                  const ExpMapOptions& o = SingleMechanismOptions()) {
  ExperienceMap stored(o);
  for (std::size_t i = 0; i + 5 < start; ++i) {
    stored.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  stored.Finish();
  ExperienceMap map(o);
  map.DeserializeState(stored.SerializeState());
  map.BeginSession();
  return map;
}

TEST(ExperienceMap, NewSessionInAStoredMapJoinsItsFrame) {
  const SyntheticRoute route = TwoLaps();
  const std::size_t lap = SecondSessionStart(route);
  ASSERT_GT(lap, 0u);
  ExperienceMap map = StoredMapNewSession(route, lap);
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
  // The merge and the link use the measured transform (the frame does not sit on the matched
  // vertex): 0.24 m, from the route's yaw noise (it was 8 m when closures assumed that).
  EXPECT_LT(worst, 0.5);
}

// The route of NewSessionInAStoredMapJoinsItsFrame on a hillside: flat along its first side
// (y < 2 m), then rising 5 % towards +y; camera poses with the pitch and roll of the ground,
// odometry and view measurements from them.
std::vector<Eigen::Isometry3d> OnHillside(SyntheticRoute* route) {
  constexpr double kGrade = 0.05;
  const auto sigmoid = [](double y) { return 1.0 / (1.0 + std::exp(-(y - 2.0))); };
  std::vector<Eigen::Isometry3d> T_w_c;
  for (const Pose2& p : route->gt) {
    const double slope = kGrade * sigmoid(p.y);                      // dh/dy
    const double height = kGrade * std::log1p(std::exp(p.y - 2.0));  // its integral
    Eigen::Isometry3d T = CameraFromPlanar(p);
    const double pitch = std::atan(slope * std::sin(p.yaw));  // uphill ahead: nose up
    const double roll = std::atan(slope * std::cos(p.yaw));   // uphill on the left
    T.linear() = T.linear() * (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    T.translation().y() = -height;  // camera y points down
    T_w_c.push_back(T);
  }
  for (std::size_t i = 1; i < T_w_c.size(); ++i) {
    route->odometry[i].T_prev_cur = T_w_c[i - 1].inverse() * T_w_c[i];
    ViewActivation& v = route->views[i];
    if (v.verified) v.T_view_cur = T_w_c[v.view_frame_seq].inverse() * T_w_c[i];
  }
  return T_w_c;
}

TEST(ExperienceMap, NewSessionOnAHillsideIsLevelledIntoTheStoredMap) {
  // The stored session starts on the flat, the new one on the slope facing uphill: their camera
  // frames differ by ~3 degrees in pitch, which over the new session's 300 m would put its
  // frames metres off in height if the merge moved it in the plane only. With the frame
  // smoothing on, the frames' own VO steps must be levelled too, or they bend the path back.
  for (const double smoothing_frames : {0.0, 40.0}) {
    SCOPED_TRACE("frame_smoothing_frames " + std::to_string(smoothing_frames));
    ExpMapOptions o = SingleMechanismOptions();
    o.frame_smoothing_frames = smoothing_frames;
    SyntheticRoute route = TwoLaps();
    const std::vector<Eigen::Isometry3d> T_w_c = OnHillside(&route);
    const std::size_t lap = SecondSessionStart(route);
    ASSERT_GT(lap, 0u);
    ExperienceMap map = StoredMapNewSession(route, lap, o);
    route.odometry[lap].T_prev_cur = Eigen::Isometry3d::Identity();  // a session's first frame
    // No view verifies over the session's first 120 frames, which it drives in its own frame.
    for (std::size_t i = lap; i < lap + 120 && i < route.views.size(); ++i) {
      route.views[i].verified = false;
    }
    bool closed = false;
    for (std::size_t i = lap; i < route.gt.size(); ++i) {
      closed |=
          map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]).loop.has_value();
    }
    ASSERT_TRUE(closed) << "the second session never closed into the stored map";
    // Ground truth in the stored map's frame: the first session's first camera frame.
    const std::vector<Eigen::Isometry3d> poses = MapPosesCamera(map);
    double worst_height = 0.0, worst_horizontal = 0.0, worst_tilt_deg = 0.0;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const Eigen::Isometry3d gt = T_w_c[0].inverse() * T_w_c[lap + k];
      const Eigen::Vector3d d = poses[k].translation() - gt.translation();
      worst_height = std::max(worst_height, std::fabs(d.y()));
      worst_horizontal = std::max(worst_horizontal, std::hypot(d.x(), d.z()));
      const Eigen::AngleAxisd r(gt.linear().transpose() * poses[k].linear());
      worst_tilt_deg = std::max(worst_tilt_deg, r.angle() * 180.0 / M_PI);
    }
    // Measured: 0 m, 0 m, 0 degrees, exact odometry and views. Before, moved in the plane only:
    // 0.28 m and 2.5 degrees (the later closures bending the heights back); smoothed with the
    // steps left unlevelled: 1.24 m in height.
    EXPECT_LT(worst_height, 0.15);
    EXPECT_LT(worst_horizontal, 0.1);
    EXPECT_LT(worst_tilt_deg, 0.5);
  }
}

// First frame of the second lap that stands on a first-lap vertex (exact odometry, so the map
// already has the frame where the view measures it).
std::size_t FirstFrameBackOnTheFirstLap(const ExpMapOptions& o) {
  SyntheticRouteOptions ro;
  // Streets along the middle of the code cells (4 m), so both laps see the same cells.
  ro.waypoints = {{102, 2}, {102, 62}, {2, 62}, {2, 2}, {102, 2}, {102, 62}};
  ro.scale_error = 0.0;
  ro.yaw_bias_per_m = 0.0;
  ro.yaw_noise = 0.0;
  const SyntheticRoute route = MakeSyntheticRoute(ro);
  ExperienceMap map(o);
  std::uint64_t first_view_frame = 0;  // the first frame whose view re-activates
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    const FrameResult r = map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
    if (i < 300) continue;
    if (first_view_frame == 0 && route.views[i].verified &&
        route.views[i].view_frame_seq + 300 < i) {
      first_view_frame = i;
    }
    if (map.vertices()[r.vertex].frame_seq + 300 < i) return i - first_view_frame;
  }
  return route.gt.size();
}

TEST(ExperienceMap, AMatchWhereTheMapAlreadyIsClosesWithoutAStreak) {
  ExpMapOptions o = SingleMechanismOptions();
  o.loop_confirm_frames = 6;
  // A new closure waits for six consecutive agreeing frames (27 here: the corner before the
  // old street breaks the first streak) ...
  EXPECT_GE(FirstFrameBackOnTheFirstLap(o), 5u);
  // ... unless the measurement puts the frame where the map has it already.
  o.loop_agree_m = 2.0;
  o.loop_agree_yaw_rad = 0.05;
  EXPECT_EQ(FirstFrameBackOnTheFirstLap(o), 0u);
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
  // Following does not correct the heading (only a closure does, with the measured yaw): VO
  // drifts ~0.05 deg per 100 m (synthetic 00), so the test drives with a scale error only.
  ro.yaw_bias_per_m = 0.0;
  const SyntheticRoute route = MakeSyntheticRoute(ro);
  std::size_t lap = 0;  // first frame of the second lap's second side (the first one's start
                        // differs: lap 1 starts at rest, lap 2 out of a corner)
  for (std::size_t i = 300; i < route.gt.size() && lap == 0; ++i) {
    if (route.gt[i].x > 99.0 && route.gt[i].y > 5.0) lap = i;
  }
  ExpMapOptions o = SingleMechanismOptions();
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
      "optimizer: relaxation\nloop_overlap: 0.6\nloop_loss: cauchy\n");
  EXPECT_EQ(o.optimizer, Optimizer::kRelaxation);
  EXPECT_DOUBLE_EQ(o.loop_overlap, 0.6);
  EXPECT_EQ(o.loop_loss, LoopLoss::kCauchy);
  EXPECT_THROW(config::ParseString<ExpMapOptions>("loop_heading: keep\n"), config::ConfigError);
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
  EXPECT_EQ(o.loop_loss, defaults.loop_loss);
  EXPECT_DOUBLE_EQ(o.loop_loss_scale, defaults.loop_loss_scale);
  EXPECT_DOUBLE_EQ(o.odom_sigma_xy_per_m, defaults.odom_sigma_xy_per_m);
  EXPECT_DOUBLE_EQ(o.loop_sigma_xy_min, defaults.loop_sigma_xy_min);
}

// Out along a street and back on its other side (3 m over, the opposite heading), with a yaw
// bias in the odometry: the forward camera sees other views on the way back, so only boundary
// matches (BVC) recognise the street. `bogus_every` > 0 makes every such match measure 3 m off;
// `slide_m` moves every match that far along the street (an opposite-direction registration's
// bias: consecutive matches agree with each other, not with the map).
struct OutAndBack {
  std::vector<Pose2> gt, dead_reckoning;
  std::vector<Odometry> odometry;
  std::vector<BoundaryMatch> boundary;
  std::size_t back = 0;  ///< first frame of the way back
};
OutAndBack MakeOutAndBack(int bogus_every, double slide_m = 0.0) {
  OutAndBack t;
  for (int k = 0; k <= 80; ++k) t.gt.push_back({1.0 * k, 0.0, 0.0});
  for (int j = 1; j < 8; ++j) {  // a U-turn of radius 1.5 m
    const double a = M_PI * j / 8.0;
    t.gt.push_back({80.0 + 1.5 * std::sin(a), 1.5 - 1.5 * std::cos(a), a});
  }
  t.back = t.gt.size();
  for (int k = 80; k >= 0; --k) t.gt.push_back({1.0 * k, 3.0, M_PI});
  Pose2 dr;
  int matches = 0;
  for (std::size_t f = 0; f < t.gt.size(); ++f) {
    Pose2 step = f ? Between(t.gt[f - 1], t.gt[f]) : Pose2{};
    step.yaw += 5e-4 * std::hypot(step.x, step.y);  // 0.04 rad (2.3 deg) after the turn
    dr = Compose(dr, step);
    Odometry odo = Forward(f, 0.0);
    odo.T_prev_cur = CameraFromPlanar(step);
    t.odometry.push_back(odo);
    t.dead_reckoning.push_back(dr);
    BoundaryMatch b;
    b.frame_seq = f;
    const auto outbound = static_cast<std::size_t>(std::lround(t.gt[f].x));
    if (f >= t.back && f % 3 == 0 && outbound < 60) {  // the BVC keeps the last tens of metres
      Pose2 measured = Between(t.gt[outbound], t.gt[f]);
      if (bogus_every > 0 && ++matches % bogus_every == 0) measured.x += 3.0;
      measured.x += slide_m;
      b = {f, true, outbound, measured.x, measured.y, measured.yaw, 0.0};
    }
    t.boundary.push_back(b);
  }
  return t;
}

ExperienceMap DriveOutAndBack(const OutAndBack& t, bool bvc_closures, double gate_m = 2.0) {
  ExpMapOptions o = SingleMechanismOptions();
  o.bvc_closures = bvc_closures;
  o.bvc_gate_m = gate_m;
  o.loop_exclude_recent = 10;
  ExperienceMap map(o);
  for (std::size_t f = 0; f < t.gt.size(); ++f) {
    ViewActivation v;  // every view novel: the way back looks at other facades
    v.frame_seq = f;
    v.view_id = static_cast<std::uint32_t>(f);
    v.novel = true;
    const PlaceCode code = Code(f, {static_cast<std::uint32_t>(10 * f)});
    map.Step(t.odometry[f], code, v, PlanarFromView(v), t.boundary[f], HdState{});
  }
  map.Finish();
  return map;
}

double AteOfTheWayBack(const OutAndBack& t, const std::vector<Pose2>& poses) {
  const std::vector<Pose2> gt(t.gt.begin() + static_cast<long>(t.back), t.gt.end());
  const std::vector<Pose2> est(poses.begin() + static_cast<long>(t.back), poses.end());
  return eval::AbsoluteTrajectoryError(ToCamera(gt), ToCamera(est), eval::AlignMode::kNone).rmse;
}

TEST(ExperienceMap, BoundaryMatchesCloseTheStreetDrivenTheOtherWay) {
  const OutAndBack t = MakeOutAndBack(0);
  EXPECT_TRUE(DriveOutAndBack(t, false).loops().empty());  // the views never recognise it
  const ExperienceMap map = DriveOutAndBack(t, true);
  ASSERT_FALSE(map.loops().empty());
  for (const LoopEvent& e : map.loops()) {
    EXPECT_EQ(e.source, LoopSource::kBoundary);
    EXPECT_EQ(e.inliers, 0u);
    // The link is the true pose of the matched vertex seen from the current one (turned by
    // about 180 degrees): odometry within one vertex plus the boundary measurement.
    const Pose2 truth = Between(t.gt[e.vertex_frame], t.gt[e.matched_frame]);
    EXPECT_NEAR(e.link.x, truth.x, 0.1);
    EXPECT_NEAR(e.link.y, truth.y, 0.1);
    EXPECT_NEAR(WrapAngle(e.link.yaw - truth.yaw), 0.0, 0.01);
    EXPECT_GT(std::fabs(truth.yaw), 3.0);
  }
  const double odometry = AteOfTheWayBack(t, t.dead_reckoning);
  const double mapped = AteOfTheWayBack(t, map.FramePoses());
  // 1.59 -> 0.42 m: what is left is the bend both passes share (the odometry's yaw bias).
  EXPECT_LT(mapped, 0.3 * odometry) << "odometry " << odometry << " m, map " << mapped << " m";
}

TEST(ExperienceMap, BoundaryMatchesThatDisagreeDoNotClose) {
  // Every second match 3 m off: no two consecutive matches agree on the correction.
  const OutAndBack t = MakeOutAndBack(2);
  EXPECT_TRUE(DriveOutAndBack(t, true).loops().empty());
  // With every fourth one off, the two agreeing ones in between close, with the true link.
  const OutAndBack mostly = MakeOutAndBack(4);
  const ExperienceMap map = DriveOutAndBack(mostly, true);
  ASSERT_FALSE(map.loops().empty());
  const LoopEvent& e = map.loops().front();
  const Pose2 truth = Between(mostly.gt[e.vertex_frame], mostly.gt[e.matched_frame]);
  EXPECT_NEAR(e.link.x, truth.x, 0.1);
  EXPECT_NEAR(e.link.y, truth.y, 0.1);
}

TEST(ExperienceMap, TheDriftGateRefusesBoundaryMatchesThatSlideAlongTheStreet) {
  // Every match 6 m along the street: they agree with each other, so without the gate they close
  // a link 6 m wrong. The map's own prediction is within 2 m + 0.5 % of the ~50-120 m chain.
  const OutAndBack t = MakeOutAndBack(0, 6.0);
  const ExperienceMap ungated = DriveOutAndBack(t, true, 1e9);
  ASSERT_FALSE(ungated.loops().empty());
  const LoopEvent& bad = ungated.loops().front();
  const Pose2 truth = Between(t.gt[bad.vertex_frame], t.gt[bad.matched_frame]);
  EXPECT_GT(std::hypot(bad.link.x - truth.x, bad.link.y - truth.y), 5.0);
  const ExperienceMap gated = DriveOutAndBack(t, true);
  EXPECT_TRUE(gated.loops().empty());
  const auto& checks = gated.boundary_gate_checks();
  ASSERT_FALSE(checks.empty());
  for (const BoundaryGateCheck& c : checks) {
    EXPECT_TRUE(c.refused);
    EXPECT_GT(c.error_m, c.tolerance_m);
    EXPECT_GT(c.chain_m, 40.0);  // the way out past the match, the turn, the way back to it
  }
  // The true matches pass it and close (BoundaryMatchesCloseTheStreetDrivenTheOtherWay).
  const ExperienceMap honest = DriveOutAndBack(MakeOutAndBack(0), true);
  EXPECT_FALSE(honest.loops().empty());
  for (const BoundaryGateCheck& c : honest.boundary_gate_checks()) EXPECT_FALSE(c.refused);
}

TEST(ExperienceMap, BoundaryMatchesOfAStoredSessionAreIgnored) {
  const OutAndBack t = MakeOutAndBack(0);
  ExperienceMap stored = DriveOutAndBack(t, true);
  ExpMapOptions o = SingleMechanismOptions();
  o.bvc_closures = true;
  o.loop_exclude_recent = 10;
  ExperienceMap map(o);
  map.DeserializeState(stored.SerializeState());
  map.BeginSession();
  // The stored session's frame numbers come again: a match naming one must not close.
  for (std::size_t f = 0; f < t.gt.size(); ++f) {
    ViewActivation v;
    v.frame_seq = f;
    v.view_id = static_cast<std::uint32_t>(100000 + f);
    v.novel = true;
    map.Step(t.odometry[f], Code(f, {static_cast<std::uint32_t>(7 * f + 3)}), v, PlanarFromView(v),
             t.boundary[f], HdState{});
  }
  EXPECT_TRUE(map.loops().empty());
  ExperienceMap restored(o);
  restored.DeserializeState(map.SerializeState());  // the session's kind survives a restart
  EXPECT_EQ(restored.SerializeState(), map.SerializeState());
}
}  // namespace
}  // namespace cogmap::expmap
