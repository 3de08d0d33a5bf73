// Time per frame of the dentate gyrus at the paper's size (6400 x 1200), one core.
#include <benchmark/benchmark.h>

#include <cmath>

#include "cogmap/dg/dentate_gyrus.h"
#include "cogmap/dg/ideal_grid.h"

namespace cogmap::dg {
namespace {

Eigen::VectorXf InputAt(double x, double y) {
  const auto grids = IdealGridStates(IdealGridOptions{}, x, y);
  Eigen::VectorXf m(1200);
  int j = 0;
  for (const auto& g : grids)
    for (float v : g.sheet) m[j++] = v;
  return m;
}

void BM_Projection(benchmark::State& state) {
  DentateGyrus dg(DgOptions{});
  const Eigen::VectorXf m = InputAt(10.0, 20.0);
  Eigen::VectorXf h(6400);
  for (auto _ : state) {
    dg.Project(m, &h);
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_Projection)->Unit(benchmark::kMicrosecond);

// The screened projection of the learned step (exact only where the threshold reads).
void BM_ProjectionScreened(benchmark::State& state) {
  DentateGyrus dg(DgOptions{});
  const Eigen::VectorXf m = InputAt(10.0, 20.0);
  Eigen::VectorXf h(6400);
  for (auto _ : state) {
    benchmark::DoNotOptimize(dg.ProjectScreened(m, &h));
    benchmark::DoNotOptimize(h.data());
  }
  int exact = 0;
  for (int i = 0; i < h.size(); ++i) exact += std::isfinite(h[i]) ? 1 : 0;
  state.counters["exact_rows"] = exact;
}
BENCHMARK(BM_ProjectionScreened)->Unit(benchmark::kMicrosecond);

void BM_Threshold(benchmark::State& state) {
  DentateGyrus dg(DgOptions{});
  const Eigen::VectorXf m = InputAt(10.0, 20.0);
  Eigen::VectorXf h(6400);
  dg.Project(m, &h);
  std::size_t active = 0;
  for (auto _ : state) {
    const PlaceCode c = dg.Threshold(h);
    active = c.ids.size();
    benchmark::DoNotOptimize(active);
  }
  state.counters["active"] = static_cast<double>(active);
}
BENCHMARK(BM_Threshold)->Unit(benchmark::kMicrosecond);

void BM_Learning(benchmark::State& state) {
  DentateGyrus dg(DgOptions{});
  const Eigen::VectorXf m = InputAt(10.0, 20.0);
  Eigen::VectorXf h(6400);
  dg.Project(m, &h);
  const PlaceCode c = dg.Threshold(h);
  for (auto _ : state) {
    dg.Learn(m, c);
    benchmark::ClobberMemory();
  }
  state.counters["rows"] = static_cast<double>(c.ids.size());
}
BENCHMARK(BM_Learning)->Unit(benchmark::kMicrosecond);

void StepAlongLine(benchmark::State& state, const std::string& impl, bool screening = true) {
  DgOptions o;
  o.impl = *config::ValueOf(impl, DgImplNames());
  DentateGyrus dg(o);
  dg.set_screening(screening);
  std::vector<Eigen::VectorXf> inputs;
  for (int f = 0; f < 64; ++f) inputs.push_back(InputAt(0.8 * f, 0.3 * f));
  std::size_t f = 0;
  for (auto _ : state) {
    const PlaceCode c = dg.StepInput(inputs[f++ % inputs.size()]);
    benchmark::DoNotOptimize(c.ids.data());
  }
}
// Arg 1: the dense projection every frame (the baseline).
void BM_StepLearned(benchmark::State& state) {
  StepAlongLine(state, "learned", state.range(0) == 0);
}
void BM_StepFlyHash(benchmark::State& state) { StepAlongLine(state, "flyhash"); }
BENCHMARK(BM_StepLearned)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepFlyHash)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cogmap::dg
