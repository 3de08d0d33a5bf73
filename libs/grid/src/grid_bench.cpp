// Time per 100 ms frame of one grid module at the paper's size (20x20 x 7x7 units).
#include "cogmap/grid/grid_module.h"

#include <benchmark/benchmark.h>

namespace cogmap::grid {
namespace {

void BM_GridModuleFrame(benchmark::State& state) {
  GridOptions o;
  o.warmup = 0.2;
  GridModule g(o, static_cast<int>(state.range(0)));
  Odometry odo;
  odo.dt = 0.1;
  odo.v = 10.0;
  double heading = 0.0;
  for (auto _ : state) {
    heading += 0.01;
    GridState s = g.Step(odo, heading, nullptr);
    benchmark::DoNotOptimize(s.phase_x);
  }
  state.SetLabel("beta=" + std::to_string(o.modules[state.range(0)].time_compression));
}
BENCHMARK(BM_GridModuleFrame)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The same without time compression (25 substeps of 4 ms per frame), for comparison.
void BM_GridModuleFrameUncompressed(benchmark::State& state) {
  GridOptions o;
  o.warmup = 0.2;
  for (auto& m : o.modules) m.time_compression = 1.0;
  GridModule g(o, 0);
  Odometry odo;
  odo.dt = 0.1;
  odo.v = 10.0;
  for (auto _ : state) {
    GridState s = g.Step(odo, 0.3, nullptr);
    benchmark::DoNotOptimize(s.phase_x);
  }
}
BENCHMARK(BM_GridModuleFrameUncompressed)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cogmap::grid
