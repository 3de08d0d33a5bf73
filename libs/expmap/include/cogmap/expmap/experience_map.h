#pragma once
// The experience map (the paper's "Cognitive Map", after OpenRatSLAM's experience map): a graph
// of vertices (pose x, y, theta in the planar frame of cogmap/core/planar.h, plus height z, place
// code, view id) joined by links that hold the transition between them and its standard
// deviations. A frame creates a vertex when it has moved far enough from the current vertex or
// its place code has changed. It closes a loop when its place code matches an older vertex's
// code for a few frames and a geometrically verified view, first seen near that vertex, measures
// where the frame stands: the loop link holds that measurement (docs/architecture.md §1, "a
// recognised place is a measurement, not an identity"). Closures are absorbed by pose-graph
// optimisation (Ceres) or graph relaxation (OpenRatSLAM / Duckett 2002), both weighted by the
// links' standard deviations. After a closure the frame follows the old path: leaving its
// vertex, it steps onto a nearby vertex a few links away whose code still matches.
// Every frame keeps its height offset and VO tilt, so with no closure the map reproduces VO.
#include <cogmap/config/reader.h>
#include <cogmap/core/code_overlap.h>
#include <cogmap/core/planar.h>
#include <cogmap/core/types.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace cogmap::expmap {

namespace pb {
class ExperienceMap;  // proto/expmap.proto
}

inline constexpr std::uint32_t kNoVertex = 0xffffffffu;

enum class OdometrySource { kTransform, kVelocity };
enum class Optimizer { kRelaxation, kCeres };
enum class LoopLoss { kNone, kHuber, kCauchy };
// Their spellings in config files and on command lines.
inline const config::EnumNames<OdometrySource>& OdometrySourceNames() {
  static const config::EnumNames<OdometrySource> names = {{"transform", OdometrySource::kTransform},
                                                          {"velocity", OdometrySource::kVelocity}};
  return names;
}
inline const config::EnumNames<Optimizer>& OptimizerNames() {
  static const config::EnumNames<Optimizer> names = {{"relaxation", Optimizer::kRelaxation},
                                                     {"ceres", Optimizer::kCeres}};
  return names;
}
inline const config::EnumNames<LoopLoss>& LoopLossNames() {
  static const config::EnumNames<LoopLoss> names = {
      {"none", LoopLoss::kNone}, {"huber", LoopLoss::kHuber}, {"cauchy", LoopLoss::kCauchy}};
  return names;
}

struct ExpMapOptions {
  OdometrySource odometry_source = OdometrySource::kTransform;  ///< transform (T_prev_cur) |
                                                                ///< velocity (v, omega, dt)
  double vertex_distance_m = 3.0;    ///< new vertex when this far from the current one
  double vertex_turn_rad = 0.5;      ///< ... or turned this much relative to it
  double vertex_code_overlap = 0.5;  ///< ... or code overlap with the current vertex below this
  double loop_overlap = 0.35;        ///< loop closure when code overlap with a vertex >= this
  int loop_min_active = 4;           ///< codes with fewer active units never match
  int loop_view_window = 5;          ///< a closure needs a verified view first seen within
                                     ///< this many vertices (about 3 m each) of the candidate
  int loop_confirm_frames = 6;       ///< consecutive frames whose matches agree (within
                                     ///< loop_confirm_window vertices) before a closure
  int loop_confirm_window = 4;       ///< vertices between consecutive frames' matches
  double loop_agree_m = 2.0;         ///< a match whose measured pose lies within this of the
                                     ///< frame's map pose closes at once (0 = off) ...
  double loop_agree_yaw_rad = 0.05;  ///< ... and within this in heading
  int loop_exclude_recent = 30;      ///< the newest N vertices are never loop candidates
  int follow_hops = 2;               ///< follow a known path: a frame leaving its vertex
                                     ///< moves onto a vertex up to this many links away
                                     ///< (0 = off) instead of making a new one, when
  double follow_overlap = 0.35;      ///< its code overlaps at least this much and it lies
                                     ///< within vertex_distance_m / vertex_turn_rad
  Optimizer optimizer = Optimizer::kCeres;  ///< relaxation | ceres
  double relax_correction = 0.5;            ///< OpenRatSLAM EXP_CORRECTION: share of a link's error
  int relax_iterations_per_frame = 20;      ///< relaxation sweeps after every frame
  int relax_iterations_final = 2000;        ///< sweeps in Finish()
  int ceres_max_iterations = 100;           ///< LM iterations per optimisation
  double odom_sigma_xy_min = 0.01;          ///< m, std-dev of an odometric link's translation ...
  double odom_sigma_xy_per_m = 0.01;        ///< ... plus this per metre of link length
  double odom_sigma_yaw_min = 0.001;        ///< rad, std-dev of an odometric link's rotation ...
  double odom_sigma_yaw_per_m = 0.001;      ///< ... plus this per metre of link length
  double loop_sigma_xy_min = 0.05;          ///< m, floor of a loop link's (measured) std-dev
  double loop_sigma_yaw_min = 0.01;         ///< rad, floor of a loop link's (measured) std-dev
  LoopLoss loop_loss = LoopLoss::kHuber;    ///< none | huber | cauchy: Ceres loss on loop links
  double loop_loss_scale = 3.0;             ///< loss scale in standard deviations
  // Closures from boundary vector cells (BoundaryMatch): recognised whatever the direction of
  // travel, measured by registering two boundary maps.
  bool bvc_closures = true;           ///< accept them (off: the map ignores the BVC region)
  int bvc_confirm_matches = 2;        ///< consecutive matches that must agree before a closure
  double bvc_confirm_m = 1.0;         ///< ... on where they put the frame in the map, m
  double bvc_confirm_yaw_rad = 0.02;  ///< ... and on its heading
  double bvc_sigma_xy = 0.3;          ///< m, std-dev of a BVC loop link's translation
  double bvc_sigma_yaw = 0.01;        ///< rad, std-dev of its rotation
  // The drift gate: a BVC match must put the frame within bvc_gate_m + bvc_gate_per_m * d of
  // where the map has it, d the odometric length of the shortest chain of links between the
  // frame's vertex and the matched one (loop links count 0): the map's own prediction of the
  // relative pose is off by about the VO drift over that chain. Checked on matches whose
  // relative yaw exceeds bvc_gate_min_yaw_rad (pi/2: opposite-direction ones only; 0: all;
  // > pi: none).
  double bvc_gate_m = 2.0;               ///< m, the tolerance at d = 0 (1e9: gate off)
  double bvc_gate_per_m = 0.005;         ///< ... plus this per metre of d (0.5 %)
  double bvc_gate_min_yaw_rad = M_PI_2;  ///< rad, matches turned more than this are gated
  // At a closure, optimise only this many vertices nearest (in links) to its two ends, the rest
  // held (0 = the whole map at every closure); Finish() optimises the whole map.
  int ceres_local_vertices = 1000;
  /// The frames' poses in the final map are their vertices' (+) their offsets, smoothed with
  /// their own odometry over about this many frames (0 = not smoothed): a frame that passes
  /// from one vertex to another of an older pass would otherwise jump by the two passes'
  /// disagreement.
  double frame_smoothing_frames = 120.0;
};
void ReadOptions(config::Reader& r, ExpMapOptions* o);

// Planar pose algebra: a (+) b, and a^-1 (+) b.
Pose2 Compose(const Pose2& a, const Pose2& b);
Pose2 Between(const Pose2& a, const Pose2& b);
// The planar motion of one frame from its odometry (relative motion projected to the plane;
// the map itself uses the planar poses of the integrated VO, see ExperienceMap::Step).
Pose2 PlanarMotion(const Odometry& odo, bool from_velocity);
// The tilt of a camera pose: CameraFromPlanar(PlanarFromCamera(T)).linear()^T * T.linear(), the
// rotation that is left once the heading is taken out (pitch and roll).
Eigen::Quaterniond TiltOf(const Eigen::Isometry3d& T_w_c);
// A map pose in camera axes: the level heading and height, then the frame's pitch and roll.
Eigen::Isometry3d CameraPose(const Pose2& pose, double z, const Eigen::Quaterniond& tilt);

struct Vertex {
  std::uint32_t id = 0;
  Pose2 pose;                       ///< relaxed map pose
  double z = 0.0;                   ///< relaxed height, m (up)
  std::vector<std::uint32_t> code;  ///< place code (active ids, ascending) when created
  std::uint32_t view_id = 0;
  bool view_valid = false;
  std::uint64_t frame_seq = 0;  ///< frame that created it
  std::int64_t t_ns = 0;
};

struct Link {
  std::uint32_t from = 0;
  std::uint32_t to = 0;
  Pose2 delta;        ///< pose of `to` in the frame of `from`
  bool loop = false;  ///< made by a loop closure
  std::uint64_t frame_seq = 0;
  double dz = 0.0;         ///< height of `to` minus height of `from`, m
  double sigma_xy = 1.0;   ///< std-dev of delta.x, delta.y and dz, m
  double sigma_yaw = 1.0;  ///< std-dev of delta.yaw, rad
};

struct FrameRecord {
  std::uint64_t frame_seq = 0;
  std::uint32_t vertex = kNoVertex;
  Pose2 offset;     ///< frame pose in the frame of its vertex (odometry since the vertex)
  double dz = 0.0;  ///< frame height minus its vertex's height, m
  Eigen::Quaterniond tilt = Eigen::Quaterniond::Identity();  ///< VO pitch and roll (TiltOf)
  Pose2 step;            ///< the frame's own planar motion since the previous frame (VO)
  double step_dz = 0.0;  ///< ... and its height gain, m
};

// Where a view cell was new: its vertex and the pose of the view's frame in that vertex's frame,
// so that a later verified match (the current frame in the view's frame) is a metric link.
struct ViewHome {
  std::uint32_t vertex = 0;
  Pose2 offset;
  double dz = 0.0;
  Eigen::Quaterniond tilt = Eigen::Quaterniond::Identity();  ///< of the view's frame
};

enum class LoopSource : std::uint8_t { kView = 0, kBoundary = 1 };

struct LoopEvent {
  std::uint64_t frame = 0;
  std::uint64_t matched_frame = 0;  ///< frame that created the matched vertex
  std::uint32_t vertex = 0;         ///< current vertex the loop link leaves
  std::uint32_t matched_vertex = 0;
  double overlap = 0.0;
  std::uint64_t vertex_frame = 0;  ///< frame that created `vertex`
  std::uint64_t view_frame = 0;    ///< frame that created the verified view
  Pose2 link{};                    ///< the loop link's delta: matched vertex in vertex's frame
  double link_dz = 0.0;            ///< the loop link's height difference, m
  std::uint32_t inliers = 0;       ///< of the view's registration (0 for a BVC closure)
  LoopSource source = LoopSource::kView;  ///< what recognised the place and measured the link
};

// A BVC match checked by the drift gate (ExpMapOptions::bvc_gate_m): where it puts the frame
// against the map's pose for it, and the tolerance it was held to.
struct BoundaryGateCheck {
  std::uint64_t frame = 0;
  std::uint64_t match_frame = 0;
  double relative_yaw = 0.0;  ///< rad, the match's yaw (this frame in match_frame's frame)
  double error_m = 0.0;       ///< between the match's and the map's pose of the frame
  /// d: odometric length of the shortest chain of links (exact for a refused match; for an
  /// admitted one at least the length that admits it: the search stops there)
  double chain_m = 0.0;
  double tolerance_m = 0.0;  ///< bvc_gate_m + bvc_gate_per_m * d
  bool refused = false;
};

struct FrameResult {
  std::uint64_t frame_seq = 0;
  std::uint32_t vertex = kNoVertex;
  Pose2 offset;
  Pose2 pose;  ///< the frame's pose in the map as it is now
  bool new_vertex = false;
  bool relocalised = false;  ///< moved to an older vertex already linked to the current one
  std::optional<LoopEvent> loop;
  double best_overlap = 0.0;  ///< best code overlap among the loop candidates
  std::size_t vertices = 0;
  std::size_t links = 0;
};

class ExperienceMap {
 public:
  explicit ExperienceMap(const ExpMapOptions& options = {});

  // One frame; inputs are joined by frame_seq by the caller. Deterministic.
  FrameResult Step(const Odometry& odo, const PlaceCode& code, const ViewActivation& view,
                   const HdState& hd);
  // The same with the view's planar measurement given (the map uses only these quantities of
  // a verified view, so a replay from trace.csv reproduces the live map exactly).
  FrameResult Step(const Odometry& odo, const PlaceCode& code, const ViewActivation& view,
                   const PlanarViewMeasurement& measured, const HdState& hd);
  // The same with the BVC region's recognition of the frame (used with options.bvc_closures).
  FrameResult Step(const Odometry& odo, const PlaceCode& code, const ViewActivation& view,
                   const PlanarViewMeasurement& measured, const BoundaryMatch& boundary,
                   const HdState& hd);
  // End of a run: the final relaxation (or optimisation) of the whole map.
  void Finish();

  // Graph correction. Relax: `iterations` sweeps of OpenRatSLAM's pairwise correction.
  void Relax(int iterations);
  // Ceres SE(2) pose-graph optimisation of all vertices (first vertex of each component fixed).
  // Returns the final cost.
  double Optimize(int max_iterations);
  // The same on at most max_vertices vertices, those nearest in links to a and b (breadth-first
  // from both), the vertices linked to them held: a closure's cost that does not grow with the
  // map (max_vertices <= 0 or >= the map: Optimize).
  double OptimizeAround(std::uint32_t a, std::uint32_t b, int max_vertices, int max_iterations);

  // Each frame's pose in the current map: its vertex's pose (+) its offset, and its height: its
  // vertex's height + its offset; both smoothed with the frames' steps
  // (ExpMapOptions::frame_smoothing_frames) in one solve.
  struct FramePlacement {
    Pose2 pose;
    double z = 0.0;
  };
  std::vector<FramePlacement> FramePlacements() const;
  std::vector<Pose2> FramePoses() const;  // the poses of FramePlacements()

  const ExpMapOptions& options() const { return options_; }
  const std::vector<Vertex>& vertices() const { return vertices_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<FrameRecord>& frames() const { return frames_; }
  const std::vector<LoopEvent>& loops() const { return loops_; }
  /// Every BVC match the drift gate checked since this map was made or restored (not stored
  /// in SerializeState: a diagnostic of the run; refused ones have refused set).
  const std::vector<BoundaryGateCheck>& boundary_gate_checks() const { return gate_checks_; }
  /// How many of those the gate refused.
  std::size_t boundary_gate_refusals() const {
    return static_cast<std::size_t>(std::count_if(gate_checks_.begin(), gate_checks_.end(),
                                                  [](const auto& c) { return c.refused; }));
  }
  std::uint32_t current_vertex() const { return current_; }

  // For a later run in a stored map (--load-map): keeps the graph, forgets the per-frame
  // records and the current vertex; the next frame starts a new component at the origin that a
  // loop closure then joins to the stored map.
  void BeginSession();

  // State that must survive a restart (protobuf cogmap.expmap.pb.ExperienceMap).
  std::string SerializeState() const;
  // Throws std::runtime_error on corrupt or inconsistent input, leaving this map unchanged.
  void DeserializeState(const std::string& bytes);

 private:
  std::uint32_t AddVertex(const Pose2& pose, double z, const PlaceCode& code,
                          const ViewActivation& view);
  void AddLink(std::uint32_t from, std::uint32_t to, const Pose2& delta, double dz, bool loop,
               double sigma_xy, double sigma_yaw);
  // The VO pose after this frame's motion; returns the planar motion and height gain.
  Pose2 Integrate(const Odometry& odo, double* dz);
  struct Match {
    std::uint32_t vertex = kNoVertex;
    double overlap = 0.0;
  };
  Match FindMatch(const PlaceCode& code, const ViewActivation& view, const Pose2& pose) const;
  bool Linked(std::uint32_t a, std::uint32_t b) const;
  // Vertices at or after this index are the newest loop_exclude_recent: never loop candidates.
  std::size_t LoopCandidateEnd() const;
  // `start` and the vertices at most `max_hops` links from it (all connected ones when
  // max_hops < 0), in breadth-first order.
  std::vector<std::uint32_t> Reachable(std::uint32_t start, int max_hops) const;
  // A vertex of the current one's neighbourhood that this frame can stand on (see
  // ExpMapOptions::follow_hops), or kNoVertex.
  std::uint32_t FollowKnownPath(const Pose2& pose, const PlaceCode& code) const;
  bool Confirmed(std::uint32_t vertex);
  // Where a recognition puts the frame: in the frame of the vertex `home` of the recognised
  // earlier frame (a view's home, or the BVC match's frame), with the link's deviations.
  struct Recognition {
    std::uint32_t home = kNoVertex;
    Pose2 T_home_cur;
    double z_home_cur = 0.0;
    Eigen::Quaterniond tilt_there = Eigen::Quaterniond::Identity();  ///< frame's pitch, roll
    double sigma_xy = 0.0, sigma_yaw = 0.0;
    double home_offset_m = 0.0;  ///< distance of the recognised frame from its vertex home
    LoopEvent event;             ///< source, overlap, view_frame and inliers filled in
  };
  Recognition FromView(const Match& m, const ViewActivation& view,
                       const PlanarViewMeasurement& measured) const;
  std::optional<Recognition> FromBoundary(const BoundaryMatch& b) const;
  // The recognition puts the frame within loop_agree_m / loop_agree_yaw_rad of `pose`.
  bool AgreesWithMap(const Recognition& rec, const Pose2& pose) const;
  // A confirmed recognition: links the current vertex to its home with the measured transform
  // and moves the frame there (or, with keep_pose, onto the home where it stands, when the two
  // are already linked). False (nothing done) when the home is the current vertex.
  bool CloseLoop(const Recognition& rec, bool keep_pose, FrameResult* result);
  // The drift gate (ExpMapOptions::bvc_gate_m): false when the match is refused. Records it.
  bool PassesDriftGate(const Recognition& rec, const BoundaryMatch& b, const Pose2& pose);
  // Odometric length of the shortest chain of links from a to b (loop links count 0; Dijkstra);
  // infinity when they are not connected. The search stops at the first distance d with
  // long_enough(d) (which must stay true for longer ones) and returns d, a lower bound.
  double ChainLength(std::uint32_t a, std::uint32_t b,
                     const std::function<bool(double)>& long_enough) const;
  // A BVC match closes after bvc_confirm_matches consecutive ones that agree on the frame.
  bool BoundaryConfirmed(const Recognition& rec, const Pose2& pose);
  // One frame after the first: closure, following, new vertex or staying.
  void Advance(const PlaceCode& code, const ViewActivation& view,
               const PlanarViewMeasurement& measured, const BoundaryMatch& boundary,
               FrameResult* r);
  // Joins the current vertex's component to the home's one when they are not yet connected,
  // moving it rigidly (SE(3)) so that the frame lands where the measurement puts it, with the
  // pitch and roll `tilt_there`.
  void MergeComponent(std::uint32_t home, const Pose2& T_home_cur, double z_home_cur,
                      const Eigen::Quaterniond& tilt_there);
  // Moves every vertex of `component`, and what hangs on it (frames, view homes, links leaving
  // it), by T_there_now; this session's odometry follows.
  void MoveComponent(const std::vector<std::uint32_t>& component,
                     const Eigen::Isometry3d& T_there_now);
  // Turns `frame`'s VO step (from `previous`, both on the vertices `before` the move) by the move.
  static void MoveStep(const FrameRecord& previous, const Eigen::Isometry3d& T_there_now,
                       const std::vector<Vertex>& before, FrameRecord* frame);
  void RebuildLinkIndex();
  // Ceres optimisation of the vertices with free[v] != 0 (the others in the problem held).
  double Solve(const std::vector<char>& free, int max_iterations);
  // Frame poses (x, y, unwrapped yaw, z) on their vertices, smoothed when so configured.
  std::vector<std::array<double, 4>> FramePath() const;
  // Parts of DeserializeState (into a fresh map; throw on corrupt input).
  void ReadGraph(const pb::ExperienceMap& m);
  void ReadFrames(const pb::ExperienceMap& m);
  void ReadViewHomes(const pb::ExperienceMap& m);

  ExpMapOptions options_;
  std::vector<Vertex> vertices_;
  std::vector<Link> links_;
  std::vector<std::vector<std::uint32_t>> links_of_;  ///< link ids touching each vertex
  std::vector<FrameRecord> frames_;
  std::vector<LoopEvent> loops_;
  std::vector<BoundaryGateCheck> gate_checks_;
  std::uint32_t current_ = kNoVertex;
  std::map<std::uint32_t, ViewHome> view_home_;  ///< view id -> where it was first seen
  std::uint32_t streak_vertex_ = kNoVertex;      ///< last frame's candidate (sequence check)
  int streak_ = 0;                               ///< consecutive agreeing candidates
  int boundary_streak_ = 0;                      ///< consecutive agreeing BVC matches
  Pose2 boundary_correction_;  ///< the last BVC match: where it puts the frame (+) map pose^-1
  bool loaded_map_ = false;    ///< a session in a stored map (BeginSession)
  Pose2 offset_;
  double offset_dz_ = 0.0;  ///< height of the frame above its vertex
  /// Integrated VO (world = the session's first camera frame): the map follows its planar
  /// poses and height, so with no closure the map's frames are VO's in all six axes.
  Eigen::Isometry3d T_w_c_ = Eigen::Isometry3d::Identity();
  std::uint64_t step_frame_ = 0;  ///< frame being processed (stamps new vertices and links)
};

}  // namespace cogmap::expmap
