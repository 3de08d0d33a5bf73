// Time per 100 ms frame of one grid module at the paper's size (20x20 x 7x7 units). Args:
// module, operator (0 = GridOperator::kLowRank in use, 1 = kPerNuInverse, the baseline).
#include "cogmap/grid/grid_module.h"

#include <benchmark/benchmark.h>

#include "grid_module_internal.h"

namespace cogmap::grid {
namespace {

GridOperator OperatorArg(std::int64_t arg) {
  return arg == 0 ? GridOperator::kLowRank : GridOperator::kPerNuInverse;
}

void BM_GridModuleFrame(benchmark::State& state) {
  GridOptions o;
  o.warmup = 0.2;
  GridModule g(o, static_cast<int>(state.range(0)));
  GridModuleAccess::UseOperator(&g, OperatorArg(state.range(1)));
  Odometry odo;
  odo.dt = 0.1;
  odo.v = 10.0;
  double heading = 0.0;
  for (auto _ : state) {
    heading += 0.01;
    GridState s = g.Step(odo, heading, nullptr);
    benchmark::DoNotOptimize(s.phase_x);
  }
  state.SetLabel("beta=" + std::to_string(o.modules[state.range(0)].time_compression) +
                 (state.range(1) == 0 ? "" : " baseline"));
}
BENCHMARK(BM_GridModuleFrame)->ArgsProduct({{0, 1, 2}, {0, 1}})->Unit(benchmark::kMillisecond);

// The same without time compression (25 substeps of 4 ms per frame), for comparison.
void BM_GridModuleFrameUncompressed(benchmark::State& state) {
  GridOptions o;
  o.warmup = 0.2;
  for (auto& m : o.modules) m.time_compression = 1.0;
  GridModule g(o, 0);
  GridModuleAccess::UseOperator(&g, OperatorArg(state.range(0)));
  Odometry odo;
  odo.dt = 0.1;
  odo.v = 10.0;
  for (auto _ : state) {
    GridState s = g.Step(odo, 0.3, nullptr);
    benchmark::DoNotOptimize(s.phase_x);
  }
}
BENCHMARK(BM_GridModuleFrameUncompressed)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cogmap::grid
