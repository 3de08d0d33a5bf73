#pragma once
// A synthetic street for the BVC tests and benchmark: facades with random setbacks on both
// sides of a straight road along +x (y = 0 is the road's centre), with trees and poles at random
// places, as 2-D boundary points; and what a forward stereo camera driving it sees per frame.
#include <cogmap/bvc/boundary.h>

#include <cmath>
#include <random>

namespace cogmap::bvc::testing {

inline Points2 SyntheticStreet(double length_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> seg(6.0, 20.0), setback(0.0, 4.0), u(0.0, 1.0);
  Points2 pts;
  for (const double side : {-1.0, 1.0}) {
    for (double x = -40.0; x < length_m + 40.0;) {
      const double len = seg(rng), y = side * (9.0 + setback(rng));
      for (double t = 0.0; t < len; t += 0.2) pts.emplace_back(x + t, y);
      // The building's side walls, back to the next one's facade line.
      for (double d = 0.0; d < 4.0; d += 0.2) pts.emplace_back(x, y + side * d);
      x += len;
    }
    for (double x = -40.0; x < length_m + 40.0; x += 3.0) {
      if (u(rng) < 0.35) {  // a tree trunk or pole at the kerb
        const double cx = x + 3.0 * u(rng), cy = side * (6.5 + u(rng));
        for (int k = 0; k < 8; ++k) {
          pts.emplace_back(cx + 0.2 * std::cos(k * M_PI / 4), cy + 0.2 * std::sin(k * M_PI / 4));
        }
      }
    }
  }
  return pts;
}

// The street points a forward camera at planar pose `p` sees (within range and field of view),
// in its planar frame (x forward, y left); occlusion is ignored.
inline Points2 ViewFrom(const Points2& world, const Pose2& p, double range_m = 30.0,
                        double half_fov_rad = 0.7) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  Points2 out;
  for (const auto& w : world) {
    const double dx = w.x() - p.x, dy = w.y() - p.y;
    const double x = c * dx + s * dy, y = -s * dx + c * dy;
    if (x <= 0.5 || std::hypot(x, y) > range_m || std::fabs(std::atan2(y, x)) > half_fov_rad) {
      continue;
    }
    out.emplace_back(static_cast<float>(x), static_cast<float>(y));
  }
  return out;
}

}  // namespace cogmap::bvc::testing
