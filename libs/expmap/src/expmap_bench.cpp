// bench_expmap: what one frame of the experience map costs as the map grows (issue
// "Performance", item 5): 10k, 50k and 100k stored places. The map is built by driving a long
// synthetic lawn-mower route (one vertex per frame, codes hashed from the position like the
// unit tests' routes); each timed frame then drives on into new ground, so it pays the loop
// candidate search but closes nothing. BM_WholeMapCodeSearch is the search the map made before
// (shared-unit counts through an inverted index of every vertex's code, then the view check),
// the baseline the frame cost is compared with. BM_ExpMapClosureOptimisation times the
// optimisation of the whole map a closure triggered before (and Finish() still runs), and
// BM_ExpMapClosureLocal the bounded one a closure runs now. COGMAP_BENCH_PLACES sets other sizes
// (core/bench_places.h).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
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
