#include <cogmap/synth/city_route.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cogmap::synth {
namespace {

// Intersections visited, in grid units; consecutive nodes share a street and the route never
// reverses. Loop 1 runs the outer ring, later legs drive it the other way round and add the
// inner streets, so most streets are seen in both directions.
constexpr int kNodes[][2] = {{0, 0}, {3, 0}, {3, 2}, {0, 2}, {0, 1}, {2, 1}, {2, 0}, {1, 0},
                             {1, 2}, {3, 2}, {3, 0}, {0, 0}, {0, 2}, {2, 2}, {2, 0}, {3, 0}};

struct Piece {  // a straight segment or a quarter-circle arc
  bool arc = false;
  Eigen::Vector2d start = Eigen::Vector2d::Zero(), a = Eigen::Vector2d::Zero(),
                  b = Eigen::Vector2d::Zero(), centre = Eigen::Vector2d::Zero();  // see At()
  double length = 0, radius = 0, cruise = 0;
  double turn_sign = 0;  // +1 when turning towards +90 deg of a (for curvature sign)
};

class Path {
 public:
  void Add(const Piece& p) {
    pieces_.push_back(p);
    begins_.push_back(length_);
    length_ += p.length;
  }
  double length() const { return length_; }
  // Position, unit tangent, signed curvature and cruise speed at arc length s.
  void At(double s, Eigen::Vector2d* pos, Eigen::Vector2d* tan, double* curv,
          double* cruise) const {
    s = std::clamp(s, 0.0, length_);
    std::size_t i = std::upper_bound(begins_.begin(), begins_.end(), s) - begins_.begin() - 1;
    i = std::min(i, pieces_.size() - 1);
    const Piece& p = pieces_[i];
    const double u = s - begins_[i];
    *cruise = p.cruise;
    if (!p.arc) {
      *pos = p.start + p.a * u;
      *tan = p.a;
      *curv = 0;
      return;
    }
    const double th = u / p.radius;
    *pos = p.centre + p.radius * (-p.b * std::cos(th) + p.a * std::sin(th));
    *tan = (p.b * std::sin(th) + p.a * std::cos(th)).normalized();
    *curv = p.turn_sign / p.radius;
  }

 private:
  std::vector<Piece> pieces_;
  std::vector<double> begins_;
  double length_ = 0;
};

// Uniform in [lo, hi) from a small LCG (cruise speeds only).
double UniformFrom(std::uint64_t* state, double lo, double hi) {
  *state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
  return lo + (hi - lo) * static_cast<double>(*state >> 11) * (1.0 / 9007199254740992.0);
}

Path BuildPath(const CityOptions& o) {
  const int n = static_cast<int>(sizeof(kNodes) / sizeof(kNodes[0]));
  // Grid (i, j) -> world (x, z) = (j, i) * block: the first street runs along +z.
  auto node = [&](int k) {
    return Eigen::Vector2d(kNodes[k][1] * o.block_size, kNodes[k][0] * o.block_size);
  };
  std::uint64_t rng = o.seed * 0x9E3779B97F4A7C15ULL + 1;
  const double r = o.turn_radius;
  Path path;
  Eigen::Vector2d cursor = node(0);
  for (int k = 0; k + 1 < n; ++k) {
    const Eigen::Vector2d a = (node(k + 1) - node(k)).normalized();
    const Eigen::Vector2d end = node(k + 1) - (k + 2 < n ? r : 0.0) * a;
    Piece straight;
    straight.start = cursor;
    straight.a = a;
    straight.length = (end - cursor).norm();
    straight.cruise = UniformFrom(&rng, std::min(8.0, o.max_speed), o.max_speed);
    path.Add(straight);
    if (k + 2 >= n) break;
    const Eigen::Vector2d b = (node(k + 2) - node(k + 1)).normalized();
    Piece arc;
    arc.arc = true;
    arc.a = a;
    arc.b = b;
    arc.radius = r;
    arc.centre = node(k + 1) - a * r + b * r;
    arc.length = 0.5 * M_PI * r;
    arc.cruise = o.min_speed;
    arc.turn_sign = (a.x() * b.y() - a.y() * b.x()) > 0 ? 1.0 : -1.0;
    path.Add(arc);
    cursor = node(k + 1) + b * r;
  }
  return path;
}

// Speed along the path: cruise limits, then acceleration / braking limits, then smoothing.
std::vector<double> SpeedProfile(const Path& path, const CityOptions& o, double ds) {
  const std::size_t n = static_cast<std::size_t>(path.length() / ds) + 2;
  std::vector<double> v(n);
  Eigen::Vector2d pos, tan;
  double curv, cruise;
  for (std::size_t i = 0; i < n; ++i) {
    path.At(i * ds, &pos, &tan, &curv, &cruise);
    v[i] = cruise;
  }
  v[0] = std::min(v[0], o.min_speed);
  for (std::size_t i = 1; i < n; ++i)
    v[i] = std::min(v[i], std::sqrt(v[i - 1] * v[i - 1] + 2 * o.accel * ds));
  for (std::size_t i = n - 1; i-- > 0;)
    v[i] = std::min(v[i], std::sqrt(v[i + 1] * v[i + 1] + 2 * o.decel * ds));
  // Moving average over +-8 m: bounded jerk, no kinks in the speed.
  const int half = static_cast<int>(8.0 / ds);
  std::vector<double> smooth(n);
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0;
    int count = 0;
    for (int k = -half; k <= half; ++k) {
      const long j = static_cast<long>(i) + k;
      if (j < 0 || j >= static_cast<long>(n)) continue;
      sum += v[j];
      ++count;
    }
    smooth[i] = sum / count;
  }
  return smooth;
}

double GroundAltitude(const CityOptions& o, double x, double z) {
  return o.hill_height * (0.6 * std::sin(x / 160.0 + 0.4) * std::cos(z / 210.0 - 0.2) +
                          0.4 * std::sin((x + z) / 95.0 + 1.1));
}

}  // namespace

Route MakeCityRoute(const CityOptions& o, double camera_height) {
  if (o.min_speed > o.max_speed || 2 * o.turn_radius >= o.block_size) {
    throw std::invalid_argument("MakeCityRoute: inconsistent speeds or turn radius");
  }
  const Path path = BuildPath(o);
  const double ds = 0.25;
  const std::vector<double> speed = SpeedProfile(path, o, ds);
  auto speed_at = [&](double s) {
    const double g = std::clamp(s / ds, 0.0, static_cast<double>(speed.size() - 1) - 1e-9);
    const std::size_t i = static_cast<std::size_t>(g);
    return speed[i] + (speed[i + 1] - speed[i]) * (g - i);
  };
  // Camera centre (world, y down) at arc length s.
  auto centre = [&](double s) {
    Eigen::Vector2d pos, tan;
    double curv, cruise;
    path.At(s, &pos, &tan, &curv, &cruise);
    return Eigen::Vector3d(pos.x(), -GroundAltitude(o, pos.x(), pos.y()) - camera_height, pos.y());
  };
  Route route;
  const double dt = 1.0 / o.rate;
  const Eigen::Vector3d origin = centre(0);
  const Eigen::Vector3d up(0, -1, 0);
  for (double s = 0; s <= path.length();) {
    Eigen::Vector2d pos, tan;
    double curv, cruise;
    path.At(s, &pos, &tan, &curv, &cruise);
    const double v = speed_at(s);
    const Eigen::Vector3d z_c = (centre(s + 1.0) - centre(s - 1.0)).normalized();
    Eigen::Vector3d x_c = z_c.cross(up).normalized();
    Eigen::Vector3d y_c = z_c.cross(x_c);
    // Body roll away from the turn, proportional to the lateral acceleration v^2 * kappa.
    const double roll = o.roll_per_accel * v * v * curv;
    const Eigen::Vector3d x_r = std::cos(roll) * x_c + std::sin(roll) * y_c;
    y_c = z_c.cross(x_r);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().col(0) = x_r;
    T.linear().col(1) = y_c;
    T.linear().col(2) = z_c;
    T.translation() = centre(s) - origin;
    route.poses.push_back(T);
    route.times.push_back(dt * static_cast<double>(route.times.size()));
    // Midpoint integration of ds/dt = v(s).
    s += dt * speed_at(s + 0.5 * dt * v);
  }
  // Express everything in the first camera's frame, as KITTI does.
  const Eigen::Isometry3d T0_inv = route.poses.front().inverse();
  for (auto& T : route.poses) T = T0_inv * T;
  return route;
}

}  // namespace cogmap::synth
