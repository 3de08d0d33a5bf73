#pragma once
// The ground-truth revisit of docs/architecture.md §11, shared by the run report and the evidence
// tools: a frame within radius_m (planar distance) of a frame at least min_gap frames earlier.
// The radius is always an explicit argument; the two in use are named here.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <vector>

#include "cogmap/core/planar.h"

namespace cogmap {

// Frames between a revisit and the earlier visit (run report, localview, calib and dg evidence).
inline constexpr int kRevisitMinGapFrames = 300;
// Radius of a place revisit: recognising the place (local view cells, view calibration, run
// report, loop-closure scoring).
inline constexpr double kPlaceRevisitRadiusM = 10.0;
// Radius of a code revisit: passing the same spot again, where the place code should repeat
// (dentate-gyrus overlap at revisits).
inline constexpr double kCodeRevisitRadiusM = 3.0;

// Calls visit(i, j, d) for every frame i and every earlier frame j (j ascending) whose frame
// number is at least min_gap below i's and whose planar distance d is <= radius_m.
// frame_number[k] is the (ascending) frame number of p[k].
template <typename Visit>
void ForEachRevisit(const std::vector<Pose2>& p, const std::vector<std::size_t>& frame_number,
                    int min_gap, double radius_m, Visit visit) {
  const auto gap = static_cast<std::size_t>(std::max(min_gap, 0));
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = 0; j <= i && frame_number[j] + gap <= frame_number[i]; ++j) {
      const double d = std::hypot(p[i].x - p[j].x, p[i].y - p[j].y);
      if (d <= radius_m) visit(i, j, d);
    }
  }
}

// Per frame (p[k] is frame k): the nearest frame at least min_gap frames earlier within
// radius_m (the latest of equally near ones), or -1.
inline std::vector<int> NearestEarlierWithin(const std::vector<Pose2>& p, int min_gap,
                                             double radius_m) {
  std::vector<std::size_t> frame_number(p.size());
  std::iota(frame_number.begin(), frame_number.end(), std::size_t{0});
  std::vector<int> out(p.size(), -1);
  std::vector<double> best(p.size(), radius_m);
  ForEachRevisit(p, frame_number, min_gap, radius_m, [&](std::size_t i, std::size_t j, double d) {
    if (d <= best[i]) {
      best[i] = d;
      out[i] = static_cast<int>(j);
    }
  });
  return out;
}

}  // namespace cogmap
