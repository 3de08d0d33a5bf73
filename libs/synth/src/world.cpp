#include <cogmap/synth/world.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cogmap::synth {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kPointSpacing = 0.5f;  // m between densified route points
constexpr float kMargin = 90.0f;       // m of world beyond the route bounds

// Deterministic RNG for the layout (splitmix64): the layout depends only on seed and route.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ULL + 0x632BE59BD9B4E019ULL) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  float Uniform(float lo, float hi) {
    return lo + (hi - lo) * static_cast<float>(Next() >> 40) * (1.0f / 16777216.0f);
  }
  bool Chance(double p) { return Uniform(0.0f, 1.0f) < p; }
  std::uint32_t Style() { return static_cast<std::uint32_t>(Next() >> 32); }

 private:
  std::uint64_t state_;
};

enum class Zone { kDowntown, kResidential, kIndustrial, kOpen };

// Footprint of a shape as an oriented rectangle (circles as their bounding square).
struct Rect {
  Eigen::Vector2f c, ax, az;  // centre and unit axes
  float hx, hz;
};
Rect FootprintOf(const Shape& s) {
  Rect r;
  r.c = {s.cx, s.cz};
  if (s.kind == ShapeKind::kBox) {
    r.ax = {s.cos_yaw, s.sin_yaw};
    r.az = {-s.sin_yaw, s.cos_yaw};
    r.hx = s.half_x;
    r.hz = s.half_z;
  } else {
    r.ax = {1, 0};
    r.az = {0, 1};
    r.hx = r.hz = s.half_x;
  }
  return r;
}

// Separating-axis test of two oriented rectangles grown by `margin`.
bool RectsOverlap(const Rect& a, const Rect& b, float margin) {
  const Eigen::Vector2f d = b.c - a.c;
  const Eigen::Vector2f axes[4] = {a.ax, a.az, b.ax, b.az};
  for (const auto& n : axes) {
    const float ra = a.hx * std::abs(a.ax.dot(n)) + a.hz * std::abs(a.az.dot(n));
    const float rb = b.hx * std::abs(b.ax.dot(n)) + b.hz * std::abs(b.az.dot(n));
    if (std::abs(d.dot(n)) > ra + rb + margin) return false;
  }
  return true;
}

float DistanceToFootprint(const Shape& s, const Eigen::Vector2f& p) {
  const Eigen::Vector2f d = p - Eigen::Vector2f(s.cx, s.cz);
  if (s.kind != ShapeKind::kBox) return std::max(0.0f, d.norm() - s.half_x);
  const float lx = std::abs(d.x() * s.cos_yaw + d.y() * s.sin_yaw) - s.half_x;
  const float lz = std::abs(-d.x() * s.sin_yaw + d.y() * s.cos_yaw) - s.half_z;
  const float ox = std::max(lx, 0.0f), oz = std::max(lz, 0.0f);
  return std::sqrt(ox * ox + oz * oz);
}

void FootprintBounds(const Shape& s, float grow, float* x0, float* x1, float* z0, float* z1) {
  const Rect r = FootprintOf(s);
  const float ex = r.hx * std::abs(r.ax.x()) + r.hz * std::abs(r.az.x()) + grow;
  const float ez = r.hx * std::abs(r.ax.y()) + r.hz * std::abs(r.az.y()) + grow;
  *x0 = s.cx - ex;
  *x1 = s.cx + ex;
  *z0 = s.cz - ez;
  *z1 = s.cz + ez;
}

}  // namespace

World::World(const std::vector<Eigen::Isometry3d>& route, const WorldOptions& options)
    : World(route, options, {}) {}

World::World(const std::vector<Eigen::Isometry3d>& route, const WorldOptions& options,
             const std::vector<Shape>& extra_shapes)
    : options_(options), cell_(static_cast<float>(options.cell_size)) {
  if (route.empty()) throw std::invalid_argument("synth::World: the route has no poses");
  Densify(route);
  BuildRasters();
  grid_x0_ = min_x_ - kMargin;
  grid_z0_ = min_z_ - kMargin;
  grid_nx_ = static_cast<int>(std::ceil((max_x_ - min_x_ + 2 * kMargin) / cell_)) + 1;
  grid_nz_ = static_cast<int>(std::ceil((max_z_ - min_z_ + 2 * kMargin) / cell_)) + 1;
  route_buckets_.assign(static_cast<std::size_t>(grid_nx_) * grid_nz_, {});
  shape_buckets_.assign(route_buckets_.size(), {});
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const int ix = static_cast<int>((points_[i].x() - grid_x0_) / cell_);
    const int iz = static_cast<int>((points_[i].z() - grid_z0_) / cell_);
    route_buckets_[static_cast<std::size_t>(iz) * grid_nx_ + ix].push_back(static_cast<int>(i));
  }
  for (const auto& s : extra_shapes) TryAdd(s, -1.0f, false);
  PlaceObjects();
  BuildGrid();
  route_buckets_.clear();
  shape_buckets_.clear();
}

void World::Densify(const std::vector<Eigen::Isometry3d>& route) {
  points_.push_back(route.front().translation().cast<float>());
  float since_last = 0.0f;
  for (std::size_t k = 1; k < route.size(); ++k) {
    const Eigen::Vector3f a = route[k - 1].translation().cast<float>();
    const Eigen::Vector3f b = route[k].translation().cast<float>();
    const float len = (b - a).norm();
    float s = kPointSpacing - since_last;
    for (; s <= len; s += kPointSpacing) points_.push_back(a + (b - a) * (s / len));
    since_last = len - (s - kPointSpacing);
  }
  // Direction of travel from +-3 m of route around each point (robust to pose jitter); where
  // the route stands still, the camera's forward axis.
  const int half = static_cast<int>(3.0f / kPointSpacing);
  const int n = static_cast<int>(points_.size());
  const Eigen::Vector3d fwd = route.front().linear().col(2);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f d = points_[std::min(n - 1, i + half)] - points_[std::max(0, i - half)];
    Eigen::Vector2f t(d.x(), d.z());
    if (t.norm() < 1e-3f)
      t = Eigen::Vector2f(static_cast<float>(fwd.x()), static_cast<float>(fwd.z()));
    if (t.norm() < 1e-6f) t = Eigen::Vector2f(0, 1);
    tangents_.push_back(t.normalized());
    arc_.push_back(kPointSpacing * i);
  }
  min_x_ = max_x_ = points_[0].x();
  min_z_ = max_z_ = points_[0].z();
  for (const auto& p : points_) {
    min_x_ = std::min(min_x_, p.x());
    max_x_ = std::max(max_x_, p.x());
    min_z_ = std::min(min_z_, p.z());
    max_z_ = std::max(max_z_, p.z());
  }
}

void World::BuildRasters() {
  const float extent = std::max(max_x_ - min_x_, max_z_ - min_z_) + 2 * kMargin;
  // Ground heights: normalised Gaussian convolution of the route's ground heights, so the road
  // under the camera is camera_height below it and follows its altitude smoothly.
  ground_.step = std::max(2.0f, extent / 2000.0f);
  ground_.x0 = min_x_ - kMargin;
  ground_.z0 = min_z_ - kMargin;
  const int gnx = static_cast<int>(std::ceil((max_x_ - min_x_ + 2 * kMargin) / ground_.step)) + 2;
  const int gnz = static_cast<int>(std::ceil((max_z_ - min_z_ + 2 * kMargin) / ground_.step)) + 2;
  cv::Mat sum = cv::Mat::zeros(gnz, gnx, CV_32F), weight = cv::Mat::zeros(gnz, gnx, CV_32F);
  const float h = static_cast<float>(options_.camera_height);
  for (const auto& p : points_) {  // bilinear splat: no quantisation of the positions
    const float gx = (p.x() - ground_.x0) / ground_.step, gz = (p.z() - ground_.z0) / ground_.step;
    const int ix = static_cast<int>(gx), iz = static_cast<int>(gz);
    const float tx = gx - static_cast<float>(ix), tz = gz - static_cast<float>(iz);
    const float w[4] = {(1 - tx) * (1 - tz), tx * (1 - tz), (1 - tx) * tz, tx * tz};
    for (int k = 0; k < 4; ++k) {
      sum.at<float>(iz + k / 2, ix + k % 2) += w[k] * (p.y() + h);
      weight.at<float>(iz + k / 2, ix + k % 2) += w[k];
    }
  }
  const double sigma = std::max(0.5, options_.ground_smoothing / ground_.step);
  cv::GaussianBlur(sum, sum, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  cv::GaussianBlur(weight, weight, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  double max_w = 0;
  cv::minMaxLoc(weight, nullptr, &max_w);
  cv::Mat invalid(gnz, gnx, CV_8U);
  ground_.values = cv::Mat(gnz, gnx, CV_32F);
  for (int r = 0; r < gnz; ++r) {
    for (int c = 0; c < gnx; ++c) {
      const float w = weight.at<float>(r, c);
      const bool ok = w > 1e-3 * max_w;
      invalid.at<uchar>(r, c) = ok ? 0 : 255;
      ground_.values.at<float>(r, c) = ok ? sum.at<float>(r, c) / w : 0.0f;
    }
  }
  // Far from the route: the height of the nearest smoothed cell.
  cv::Mat dist, labels;
  cv::distanceTransform(invalid, dist, labels, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
  std::vector<float> label_value(static_cast<std::size_t>(gnx) * gnz + 1, 0.0f);
  for (int r = 0; r < gnz; ++r)
    for (int c = 0; c < gnx; ++c)
      if (!invalid.at<uchar>(r, c))
        label_value[labels.at<int>(r, c)] = ground_.values.at<float>(r, c);
  for (int r = 0; r < gnz; ++r)
    for (int c = 0; c < gnx; ++c)
      if (invalid.at<uchar>(r, c))
        ground_.values.at<float>(r, c) = label_value[labels.at<int>(r, c)];

  // Distance to the route centre line, for road, kerb and sidewalk.
  distance_.step = std::max(0.5f, extent / 4000.0f);
  distance_.x0 = ground_.x0;
  distance_.z0 = ground_.z0;
  const int dnx = static_cast<int>(std::ceil((max_x_ - min_x_ + 2 * kMargin) / distance_.step)) + 2;
  const int dnz = static_cast<int>(std::ceil((max_z_ - min_z_ + 2 * kMargin) / distance_.step)) + 2;
  cv::Mat mask(dnz, dnx, CV_8U, cv::Scalar(255));
  auto to_px = [&](const Eigen::Vector3f& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - distance_.x0) / distance_.step)),
                     static_cast<int>(std::lround((p.z() - distance_.z0) / distance_.step)));
  };
  for (std::size_t i = 0; i + 1 < points_.size(); ++i)
    cv::line(mask, to_px(points_[i]), to_px(points_[i + 1]), cv::Scalar(0), 1, cv::LINE_8);
  mask.at<uchar>(to_px(points_[0])) = 0;
  cv::distanceTransform(mask, distance_.values, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  distance_.values *= distance_.step;
  ground_.Finish();
  distance_.Finish();
}

float World::ShapeClearance(const Shape& s) const {
  float best = kInf;
  for (const auto& p : points_) best = std::min(best, DistanceToFootprint(s, {p.x(), p.z()}));
  return best;
}

bool World::Overlaps(const Shape& s) const {
  float x0, x1, z0, z1;
  FootprintBounds(s, 0.5f, &x0, &x1, &z0, &z1);
  const Rect a = FootprintOf(s);
  const int ix0 = std::max(0, static_cast<int>((x0 - grid_x0_) / cell_));
  const int ix1 = std::min(grid_nx_ - 1, static_cast<int>((x1 - grid_x0_) / cell_));
  const int iz0 = std::max(0, static_cast<int>((z0 - grid_z0_) / cell_));
  const int iz1 = std::min(grid_nz_ - 1, static_cast<int>((z1 - grid_z0_) / cell_));
  for (int iz = iz0; iz <= iz1; ++iz)
    for (int ix = ix0; ix <= ix1; ++ix)
      for (int j : shape_buckets_[static_cast<std::size_t>(iz) * grid_nx_ + ix])
        if (RectsOverlap(a, FootprintOf(shapes_[j]), 0.5f)) return true;
  return false;
}

bool World::TryAdd(const Shape& s, float clearance, bool check_overlap) {
  float x0, x1, z0, z1;
  FootprintBounds(s, std::max(clearance, 0.0f), &x0, &x1, &z0, &z1);
  const float gx1 = grid_x0_ + cell_ * grid_nx_, gz1 = grid_z0_ + cell_ * grid_nz_;
  if (x0 < grid_x0_ || z0 < grid_z0_ || x1 >= gx1 || z1 >= gz1) return false;
  const int ix0 = static_cast<int>((x0 - grid_x0_) / cell_);
  const int ix1 = static_cast<int>((x1 - grid_x0_) / cell_);
  const int iz0 = static_cast<int>((z0 - grid_z0_) / cell_);
  const int iz1 = static_cast<int>((z1 - grid_z0_) / cell_);
  if (clearance > 0) {
    for (int iz = iz0; iz <= iz1; ++iz)
      for (int ix = ix0; ix <= ix1; ++ix)
        for (int i : route_buckets_[static_cast<std::size_t>(iz) * grid_nx_ + ix])
          if (DistanceToFootprint(s, {points_[i].x(), points_[i].z()}) < clearance) return false;
  }
  if (check_overlap && Overlaps(s)) return false;
  const int id = static_cast<int>(shapes_.size());
  shapes_.push_back(s);
  for (int k = 0; k < 8; ++k) {
    std::uint32_t h = s.style + 0x51ED27U * static_cast<std::uint32_t>(k + 1);
    h = (h ^ (h >> 16)) * 0x7feb352dU;
    h = (h ^ (h >> 15)) * 0x846ca68bU;
    h ^= h >> 16;
    shapes_.back().param[k] = static_cast<float>(h >> 8) * (1.0f / 16777216.0f);
  }
  FootprintBounds(s, 0.0f, &x0, &x1, &z0, &z1);
  for (int iz = static_cast<int>((z0 - grid_z0_) / cell_);
       iz <= static_cast<int>((z1 - grid_z0_) / cell_); ++iz)
    for (int ix = static_cast<int>((x0 - grid_x0_) / cell_);
         ix <= static_cast<int>((x1 - grid_x0_) / cell_); ++ix)
      shape_buckets_[static_cast<std::size_t>(iz) * grid_nx_ + ix].push_back(id);
  return true;
}

void World::PlaceObjects() {
  Rng rng(options_.seed);
  const float clear = static_cast<float>(options_.clearance);
  const float road = static_cast<float>(options_.road_half_width);
  const float walk = static_cast<float>(options_.sidewalk_width);
  struct SideState {
    Zone zone = Zone::kOpen;
    float zone_end = -1, next_building = 0, next_far = 0, next_wall = 0, next_pole = 0,
          next_tree = 0, next_car = 0, next_rail = 0;
  };
  SideState sides[2];
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const float s = arc_[i];
    const Eigen::Vector2f p(points_[i].x(), points_[i].z());
    const Eigen::Vector2f t = tangents_[i];
    for (int side = 0; side < 2; ++side) {
      SideState& st = sides[side];
      const float sign = side == 0 ? 1.0f : -1.0f;
      const Eigen::Vector2f out = sign * Eigen::Vector2f(t.y(), -t.x());  // away from the road
      // A box of length len (along t), depth dep (across), whose near face is at `lateral`.
      auto make_box = [&](Material m, float lateral, float len, float dep, float height,
                          float sink) {
        Shape b;
        b.kind = ShapeKind::kBox;
        b.material = m;
        const Eigen::Vector2f c = p + t * (0.5f * len) + out * (lateral + 0.5f * dep);
        b.cx = c.x();
        b.cz = c.y();
        b.cos_yaw = t.x();
        b.sin_yaw = t.y();
        b.half_x = 0.5f * len;
        b.half_z = 0.5f * dep;
        const float gy = GroundY(b.cx, b.cz);
        b.y_bottom = gy + sink;
        b.y_top = gy - height;
        b.style = rng.Style();
        return b;
      };
      if (s >= st.zone_end) {
        const float u = rng.Uniform(0, 1);
        if (u >= options_.building_density) {
          st.zone = Zone::kOpen;
        } else {
          const float v = rng.Uniform(0, 1);
          st.zone =
              v < 0.35f ? Zone::kDowntown : (v < 0.8f ? Zone::kResidential : Zone::kIndustrial);
        }
        st.zone_end = s + rng.Uniform(60, 170);
      }
      if (st.zone != Zone::kOpen && s >= st.next_building) {
        float lateral, len, dep, height, gap;
        if (st.zone == Zone::kDowntown) {
          lateral = rng.Uniform(road + walk, road + walk + 3);
          len = rng.Uniform(12, 30);
          dep = rng.Uniform(10, 20);
          height = rng.Uniform(12, 30);
          gap = rng.Uniform(0.6f, 3);
        } else if (st.zone == Zone::kResidential) {
          lateral = rng.Uniform(road + walk + 1, road + walk + 7);
          len = rng.Uniform(8, 17);
          dep = rng.Uniform(8, 12);
          height = rng.Uniform(5, 11);
          gap = rng.Uniform(3, 10);
        } else {
          lateral = rng.Uniform(road + walk + 3, road + walk + 14);
          len = rng.Uniform(20, 45);
          dep = rng.Uniform(15, 30);
          height = rng.Uniform(5, 10);
          gap = rng.Uniform(5, 15);
        }
        const Shape b = make_box(Material::kBuilding, lateral, len, dep, height, 1.0f);
        st.next_building = TryAdd(b, clear + 2.0f, true) ? s + len + gap : s + 2.0f;
      }
      if (st.zone == Zone::kOpen && s >= st.next_far) {
        // Sparse distant structures keep open stretches textured and give parallax.
        const float far_scale = static_cast<float>(options_.far_lateral_scale);
        const Shape b =
            make_box(Material::kBuilding, far_scale * rng.Uniform(22, 50), rng.Uniform(15, 40),
                     rng.Uniform(10, 25), rng.Uniform(6, 22), 1.0f);
        const bool placed = rng.Chance(0.6) && TryAdd(b, clear + 10.0f, true);
        st.next_far = s + (placed ? 2 * b.half_x : 0.0f) + rng.Uniform(10, 40);
      }
      if ((st.zone == Zone::kOpen || st.zone == Zone::kIndustrial) && s >= st.next_wall) {
        const float len = rng.Uniform(8, 30);
        const Shape w = make_box(Material::kWall, rng.Uniform(road + walk + 0.5f, road + walk + 5),
                                 len, 0.3f, rng.Uniform(1.0f, 2.4f), 0.3f);
        const bool placed = rng.Chance(0.5) && TryAdd(w, clear + 1.0f, true);
        st.next_wall = s + (placed ? len : 0.0f) + rng.Uniform(4, 25);
      }
      if (options_.guard_rails && s >= st.next_rail) {
        // A W-beam band 0.45-0.8 m above the road edge in overlapping 4.2 m segments, on a post
        // every 4 m: the verge stays visible under the band, as on a real motorway.
        const Shape rail = make_box(Material::kRail, road + 0.2f, 4.2f, 0.1f, 0.8f, -0.45f);
        TryAdd(rail, clear, false);
        const Shape post = make_box(Material::kPole, road + 0.3f, 0.12f, 0.12f, 0.75f, 0.1f);
        TryAdd(post, clear, false);
        st.next_rail = s + 4.0f;
      }
      if (s >= st.next_pole) {
        Shape pole;
        pole.kind = ShapeKind::kCylinder;
        pole.material = Material::kPole;
        const Eigen::Vector2f c = p + out * (road + 0.6f);
        pole.cx = c.x();
        pole.cz = c.y();
        pole.half_x = 0.13f;
        const float gy = GroundY(pole.cx, pole.cz);
        pole.y_bottom = gy + 0.3f;
        pole.y_top = gy - rng.Uniform(5.5f, 8.5f);
        pole.style = rng.Style();
        TryAdd(pole, clear, true);
        const float spacing = static_cast<float>(options_.pole_spacing);
        st.next_pole = s + rng.Uniform(0.7f * spacing, 1.3f * spacing);
      }
      if (s >= st.next_tree) {
        const float r = rng.Uniform(1.4f, 2.8f);
        const float prob = options_.tree_density * (st.zone == Zone::kDowntown ? 0.5 : 1.0);
        const float lateral = std::max(road + 1.2f, clear + r + 0.3f) +
                              rng.Uniform(0, st.zone == Zone::kOpen ? 8.0f : 1.5f);
        const Eigen::Vector2f c = p + out * lateral;
        const float gy = GroundY(c.x(), c.y());
        const float trunk_h = rng.Uniform(2.0f, 3.5f);
        Shape crown;
        crown.kind = ShapeKind::kSphere;
        crown.material = Material::kCrown;
        crown.cx = c.x();
        crown.cz = c.y();
        crown.half_x = r;
        crown.cy = gy - trunk_h - 0.8f * r;
        crown.y_top = crown.cy - r;
        crown.y_bottom = crown.cy + r;
        crown.style = rng.Style();
        if (rng.Chance(prob) && TryAdd(crown, clear, true)) {
          Shape trunk = crown;
          trunk.kind = ShapeKind::kCylinder;
          trunk.material = Material::kTrunk;
          trunk.half_x = rng.Uniform(0.15f, 0.3f);
          trunk.y_bottom = gy + 0.3f;
          trunk.y_top = crown.cy;
          TryAdd(trunk, -1.0f, false);
        }
        st.next_tree = s + rng.Uniform(7, 15);
      }
      if (st.zone != Zone::kOpen && s >= st.next_car) {
        const float len = rng.Uniform(3.8f, 4.8f), width = rng.Uniform(1.7f, 1.95f);
        const float lateral = std::max(road - width - 0.3f, clear + 0.1f) + rng.Uniform(0, 0.3f);
        Shape body = make_box(Material::kCar, lateral, len, width, rng.Uniform(0.85f, 1.0f), 0.1f);
        if (rng.Chance(options_.car_density) && TryAdd(body, clear, true)) {
          // The cabin sits inside the body's footprint: no overlap check against it.
          Shape cabin = body;
          cabin.half_x *= rng.Uniform(0.5f, 0.65f);
          cabin.half_z *= 0.9f;
          cabin.y_bottom = body.y_top + 0.01f;
          cabin.y_top = body.y_top - rng.Uniform(0.45f, 0.65f);
          TryAdd(cabin, -1.0f, false);
        }
        st.next_car = s + len + rng.Uniform(1.0f, 6.0f);
      }
    }
  }
}

void World::BuildGrid() {
  const std::size_t cells = static_cast<std::size_t>(grid_nx_) * grid_nz_;
  cells_.assign(cells, Cell{});
  cell_items_.clear();
  for (std::size_t c = 0; c < cells; ++c) {
    cells_[c].begin = static_cast<int>(cell_items_.size());
    for (int j : shape_buckets_[c]) {
      cell_items_.push_back({j, shapes_[j].y_top});
      cells_[c].top = std::min(cells_[c].top, shapes_[j].y_top);
    }
    cells_[c].end = static_cast<int>(cell_items_.size());
  }
  top_y_ = kInf;
  for (const auto& s : shapes_) top_y_ = std::min(top_y_, s.y_top);
  const int coarse_nx = (grid_nx_ + kCoarse - 1) / kCoarse;
  std::vector<float> block_top(
      static_cast<std::size_t>(coarse_nx) * ((grid_nz_ + kCoarse - 1) / kCoarse), kInf);
  auto block_of = [&](int ix, int iz) {
    return static_cast<std::size_t>(iz / kCoarse) * coarse_nx + ix / kCoarse;
  };
  for (int iz = 0; iz < grid_nz_; ++iz)
    for (int ix = 0; ix < grid_nx_; ++ix) {
      float& top = block_top[block_of(ix, iz)];
      top = std::min(top, cells_[static_cast<std::size_t>(iz) * grid_nx_ + ix].top);
    }
  for (int iz = 0; iz < grid_nz_; ++iz)
    for (int ix = 0; ix < grid_nx_; ++ix)
      cells_[static_cast<std::size_t>(iz) * grid_nx_ + ix].block_top = block_top[block_of(ix, iz)];
}

bool World::IntersectShape(const Shape& s, const Eigen::Vector3f& o, const Eigen::Vector3f& d,
                           float t_max, float* t_hit, Eigen::Vector3f* n, int* face) const {
  const float ox = o.x() - s.cx, oz = o.z() - s.cz;
  if (s.kind == ShapeKind::kBox) {
    const float lox = ox * s.cos_yaw + oz * s.sin_yaw, loz = -ox * s.sin_yaw + oz * s.cos_yaw;
    const float ldx = d.x() * s.cos_yaw + d.z() * s.sin_yaw;
    const float ldz = -d.x() * s.sin_yaw + d.z() * s.cos_yaw;
    const float ix = 1.0f / ldx, iy = 1.0f / d.y(), iz = 1.0f / ldz;
    float tx0 = (-s.half_x - lox) * ix, tx1 = (s.half_x - lox) * ix;
    float ty0 = (s.y_top - o.y()) * iy, ty1 = (s.y_bottom - o.y()) * iy;
    float tz0 = (-s.half_z - loz) * iz, tz1 = (s.half_z - loz) * iz;
    if (tx0 > tx1) std::swap(tx0, tx1);
    if (ty0 > ty1) std::swap(ty0, ty1);
    if (tz0 > tz1) std::swap(tz0, tz1);
    float t_near = tx0;
    int axis = 0;
    if (tz0 > t_near) {
      t_near = tz0;
      axis = 1;
    }
    if (ty0 > t_near) {
      t_near = ty0;
      axis = 2;
    }
    const float t_far = std::min(tx1, std::min(ty1, tz1));
    if (!(t_near <= t_far) || t_near <= 1e-4f || t_near >= t_max) return false;
    *t_hit = t_near;
    *face = axis;
    if (axis == 0) {
      const float sg = ldx > 0 ? -1.0f : 1.0f;
      *n = Eigen::Vector3f(sg * s.cos_yaw, 0, sg * s.sin_yaw);
    } else if (axis == 1) {
      const float sg = ldz > 0 ? -1.0f : 1.0f;
      *n = Eigen::Vector3f(-sg * s.sin_yaw, 0, sg * s.cos_yaw);
    } else {
      *n = Eigen::Vector3f(0, d.y() > 0 ? -1.0f : 1.0f, 0);
    }
    return true;
  }
  if (s.kind == ShapeKind::kCylinder) {
    const float a = d.x() * d.x() + d.z() * d.z();
    if (a < 1e-12f) return false;
    const float b = ox * d.x() + oz * d.z();
    const float c = ox * ox + oz * oz - s.half_x * s.half_x;
    const float disc = b * b - a * c;
    if (disc < 0) return false;
    const float t = (-b - std::sqrt(disc)) / a;
    if (t <= 1e-4f || t >= t_max) return false;
    const float y = o.y() + t * d.y();
    if (y < s.y_top || y > s.y_bottom) return false;
    *t_hit = t;
    *face = 0;
    *n = Eigen::Vector3f(ox + t * d.x(), 0, oz + t * d.z()) / s.half_x;
    return true;
  }
  const Eigen::Vector3f oc(ox, o.y() - s.cy, oz);
  const float a = d.squaredNorm();
  const float b = oc.dot(d);
  const float c = oc.squaredNorm() - s.half_x * s.half_x;
  const float disc = b * b - a * c;
  if (disc < 0) return false;
  const float t = (-b - std::sqrt(disc)) / a;
  if (t <= 1e-4f || t >= t_max) return false;
  *t_hit = t;
  *face = 0;
  *n = (oc + t * d) / s.half_x;
  return true;
}

float World::TraceGround(const RayOrigin& origin, const Eigen::Vector3f& d, float t_max) const {
  const Eigen::Vector3f& o = origin.o;
  // f(t) = ray_y(t) - ground_y(t) (y down): negative above the ground, f(0) < 0.
  auto f = [&](float t) {
    const Eigen::Vector3f p = o + t * d;
    return p.y() - GroundY(p.x(), p.z());
  };
  const float gx = origin.dydx, gz = origin.dydz;
  const float g0 = origin.ground_y;
  if (o.y() >= g0) return kInf;  // below the ground: nothing sensible to see
  // Bracket the first crossing, starting from the hit with the local tangent plane.
  const float slope0 = d.y() - gx * d.x() - gz * d.z();
  float lo = 0, f_lo = o.y() - g0, hi, f_hi;
  const float t_plane = slope0 > 1e-7f ? (g0 - o.y()) / slope0 : kInf;
  if (t_plane < t_max) {
    hi = t_plane;
    f_hi = f(hi);
    if (std::abs(f_hi) < 1e-3f) return hi;  // locally planar ground: the usual case
    while (f_hi < 0) {
      if (hi >= t_max) return kInf;
      lo = hi;
      f_lo = f_hi;
      hi = std::min(t_max, hi * 1.25f + 0.5f);
      f_hi = f(hi);
    }
  } else {
    hi = t_max;
    f_hi = f(hi);
    if (f_hi < 0) return kInf;
  }
  // Illinois regula falsi: converges fast on the smooth height field, never leaves the bracket.
  int side = 0;
  for (int it = 0; it < 10 && hi - lo > 2e-4f * hi; ++it) {
    const float t = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
    const float ft = f(t);
    if (ft < 0) {
      lo = t;
      f_lo = ft;
      if (side == -1) f_hi *= 0.5f;
      side = -1;
    } else {
      hi = t;
      f_hi = ft;
      if (side == 1) f_lo *= 0.5f;
      side = 1;
    }
    if (std::abs(ft) < 1e-3f) return t;  // 1 mm
  }
  return f_hi - f_lo != 0 ? (lo * f_hi - hi * f_lo) / (f_hi - f_lo) : hi;
}

bool World::SkipBlock(float gx, float gz, float dx, float dz, float inv_dx, float inv_dz,
                      int step_x, int step_z, float* t, int* ix, int* iz) const {
  const int bx = *ix / kCoarse, bz = *iz / kCoarse;
  const int x_out = step_x > 0 ? (bx + 1) * kCoarse : bx * kCoarse - 1;  // first cell outside
  const int z_out = step_z > 0 ? (bz + 1) * kCoarse : bz * kCoarse - 1;
  const float tx = std::isinf(inv_dx)
                       ? kInf
                       : (static_cast<float>(step_x > 0 ? x_out : x_out + 1) - gx) * inv_dx;
  const float tz = std::isinf(inv_dz)
                       ? kInf
                       : (static_cast<float>(step_z > 0 ? z_out : z_out + 1) - gz) * inv_dz;
  if (tx < tz) {
    *t = tx;
    *ix = x_out;
    *iz = std::clamp(static_cast<int>(gz + dz * tx), bz * kCoarse, bz * kCoarse + kCoarse - 1);
  } else {
    *t = tz;
    *iz = z_out;
    *ix = std::clamp(static_cast<int>(gx + dx * tz), bx * kCoarse, bx * kCoarse + kCoarse - 1);
  }
  return !std::isinf(*t) && *ix >= 0 && *ix < grid_nx_ && *iz >= 0 && *iz < grid_nz_;
}

namespace {

constexpr int kHorizonBins = 2048;

// Pseudo-angle of the 2D direction (x, z) in [0, 4): monotonic in the true angle, no atan2.
float PseudoAngle(float x, float z) {
  const float sum = std::abs(x) + std::abs(z);
  if (sum == 0) return 0;
  const float p = x / sum;
  return z >= 0 ? 1.0f - p : 3.0f + p;
}

int HorizonBin(float x, float z) {
  return std::min(kHorizonBins - 1, static_cast<int>(PseudoAngle(x, z) * (kHorizonBins / 4.0f)));
}

}  // namespace

RayOrigin World::ImageOrigin(const Eigen::Vector3f& o) const {
  RayOrigin r = Origin(o);
  r.horizon.assign(kHorizonBins, 0.0f);
  r.horizon_top.assign(kHorizonBins, 0.0f);
  const float reach = static_cast<float>(options_.max_distance);
  // Raises the bound over the azimuth range of the 2D points corners[0..n) (seen from o, all
  // within less than 180 degrees of each other) to h / near.
  auto raise = [&](const Eigen::Vector2f* corners, int n, float h, float near) {
    const float ref = PseudoAngle(corners[0].x(), corners[0].y());
    float lo = 0, hi = 0;
    for (int k = 1; k < n; ++k) {
      float delta = PseudoAngle(corners[k].x(), corners[k].y()) - ref;
      delta -= delta > 2.0f ? 4.0f : (delta <= -2.0f ? -4.0f : 0.0f);
      lo = std::min(lo, delta);
      hi = std::max(hi, delta);
    }
    // One bin of margin each side against rounding.
    const int b0 = static_cast<int>(std::floor((ref + lo) * (kHorizonBins / 4.0f))) - 1;
    const int b1 = static_cast<int>(std::floor((ref + hi) * (kHorizonBins / 4.0f))) + 1;
    const float tan_top = h / near;
    for (int k = b0; k <= b1; ++k) {
      float& bin =
          r.horizon[static_cast<std::size_t>((k % kHorizonBins + kHorizonBins) % kHorizonBins)];
      bin = std::max(bin, tan_top);
      float& top = r.horizon_top[static_cast<std::size_t>(&bin - r.horizon.data())];
      top = std::max(top, h);
    }
  };
  float free2 = kInf;  // squared 2D distance to the nearest footprint
  for (const Shape& s : shapes_) {
    if (s.kind == ShapeKind::kBox) {
      const float ox = o.x() - s.cx, oz = o.z() - s.cz;
      const float ex = std::max(0.0f, std::abs(ox * s.cos_yaw + oz * s.sin_yaw) - s.half_x);
      const float ez = std::max(0.0f, std::abs(-ox * s.sin_yaw + oz * s.cos_yaw) - s.half_z);
      free2 = std::min(free2, ex * ex + ez * ez);
    } else {
      const float e = std::max(0.0f, std::hypot(o.x() - s.cx, o.z() - s.cz) - s.half_x);
      free2 = std::min(free2, e * e);
    }
  }
  // 1 mm and 0.1 % margin against rounding.
  r.free_radius = std::max(0.0f, std::sqrt(free2) * 0.999f - 1e-3f);
  for (const Shape& s : shapes_) {
    const float h = o.y() - s.y_top;  // top above the camera (y down)
    if (h <= 0) continue;             // a rising ray never reaches it
    // Every point of the shape is at least `near` away (2D) and h above the camera at most,
    // so a ray rising faster than h / near passes above it.
    const float cx = s.cx - o.x(), cz = s.cz - o.z();
    const float radius = s.kind == ShapeKind::kBox ? std::hypot(s.half_x, s.half_z) : s.half_x;
    const float dist = std::hypot(cx, cz);
    if (dist - radius >= reach) continue;
    if (s.kind != ShapeKind::kBox) {
      const float near = dist - radius;
      if (near < 0.25f) {  // camera (almost) inside the footprint: no bound at all
        r.horizon.clear();
        r.horizon_top.clear();
        return r;
      }
      // Square around the circle: its corners span the circle's azimuth range.
      const Eigen::Vector2f sq[4] = {{cx - radius, cz - radius},
                                     {cx + radius, cz - radius},
                                     {cx - radius, cz + radius},
                                     {cx + radius, cz + radius}};
      if (near > 1.5f * radius) {
        raise(sq, 4, h, near);
        continue;
      }
    }
    // Boxes (and circles seen from close by, as their bounding square): pieces of <= 4 m a side,
    // each with its exact distance, so a long facade close by raises only its own azimuths.
    const bool box = s.kind == ShapeKind::kBox;
    const float hx = box ? s.half_x : s.half_x, hz = box ? s.half_z : s.half_x;
    const float cs = box ? s.cos_yaw : 1.0f, sn = box ? s.sin_yaw : 0.0f;
    const int nx = std::max(1, static_cast<int>(std::ceil(hx / 2.0f)));
    const int nz = std::max(1, static_cast<int>(std::ceil(hz / 2.0f)));
    // Camera in the box frame (local x along (cs, sn)).
    const float ox = -cx * cs - cz * sn, oz = cx * sn - cz * cs;
    for (int i = 0; i < nx; ++i) {
      const float x0 = -hx + 2 * hx * i / nx, x1 = -hx + 2 * hx * (i + 1) / nx;
      for (int j = 0; j < nz; ++j) {
        const float z0 = -hz + 2 * hz * j / nz, z1 = -hz + 2 * hz * (j + 1) / nz;
        const float ex = std::max({x0 - ox, ox - x1, 0.0f}),
                    ez = std::max({z0 - oz, oz - z1, 0.0f});
        const float near = std::hypot(ex, ez);
        if (near >= reach) continue;
        if (near < 0.25f) {
          r.horizon.clear();
          r.horizon_top.clear();
          return r;
        }
        Eigen::Vector2f corners[4];
        int k = 0;
        for (float lx : {x0, x1})
          for (float lz : {z0, z1})
            corners[k++] = Eigen::Vector2f(cx + lx * cs - lz * sn, cz + lx * sn + lz * cs);
        raise(corners, 4, h, near);
      }
    }
  }
  return r;
}

float World::RisingLimit(const RayOrigin& origin, const Eigen::Vector3f& d) const {
  if (d.y() >= 0) return kInf;
  // Above every shape beyond the height of the tallest one (y down).
  float limit = (top_y_ - origin.o.y()) / d.y();
  if (origin.horizon.empty()) return limit;
  const auto bin = static_cast<std::size_t>(HorizonBin(d.x(), d.z()));
  // tan(elevation) = -d.y / |d_xz| above the bin's bound: no shape at all (compared squared,
  // 0.1 % margin).
  const float bound = origin.horizon[bin];
  if (d.y() * d.y() > bound * bound * (d.x() * d.x() + d.z() * d.z()) * 1.002f + 1e-12f) {
    return -1.0f;
  }
  // The ray keeps its azimuth: above the tallest shape of its bin, it is above all of them.
  return std::min(limit, origin.horizon_top[bin] * 1.001f / -d.y());
}

Hit World::Trace(const RayOrigin& origin, const Eigen::Vector3f& d, float t_max) const {
  const Eigen::Vector3f& o = origin.o;
  Hit hit;
  const float t_ground = TraceGround(origin, d, t_max);
  float best = std::min(t_ground, t_max);
  // 2D DDA over the grid (Amanatides & Woo) in cell units.
  const float gx = (o.x() - grid_x0_) / cell_, gz = (o.z() - grid_z0_) / cell_;
  const float dx = d.x() / cell_, dz = d.z() / cell_;
  const float inv_dx = dx != 0 ? 1.0f / dx : kInf, inv_dz = dz != 0 ? 1.0f / dz : kInf;
  // Clip the ray to the grid rectangle.
  float t0 = 0, t1 = best;
  auto clip = [&](float g, float inv, float n) {
    if (std::isinf(inv)) return g >= 0 && g < n;
    float a = (0 - g) * inv, b = (n - g) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    return t0 < t1;
  };
  // A rising ray is above every shape beyond t_top: sky rays stop walking early (or never start).
  const float t_top = RisingLimit(origin, d);
  // No footprint within free_radius (2D) of the origin: the walk starts there.
  if (origin.free_radius > 0) {
    const float flat = std::sqrt(d.x() * d.x() + d.z() * d.z());
    if (flat > 0) t0 = origin.free_radius / flat;
  }
  if (t_top >= 0 && clip(gx, inv_dx, static_cast<float>(grid_nx_)) &&
      clip(gz, inv_dz, static_cast<float>(grid_nz_))) {
    const float sx = gx + dx * t0, sz = gz + dz * t0;
    int ix = std::clamp(static_cast<int>(sx), 0, grid_nx_ - 1);
    int iz = std::clamp(static_cast<int>(sz), 0, grid_nz_ - 1);
    const int step_x = dx > 0 ? 1 : -1, step_z = dz > 0 ? 1 : -1;
    const float delta_x = std::abs(inv_dx), delta_z = std::abs(inv_dz);
    float next_x = std::isinf(inv_dx) ? kInf : ((dx > 0 ? ix + 1 : ix) - gx) * inv_dx;
    float next_z = std::isinf(inv_dz) ? kInf : ((dz > 0 ? iz + 1 : iz) - gz) * inv_dz;
    // The last shapes tested: a shape spans several consecutive cells of the walk.
    int mailbox[4] = {-1, -1, -1, -1};
    int mail_count = 0;
    float t_in = t0;
    Eigen::Vector3f n(0, -1, 0);
    int face = 0;
    const bool rising = d.y() < 0;
    const int cell_step_z = step_z * grid_nx_;
    std::size_t c = static_cast<std::size_t>(iz) * grid_nx_ + ix;
    while (t_in < best && t_in <= t_top) {
      const Cell& cell = cells_[c];
      if (rising && o.y() + d.y() * t_in < cell.block_top) {
        // Above everything in this coarse block for the rest of the ray: jump to its exit.
        if (!SkipBlock(gx, gz, dx, dz, inv_dx, inv_dz, step_x, step_z, &t_in, &ix, &iz)) break;
        next_x = std::isinf(inv_dx) ? kInf : ((dx > 0 ? ix + 1 : ix) - gx) * inv_dx;
        next_z = std::isinf(inv_dz) ? kInf : ((dz > 0 ? iz + 1 : iz) - gz) * inv_dz;
        c = static_cast<std::size_t>(iz) * grid_nx_ + ix;
        continue;
      }
      const bool along_x = next_x < next_z;
      const float t_out = along_x ? next_x : next_z;
      if (cell.begin != cell.end) {
        // Skip the shapes of a cell when the ray passes above all of them (y is down).
        const float y_low = o.y() + d.y() * (rising ? t_in : std::min(t_out, best));
        if (y_low >= cell.top) {
          for (int k = cell.begin; k < cell.end; ++k) {
            if (y_low < cell_items_[k].top) continue;  // above this shape
            const int j = cell_items_[k].shape;
            if ((mailbox[0] == j) | (mailbox[1] == j) | (mailbox[2] == j) | (mailbox[3] == j))
              continue;
            mailbox[mail_count++ & 3] = j;
            float t;
            Eigen::Vector3f nn(0, -1, 0);
            int ff;
            if (IntersectShape(shapes_[j], o, d, best, &t, &nn, &ff)) {
              best = t;
              n = nn;
              face = ff;
              hit.kind = HitKind::kShape;
              hit.shape = j;
            }
          }
        }
      }
      if (best <= t_out) break;
      t_in = t_out;
      // Branch-free step (the x / z choice is unpredictable for diagonal rays).
      ix += along_x ? step_x : 0;
      iz += along_x ? 0 : step_z;
      c += along_x ? step_x : cell_step_z;
      next_x += along_x ? delta_x : 0.0f;
      next_z += along_x ? 0.0f : delta_z;
      if (static_cast<unsigned>(ix) >= static_cast<unsigned>(grid_nx_) ||
          static_cast<unsigned>(iz) >= static_cast<unsigned>(grid_nz_))
        break;
    }
    if (hit.kind == HitKind::kShape) {
      hit.t = best;
      hit.normal = n;
      hit.face = face;
      return hit;
    }
  }
  if (t_ground <= t_max) {
    float ddx, ddz;
    const Eigen::Vector3f p = o + t_ground * d;
    GroundY(p.x(), p.z(), &ddx, &ddz);
    hit.kind = HitKind::kGround;
    hit.t = t_ground;
    hit.normal = Eigen::Vector3f(ddx, -1.0f, ddz).normalized();
  }
  return hit;
}

}  // namespace cogmap::synth
