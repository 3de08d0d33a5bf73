#include "cogmap/expmap/synthetic_route.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "cogmap/expmap/experience_map.h"

namespace cogmap::expmap {
namespace {

std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t CellKey(const Pose2& p, double cell) {
  const auto cx = static_cast<std::int64_t>(std::floor(p.x / cell));
  const auto cy = static_cast<std::int64_t>(std::floor(p.y / cell));
  return SplitMix(SplitMix(static_cast<std::uint64_t>(cx)) ^ static_cast<std::uint64_t>(cy));
}

std::vector<std::uint32_t> CellCode(std::uint64_t key, const SyntheticRouteOptions& o,
                                    std::mt19937_64* rng) {
  std::vector<std::uint32_t> ids;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::uniform_int_distribution<std::uint32_t> any(0, o.n_cells - 1);
  for (std::uint64_t k = 0; static_cast<int>(ids.size()) < o.code_size; ++k) {
    std::uint32_t id = static_cast<std::uint32_t>(SplitMix(key + k) % o.n_cells);
    if (u01(*rng) < o.code_dropout) id = any(*rng);
    if (std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::vector<std::array<double, 2>> DefaultWaypoints() {
  // Two blocks driven so that most streets are revisited, one of them in the other direction.
  return {{150, 0}, {150, 100}, {0, 100},   {0, 0},   {150, 0}, {150, 100}, {300, 100},
          {300, 0}, {150, 0},   {150, 100}, {0, 100}, {0, 0},   {0, 100},   {150, 100}};
}

// The view's frame and the exact pose of the current one in it (localview's registration).
void MeasureView(const SyntheticRouteOptions& o, const std::vector<Pose2>& gt, const Pose2& pose,
                 std::uint64_t view_frame, ViewActivation* view) {
  view->view_frame_seq = view_frame;
  if (view->novel) return;
  view->verified = true;
  view->inliers = 100;
  view->T_view_cur = CameraFromPlanar(Between(gt[view_frame], pose));
  const double sxy2 = o.view_sigma_xy * o.view_sigma_xy;
  const double syaw2 = o.view_sigma_yaw * o.view_sigma_yaw;
  view->covariance.diagonal() << sxy2, sxy2, sxy2, syaw2, syaw2, syaw2;
}

}  // namespace

SyntheticRoute MakeSyntheticRoute(const SyntheticRouteOptions& o) {
  const auto waypoints = o.waypoints.empty() ? DefaultWaypoints() : o.waypoints;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  SyntheticRoute r;
  Pose2 pose;  // at the origin facing +X
  Pose2 dr;
  std::map<std::uint64_t, std::uint32_t> view_of_cell;
  std::vector<std::uint64_t> view_frame;  // view id -> frame that created it
  std::size_t wp = 0;
  const auto emit = [&](const Pose2& prev, std::uint64_t frame) {
    const Pose2 true_step = Between(prev, pose);
    Pose2 meas = true_step;
    if (frame > 0) {
      meas.x *= 1.0 + o.scale_error;
      meas.y *= 1.0 + o.scale_error;
      meas.yaw = WrapAngle(meas.yaw + o.yaw_bias_per_m * o.step_m + o.yaw_noise * n01(rng));
    }
    dr = Compose(dr, meas);
    Odometry odo;
    odo.frame_seq = frame;
    odo.t_ns = static_cast<std::int64_t>(std::llround(1e9 * o.dt * static_cast<double>(frame)));
    odo.dt = frame > 0 ? o.dt : 0.0;
    odo.status = frame > 0 ? OdometryStatus::kOk : OdometryStatus::kInitialising;
    if (frame > 0) {
      odo.v = std::hypot(meas.x, meas.y) / o.dt;
      odo.omega = meas.yaw / o.dt;
      odo.T_prev_cur = CameraFromPlanar(meas);
    }
    PlaceCode code;
    code.frame_seq = frame;
    code.t_ns = odo.t_ns;
    code.n_cells = o.n_cells;
    const std::uint64_t key = CellKey(pose, o.cell_m);
    code.ids = CellCode(key, o, &rng);
    ViewActivation view;
    view.frame_seq = frame;
    view.t_ns = odo.t_ns;
    const auto it = view_of_cell.find(key);
    view.novel = it == view_of_cell.end();
    view.view_id = view.novel ? static_cast<std::uint32_t>(view_of_cell.size()) : it->second;
    if (view.novel) {
      view_of_cell[key] = view.view_id;
      view_frame.push_back(frame);
    }
    MeasureView(o, r.gt, pose, view_frame[view.view_id], &view);
    HdState hd;
    hd.frame_seq = frame;
    hd.t_ns = odo.t_ns;
    hd.heading = dr.yaw;
    hd.omega = odo.omega;
    r.gt.push_back(pose);
    r.dead_reckoning.push_back(dr);
    r.odometry.push_back(odo);
    r.codes.push_back(std::move(code));
    r.views.push_back(view);
    r.hd.push_back(hd);
  };
  emit(pose, 0);
  // Lane following: steer onto the line from the previous waypoint to the next one, so that
  // every pass along a street drives (nearly) the same line, and turn a little before a corner.
  std::array<double, 2> from{0.0, 0.0};
  for (std::uint64_t frame = 1; wp < waypoints.size() && frame < 1000000; ++frame) {
    const Pose2 prev = pose;
    const auto& to = waypoints[wp];
    const double sx = to[0] - from[0], sy = to[1] - from[1];
    const double len = std::max(std::hypot(sx, sy), 1e-9);
    const double ux = sx / len, uy = sy / len;
    const double cross = -(pose.x - from[0]) * uy + (pose.y - from[1]) * ux;  // left of line > 0
    const double desired = std::atan2(uy, ux) - std::atan(cross / 5.0);
    const double turn = WrapAngle(desired - pose.yaw);
    const double max_turn = o.max_turn_per_m * o.step_m;
    pose.yaw = WrapAngle(pose.yaw + std::clamp(turn, -max_turn, max_turn));
    pose.x += o.step_m * std::cos(pose.yaw);
    pose.y += o.step_m * std::sin(pose.yaw);
    const double along = (pose.x - from[0]) * ux + (pose.y - from[1]) * uy;
    if (along > len - 8.0) {
      from = to;
      ++wp;
    }
    emit(prev, frame);
  }
  return r;
}

ExpMapOptions SingleMechanismOptions() {
  ExpMapOptions o;
  o.loop_confirm_frames = 1;
  o.loop_agree_m = 0.0;
  o.loop_agree_yaw_rad = 0.02;
  o.follow_hops = 0;
  o.frame_smoothing_frames = 0.0;
  return o;
}

}  // namespace cogmap::expmap
