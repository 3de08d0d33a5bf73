#pragma once
// One consistent 3D street world for a whole route. World axes are those of KITTI poses:
// x right, y DOWN, z forward of the first camera, so "up" is -y. The world is built once from
// every route point (the union of all passes) and the seed: the ground is a smooth height field
// at camera_height below the route, objects line the route at both sides and keep `clearance`
// from every route point. Appearance is a pure function of the world point and the seed, so a
// place looks the same from any pass and any direction.
#include <cogmap/synth/options.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace cogmap::synth {

enum class ShapeKind : std::uint8_t { kBox, kCylinder, kSphere };
enum class Material : std::uint8_t { kBuilding, kCar, kPole, kTrunk, kCrown, kWall, kRail };

// A solid in the world. Boxes have a vertical axis and a yaw; cylinders and spheres use
// radius = half_x. Heights are world y (down): y_top < y_bottom.
struct Shape {
  ShapeKind kind = ShapeKind::kBox;
  Material material = Material::kBuilding;
  float cx = 0, cz = 0;            ///< footprint centre (world x, z)
  float cos_yaw = 1, sin_yaw = 0;  ///< local x axis = (cos_yaw, sin_yaw) in world (x, z)
  float half_x = 1, half_z = 1;    ///< box half extents along local x / z
  float y_top = 0, y_bottom = 0;   ///< vertical extent (y down)
  float cy = 0;                    ///< sphere centre y
  std::uint32_t style = 0;         ///< hash selecting colours and patterns
  float param[8] = {};             ///< style parameters in [0, 1), derived from `style`
};

enum class HitKind : std::uint8_t { kSky, kGround, kShape };

struct Hit {
  HitKind kind = HitKind::kSky;
  float t = 0;  ///< ray parameter (= camera depth for the renderer's rays)
  Eigen::Vector3f normal{0, -1, 0};
  int shape = -1;  ///< index into shapes() when kind == kShape
  int face = 0;    ///< box: 0 = local x faces, 1 = local z faces, 2 = top/bottom
};

// A ray origin with the ground under it, shared by all rays of one camera image (saves one
// height-field lookup per ray).
struct RayOrigin {
  Eigen::Vector3f o;
  float ground_y = 0, dydx = 0, dydz = 0;
  // Optional (World::ImageOrigin): per azimuth bin an upper bound of tan(elevation) of every
  // shape seen from o. A rising ray above it cannot hit a shape and skips the grid walk (sky
  // rays otherwise walk ~20 cells each), and the greatest height of those shapes above o: a
  // rising ray stops walking once above it. Empty: no bound.
  std::vector<float> horizon, horizon_top;
  float free_radius = 0;  ///< no shape footprint within this 2D distance of o (ImageOrigin)
};

class World {
 public:
  // Builds the world along `route` (camera poses T_w_c, in order). Throws std::invalid_argument
  // if the route is empty.
  World(const std::vector<Eigen::Isometry3d>& route, const WorldOptions& options);
  // As above, with additional hand-placed shapes (tests); they are not checked for clearance.
  World(const std::vector<Eigen::Isometry3d>& route, const WorldOptions& options,
        const std::vector<Shape>& extra_shapes);

  // First intersection of the ray o + t d, 0 < t <= t_max (d need not be unit length).
  Hit Trace(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_max) const {
    return Trace(Origin(o), d, t_max);
  }
  // As above from a precomputed origin (Origin(o)); same result.
  Hit Trace(const RayOrigin& origin, const Eigen::Vector3f& d, float t_max) const;
  RayOrigin Origin(const Eigen::Vector3f& o) const {
    RayOrigin r;
    r.o = o;
    r.ground_y = GroundY(o.x(), o.z(), &r.dydx, &r.dydz);
    return r;
  }
  // As Origin(o) plus the horizon bound, for the many rays of an image (costs a pass over the
  // shapes); Trace gives the same hits from either.
  RayOrigin ImageOrigin(const Eigen::Vector3f& o) const;

  // Ray parameter beyond which a ray cannot hit a shape (rising rays); negative: no shape at all.
  float RisingLimit(const RayOrigin& origin, const Eigen::Vector3f& d) const;
  // Ground surface y (down) and its gradient dy/dx, dy/dz at world (x, z).
  float GroundY(float x, float z, float* dydx = nullptr, float* dydz = nullptr) const {
    return ground_.Sample(x, z, dydx, dydz);
  }
  // 2D distance from (x, z) to the route centre line (clamped far from the route).
  float RouteDistance(float x, float z) const { return distance_.Sample(x, z); }

  const std::vector<Shape>& shapes() const { return shapes_; }
  const WorldOptions& options() const { return options_; }
  // Distance of the shape's footprint to the nearest route point (for tests).
  float ShapeClearance(const Shape& s) const;

 private:
  struct Raster {  // a scalar field sampled on a regular grid, bilinear lookup
    float x0 = 0, z0 = 0, step = 1;
    cv::Mat values;  // CV_32F, rows along z, cols along x
    // Inline: this is called several times per pixel.
    float Sample(float x, float z, float* ddx = nullptr, float* ddz = nullptr) const {
      const float gx = std::clamp((x - x0) * inv_step, 0.0f, max_gx);
      const float gz = std::clamp((z - z0) * inv_step, 0.0f, max_gz);
      const int ix = static_cast<int>(gx), iz = static_cast<int>(gz);
      const float tx = gx - static_cast<float>(ix), tz = gz - static_cast<float>(iz);
      const float* r0 = data + static_cast<std::size_t>(iz) * stride + ix;
      const float* r1 = r0 + stride;
      const float a = r0[0], b = r0[1], c = r1[0], d = r1[1];
      if (ddx) *ddx = ((b - a) * (1 - tz) + (d - c) * tz) * inv_step;
      if (ddz) *ddz = ((c - a) * (1 - tx) + (d - b) * tx) * inv_step;
      return (a + (b - a) * tx) * (1 - tz) + (c + (d - c) * tx) * tz;
    }
    void Finish() {  // call once `values` is final
      data = values.ptr<float>(0);
      inv_step = 1.0f / step;  // a multiply instead of a divide per lookup
      stride = values.step1();
      max_gx = static_cast<float>(values.cols - 1) - 1e-3f;
      max_gz = static_cast<float>(values.rows - 1) - 1e-3f;
    }
    const float* data = nullptr;
    std::size_t stride = 0;
    float max_gx = 0, max_gz = 0, inv_step = 1;
  };
  void Densify(const std::vector<Eigen::Isometry3d>& route);
  void BuildRasters();
  void PlaceObjects();
  void BuildGrid();
  bool TryAdd(const Shape& s, float clearance, bool check_overlap);
  bool Overlaps(const Shape& s) const;
  // Moves a rising ray from its cell (*ix, *iz) to the first cell after the cell's block, at
  // ray parameter *t; false if it leaves the grid.
  bool SkipBlock(float gx, float gz, float dx, float dz, float inv_dx, float inv_dz, int step_x,
                 int step_z, float* t, int* ix, int* iz) const;
  float TraceGround(const RayOrigin& origin, const Eigen::Vector3f& d, float t_max) const;
  bool IntersectShape(const Shape& s, const Eigen::Vector3f& o, const Eigen::Vector3f& d,
                      float t_max, float* t, Eigen::Vector3f* n, int* face) const;

  WorldOptions options_;
  std::vector<Eigen::Vector3f> points_;    // densified route (camera centres)
  std::vector<Eigen::Vector2f> tangents_;  // unit (x, z) direction of travel per point
  std::vector<float> arc_;                 // arc length per point
  float min_x_ = 0, max_x_ = 0, min_z_ = 0, max_z_ = 0;  // route bounds
  Raster ground_, distance_;
  std::vector<Shape> shapes_;
  // Uniform 2D grid over the world: per cell a range of shape indices in cell_items_ and the
  // highest point (min y) of its shapes (+inf if empty); 16 bytes, one load per cell step.
  // block_top: the same over the cell's block of kCoarse x kCoarse cells; a rising ray above it
  // skips the whole block.
  struct Cell {
    int begin = 0, end = 0;
    float top = std::numeric_limits<float>::infinity();
    float block_top = std::numeric_limits<float>::infinity();
  };
  float grid_x0_ = 0, grid_z0_ = 0, cell_ = 4;
  int grid_nx_ = 0, grid_nz_ = 0;
  std::vector<Cell> cells_;
  struct CellItem {
    int shape;
    float top;  // the shape's y_top, to skip it without loading the shape
  };
  std::vector<CellItem> cell_items_;
  static constexpr int kCoarse = 8;
  float top_y_ = 0;  // highest point (min y) of all shapes; +inf if none
  // Route points bucketed on the same kind of grid, for clearance checks while placing.
  std::vector<std::vector<int>> route_buckets_;
  std::vector<std::vector<int>> shape_buckets_;
};

}  // namespace cogmap::synth
