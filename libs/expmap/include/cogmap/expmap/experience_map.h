#pragma once
// The experience map (the paper's "Cognitive Map", after OpenRatSLAM's experience map): a graph
// of vertices (pose x, y, theta in the planar frame of cogmap/core/planar.h, place code, view id)
// joined by links that hold the odometric transition between them. A frame creates a vertex
// when it has moved far enough from the current vertex or its place code has changed; it closes
// a loop when its place code matches an older vertex's code. Loop closures are absorbed by
// graph relaxation (OpenRatSLAM / Duckett 2002) or, optionally, pose-graph optimisation (Ceres).
// After a closure the frame follows the old path: leaving its vertex, it steps onto a nearby
// vertex a few links away whose code still matches instead of making a new one.
#include <cogmap/config/reader.h>
#include <cogmap/core/planar.h>
#include <cogmap/core/types.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace cogmap::expmap {

inline constexpr std::uint32_t kNoVertex = 0xffffffffu;

struct ExpMapOptions {
  std::string odometry_source = "transform";  ///< transform (T_prev_cur) | velocity (v, omega, dt)
  double vertex_distance_m = 3.0;             ///< new vertex when this far from the current one
  double vertex_turn_rad = 0.5;               ///< ... or turned this much relative to it
  double vertex_code_overlap = 0.5;      ///< ... or code overlap with the current vertex below this
  double loop_overlap = 0.35;            ///< loop closure when code overlap with a vertex >= this
  int loop_min_active = 4;               ///< codes with fewer active units never match
  bool loop_require_view = false;        ///< a closure also needs the local view to agree: the
                                         ///< current (re-activated) view was first seen within
                                         ///< loop_view_window vertices of the candidate
  int loop_view_window = 5;              ///< vertices (about 3 m each) around a view's home
  int loop_confirm_frames = 1;           ///< consecutive frames whose matches agree (within
                                         ///< loop_confirm_window vertices) before a closure
  int loop_confirm_window = 4;           ///< vertices between consecutive frames' matches
  int loop_exclude_recent = 30;          ///< the newest N vertices are never loop candidates
  int follow_hops = 0;                   ///< follow a known path: a frame leaving its vertex
                                         ///< moves onto a vertex up to this many links away
                                         ///< (0 = off) instead of making a new one, when
  double follow_overlap = 0.35;          ///< its code overlaps at least this much and it lies
                                         ///< within vertex_distance_m / vertex_turn_rad
  std::string loop_heading = "keep";     ///< along_or_against | keep: yaw on a closure
  std::string optimizer = "relaxation";  ///< relaxation | ceres
  double relax_correction = 0.5;         ///< OpenRatSLAM EXP_CORRECTION: share of a link's error
  int relax_iterations_per_frame = 20;   ///< relaxation sweeps after every frame
  int relax_iterations_final = 2000;     ///< sweeps in Finish()
  int ceres_max_iterations = 100;        ///< LM iterations per optimisation
  double odom_sigma_xy = 0.05;           ///< std-dev of an odometric link's translation, m
  double odom_sigma_yaw = 0.005;         ///< std-dev of an odometric link's rotation, rad
  double loop_sigma_xy = 1.0;            ///< std-dev of a loop link's translation, m
  double loop_sigma_yaw = 0.05;          ///< std-dev of a loop link's rotation, rad
  double loop_cauchy_scale = 0.0;        ///< Cauchy loss on loop links (0 = plain least squares)
};
void ReadOptions(config::Reader& r, ExpMapOptions* o);

// Planar pose algebra: a (+) b, and a^-1 (+) b.
Pose2 Compose(const Pose2& a, const Pose2& b);
Pose2 Between(const Pose2& a, const Pose2& b);
// The planar motion of one frame from its odometry.
Pose2 PlanarMotion(const Odometry& odo, bool from_velocity);
// |A ∩ B| / max(|A|, |B|) of two ascending id lists (0 when either is empty).
double CodeOverlap(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b);

struct Vertex {
  std::uint32_t id = 0;
  Pose2 pose;                       ///< relaxed map pose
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
};

struct FrameRecord {
  std::uint64_t frame_seq = 0;
  std::uint32_t vertex = kNoVertex;
  Pose2 offset;  ///< frame pose in the frame of its vertex (odometry since the vertex)
};

struct LoopEvent {
  std::uint64_t frame = 0;
  std::uint64_t matched_frame = 0;  ///< frame that created the matched vertex
  std::uint32_t vertex = 0;         ///< current vertex the loop link leaves
  std::uint32_t matched_vertex = 0;
  double overlap = 0.0;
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
  // End of a run: the final relaxation (or optimisation) of the whole map.
  void Finish();

  // Graph correction. Relax: `iterations` sweeps of OpenRatSLAM's pairwise correction.
  void Relax(int iterations);
  // Ceres SE(2) pose-graph optimisation of all vertices (first vertex of each component fixed).
  // Returns the final cost.
  double Optimize(int max_iterations);

  // Each frame's pose in the current map: its vertex's pose (+) its offset.
  std::vector<Pose2> FramePoses() const;

  const ExpMapOptions& options() const { return options_; }
  const std::vector<Vertex>& vertices() const { return vertices_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<FrameRecord>& frames() const { return frames_; }
  const std::vector<LoopEvent>& loops() const { return loops_; }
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
  std::uint32_t AddVertex(const Pose2& pose, const PlaceCode& code, const ViewActivation& view);
  void AddLink(std::uint32_t from, std::uint32_t to, const Pose2& delta, bool loop);
  struct Match {
    std::uint32_t vertex = kNoVertex;
    double overlap = 0.0;
  };
  Match FindMatch(const PlaceCode& code, const ViewActivation& view, const Pose2& pose) const;
  bool Linked(std::uint32_t a, std::uint32_t b) const;
  // `start` and the vertices at most `max_hops` links from it (all connected ones when
  // max_hops < 0), in breadth-first order.
  std::vector<std::uint32_t> Reachable(std::uint32_t start, int max_hops) const;
  // A vertex of the current one's neighbourhood that this frame can stand on (see
  // ExpMapOptions::follow_hops), or kNoVertex.
  std::uint32_t FollowKnownPath(const Pose2& pose, const PlaceCode& code) const;
  bool ViewAgrees(const ViewActivation& view, std::uint32_t vertex) const;
  bool Confirmed(std::uint32_t vertex);
  void CloseLoop(const Match& m, std::uint64_t frame_seq, FrameResult* result);
  // Joins the current vertex's component to the target's one when they are not yet connected.
  void MergeComponent(const Pose2& frame_pose, const Vertex& target);
  void RebuildIndex();

  ExpMapOptions options_;
  std::vector<Vertex> vertices_;
  std::vector<Link> links_;
  std::vector<std::vector<std::uint32_t>> links_of_;  ///< link ids touching each vertex
  std::vector<FrameRecord> frames_;
  std::vector<LoopEvent> loops_;
  std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> index_;  ///< unit -> vertices
  std::uint32_t current_ = kNoVertex;
  std::map<std::uint32_t, std::uint32_t> view_home_;  ///< view id -> vertex where first seen
  std::uint32_t streak_vertex_ = kNoVertex;           ///< last frame's candidate (sequence check)
  int streak_ = 0;                                    ///< consecutive agreeing candidates
  Pose2 offset_;
  std::uint64_t step_frame_ = 0;  ///< frame being processed (stamps new vertices and links)
};

}  // namespace cogmap::expmap
