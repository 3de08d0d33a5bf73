// Time per 100 ms frame of the HD-by-velocity network (shipped size 768 x 41 units, 20 substeps
// of 5 ms), one core; n_theta 256 and 512 for the heading-resolution trade-off.
#include "cogmap/hd/hd_network.h"

#include <benchmark/benchmark.h>

#include <cmath>

namespace {

void BM_HdStep(benchmark::State& state) {
  cogmap::hd::HdOptions o;
  o.max_substep = static_cast<double>(state.range(0)) * 1e-4;
  o.n_theta = static_cast<int>(state.range(1));
  cogmap::hd::HdNetwork net(o);
  cogmap::Odometry odo;
  odo.dt = 0.1;
  std::uint64_t seq = 0;
  for (auto _ : state) {
    odo.frame_seq = ++seq;
    odo.omega = 0.5 * std::sin(0.05 * static_cast<double>(seq));
    benchmark::DoNotOptimize(net.Step(odo, nullptr));
  }
  state.counters["substeps"] = std::ceil(0.1 / o.max_substep - 1e-9);
}
BENCHMARK(BM_HdStep)
    ->ArgsProduct({{50, 25}, {256, 512, 768}})
    ->ArgNames({"substep_1e-4s", "n_theta"})
    ->Unit(benchmark::kMillisecond);

void BM_HdStepWithInjection(benchmark::State& state) {
  cogmap::hd::HdOptions o;
  o.injection.frames = 1 << 30;  // inject on every frame
  cogmap::hd::HdNetwork net(o);
  cogmap::Odometry odo;
  odo.dt = 0.1;
  cogmap::ViewActivation view;
  view.view_id = 1;
  view.novel = true;
  net.Step(odo, &view);
  view.novel = false;
  for (auto _ : state) benchmark::DoNotOptimize(net.Step(odo, &view));
}
BENCHMARK(BM_HdStepWithInjection)->Unit(benchmark::kMillisecond);

}  // namespace
