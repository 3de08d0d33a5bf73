#include <cogmap/bvc/bvc_cells.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "proto/bvc.pb.h"  // generated (build tree)

namespace cogmap::bvc {
namespace {

std::int64_t CellKey(double x, double y, double cell) {
  const auto ix = static_cast<std::int64_t>(std::floor(x / cell));
  const auto iy = static_cast<std::int64_t>(std::floor(y / cell));
  // Shifted as unsigned: a left shift of a negative signed value is undefined before C++20
  // (UBSan in scripts/sanitize.sh); the keys are the same bits.
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(ix) << 32) ^
                                   (static_cast<std::uint64_t>(iy) & 0xffffffffULL));
}

// An axis (direction modulo pi) in (-pi/2, pi/2].
double WrapAxis(double a) {
  a = WrapAngle(a);
  if (a > M_PI / 2) a -= M_PI;
  if (a <= -M_PI / 2) a += M_PI;
  return a;
}

// Pose b in the frame of pose a, and its inverse: pose b of a in a's frame.
Pose2 Between(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {c * (b.x - a.x) + s * (b.y - a.y), -s * (b.x - a.x) + c * (b.y - a.y),
          WrapAngle(b.yaw - a.yaw)};
}
Pose2 Compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, WrapAngle(a.yaw + b.yaw)};
}

double KeyDistance(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

}  // namespace

std::size_t StoredPlace::MemoryBytes() const {
  return sizeof(StoredPlace) + sizeof(float) * (code.capacity() + key.capacity()) +
         map.bytes().capacity() + near_map.bytes().capacity();
}

BvcCells::BvcCells(const BvcOptions& o)
    : o_(o),
      encoder_(o.code),
      grid_(FieldGridFor(o.match, o.map.radius_m)),
      near_grid_(FieldGridFor(o.match, o.match.opposite_radius_m)) {
  if (o.map.radius_m + o.map.lag_m > o.map.trail_m + o.depth.max_depth_m ||
      o.match.opposite_radius_m + o.match.opposite_lag_m > o.map.trail_m + o.depth.max_depth_m) {
    throw std::invalid_argument("bvc.map.radius_m exceeds what the trail can have seen");
  }
  if (o.map.lag_m > 0.0 && o.match.opposite_lag_m > 0.0) {
    throw std::invalid_argument("bvc: map.lag_m and match.opposite_lag_m exclude each other");
  }
}

void BvcCells::AddPoints(const Points2& points, const Pose2& pose) {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const auto near_depth = static_cast<float>(o_.match.opposite_near_m);
  for (const auto& p : points) {
    const double x = pose.x + c * p.x() - s * p.y();
    const double y = pose.y + s * p.x() + c * p.y();
    Cell& cell = cells_[CellKey(x, y, o_.map.cell_m)];
    cell.x = static_cast<float>(x);
    cell.y = static_cast<float>(y);
    cell.seen_m = path_m_;
    cell.near = cell.near || p.x() <= near_depth;  // the depth, as DepthOptions::max_depth_m
  }
}

void BvcCells::Forget() {
  for (auto it = cells_.begin(); it != cells_.end();) {
    it = it->second.seen_m < path_m_ - o_.map.trail_m ? cells_.erase(it) : std::next(it);
  }
}

Points2 BvcCells::LocalMap() const {
  return LocalMapAround(pose_, heading_offset_, o_.map.radius_m, false);
}

Points2 BvcCells::LocalMapAround(const Pose2& pose, double heading_offset, double radius,
                                 bool near_only) const {
  // Sorted by cell so that the order (which the registration subsamples) does not depend on the
  // hash table's history: a restored model gives the same points.
  std::vector<std::pair<std::int64_t, Eigen::Vector2f>> near;
  const double c = std::cos(heading_offset), s = std::sin(heading_offset);
  const double r2 = radius * radius;
  for (const auto& [key, cell] : cells_) {
    const double dx = cell.x - pose.x, dy = cell.y - pose.y;
    if (dx * dx + dy * dy > r2 || (near_only && !cell.near)) continue;
    near.emplace_back(key, Eigen::Vector2f(static_cast<float>(c * dx - s * dy),
                                           static_cast<float>(s * dx + c * dy)));
  }
  std::sort(near.begin(), near.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  Points2 out;
  out.reserve(near.size());
  for (const auto& n : near) out.push_back(n.second);
  return out;
}

std::size_t BvcCells::PlacesMemoryBytes() const {
  std::size_t n = sizeof(StoredPlace) * (places_.capacity() - places_.size());
  for (const StoredPlace& p : places_) n += p.MemoryBytes();
  return n;
}

std::shared_ptr<const RegistrationTarget> BvcCells::TargetOf(const StoredPlace& place,
                                                             bool near) const {
  const auto hit = std::find_if(targets_.begin(), targets_.end(), [&](const CachedTarget& t) {
    return t.frame_seq == place.frame_seq && t.near == near;
  });
  CachedTarget t;
  if (hit != targets_.end()) {
    t = *hit;
    targets_.erase(hit);
  } else {
    t = {place.frame_seq, near,
         std::make_shared<const RegistrationTarget>(near ? place.near_map : place.map, o_.match)};
  }
  targets_.push_front(t);
  if (targets_.size() > static_cast<std::size_t>(o_.match.candidates)) targets_.pop_back();
  return t.target;
}

void BvcCells::Match(const StoredPlace& query, const Points2& query_points, Side side,
                     const Pose2& key_pose, const Pose2& pose, double z, BvcActivation* a,
                     bool* covered) const {
  std::vector<std::pair<double, std::size_t>> ranked;
  for (std::size_t k = 0; k < places_.size(); ++k) {
    const StoredPlace& p = places_[k];
    if (p.path_m > query.path_m - o_.match.exclude_recent_m) break;  // stored in order
    if (side != Side::kAll &&
        (std::fabs(WrapAngle(p.heading - query.heading)) > M_PI / 2) != (side == Side::kOpposite)) {
      continue;
    }
    if (side == Side::kOpposite && p.near_map.empty()) continue;
    // The key alone does not find a street driven on its other side: a few metres sideways
    // change every distance (measured on the synthetic street, bvc_test). VO says which
    // stored places can be near; the key orders them.
    const double vo_distance = std::hypot(p.x - query.x, p.y - query.y);
    if (o_.match.max_vo_distance_m > 0.0 && vo_distance > o_.match.max_vo_distance_m) continue;
    ranked.emplace_back(o_.match.rank_by_vo ? vo_distance : KeyDistance(query.key, p.key), k);
  }
  const std::size_t n = std::min<std::size_t>(ranked.size(), o_.match.candidates);
  std::partial_sort(ranked.begin(), ranked.begin() + n, ranked.end());
  for (std::size_t r = 0; r < n; ++r) {  // the attempts list the key distance either way
    ranked[r].first = KeyDistance(query.key, places_[ranked[r].second].key);
  }
  // A lagged query's frame lies behind this one: its registrations are carried here by VO.
  const bool carry = query.frame_seq != a->frame_seq;
  const Pose2 motion = Between(key_pose, pose);
  for (std::size_t r = 0; r < n; ++r) {
    const StoredPlace& cand = places_[ranked[r].second];
    const PackedMap& cand_map = side == Side::kOpposite ? cand.near_map : cand.map;
    if (static_cast<int>(cand_map.cells()) < o_.match.min_points) continue;
    const double sim =
        encoder_
            .BestShift(
                query.code, cand.code,
                static_cast<int>(std::ceil(o_.match.max_heading_error_rad / encoder_.bin_rad())))
            .second;
    if (sim < o_.match.min_code_similarity) continue;
    // The maps are allocentric, so the registration starts from the same heading; the code's
    // best shift is not used as the start: a few metres sideways it is often a bin or more off
    // (bvc_test's street).
    const Registration reg =
        Register(query_points, *TargetOf(cand, side == Side::kOpposite), 0.0, o_.match);
    ++a->tried;
    // The agent stands at (x, y) of the stored map (allocentric axes there) with heading
    // query.heading + yaw; in the stored frame's planar frame:
    const double c = std::cos(cand.heading), s = std::sin(cand.heading);
    const Pose2 registered{c * reg.x + s * reg.y, -s * reg.x + c * reg.y,
                           WrapAngle(query.heading + reg.yaw - cand.heading)};
    if (covered && std::fabs(registered.yaw) <= M_PI / 2 && reg.fitness >= o_.match.cover_fitness &&
        std::hypot(registered.x, registered.y) <= o_.match.cover_m) {
      *covered = true;
    }
    const Pose2 here = carry ? Compose(registered, motion) : registered;
    a->attempts.push_back({cand.frame_seq, here, reg.fitness, reg.margin, reg.rms_m,
                           ranked[r].first, sim, WrapAxis(reg.along_yaw - cand.heading),
                           reg.sigma_along_m, reg.sigma_across_m});
    if (!a->matched && reg.fitness > a->fitness) {  // the best attempt, for the evidence
      a->fitness = reg.fitness;
      a->margin = reg.margin;
      a->match_frame_seq = cand.frame_seq;
    }
    if (!reg.ok || std::fabs(here.yaw) > o_.match.max_relative_yaw_rad ||
        (a->matched && reg.fitness <= a->fitness)) {
      continue;
    }
    for (auto& t : a->attempts) t.accepted = false;
    a->attempts.back().accepted = true;
    a->matched = true;
    a->match_frame_seq = cand.frame_seq;
    a->pose = here;
    a->dz = z - cand.z;
    a->fitness = reg.fitness;
    a->rms_m = reg.rms_m;
    a->margin = reg.margin;
    a->key_distance = ranked[r].first;
    a->similarity = sim;
    a->along_yaw = a->attempts.back().along_yaw;
    a->sigma_along_m = reg.sigma_along_m;
    a->sigma_across_m = reg.sigma_across_m;
  }
}

BvcActivation BvcCells::Step(std::uint64_t frame_seq, std::int64_t t_ns, const Points2& points,
                             const Eigen::Isometry3d& T_w_c, double heading) {
  const Pose2 pose = PlanarFromCamera(T_w_c);
  if (started_) path_m_ += std::hypot(pose.x - pose_.x, pose.y - pose_.y);
  started_ = true;
  pose_ = pose;
  heading_offset_ = WrapAngle(heading - pose.yaw);
  AddPoints(points, pose);
  BvcActivation a;
  a.frame_seq = frame_seq;
  a.t_ns = t_ns;
  a.n_directions = o_.code.n_directions;
  a.n_distances = o_.code.n_distances;
  const double z = -T_w_c.translation().y();
  const bool lagged = o_.map.lag_m > 0.0, opposite = o_.match.opposite_lag_m > 0.0;
  if (path_m_ - last_store_m_ >= o_.match.store_every_m) {
    const Pending now{frame_seq, path_m_, heading, heading_offset_, z, pose};
    if (lagged) {
      pending_.push_back(now);
      last_store_m_ = path_m_;
    } else if (Store(now, pose, z, &a)) {  // else: a sparse map retries on the next frame
      last_store_m_ = path_m_;
      if (opposite) pending_.push_back(now);
    }
  }
  const double lag = lagged ? o_.map.lag_m : o_.match.opposite_lag_m;
  if (!pending_.empty() && path_m_ - pending_.front().path_m >= lag) {
    const Pending key = pending_.front();
    pending_.pop_front();
    if (lagged) {
      Store(key, pose, z, &a);
    } else {
      MatchOpposite(key, pose, z, &a);
    }
  }
  return a;
}

bool BvcCells::Store(const Pending& key, const Pose2& pose, double z, BvcActivation* a) {
  Forget();
  StoredPlace q;
  q.frame_seq = key.frame_seq;
  q.path_m = key.path_m;
  q.heading = key.heading;
  q.z = key.z;
  q.x = key.pose.x;
  q.y = key.pose.y;
  const Points2 points = LocalMapAround(key.pose, key.heading_offset, o_.map.radius_m, false);
  a->n_points = static_cast<std::uint32_t>(points.size());
  if (static_cast<int>(points.size()) < o_.match.min_points) return false;
  q.code = encoder_.Encode(points);
  q.key = encoder_.Key(q.code);
  const Side side = o_.match.opposite_lag_m > 0.0 ? Side::kSame : Side::kAll;
  bool covered = false;
  Match(q, points, side, key.pose, pose, z, a, o_.match.cover_m > 0.0 ? &covered : nullptr);
  a->stored = true;
  a->code = q.code;
  if (covered) return true;  // (nor is its near map made: MatchOpposite finds no place)
  q.map = PackedMap(points, grid_);
  a->kept = true;
  places_.push_back(std::move(q));
  return true;
}

void BvcCells::MatchOpposite(const Pending& key, const Pose2& pose, double z, BvcActivation* a) {
  // Pending frames are those of stored places, in order: the place is near the end.
  auto it = std::find_if(places_.rbegin(), places_.rend(),
                         [&](const StoredPlace& p) { return p.frame_seq == key.frame_seq; });
  if (it == places_.rend()) return;
  Forget();
  const Points2 near =
      LocalMapAround(key.pose, key.heading_offset, o_.match.opposite_radius_m, true);
  if (static_cast<int>(near.size()) < o_.match.min_points) return;
  Match(*it, near, Side::kOpposite, key.pose, pose, z, a);  // (never a candidate of itself)
  it->near_map = PackedMap(near, near_grid_);
}

BvcActivation BvcCells::Step(const Points2& points, const Odometry& odo, double heading) {
  T_w_c_ = T_w_c_ * odo.T_prev_cur;
  return Step(odo.frame_seq, odo.t_ns, points, T_w_c_, heading);
}

void BvcCells::BeginSession() {
  cells_.clear();
  pending_.clear();  // their maps are gone
  T_w_c_ = Eigen::Isometry3d::Identity();
  started_ = false;
  // Travel keeps counting, so every stored place is older than exclude_recent_m.
  path_m_ = places_.empty() ? path_m_
                            : std::max(path_m_, places_.back().path_m) + o_.match.exclude_recent_m;
  last_store_m_ = -1e9;
}

std::string BvcCells::SerializeState() const {
  pb::BvcState m;
  m.set_format_version(2);
  m.set_field_res_m(grid_.res_m);
  m.set_field_half_m(grid_.half_m);
  m.set_field_size(grid_.size);
  m.set_near_half_m(near_grid_.half_m);
  m.set_near_size(near_grid_.size);
  std::vector<std::int64_t> keys;
  for (const auto& kv : cells_) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  for (const std::int64_t k : keys) {
    const Cell& c = cells_.at(k);
    m.add_cell_keys(k);
    m.add_cell_xy(c.x);
    m.add_cell_xy(c.y);
    m.add_cell_seen_m(c.seen_m);
    m.add_cell_near(c.near);
  }
  for (const StoredPlace& p : places_) {
    pb::Place* q = m.add_places();
    q->set_frame_seq(p.frame_seq);
    q->set_path_m(p.path_m);
    q->set_heading(p.heading);
    q->set_x(p.x);
    q->set_y(p.y);
    q->set_z(p.z);
    *q->mutable_code() = {p.code.begin(), p.code.end()};
    *q->mutable_key() = {p.key.begin(), p.key.end()};
    q->set_map_pixels(p.map.bytes());
    q->set_map_pixel_count(p.map.pixels());
    q->set_map_cells(p.map.cells());
    q->set_near_pixels(p.near_map.bytes());
    q->set_near_pixel_count(p.near_map.pixels());
    q->set_near_cells(p.near_map.cells());
  }
  for (const Pending& p : pending_) {
    pb::Pending* q = m.add_pending();
    q->set_frame_seq(p.frame_seq);
    q->set_path_m(p.path_m);
    q->set_heading(p.heading);
    q->set_heading_offset(p.heading_offset);
    q->set_z(p.z);
    q->set_x(p.pose.x);
    q->set_y(p.pose.y);
    q->set_yaw(p.pose.yaw);
  }
  m.set_x(pose_.x);
  m.set_y(pose_.y);
  m.set_yaw(pose_.yaw);
  m.set_heading_offset(heading_offset_);
  m.set_path_m(path_m_);
  m.set_last_store_m(last_store_m_);
  m.set_started(started_);
  const Eigen::Matrix<double, 3, 4, Eigen::RowMajor> T = T_w_c_.matrix().topRows<3>();
  for (int k = 0; k < 12; ++k) m.add_t_w_c(T.data()[k]);
  return m.SerializeAsString();
}

void BvcCells::DeserializeState(const std::string& bytes) {
  pb::BvcState m;
  const auto fail = [](const std::string& why) { throw std::runtime_error("bvc state: " + why); };
  if (!m.ParseFromString(bytes)) fail("corrupt input (not a cogmap.bvc.pb.BvcState)");
  // 1: the stored maps as points; 2: packed on the registration's field grids (PackedMap).
  const std::uint32_t version = m.format_version();
  if (version != 1 && version != 2) {
    fail("format_version " + std::to_string(version) + " (this build reads 1 and 2)");
  }
  const int n_cells = m.cell_keys_size();
  if (m.cell_xy_size() != 2 * n_cells || m.cell_seen_m_size() != n_cells ||
      (m.cell_near_size() != 0 && m.cell_near_size() != n_cells)) {
    fail("cell arrays of different lengths");
  }
  const std::size_t code_size = static_cast<std::size_t>(o_.code.n_directions) *
                                static_cast<std::size_t>(o_.code.n_distances);
  // A state saved with other registration options (--load-map with another configuration):
  // its maps are repacked on this one's grids.
  const FieldGrid grid{m.field_res_m(), m.field_half_m(), m.field_size()};
  const FieldGrid near_grid{m.field_res_m(), m.near_half_m(), m.near_size()};
  if (version == 2 && (!(grid.res_m > 0.0) || grid.size <= 0 || near_grid.size <= 0)) {
    fail("no field grid");
  }
  const auto map_of = [&](const std::string& pixels, std::uint32_t n_pixels, std::uint32_t n,
                          const FieldGrid& saved, const FieldGrid& now) {
    try {
      return PackedMap(pixels, n_pixels, n, saved).OnGrid(now);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("bvc state: ") + e.what());
    }
  };
  std::vector<StoredPlace> places;
  for (const pb::Place& q : m.places()) {
    if (q.code_size() != static_cast<int>(code_size) || q.key_size() != o_.code.n_distances ||
        q.points_size() % 2 != 0 || q.near_points_size() % 2 != 0) {
      fail("a stored place does not fit the configured code");
    }
    StoredPlace p{q.frame_seq(),
                  q.path_m(),
                  q.heading(),
                  q.x(),
                  q.y(),
                  q.z(),
                  {q.code().begin(), q.code().end()},
                  {q.key().begin(), q.key().end()},
                  {},
                  {}};
    if (version == 1) {  // packed as they would have been registered: the same fields
      Points2 points, near;
      for (int k = 0; k < q.points_size(); k += 2)
        points.emplace_back(q.points(k), q.points(k + 1));
      for (int k = 0; k < q.near_points_size(); k += 2)
        near.emplace_back(q.near_points(k), q.near_points(k + 1));
      p.map = PackedMap(points, grid_);
      if (!near.empty()) p.near_map = PackedMap(near, near_grid_);
    } else {
      p.map = map_of(q.map_pixels(), q.map_pixel_count(), q.map_cells(), grid, grid_);
      p.near_map =
          map_of(q.near_pixels(), q.near_pixel_count(), q.near_cells(), near_grid, near_grid_);
    }
    places.push_back(std::move(p));
  }
  if (m.t_w_c_size() != 12) fail("T_w_c is not 12 numbers");
  Eigen::Isometry3d T_w_c = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 3, 4, Eigen::RowMajor> T;
  for (int k = 0; k < 12; ++k) T.data()[k] = m.t_w_c(k);
  T_w_c.matrix().topRows<3>() = T;
  std::unordered_map<std::int64_t, Cell> cells;
  for (int k = 0; k < n_cells; ++k) {
    cells[m.cell_keys(k)] = {m.cell_xy(2 * k), m.cell_xy(2 * k + 1), m.cell_seen_m(k),
                             m.cell_near_size() != 0 && m.cell_near(k)};
  }
  std::deque<Pending> pending;
  for (const pb::Pending& q : m.pending()) {
    pending.push_back({q.frame_seq(),
                       q.path_m(),
                       q.heading(),
                       q.heading_offset(),
                       q.z(),
                       {q.x(), q.y(), q.yaw()}});
  }
  cells_ = std::move(cells);
  places_ = std::move(places);
  targets_.clear();  // of the places replaced
  pending_ = std::move(pending);
  pose_ = {m.x(), m.y(), m.yaw()};
  heading_offset_ = m.heading_offset();
  path_m_ = m.path_m();
  last_store_m_ = m.last_store_m();
  started_ = m.started();
  T_w_c_ = T_w_c;
}

}  // namespace cogmap::bvc
