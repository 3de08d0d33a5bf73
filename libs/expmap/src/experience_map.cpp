#include "cogmap/expmap/experience_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <unordered_map>
#include <utility>

namespace cogmap::expmap {

void ReadOptions(config::Reader& r, ExpMapOptions* o) {
  r.GetEnum("odometry_source", &o->odometry_source, OdometrySourceNames());
  r.Get("vertex_distance_m", &o->vertex_distance_m, 0.01, 1000.0);
  r.Get("vertex_turn_rad", &o->vertex_turn_rad, 0.01, 2.0 * M_PI);
  r.Get("vertex_code_overlap", &o->vertex_code_overlap, 0.0, 1.0);
  r.Get("loop_overlap", &o->loop_overlap, 0.0, 1.0);
  r.Get("loop_min_active", &o->loop_min_active, 1, 1000000);
  r.Get("loop_view_window", &o->loop_view_window, 0, 1000000);
  r.Get("loop_confirm_frames", &o->loop_confirm_frames, 1, 1000);
  r.Get("loop_confirm_window", &o->loop_confirm_window, 0, 1000000);
  r.Get("loop_agree_m", &o->loop_agree_m, 0.0, 1000.0);
  r.Get("loop_agree_yaw_rad", &o->loop_agree_yaw_rad, 0.0, M_PI);
  r.Get("loop_exclude_recent", &o->loop_exclude_recent, 0, 1000000);
  r.Get("follow_hops", &o->follow_hops, 0, 1000);
  r.Get("follow_overlap", &o->follow_overlap, 0.0, 1.0);
  r.GetEnum("optimizer", &o->optimizer, OptimizerNames());
  r.Get("relax_correction", &o->relax_correction, 0.0, 0.5);
  r.Get("relax_iterations_per_frame", &o->relax_iterations_per_frame, 0, 100000);
  r.Get("relax_iterations_final", &o->relax_iterations_final, 0, 10000000);
  r.Get("ceres_max_iterations", &o->ceres_max_iterations, 1, 100000);
  r.Get("ceres_local_vertices", &o->ceres_local_vertices, 0, 100000000);
  r.Get("odom_sigma_xy_min", &o->odom_sigma_xy_min, 1e-6, 1000.0);
  r.Get("odom_sigma_xy_per_m", &o->odom_sigma_xy_per_m, 0.0, 10.0);
  r.Get("odom_sigma_yaw_min", &o->odom_sigma_yaw_min, 1e-6, 10.0);
  r.Get("odom_sigma_yaw_per_m", &o->odom_sigma_yaw_per_m, 0.0, 10.0);
  r.Get("loop_sigma_xy_min", &o->loop_sigma_xy_min, 1e-6, 1000.0);
  r.Get("loop_sigma_yaw_min", &o->loop_sigma_yaw_min, 1e-6, 10.0);
  r.GetEnum("loop_loss", &o->loop_loss, LoopLossNames());
  r.Get("loop_loss_scale", &o->loop_loss_scale, 1e-6, 1000.0);
  r.Get("bvc_closures", &o->bvc_closures);
  r.Get("bvc_confirm_matches", &o->bvc_confirm_matches, 1, 1000);
  r.Get("bvc_confirm_m", &o->bvc_confirm_m, 0.0, 1000.0);
  r.Get("bvc_confirm_yaw_rad", &o->bvc_confirm_yaw_rad, 0.0, M_PI);
  r.Get("bvc_sigma_xy", &o->bvc_sigma_xy, 1e-6, 1000.0);
  r.Get("bvc_sigma_yaw", &o->bvc_sigma_yaw, 1e-6, 10.0);
  r.Get("bvc_gate_m", &o->bvc_gate_m, 0.0, 1e9);
  r.Get("bvc_gate_per_m", &o->bvc_gate_per_m, 0.0, 10.0);
  r.Get("bvc_gate_min_yaw_rad", &o->bvc_gate_min_yaw_rad, 0.0, 4.0);
  r.Get("frame_smoothing_frames", &o->frame_smoothing_frames, 0.0, 1e6);
}

Pose2 Compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, WrapAngle(a.yaw + b.yaw)};
}

Pose2 Between(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  const double dx = b.x - a.x, dy = b.y - a.y;
  return {c * dx + s * dy, -s * dx + c * dy, WrapAngle(b.yaw - a.yaw)};
}

Pose2 PlanarMotion(const Odometry& odo, bool from_velocity) {
  if (!from_velocity) return PlanarFromCamera(odo.T_prev_cur);
  // Constant v and omega over dt: the chord of the arc points along the mid-heading.
  const double dyaw = odo.omega * odo.dt;
  const double ds = odo.v * odo.dt;
  const double chord = std::fabs(dyaw) > 1e-9 ? ds * std::sin(0.5 * dyaw) / (0.5 * dyaw) : ds;
  return {chord * std::cos(0.5 * dyaw), chord * std::sin(0.5 * dyaw), WrapAngle(dyaw)};
}

Eigen::Isometry3d CameraPose(const Pose2& pose, double z, const Eigen::Quaterniond& tilt) {
  Eigen::Isometry3d T = CameraFromPlanar(pose);
  T.linear() = T.linear() * tilt.toRotationMatrix();
  T.translation().y() = -z;  // camera y points down
  return T;
}

Eigen::Quaterniond TiltOf(const Eigen::Isometry3d& T_w_c) {
  const Eigen::Matrix3d heading = CameraFromPlanar(PlanarFromCamera(T_w_c)).linear();
  return Eigen::Quaterniond(heading.transpose() * T_w_c.linear()).normalized();
}

namespace {

Pose2 Inverse(const Pose2& p) { return Between(p, Pose2{}); }

// A verified view's measurement moved into the level (heading-only) frame of the view's frame:
// on a slope that camera is pitched, and the map's planar frames are level. The yaw stays as
// measured (the tilt changes it only to second order).
struct LevelMeasurement {
  Pose2 pose;
  double dz = 0.0;
};
LevelMeasurement Level(const PlanarViewMeasurement& m, const Eigen::Quaterniond& tilt) {
  const Eigen::Vector3d t = tilt * Eigen::Vector3d(-m.y, -m.dz, m.x);  // camera axes
  return {{t.z(), -t.x(), m.yaw}, -t.y()};
}

double Length(const Pose2& d, double dz) { return std::hypot(std::hypot(d.x, d.y), dz); }

double HeightOf(const Eigen::Isometry3d& T) { return -T.translation().y(); }

// The pitch and roll of a frame that stands on the same ground as one with `tilt`, turned by
// `yaw` against it: the turn is about the first camera's own (leaning) up axis.
Eigen::Quaterniond TiltAfterTurn(const Eigen::Quaterniond& tilt, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = tilt.toRotationMatrix() * Eigen::AngleAxisd(yaw, -Eigen::Vector3d::UnitY());
  return TiltOf(T);
}

}  // namespace

ExperienceMap::ExperienceMap(const ExpMapOptions& options) : options_(options) {}

std::uint32_t ExperienceMap::AddVertex(const Pose2& pose, double z, const PlaceCode& code,
                                       const ViewActivation& view) {
  Vertex v;
  v.id = static_cast<std::uint32_t>(vertices_.size());
  v.pose = pose;
  v.z = z;
  v.code = code.ids;
  std::sort(v.code.begin(), v.code.end());
  v.view_id = view.view_id;
  v.view_valid = view.valid;
  v.frame_seq = step_frame_;
  v.t_ns = code.t_ns;
  vertices_.push_back(std::move(v));
  links_of_.emplace_back();
  return vertices_.back().id;
}

void ExperienceMap::AddLink(std::uint32_t from, std::uint32_t to, const Pose2& delta, double dz,
                            bool loop, double sigma_xy, double sigma_yaw) {
  Link l;
  l.from = from;
  l.to = to;
  l.delta = delta;
  l.loop = loop;
  l.frame_seq = step_frame_;
  l.dz = dz;
  l.sigma_xy = sigma_xy;
  l.sigma_yaw = sigma_yaw;
  const auto id = static_cast<std::uint32_t>(links_.size());
  links_.push_back(l);
  links_of_[from].push_back(id);
  links_of_[to].push_back(id);
}

bool ExperienceMap::Linked(std::uint32_t a, std::uint32_t b) const {
  for (const std::uint32_t l : links_of_[a]) {
    if (links_[l].from == b || links_[l].to == b) return true;
  }
  return false;
}

std::vector<std::uint32_t> ExperienceMap::Reachable(std::uint32_t start, int max_hops) const {
  std::vector<bool> seen(vertices_.size(), false);
  std::vector<std::uint32_t> found{start};
  seen[start] = true;
  std::size_t ring_end = found.size();  // found[k] is `hops` links away for k < ring_end
  int hops = 0;
  for (std::size_t k = 0; k < found.size(); ++k) {
    if (k == ring_end) {
      ++hops;
      ring_end = found.size();
    }
    if (max_hops >= 0 && hops >= max_hops) break;
    for (const std::uint32_t l : links_of_[found[k]]) {
      const std::uint32_t other = links_[l].from == found[k] ? links_[l].to : links_[l].from;
      if (seen[other]) continue;
      seen[other] = true;
      found.push_back(other);
    }
  }
  return found;
}

std::uint32_t ExperienceMap::FollowKnownPath(const Pose2& pose, const PlaceCode& code) const {
  // Once a closure has put the frame on a path driven before, the next vertex of that path is a
  // few links away and a few metres ahead: standing on it keeps the frame localised between the
  // view matches, which a closure needs several of in a row. The graph neighbourhood, not the
  // whole map, keeps aliased codes far away out of reach.
  if (options_.follow_hops <= 0 || static_cast<int>(code.ids.size()) < options_.loop_min_active) {
    return kNoVertex;
  }
  std::uint32_t best = kNoVertex;
  double best_dist = options_.vertex_distance_m;
  const std::vector<std::uint32_t> near = Reachable(current_, options_.follow_hops);
  for (auto it = near.begin() + 1; it != near.end(); ++it) {  // all but the current vertex
    const Vertex& vx = vertices_[*it];
    const double dist = std::hypot(vx.pose.x - pose.x, vx.pose.y - pose.y);
    if (dist > best_dist ||
        std::fabs(WrapAngle(vx.pose.yaw - pose.yaw)) > options_.vertex_turn_rad ||
        MaxNormOverlap(code.ids, vx.code) < options_.follow_overlap) {
      continue;
    }
    best = *it;
    best_dist = dist;
  }
  return best;
}

ExperienceMap::Match ExperienceMap::FindMatch(const PlaceCode& code, const ViewActivation& view,
                                              const Pose2& pose) const {
  Match best;
  if (static_cast<int>(code.ids.size()) < options_.loop_min_active) return best;
  // A re-activated view cell says "I have been here": where the map stood when that view was
  // new must be near the vertex the place code points to. Only a verified view measures where
  // the frame stands; an unverified one cannot give the loop link its transform. So only
  // vertices within loop_view_window of a verified view's home are candidates, and the search
  // looks there alone: its cost does not grow with the map.
  if (!view.valid || view.novel || !view.verified) return best;
  const auto home = view_home_.find(view.view_id);
  if (home == view_home_.end()) return best;
  const auto window = static_cast<std::int64_t>(options_.loop_view_window);
  const std::int64_t first = std::max<std::int64_t>(0, home->second.vertex - window);
  const std::int64_t last = std::min<std::int64_t>(
      static_cast<std::int64_t>(LoopCandidateEnd()) - 1, home->second.vertex + window);
  double best_dist = 0.0;
  for (std::int64_t v = first; v <= last; ++v) {
    const Vertex& vx = vertices_[static_cast<std::size_t>(v)];
    if (static_cast<int>(vx.code.size()) < options_.loop_min_active) continue;
    const double overlap = MaxNormOverlap(code.ids, vx.code);
    if (overlap == 0.0) continue;
    const double dist = std::hypot(vx.pose.x - pose.x, vx.pose.y - pose.y);
    // Highest overlap wins; among equals the vertex nearest in the map.
    if (overlap > best.overlap || (overlap == best.overlap && dist < best_dist)) {
      best = {static_cast<std::uint32_t>(v), overlap};
      best_dist = dist;
    }
  }
  if (best.overlap < options_.loop_overlap) best.vertex = kNoVertex;
  return best;
}

std::size_t ExperienceMap::LoopCandidateEnd() const {
  const std::size_t n = vertices_.size();
  return n - std::min<std::size_t>(n, static_cast<std::size_t>(options_.loop_exclude_recent));
}

bool ExperienceMap::Confirmed(std::uint32_t vertex) {
  // A revisit is a sequence: matches of consecutive frames walk along the old path, while a
  // chance match of one frame does not continue.
  const bool continues = streak_vertex_ != kNoVertex &&
                         std::labs(static_cast<long>(vertex) - static_cast<long>(streak_vertex_)) <=
                             options_.loop_confirm_window;
  streak_ = continues ? streak_ + 1 : 1;
  streak_vertex_ = vertex;
  return streak_ >= options_.loop_confirm_frames;
}

ExperienceMap::Recognition ExperienceMap::FromView(const Match& m, const ViewActivation& view,
                                                   const PlanarViewMeasurement& measured) const {
  // The frame in the view's home H is the view's frame in H (+) the measured frame in the
  // view's frame. The first part is odometry within one vertex (a few metres), so the link
  // keeps the measurement's standard deviations.
  const ViewHome& home = view_home_.at(view.view_id);  // FindMatch found it
  const LevelMeasurement level = Level(measured, home.tilt);
  Recognition rec;
  rec.home = home.vertex;
  rec.T_home_cur = Compose(home.offset, level.pose);
  rec.z_home_cur = home.dz + level.dz;
  rec.tilt_there = TiltAfterTurn(home.tilt, measured.yaw);
  rec.sigma_xy = measured.sigma_xy;
  rec.sigma_yaw = measured.sigma_yaw;
  rec.event.overlap = m.overlap;
  rec.event.view_frame = view.view_frame_seq;
  rec.event.inliers = view.inliers;
  rec.event.source = LoopSource::kView;
  return rec;
}

std::optional<ExperienceMap::Recognition> ExperienceMap::FromBoundary(
    const BoundaryMatch& b) const {
  // A stored map's BVC codes name frames of an earlier session, whose records are gone (and
  // whose frame numbers this session may repeat): such sessions join the map through views.
  if (!options_.bvc_closures || !b.matched || loaded_map_ || b.match_frame_seq >= step_frame_) {
    return std::nullopt;
  }
  const auto f =
      std::lower_bound(frames_.begin(), frames_.end(), b.match_frame_seq,
                       [](const FrameRecord& r, std::uint64_t seq) { return r.frame_seq < seq; });
  if (f == frames_.end() || f->frame_seq != b.match_frame_seq) return std::nullopt;
  if (f->vertex >= LoopCandidateEnd()) return std::nullopt;
  // The BVC measure in the level planar frames the map's records use.
  const Pose2 measured{b.x, b.y, b.yaw};
  Recognition rec;
  rec.home = f->vertex;
  rec.T_home_cur = Compose(f->offset, measured);
  rec.z_home_cur = f->dz + b.dz;
  rec.tilt_there = TiltAfterTurn(f->tilt, b.yaw);
  rec.sigma_xy = options_.bvc_sigma_xy;
  rec.sigma_yaw = options_.bvc_sigma_yaw;
  rec.home_offset_m = std::hypot(f->offset.x, f->offset.y);
  rec.event.view_frame = b.match_frame_seq;
  rec.event.source = LoopSource::kBoundary;
  return rec;
}

bool ExperienceMap::AgreesWithMap(const Recognition& rec, const Pose2& pose) const {
  // A recognition that puts the frame where the map already has it is no new hypothesis: the
  // place code (or the boundaries), the view and the odometry agree, so it need not wait for a
  // streak of frames.
  if (options_.loop_agree_m <= 0.0) return false;
  const Pose2 there = Compose(vertices_[rec.home].pose, rec.T_home_cur);
  return std::hypot(there.x - pose.x, there.y - pose.y) <= options_.loop_agree_m &&
         std::fabs(WrapAngle(there.yaw - pose.yaw)) <= options_.loop_agree_yaw_rad;
}

double ExperienceMap::ChainLength(std::uint32_t a, std::uint32_t b,
                                  const std::function<bool(double)>& long_enough) const {
  // Dijkstra over the vertices it reaches, not an array the size of the map: it ends at b or
  // at the first distance that is long enough, so its cost is that of the neighbourhood.
  std::unordered_map<std::uint32_t, double> dist;
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  dist[a] = 0.0;
  open.emplace(0.0, a);
  while (!open.empty()) {
    const auto [d, v] = open.top();
    open.pop();
    if (v == b || long_enough(d)) return d;
    if (d > dist[v]) continue;
    for (const std::uint32_t l : links_of_[v]) {
      const Link& link = links_[l];
      const std::uint32_t other = link.from == v ? link.to : link.from;
      // A loop link is a measurement, not travel: its error is in bvc_gate_m.
      const double next = d + (link.loop ? 0.0 : Length(link.delta, link.dz));
      const auto [it, inserted] = dist.try_emplace(other, next);
      if (inserted || next < it->second) {
        it->second = next;
        open.emplace(next, other);
      }
    }
  }
  return std::numeric_limits<double>::infinity();
}

bool ExperienceMap::PassesDriftGate(const Recognition& rec, const BoundaryMatch& b,
                                    const Pose2& pose) {
  // An opposite-direction registration can slide along the street by metres with a good fit
  // (README, BVC); the map knows where the frame should be up to the VO drift since the matched
  // place, so a match far outside that is a wrong place or a slide, whatever its fitness.
  if (std::fabs(WrapAngle(b.yaw)) <= options_.bvc_gate_min_yaw_rad) return true;
  BoundaryGateCheck c;
  c.frame = step_frame_;
  c.match_frame = b.match_frame_seq;
  c.relative_yaw = b.yaw;
  const Pose2 there = Compose(vertices_[rec.home].pose, rec.T_home_cur);
  c.error_m = std::hypot(there.x - pose.x, there.y - pose.y);
  const double offset_m = std::hypot(offset_.x, offset_.y);
  const auto chain = [&](double links_m) { return links_m + rec.home_offset_m + offset_m; };
  const auto tolerance = [&](double chain_m) {
    return options_.bvc_gate_m + options_.bvc_gate_per_m * chain_m;
  };
  // The tolerance only grows with the chain: once a chain this long would admit the match, a
  // longer one cannot refuse it, so the search stops there (the check records that lower bound).
  c.chain_m = chain(
      ChainLength(current_, rec.home, [&](double d) { return c.error_m <= tolerance(chain(d)); }));
  c.tolerance_m = tolerance(c.chain_m);
  c.refused = !(c.error_m <= c.tolerance_m);
  gate_checks_.push_back(c);
  if (c.refused) boundary_streak_ = 0;  // a refused match confirms nothing, before or after
  return !c.refused;
}

bool ExperienceMap::BoundaryConfirmed(const Recognition& rec, const Pose2& pose) {
  // Matches of one revisit put the map's frames through the same correction (the drift since
  // the first pass), so consecutive matches must agree on it; a chance registration does not.
  const Pose2 there = Compose(vertices_[rec.home].pose, rec.T_home_cur);
  const Pose2 correction = Compose(there, Inverse(pose));
  const Pose2 change = Between(boundary_correction_, correction);
  const bool agrees = boundary_streak_ > 0 &&
                      std::hypot(change.x, change.y) <= options_.bvc_confirm_m &&
                      std::fabs(change.yaw) <= options_.bvc_confirm_yaw_rad;
  boundary_streak_ = agrees ? boundary_streak_ + 1 : 1;
  boundary_correction_ = correction;
  return boundary_streak_ >= options_.bvc_confirm_matches;
}

void ExperienceMap::MergeComponent(std::uint32_t home, const Pose2& T_home_cur, double z_home_cur,
                                   const Eigen::Quaterniond& tilt_there) {
  const std::vector<std::uint32_t> component = Reachable(current_, -1);
  if (std::find(component.begin(), component.end(), home) != component.end()) {
    return;  // already one graph
  }
  // A component from a new session (--load-map) has its own origin: that session's first camera
  // frame, which is turned and tilted against the stored map's. Move it rigidly in SE(3), so
  // that this frame lands where the view measurement puts it, level with the stored map (its
  // pitch and roll there are the view's, turned by the measured yaw: the same road).
  const Eigen::Isometry3d frame_now =
      CameraPose(Compose(vertices_[current_].pose, offset_), vertices_[current_].z + offset_dz_,
                 TiltOf(T_w_c_));
  const Eigen::Isometry3d frame_there = CameraPose(Compose(vertices_[home].pose, T_home_cur),
                                                   vertices_[home].z + z_home_cur, tilt_there);
  MoveComponent(component, frame_there * frame_now.inverse());
}

void ExperienceMap::MoveStep(const FrameRecord& previous, const Eigen::Isometry3d& T_there_now,
                             const std::vector<Vertex>& before, FrameRecord* frame) {
  const Vertex& v = before[previous.vertex];
  const Pose2 from = Compose(v.pose, previous.offset);
  const double from_z = v.z + previous.dz;
  const Eigen::Isometry3d T_from = T_there_now * CameraPose(from, from_z, previous.tilt);
  const Eigen::Isometry3d T_to =
      T_there_now * CameraPose(Compose(from, frame->step), from_z + frame->step_dz, frame->tilt);
  frame->step = Between(PlanarFromCamera(T_from), PlanarFromCamera(T_to));
  frame->step_dz = HeightOf(T_to) - HeightOf(T_from);
}

void ExperienceMap::MoveComponent(const std::vector<std::uint32_t>& component,
                                  const Eigen::Isometry3d& T_there_now) {
  std::vector<bool> moved(vertices_.size(), false);
  for (const std::uint32_t v : component) moved[v] = true;
  const std::vector<Vertex> before = vertices_;
  const auto move_level = [&](const Pose2& pose, double z, Pose2* out_pose, double* out_z) {
    const Eigen::Isometry3d T = T_there_now * CameraPose(pose, z, Eigen::Quaterniond::Identity());
    *out_pose = PlanarFromCamera(T);
    *out_z = HeightOf(T);
  };
  for (const std::uint32_t v : component) {
    move_level(before[v].pose, before[v].z, &vertices_[v].pose, &vertices_[v].z);
  }
  // What is stored relative to a vertex (a frame, a view's frame, a link's far end) is moved in
  // 3-D with it and expressed again in the moved, level vertex frame.
  const auto rebase = [&](std::uint32_t v, Pose2* offset, double* dz, Eigen::Quaterniond* tilt) {
    const Eigen::Isometry3d T =
        T_there_now * CameraPose(Compose(before[v].pose, *offset), before[v].z + *dz, *tilt);
    *offset = Between(vertices_[v].pose, PlanarFromCamera(T));
    *dz = HeightOf(T) - vertices_[v].z;
    *tilt = TiltOf(T);
  };
  // A frame's own VO step is moved too: the smoothing of FramePath() holds each frame to it, and
  // a step left in the session's tilted frame bends the levelled path (0.41 -> 1.23 m in height
  // on a --load-map session of synthetic 00).
  for (std::size_t i = frames_.size(); i-- > 1;) {
    if (moved[frames_[i].vertex]) MoveStep(frames_[i - 1], T_there_now, before, &frames_[i]);
  }
  for (FrameRecord& f : frames_) {
    if (moved[f.vertex]) rebase(f.vertex, &f.offset, &f.dz, &f.tilt);
  }
  for (auto& [id, home] : view_home_) {
    if (moved[home.vertex]) rebase(home.vertex, &home.offset, &home.dz, &home.tilt);
  }
  for (Link& l : links_) {
    if (!moved[l.from]) continue;
    Pose2 to_pose;
    double to_z = 0.0;
    move_level(Compose(before[l.from].pose, l.delta), before[l.from].z + l.dz, &to_pose, &to_z);
    l.delta = Between(vertices_[l.from].pose, to_pose);
    l.dz = to_z - vertices_[l.from].z;
  }
  T_w_c_ = T_there_now * T_w_c_;  // this session's odometry continues in the stored map's frame
}

bool ExperienceMap::CloseLoop(const Recognition& rec, bool keep_pose, FrameResult* result) {
  if (rec.home == current_) return false;
  MergeComponent(rec.home, rec.T_home_cur, rec.z_home_cur, rec.tilt_there);
  if (!Linked(current_, rec.home)) {
    const Pose2 delta = Compose(offset_, Inverse(rec.T_home_cur));  // home in current's frame
    const double dz = offset_dz_ - rec.z_home_cur;
    AddLink(current_, rec.home, delta, dz, true, std::max(rec.sigma_xy, options_.loop_sigma_xy_min),
            std::max(rec.sigma_yaw, options_.loop_sigma_yaw_min));
    LoopEvent e = rec.event;
    e.frame = step_frame_;
    e.matched_frame = vertices_[rec.home].frame_seq;
    e.vertex = current_;
    e.matched_vertex = rec.home;
    e.vertex_frame = vertices_[current_].frame_seq;
    e.link = delta;
    e.link_dz = dz;
    loops_.push_back(e);
    result->loop = e;
    boundary_streak_ = 0;  // the map moves: corrections measured before no longer compare
  } else {
    result->relocalised = true;
  }
  const Pose2 frame = Compose(vertices_[current_].pose, offset_);
  const double frame_z = vertices_[current_].z + offset_dz_;
  current_ = rec.home;
  if (keep_pose && result->relocalised) {
    // Where the map has the frame already agrees with the measurement: moving it there would
    // only add the measurement's noise to the frame's path.
    offset_ = Between(vertices_[current_].pose, frame);
    offset_dz_ = frame_z - vertices_[current_].z;
  } else {
    offset_ = rec.T_home_cur;  // where the measurement puts the frame: no snap onto the vertex
    offset_dz_ = rec.z_home_cur;
  }
  return true;
}

Pose2 ExperienceMap::Integrate(const Odometry& odo, double* dz) {
  const Eigen::Isometry3d before = T_w_c_;
  T_w_c_ = T_w_c_ * odo.T_prev_cur;
  *dz = before.translation().y() - T_w_c_.translation().y();  // camera y points down
  if (options_.odometry_source == OdometrySource::kVelocity) return PlanarMotion(odo, true);
  // Between the planar poses of the integrated VO, not the planar projection of the relative
  // motion: on a slope the camera's own x-z plane is tilted, and projecting the motion in it
  // shortens and turns it, so the map would leave VO.
  return Between(PlanarFromCamera(before), PlanarFromCamera(T_w_c_));
}

void ExperienceMap::Advance(const PlaceCode& code, const ViewActivation& view,
                            const PlanarViewMeasurement& measured, const BoundaryMatch& boundary,
                            FrameResult* r) {
  const Pose2 pose = Compose(vertices_[current_].pose, offset_);
  const double z = vertices_[current_].z + offset_dz_;
  const Match m = FindMatch(code, view, pose);
  r->best_overlap = m.overlap;
  if (m.vertex == kNoVertex) {
    streak_ = 0;
    streak_vertex_ = kNoVertex;
  }
  if (m.vertex != kNoVertex) {
    const bool confirmed = Confirmed(m.vertex);  // keeps the streak going either way
    const Recognition rec = FromView(m, view, measured);
    const bool agrees = !confirmed && AgreesWithMap(rec, pose);
    if ((confirmed || agrees) && m.vertex != current_ && CloseLoop(rec, agrees, r)) return;
  }
  if (const auto rec = FromBoundary(boundary); rec && PassesDriftGate(*rec, boundary, pose)) {
    // A BVC link is coarser than a view's (0.15 against 0.02 m median on synthetic 00): one
    // that agrees with the map would add error, not information, so it only moves the frame
    // onto the recognised vertex where it is already linked.
    if (AgreesWithMap(*rec, pose)) {
      if (Linked(current_, rec->home) && CloseLoop(*rec, true, r)) return;
    } else if (BoundaryConfirmed(*rec, pose) && CloseLoop(*rec, false, r)) {
      return;
    }
  }
  const Vertex& cur = vertices_[current_];
  const bool far = std::hypot(offset_.x, offset_.y) > options_.vertex_distance_m ||
                   std::fabs(offset_.yaw) > options_.vertex_turn_rad;
  const bool code_changed = static_cast<int>(code.ids.size()) >= options_.loop_min_active &&
                            MaxNormOverlap(code.ids, cur.code) < options_.vertex_code_overlap;
  if (!far && !code_changed) return;
  if (const std::uint32_t next = FollowKnownPath(pose, code); next != kNoVertex) {
    current_ = next;
    offset_ = Between(vertices_[next].pose, pose);  // the frame keeps its map pose
    offset_dz_ = z - vertices_[next].z;
    r->relocalised = true;
    return;
  }
  // Odometric links: VO's error grows with the distance driven (see config/expmap.yaml).
  const double length = Length(offset_, offset_dz_);
  const std::uint32_t id = AddVertex(pose, z, code, view);
  AddLink(current_, id, offset_, offset_dz_, false,
          options_.odom_sigma_xy_min + options_.odom_sigma_xy_per_m * length,
          options_.odom_sigma_yaw_min + options_.odom_sigma_yaw_per_m * length);
  current_ = id;
  offset_ = Pose2{};
  offset_dz_ = 0.0;
  r->new_vertex = true;
}

FrameResult ExperienceMap::Step(const Odometry& odo, const PlaceCode& code,
                                const ViewActivation& view, const HdState& hd) {
  return Step(odo, code, view, PlanarFromView(view), hd);
}

FrameResult ExperienceMap::Step(const Odometry& odo, const PlaceCode& code,
                                const ViewActivation& view, const PlanarViewMeasurement& measured,
                                const HdState& hd) {
  return Step(odo, code, view, measured, BoundaryMatch{}, hd);
}

FrameResult ExperienceMap::Step(const Odometry& odo, const PlaceCode& code,
                                const ViewActivation& view, const PlanarViewMeasurement& measured,
                                const BoundaryMatch& boundary, const HdState& /*hd*/) {
  FrameResult r;
  r.frame_seq = odo.frame_seq;
  step_frame_ = odo.frame_seq;
  double dz = 0.0;
  const Pose2 motion = Integrate(odo, &dz);
  PlaceCode sorted = code;
  std::sort(sorted.ids.begin(), sorted.ids.end());
  if (current_ == kNoVertex) {
    current_ = AddVertex(PlanarFromCamera(T_w_c_), -T_w_c_.translation().y(), sorted, view);
    offset_ = Pose2{};
    offset_dz_ = 0.0;
    r.new_vertex = true;
  } else {
    offset_ = Compose(offset_, motion);
    offset_dz_ += dz;
    Advance(sorted, view, measured, boundary, &r);
  }
  // After Advance: a frame that joined its session to the stored map moved T_w_c_.
  const Eigen::Quaterniond tilt = TiltOf(T_w_c_);
  frames_.push_back({odo.frame_seq, current_, offset_, offset_dz_, tilt, motion, dz});
  if (view.valid && view.novel) {
    view_home_[view.view_id] = {current_, offset_, offset_dz_, tilt};
  }
  if (options_.optimizer == Optimizer::kCeres) {
    if (r.loop) {
      OptimizeAround(r.loop->vertex, r.loop->matched_vertex, options_.ceres_local_vertices,
                     options_.ceres_max_iterations);
    }
  } else {
    Relax(options_.relax_iterations_per_frame);
  }
  r.vertex = current_;
  r.offset = offset_;
  r.pose = Compose(vertices_[current_].pose, offset_);
  r.vertices = vertices_.size();
  r.links = links_.size();
  return r;
}

void ExperienceMap::Finish() {
  if (options_.optimizer == Optimizer::kCeres) {
    if (!loops_.empty()) Optimize(options_.ceres_max_iterations);
  } else {
    Relax(options_.relax_iterations_final);
  }
}

void ExperienceMap::Relax(int iterations) {
  // OpenRatSLAM's iterative correction: each link moves both ends by a share of its
  // disagreement, positions, headings and heights separately (Duckett et al. 2002). The share
  // at an end is c times the link's stiffness (1 / sigma^2) relative to the stiffest link at
  // that end, so a precise loop measurement bends less than the odometric links around it;
  // with equal links it is OpenRatSLAM's c. Each share is at most c <= 0.5: no overshoot.
  if (links_.empty() || iterations <= 0) return;
  std::vector<std::array<double, 2>> stiffest(vertices_.size(), {0.0, 0.0});
  for (const Link& l : links_) {
    for (const std::uint32_t v : {l.from, l.to}) {
      stiffest[v][0] = std::max(stiffest[v][0], 1.0 / (l.sigma_xy * l.sigma_xy));
      stiffest[v][1] = std::max(stiffest[v][1], 1.0 / (l.sigma_yaw * l.sigma_yaw));
    }
  }
  const double c = options_.relax_correction;
  for (int it = 0; it < iterations; ++it) {
    for (const Link& l : links_) {
      Vertex& a = vertices_[l.from];
      Vertex& b = vertices_[l.to];
      const double w_xy = 1.0 / (l.sigma_xy * l.sigma_xy);
      const double w_yaw = 1.0 / (l.sigma_yaw * l.sigma_yaw);
      const double ca = c * w_xy / stiffest[l.from][0], cb = c * w_xy / stiffest[l.to][0];
      const Pose2 predicted = Compose(a.pose, l.delta);
      const double ex = b.pose.x - predicted.x;
      const double ey = b.pose.y - predicted.y;
      const double ez = b.z - (a.z + l.dz);
      a.pose.x += ex * ca;
      a.pose.y += ey * ca;
      a.z += ez * ca;
      b.pose.x -= ex * cb;
      b.pose.y -= ey * cb;
      b.z -= ez * cb;
      const double eyaw = WrapAngle(b.pose.yaw - predicted.yaw);
      a.pose.yaw = WrapAngle(a.pose.yaw + eyaw * c * w_yaw / stiffest[l.from][1]);
      b.pose.yaw = WrapAngle(b.pose.yaw - eyaw * c * w_yaw / stiffest[l.to][1]);
    }
  }
}

namespace {

// argmin_p sum (p_i - a_i)^2 + lambda sum_{i>0} (p_i - p_{i-1} - d_i)^2: a tridiagonal system,
// solved by the Thomas algorithm.
std::vector<double> SmoothChain(const std::vector<double>& a, const std::vector<double>& d,
                                double lambda) {
  const std::size_t n = a.size();
  std::vector<double> c(n, 0.0), r(n, 0.0), p(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double diag = 1.0 + (i > 0 ? lambda : 0.0) + (i + 1 < n ? lambda : 0.0);
    double rhs = a[i] + (i > 0 ? lambda * d[i] : 0.0) - (i + 1 < n ? lambda * d[i + 1] : 0.0);
    const double m = diag + (i > 0 ? lambda * c[i - 1] : 0.0);  // lower diagonal is -lambda
    c[i] = -lambda / m;
    r[i] = (rhs + (i > 0 ? lambda * r[i - 1] : 0.0)) / m;
  }
  for (std::size_t k = n; k-- > 0;) p[k] = r[k] - (k + 1 < n ? c[k] * p[k + 1] : 0.0);
  return p;
}

}  // namespace

std::vector<std::array<double, 4>> ExperienceMap::FramePath() const {
  const std::size_t n = frames_.size();
  std::vector<std::array<double, 4>> path(n);
  for (std::size_t i = 0; i < n; ++i) {
    const FrameRecord& f = frames_[i];
    const Pose2 p = Compose(vertices_[f.vertex].pose, f.offset);
    const double yaw = i ? path[i - 1][2] + WrapAngle(p.yaw - path[i - 1][2]) : p.yaw;
    path[i] = {p.x, p.y, yaw, vertices_[f.vertex].z + f.dz};
  }
  const double lambda = options_.frame_smoothing_frames * options_.frame_smoothing_frames;
  if (lambda <= 0.0 || n < 3) return path;
  // Each frame stands where its vertex puts it, and moves from the previous frame as its own
  // odometry says (turned by the map's heading there). Without a change of vertex onto an
  // older pass both hold exactly, and the smoothing leaves the path as it is.
  for (int axis = 0; axis < 4; ++axis) {
    std::vector<double> anchor(n), step(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      anchor[i] = path[i][static_cast<std::size_t>(axis)];
      if (i == 0) continue;
      const Pose2& s = frames_[i].step;
      const double c = std::cos(path[i - 1][2]), sn = std::sin(path[i - 1][2]);
      const std::array<double, 4> d = {c * s.x - sn * s.y, sn * s.x + c * s.y, s.yaw,
                                       frames_[i].step_dz};
      step[i] = d[static_cast<std::size_t>(axis)];
    }
    const std::vector<double> smooth = SmoothChain(anchor, step, lambda);
    for (std::size_t i = 0; i < n; ++i) path[i][static_cast<std::size_t>(axis)] = smooth[i];
  }
  return path;
}

std::vector<ExperienceMap::FramePlacement> ExperienceMap::FramePlacements() const {
  std::vector<FramePlacement> placements;
  placements.reserve(frames_.size());
  for (const auto& p : FramePath()) placements.push_back({{p[0], p[1], WrapAngle(p[2])}, p[3]});
  return placements;
}

std::vector<Pose2> ExperienceMap::FramePoses() const {
  std::vector<Pose2> poses;
  poses.reserve(frames_.size());
  for (const FramePlacement& p : FramePlacements()) poses.push_back(p.pose);
  return poses;
}

void ExperienceMap::BeginSession() {
  // The new session's odometry starts from its own first camera frame; view homes stay, so a
  // verified view of the stored map closes metrically into it.
  frames_.clear();
  loops_.clear();
  current_ = kNoVertex;
  offset_ = Pose2{};
  offset_dz_ = 0.0;
  T_w_c_ = Eigen::Isometry3d::Identity();
  streak_ = 0;
  streak_vertex_ = kNoVertex;
  boundary_streak_ = 0;
  loaded_map_ = true;
}

void ExperienceMap::RebuildLinkIndex() {
  links_of_.assign(vertices_.size(), {});
  for (std::uint32_t i = 0; i < links_.size(); ++i) {
    links_of_[links_[i].from].push_back(i);
    links_of_[links_[i].to].push_back(i);
  }
}

}  // namespace cogmap::expmap
