#pragma once
// Boundary vector cells (O'Keefe & Burgess 1996; Hartley et al. 2000; Barry et al. 2006): cells
// that fire for a boundary at a preferred distance in a preferred allocentric direction. Here the
// boundaries are the stereo points above the ground plane (facades, trees, poles, parked cars),
// accumulated with the odometry into a local 2-D map around the agent, so that what was seen
// ahead is still known when it is beside or behind. Driven the other way along the same street,
// the map holds the same boundaries in the same world directions (Bicanski & Burgess 2018), which
// a forward camera's view does not.
//
// Planar frames are those of cogmap/core/planar.h (x forward at frame 0, y left, yaw CCW).
// "Allocentric" axes are the world's, rotated by the heading correction (HD heading minus VO
// yaw), centred on the agent.
#include <cogmap/config/reader.h>
#include <cogmap/core/planar.h>
#include <cogmap/io/kitti.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cogmap::bvc {

struct DepthOptions {
  int downscale = 3;              ///< images shrunk by this factor before block matching
  int num_disparities = 48;       ///< StereoBM search range at the reduced size (multiple of 16)
  int block_size = 11;            ///< StereoBM window (odd)
  int pixel_step = 2;             ///< every Nth disparity pixel (at the reduced size) is a point
  double min_depth_m = 3.0;       ///< nearer points are dropped (car bonnet, wrong matches)
  double max_depth_m = 30.0;      ///< farther depth is too coarse at the reduced size
  double camera_height_m = 1.65;  ///< ground plane: this far below the camera (KITTI rig)
  double min_height_m = 0.5;      ///< points at least this high above the ground are boundary
  double max_height_m = 4.0;      ///< ... and at most this high
};

struct MapOptions {
  double cell_m = 0.25;    ///< 2-D cell of the boundary map (one point per cell)
  double trail_m = 40.0;   ///< cells last seen more than this far back along the path are gone
  double radius_m = 30.0;  ///< the local map of a code: cells within this distance
  /// A frame's code is made this much travel after the frame, of the map centred on the frame
  /// (0: at the frame, of the map around the agent). Around the agent, what lies ahead was seen
  /// from afar only (with the depth's error, and sparse), what lies behind from near too; driven
  /// the other way the two halves swap, so the maps of the two passes differ and the
  /// registration slides along the street. Centred lag_m behind the agent, both halves were
  /// seen from near. The match is of the frame lag_m back, carried to the current frame by VO.
  double lag_m = 0.0;
};

struct CodeOptions {
  int n_directions = 60;  ///< allocentric direction bins (6 degrees each)
  int n_distances = 12;   ///< preferred distances, geometric from d_min_m to d_max_m
  double d_min_m = 2.0;
  double d_max_m = 30.0;
  double sigma0_m = 0.4;       ///< distance tuning width at d = 0 ...
  double beta_m = 8.0;         ///< ... growing as sigma0 (1 + d / beta) (Hartley et al. 2000)
  double sigma_dir_rad = 0.1;  ///< direction tuning width
};

struct MatchOptions {
  double store_every_m = 3.0;  ///< a code is stored every this much travel
  /// A code is not kept among the stored places when one of its registrations, same direction
  /// (relative yaw within pi/2), puts it within cover_m of a stored place at a fitness of at
  /// least cover_fitness: that place already stands for this one, and a revisit adds nothing
  /// (0: every code is kept, one per store_every_m of travel, revisits included).
  double cover_m = 0.0;
  double cover_fitness = 0.55;
  double exclude_recent_m = 80.0;   ///< codes stored within this much travel are not candidates
  double max_vo_distance_m = 25.0;  ///< candidates lie this near by VO (0: any stored place)
  int candidates = 3;               ///< stored places registered per query
  /// Candidates: the stored places nearest by VO (true), or nearest by the rotation-invariant
  /// key among those within max_vo_distance_m (false). The key does not find the other side of
  /// the street: it picked places 13-25 m from the query on every opposite pass, out of reach of
  /// the +-search_xy_m registration.
  bool rank_by_vo = true;
  /// Codes are allocentric: two of one place differ by the heading's error only. A street looks
  /// much the same turned by 180 degrees, so the shift search stays within this.
  double max_heading_error_rad = 0.35;
  double min_code_similarity = 0.0;  ///< best-shift cosine of the codes before registration
  int min_points = 150;              ///< both local maps need this many cells
  double search_xy_m = 10.0;         ///< translation searched (the other side of the road)
  double search_step_m = 1.0;        ///< coarse translation step (and its tolerance)
  double search_yaw_rad = 0.2;       ///< yaw searched around the allocentric prior (0)
  double search_yaw_step_rad = 0.04;
  double inlier_m = 0.5;      ///< a registered cell is an inlier this near a stored one
  double min_fitness = 0.55;  ///< inlier share of the current map, to accept a match
  double min_margin = 0.1;    ///< the fitness must beat any pose farther than
  double ambiguity_m = 2.0;   ///< this from the best by this margin (no corridor aliasing)
  /// Uncertainty of the translation: of the translations within +-8 inlier distances of the
  /// registered pose (its yaw, on the distance field's pixels, scored as the fine search), those
  /// within plateau_share of the best are poses the maps cannot tell apart; their spread about
  /// the best along its principal axis is sigma_along (a street: along it), across it
  /// sigma_across.
  double plateau_share = 0.05;
  double max_sigma_along_m = 0.0;  ///< refuse a match whose sigma_along exceeds this (0: off)
  /// Refuse a match whose registered relative yaw exceeds this (pi/2: opposite-direction passes
  /// are registered and listed, not published; none was correct on any route measured).
  double max_relative_yaw_rad = M_PI / 2;
  /// Opposite-direction places (allocentric headings more than pi/2 apart) are registered on
  /// other maps than the rest (0: off, all alike): opposite_lag_m of travel after the query's
  /// frame, the maps centred on the two frames, of the cells a point at most opposite_near_m
  /// deep (as max_depth_m) fell in. Around the agent, what lies ahead was seen from afar only
  /// (depth errors grow as z^2), what lies behind from near too; driven the other way the halves
  /// swap and the registration slides along the street (cogmap-evidence-bvc on the city). The match
  /// is of the frame opposite_lag_m back, carried to the current frame by VO. Published only within
  /// max_relative_yaw_rad.
  double opposite_lag_m = 0.0;
  double opposite_near_m = 12.0;
  /// Radius of those maps: within the trail behind the frame (trail_m - opposite_lag_m) and the
  /// near cells ahead of it (opposite_lag_m + opposite_near_m), so that both halves are full.
  double opposite_radius_m = 25.0;
};

struct BvcOptions {
  DepthOptions depth;
  MapOptions map;
  CodeOptions code;
  MatchOptions match;
};
void ReadOptions(config::Reader& r, DepthOptions* o);
void ReadOptions(config::Reader& r, MapOptions* o);
void ReadOptions(config::Reader& r, CodeOptions* o);
void ReadOptions(config::Reader& r, MatchOptions* o);
void ReadOptions(config::Reader& r, BvcOptions* o);

using Points2 = std::vector<Eigen::Vector2f>;

// Stereo points above the ground plane, in the planar frame of the camera (x forward, y left),
// one per pixel_step at the reduced size. Images are CV_8UC1 of the calibration's size.
Points2 BoundaryPoints(const cv::Mat& left, const cv::Mat& right, const io::StereoCalib& calib,
                       const DepthOptions& o);

// The BVC population of a local map: rates[dir * n_distances + dist], unit L2 norm (all zero for
// an empty map). Points are allocentric, relative to the agent.
class BvcEncoder {
 public:
  explicit BvcEncoder(const CodeOptions& o);
  std::vector<float> Encode(const Points2& points) const;
  // Rotation-invariant key: each distance's summed rate over all directions, unit norm.
  std::vector<float> Key(const std::vector<float>& code) const;
  // The best circular direction shift s, |s| <= max_shift (code(dir) of `a` ~ code(dir - s) of
  // `b`, i.e. `a` is `b` rotated by s bins) and its cosine similarity.
  std::pair<int, double> BestShift(const std::vector<float>& a, const std::vector<float>& b,
                                   int max_shift) const;
  const CodeOptions& options() const { return o_; }
  double bin_rad() const;
  double PreferredDistance(int j) const { return distances_[j]; }

 private:
  CodeOptions o_;
  std::vector<double> distances_;
};

// 2-D registration of a local map to a stored one: a correlative search on the stored map's
// distance field (Olson 2009), then Gauss-Newton on it.
struct Registration {
  bool ok = false;
  double x = 0.0, y = 0.0, yaw = 0.0;  ///< stored = R(yaw) current + (x, y)
  double fitness = 0.0;                ///< inlier share of the current points
  double rms_m = 0.0;                  ///< of the inliers' distances
  double margin = 0.0;                 ///< fitness minus the best farther than ambiguity_m
  /// The least-determined translation axis (stored map's axes, rad; a street's direction) and
  /// the RMS offset of the poses that fit as well along and across it, m (a field pixel /
  /// sqrt(12) when none does; the axis is then arbitrary).
  double along_yaw = 0.0;
  double sigma_along_m = 0.0, sigma_across_m = 0.0;
};
Registration Register(const Points2& current, const Points2& stored, double yaw0,
                      const MatchOptions& o, double radius_m);

// The distance field's pixels that a stored map of `radius_m` is registered on: pixel (u, v)
// is centred on (u res_m - half_m, v res_m - half_m), u, v in [0, size).
struct FieldGrid {
  double res_m = 0.0, half_m = 0.0;
  int size = 0;
  bool operator==(const FieldGrid& g) const {
    return res_m == g.res_m && half_m == g.half_m && size == g.size;
  }
};
FieldGrid FieldGridFor(const MatchOptions& o, double radius_m);

// A stored map as its registration uses it: the pixels of its field grid that hold a cell
// (the distance field is made of those only, so registering to it is registering to the
// points), as sorted pixel indices v size + u, delta-coded in LEB128 varints: 1-2 bytes a cell
// against 8 for its two floats. `cells` keeps the number of map cells it was made of (the
// min_points check).
class PackedMap {
 public:
  PackedMap() = default;
  PackedMap(const Points2& points, const FieldGrid& grid);
  // Throws std::invalid_argument on bytes that do not decode to `pixels` indices in the grid.
  PackedMap(std::string bytes, std::uint32_t pixels, std::uint32_t cells, const FieldGrid& grid);
  std::vector<std::uint32_t> Pixels() const;  ///< sorted pixel indices
  Points2 PixelCentres() const;               ///< to repack on another grid
  // This map on `grid`: itself when it is its grid, else its pixel centres repacked there (a
  // stored map read with another configuration; the cells count stays).
  PackedMap OnGrid(const FieldGrid& grid) const;
  const FieldGrid& grid() const { return grid_; }
  const std::string& bytes() const { return bytes_; }
  std::uint32_t pixels() const { return pixels_; }
  std::uint32_t cells() const { return cells_; }
  bool empty() const { return cells_ == 0; }

 private:
  FieldGrid grid_;
  std::string bytes_;
  std::uint32_t pixels_ = 0, cells_ = 0;
};
// Register(current, the points `stored` was packed from, ...) on the radius of its grid.
Registration Register(const Points2& current, const PackedMap& stored, double yaw0,
                      const MatchOptions& o);

// A stored map made ready for registration: its distance field and score images, about half
// of a registration's cost and the same for every query (BvcCells keeps those of the last
// candidates: consecutive queries share most of theirs). About 2 MB (3 images of the grid).
class RegistrationTarget {
 public:
  RegistrationTarget(const PackedMap& stored, const MatchOptions& o);
  ~RegistrationTarget();
  RegistrationTarget(const RegistrationTarget&) = delete;
  RegistrationTarget& operator=(const RegistrationTarget&) = delete;

 private:
  struct Impl;
  std::unique_ptr<const Impl> impl_;  ///< null for an empty map
  friend Registration Register(const Points2&, const RegistrationTarget&, double,
                               const MatchOptions&);
};
// The same as Register(current, stored, yaw0, o) of the map the target was made of.
Registration Register(const Points2& current, const RegistrationTarget& target, double yaw0,
                      const MatchOptions& o);

}  // namespace cogmap::bvc
