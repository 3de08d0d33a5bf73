#pragma once
// The map sizes of the scaling benchmarks (bench_expmap, bench_localview; issue "Performance",
// item 5): 10k, 50k and 100k stored places, or the comma-separated list in COGMAP_BENCH_PLACES
// (`cogmap bench --places`, and its test on small maps).
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace cogmap {

inline std::vector<int> BenchPlaces() {
  const char* env = std::getenv("COGMAP_BENCH_PLACES");
  if (env == nullptr || *env == '\0') return {10000, 50000, 100000};
  std::vector<int> places;
  std::stringstream in(env);
  for (std::string item; std::getline(in, item, ',');) {
    std::size_t used = 0;
    const int n = std::stoi(item, &used);
    if (used != item.size() || n < 1) {
      throw std::invalid_argument("COGMAP_BENCH_PLACES: not a positive count: " + item);
    }
    places.push_back(n);
  }
  return places;
}

// For BENCHMARK(...)->Apply(ArgsBenchPlaces): one run per size.
template <typename Benchmark>
void ArgsBenchPlaces(Benchmark* b) {
  for (const int n : BenchPlaces()) b->Arg(n);
}

}  // namespace cogmap
