// bench_expmap: what one frame of the experience map costs as the map grows (issue
// "Performance", item 5): 10k, 50k and 100k stored places. The map is built by driving a long
// synthetic lawn-mower route (one vertex per frame, codes hashed from the position like the
// unit tests' routes); each timed frame then drives on into new ground, so it pays the loop
// candidate search but closes nothing. BM_WholeMapCodeSearch is the search the map made before
// (shared-unit counts through an inverted index of every vertex's code, then the view check),
// the baseline the frame cost is compared with. BM_ExpMapClosureOptimisation times the
// optimisation of the whole map a closure triggered before (and Finish() still runs), and
// BM_ExpMapClosureLocal the bounded one a closure runs now. BM_ExpMapGatedFrame is a frame
// with an opposite-direction BVC match that slides 6 m along the street (the drift gate refuses
// it after a chain search bounded by where the tolerance reaches the error), BM_WholeMapChainLength
// the search the gate made before (Dijkstra over an array the size of the map, to the matched
// vertex). COGMAP_BENCH_PLACES sets other sizes (core/bench_places.h).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <queue>
#include <unordered_map>
#include <vector>

#include "cogmap/core/bench_places.h"
#include "cogmap/expmap/experience_map.h"
#include "cogmap/expmap/synthetic_route.h"

namespace cogmap::expmap {
namespace {

// Streets 60 m apart, each `street_m` long, driven back and forth: about `places` vertices.
SyntheticRoute LawnMower(int places, double step_m) {
  SyntheticRouteOptions o;
  o.step_m = step_m;
  o.code_size = 65;  // as many active units as the DG's codes on synthetic 00
  o.cell_m = step_m;
  const double street_m = 3000.0;
  const int streets = static_cast<int>(places * step_m / street_m) + 2;
  for (int s = 0; s < streets; ++s) {
    const double y = 60.0 * (s + 1);
    const bool east = s % 2 == 0;
    o.waypoints.push_back({east ? street_m : 0.0, y - 60.0});
    o.waypoints.push_back({east ? street_m : 0.0, y});
  }
  return MakeSyntheticRoute(o);
}

struct Fixture {
  SyntheticRoute route;
  std::unique_ptr<ExperienceMap> map;
  std::size_t next = 0;  ///< first frame not yet stepped
};

// One map per size, built once (a 100k-place map takes a while to drive).
Fixture& MapOf(int places) {
  static std::map<int, std::unique_ptr<Fixture>> maps;
  auto& f = maps[places];
  if (f) return *f;
  f = std::make_unique<Fixture>();
  f->route = LawnMower(places + 6000, 3.5);  // + the timed frames
  ExpMapOptions o;
  o.vertex_distance_m = 3.0;  // 3.5 m steps: a vertex per frame
  o.loop_agree_m = 2.0;
  f->map = std::make_unique<ExperienceMap>(o);
  while (f->map->vertices().size() < static_cast<std::size_t>(places)) {
    const std::size_t i = f->next++;
    f->map->Step(f->route.odometry[i], f->route.codes[i], f->route.views[i], f->route.hd[i]);
  }
  return *f;
}

void BM_ExpMapFrame(benchmark::State& state) {
  Fixture& f = MapOf(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    if (f.next >= f.route.gt.size()) {
      state.SkipWithError("route exhausted");
      break;
    }
    const std::size_t i = f.next++;
    benchmark::DoNotOptimize(
        f.map->Step(f.route.odometry[i], f.route.codes[i], f.route.views[i], f.route.hd[i]));
  }
  state.counters["vertices"] = static_cast<double>(f.map->vertices().size());
}
// A fixed number of frames, so the map stays at its size (5000 frames add 5 %).
BENCHMARK(BM_ExpMapFrame)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Iterations(5000)
    ->Unit(benchmark::kMillisecond);

// The candidate search before the window (the code, as it was): every vertex sharing a unit.
void BM_WholeMapCodeSearch(benchmark::State& state) {
  Fixture& f = MapOf(static_cast<int>(state.range(0)));
  std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> index;
  for (const Vertex& v : f.map->vertices()) {
    for (const std::uint32_t unit : v.code) index[unit].push_back(v.id);
  }
  std::size_t i = f.next;
  for (auto _ : state) {
    const PlaceCode& code = f.route.codes[i++ % f.route.codes.size()];
    std::unordered_map<std::uint32_t, int> shared;
    for (const std::uint32_t unit : code.ids) {
      const auto it = index.find(unit);
      if (it == index.end()) continue;
      for (const std::uint32_t v : it->second) ++shared[v];
    }
    std::vector<std::pair<std::uint32_t, int>> counts(shared.begin(), shared.end());
    std::sort(counts.begin(), counts.end());
    benchmark::DoNotOptimize(counts.data());
  }
  state.counters["vertices"] = static_cast<double>(f.map->vertices().size());
}
BENCHMARK(BM_WholeMapCodeSearch)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Unit(benchmark::kMillisecond);

// The BVC match of frame i: the frame matched_back frames earlier, with the relative pose the
// map has for the two frames (plus the last frame's step: the frame is not stepped yet), slid
// slide_m along the matched frame's heading and turned by pi (an opposite-direction match).
// 350 m of travel back: the gate allows 2 m + 0.5 % of it, 3.75 m, and refuses the 6 m slide.
constexpr std::size_t kMatchedBack = 100;
BoundaryMatch SlidingMatch(const ExperienceMap& map, std::size_t i, double slide_m) {
  const auto pose_of = [&](const FrameRecord& r) {
    return Compose(map.vertices()[r.vertex].pose, r.offset);
  };
  const FrameRecord& there = map.frames()[i - kMatchedBack];
  const Pose2 here = Compose(pose_of(map.frames().back()), map.frames().back().step);
  const Pose2 rel = Between(pose_of(there), here);
  BoundaryMatch b;
  b.frame_seq = i;
  b.matched = true;
  b.match_frame_seq = there.frame_seq;
  b.x = rel.x + slide_m;
  b.y = rel.y;
  b.yaw = M_PI;
  return b;
}

void BM_ExpMapGatedFrame(benchmark::State& state) {
  Fixture& f = MapOf(static_cast<int>(state.range(0)));
  std::size_t refused = 0, checks = f.map->boundary_gate_checks().size();
  const std::size_t checks_before = checks;
  double chain_m = 0.0;
  for (auto _ : state) {
    if (f.next >= f.route.gt.size()) {
      state.SkipWithError("route exhausted");
      break;
    }
    const std::size_t i = f.next++;
    const BoundaryMatch b = SlidingMatch(*f.map, i, 6.0);
    benchmark::DoNotOptimize(f.map->Step(f.route.odometry[i], f.route.codes[i], f.route.views[i],
                                         PlanarFromView(f.route.views[i]), b, f.route.hd[i]));
  }
  const auto& all = f.map->boundary_gate_checks();
  for (checks = checks_before; checks < all.size(); ++checks) {
    refused += all[checks].refused ? 1 : 0;
    chain_m += all[checks].chain_m;
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, all.size() - checks_before));
  state.counters["vertices"] = static_cast<double>(f.map->vertices().size());
  state.counters["refused"] = static_cast<double>(refused) / n;
  state.counters["chain_m"] = chain_m / n;
}
BENCHMARK(BM_ExpMapGatedFrame)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Iterations(500)
    ->Unit(benchmark::kMillisecond);

// The chain search as the gate ran it before: Dijkstra with a distance array the size of the
// map, until the matched vertex (the newest vertex to the one kMatchedBack frames earlier).
void BM_WholeMapChainLength(benchmark::State& state) {
  Fixture& f = MapOf(static_cast<int>(state.range(0)));
  const ExperienceMap& map = *f.map;
  std::vector<std::vector<std::uint32_t>> links_of(map.vertices().size());
  for (std::uint32_t l = 0; l < map.links().size(); ++l) {
    links_of[map.links()[l].from].push_back(l);
    links_of[map.links()[l].to].push_back(l);
  }
  const std::uint32_t a = map.frames().back().vertex;
  const std::uint32_t b = map.frames()[map.frames().size() - kMatchedBack].vertex;
  double length = 0.0;
  for (auto _ : state) {
    std::vector<double> dist(map.vertices().size(), std::numeric_limits<double>::infinity());
    using Item = std::pair<double, std::uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    dist[a] = 0.0;
    open.emplace(0.0, a);
    length = std::numeric_limits<double>::infinity();
    while (!open.empty()) {
      const auto [d, v] = open.top();
      open.pop();
      if (v == b) {
        length = d;
        break;
      }
      if (d > dist[v]) continue;
      for (const std::uint32_t l : links_of[v]) {
        const Link& link = map.links()[l];
        const std::uint32_t other = link.from == v ? link.to : link.from;
        const double next =
            d + (link.loop ? 0.0 : std::hypot(std::hypot(link.delta.x, link.delta.y), link.dz));
        if (next < dist[other]) {
          dist[other] = next;
          open.emplace(next, other);
        }
      }
    }
    benchmark::DoNotOptimize(length);
  }
  state.counters["vertices"] = static_cast<double>(map.vertices().size());
  state.counters["chain_m"] = length;
}
BENCHMARK(BM_WholeMapChainLength)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Unit(benchmark::kMillisecond);

void BM_ExpMapClosureOptimisation(benchmark::State& state) {
  Fixture& f = MapOf(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.map->Optimize(f.map->options().ceres_max_iterations));
  }
  state.counters["vertices"] = static_cast<double>(f.map->vertices().size());
}
BENCHMARK(BM_ExpMapClosureOptimisation)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// What a closure costs with the bounded optimisation (ExpMapOptions::ceres_local_vertices, the
// default): the vertices nearest the newest vertex and one a street back, on the same map.
void BM_ExpMapClosureLocal(benchmark::State& state) {
  Fixture& f = MapOf(static_cast<int>(state.range(0)));
  const auto newest = static_cast<std::uint32_t>(f.map->vertices().size() - 1);
  const int k = f.map->options().ceres_local_vertices;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        f.map->OptimizeAround(newest, newest - 1000, k, f.map->options().ceres_max_iterations));
  }
  state.counters["vertices"] = static_cast<double>(f.map->vertices().size());
  state.counters["free"] = k;
}
BENCHMARK(BM_ExpMapClosureLocal)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cogmap::expmap
