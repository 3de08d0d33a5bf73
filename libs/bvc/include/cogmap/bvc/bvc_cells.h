#pragma once
// The BVC region's model: per frame, the stereo boundary points join the local boundary map
// (placed with the integrated VO); every store_every_m of travel the map is encoded as a BVC
// population and stored, keyed by the frame. A stored frame is also a query: the stored codes
// nearest by the rotation-invariant key are registered to the current local map, and the best
// registration that passes the fitness and ambiguity checks is a measured place recognition.
// Nothing flows back from the map: the experience map finds the vertex from the frame.
#include <cogmap/bvc/boundary.h>
#include <cogmap/core/types.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace cogmap::bvc {

// One stored code registered to the current map (a candidate of the retrieval), accepted or not.
struct BvcAttempt {
  std::uint64_t frame_seq = 0;  ///< the candidate's frame
  Pose2 pose;                   ///< this frame in the candidate's planar frame, as registered
  double fitness = 0.0, margin = 0.0, rms_m = 0.0;
  double key_distance = 0.0, similarity = 0.0;
  /// The registration's uncertainty (Registration::along_yaw, sigma_*), the axis in the
  /// candidate's planar frame, in (-pi/2, pi/2].
  double along_yaw = 0.0, sigma_along_m = 0.0, sigma_across_m = 0.0;
  bool accepted = false;  ///< the published match
};

struct BvcActivation {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  /// A code was made on this frame and registered (published, in bvc_codes.csv) ...
  bool stored = false;
  /// ... and kept among the stored places (false: a stored place already covers it,
  /// MatchOptions::cover_m).
  bool kept = false;
  bool matched = false;               ///< a stored code was recognised and registered
  std::uint64_t match_frame_seq = 0;  ///< the frame whose code matched
  /// This frame's planar pose in the planar frame of match_frame_seq (x forward, y left).
  Pose2 pose;
  double dz = 0.0;  ///< height gain from the matched frame (VO; BVC do not measure it)
  int tried = 0;    ///< candidates registered
  /// Of the match; with no match, of the best registration tried (match_frame_seq is then its
  /// candidate's frame).
  double fitness = 0.0;  ///< inlier share of the registration
  double rms_m = 0.0;
  double margin = 0.0;
  double key_distance = 0.0;  ///< of the matched candidate
  double similarity = 0.0;    ///< best-shift cosine of the codes
  /// Of the match: the least-determined axis of its translation (in match_frame_seq's planar
  /// frame, rad, in (-pi/2, pi/2]; along a street, the street's direction) and the spread of
  /// the registration poses that fit about as well along and across it (m, 1-sigma-like).
  double along_yaw = 0.0, sigma_along_m = 0.0, sigma_across_m = 0.0;
  std::uint32_t n_points = 0;  ///< cells of the current local map
  int n_directions = 0, n_distances = 0;
  std::vector<float> code;  ///< the population ([dir][dist]); empty unless stored
  /// Every registration of this frame in the order tried (the acceptance thresholds' inputs:
  /// the region's bvc.csv, whose precision-recall curve the report draws).
  std::vector<BvcAttempt> attempts;
};

// A stored code and the local map it was made from.
struct StoredPlace {
  std::uint64_t frame_seq = 0;
  double path_m = 0.0;      ///< travel when stored
  double heading = 0.0;     ///< allocentric heading of the agent, rad
  double x = 0.0, y = 0.0;  ///< VO planar position, m
  double z = 0.0;           ///< VO height, m
  std::vector<float> code, key;
  PackedMap map;  ///< the local map (allocentric, relative to the agent), as registered to
  /// MatchOptions::opposite_lag_m: the cells seen from near, centred on the frame, allocentric
  /// (empty until opposite_lag_m of travel after the frame, or when too few)
  PackedMap near_map;
  std::size_t MemoryBytes() const;  ///< what it holds, heap included
};

class BvcCells {
 public:
  explicit BvcCells(const BvcOptions& o);
  // One frame: its boundary points (BoundaryPoints), the integrated VO camera pose and the
  // allocentric heading (HD). Deterministic.
  BvcActivation Step(std::uint64_t frame_seq, std::int64_t t_ns, const Points2& points,
                     const Eigen::Isometry3d& T_w_c, double heading);
  // The same, integrating the frame's VO motion (odo.T_prev_cur) into the camera pose (the
  // region process's way; the pose is part of the state).
  BvcActivation Step(const Points2& points, const Odometry& odo, double heading);
  // The local map now: allocentric cells within radius_m, relative to the agent.
  Points2 LocalMap() const;
  const std::vector<StoredPlace>& places() const { return places_; }
  std::size_t PlacesMemoryBytes() const;  ///< of places()
  const BvcEncoder& encoder() const { return encoder_; }

  // For a later run in a stored map (--load-map): keeps the stored places, forgets the boundary
  // map and the odometry (the new session's world frame is another one).
  void BeginSession();

  std::string SerializeState() const;
  // Throws std::runtime_error on corrupt input, leaving the model unchanged.
  void DeserializeState(const std::string& bytes);

 private:
  struct Cell {
    float x = 0.0f, y = 0.0f;  ///< world planar position of the last point in it
    double seen_m = 0.0;       ///< path length when last seen
    bool near = false;         ///< a point at most MatchOptions::opposite_near_m deep fell in it
  };
  // A frame waiting for a map lag_m (its code, MapOptions::lag_m) or opposite_lag_m (its near
  // map, MatchOptions) of travel later.
  struct Pending {
    std::uint64_t frame_seq = 0;
    double path_m = 0.0, heading = 0.0, heading_offset = 0.0, z = 0.0;
    Pose2 pose;  ///< VO planar pose
  };
  void AddPoints(const Points2& points, const Pose2& pose);
  void Forget();
  // Cells within `radius` of `pose` (all or the near ones), allocentric, relative to it.
  Points2 LocalMapAround(const Pose2& pose, double heading_offset, double radius,
                         bool near_only) const;
  // Which stored places a query registers to, and on which of their maps.
  enum class Side { kAll, kSame, kOpposite };
  // Stores the code of `key` (false: too few cells) and registers it.
  bool Store(const Pending& key, const Pose2& pose, double z, BvcActivation* a);
  // Registers the near map of the stored place of `key` to the opposite-direction places.
  void MatchOpposite(const Pending& key, const Pose2& pose, double z, BvcActivation* a);
  // Registers `query` (its map query_points) to the candidates of `side`. The attempts are of
  // the frame at `pose` (VO planar) and height z: key_pose is the query's frame's pose.
  // With `covered`, sets it when a registration covers the query (MatchOptions::cover_m).
  void Match(const StoredPlace& query, const Points2& query_points, Side side,
             const Pose2& key_pose, const Pose2& pose, double z, BvcActivation* a,
             bool* covered = nullptr) const;

  // The registration target of a stored place's map (near: its near map), from the cache of
  // the last match.candidates ones (registrations do not depend on it; it is not saved).
  std::shared_ptr<const RegistrationTarget> TargetOf(const StoredPlace& place, bool near) const;

  BvcOptions o_;
  BvcEncoder encoder_;
  FieldGrid grid_, near_grid_;  ///< of the stored maps and near maps (the registration's)
  std::unordered_map<std::int64_t, Cell> cells_;  ///< key: packed cell indices
  std::vector<StoredPlace> places_;
  std::deque<Pending> pending_;  ///< frames waiting for their code, oldest first
  Pose2 pose_;                   ///< VO planar pose of the last frame
  double heading_offset_ = 0.0;  ///< allocentric heading minus VO yaw, last frame
  double path_m_ = 0.0;
  double last_store_m_ = -1e9;
  bool started_ = false;
  Eigen::Isometry3d T_w_c_ = Eigen::Isometry3d::Identity();  ///< integrated VO (Step(odo))
  struct CachedTarget {
    std::uint64_t frame_seq = 0;
    bool near = false;
    std::shared_ptr<const RegistrationTarget> target;
  };
  mutable std::deque<CachedTarget> targets_;  ///< most recently used first
};

}  // namespace cogmap::bvc
