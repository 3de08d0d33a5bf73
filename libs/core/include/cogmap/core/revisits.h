#pragma once
// The ground-truth revisit of DESIGN.md section 5, shared by the run report and the evidence
// tools: a frame within radius_m (planar distance) of a frame at least min_gap frames earlier.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "cogmap/core/planar.h"

namespace cogmap {

// Per frame: the nearest frame at least min_gap frames earlier within radius_m (the latest of
// equally near ones), or -1.
inline std::vector<int> NearestEarlierWithin(const std::vector<Pose2>& p, int min_gap,
                                             double radius_m) {
  const auto gap = static_cast<std::size_t>(std::max(min_gap, 0));
  std::vector<int> out(p.size(), -1);
  for (std::size_t i = gap; i < p.size(); ++i) {
    double best = radius_m;
    for (std::size_t j = 0; j + gap <= i; ++j) {
      const double d = std::hypot(p[i].x - p[j].x, p[i].y - p[j].y);
      if (d <= best) {
        best = d;
        out[i] = static_cast<int>(j);
      }
    }
  }
  return out;
}

}  // namespace cogmap
