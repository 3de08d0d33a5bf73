// The neural core per 100 ms frame at paper sizes on one core: HD (256 x 41), three grid
// modules (20x20 x 7x7 each), DG (6400 x 1200) with learning, fed by oracle odometry of
// KITTI 00 (or a constant 10 m/s, 0.2 rad/s drive without the shared data). docs/architecture.md
// §11: <= 3 ms. Arg 0 is the core in use (grid GridOperator::kLowRank, DG screened projection),
// arg 1 the previous one as the baseline (grid kPerNuInverse, DG dense projection; same codes);
// the counters are each network's CPU time per frame (ms).
#include <benchmark/benchmark.h>
#include <cogmap/config/reader.h>
#include <cogmap/dg/dentate_gyrus.h>
#include <cogmap/grid/grid_module.h>
#include <cogmap/hd/hd_network.h>
#include <cogmap/io/kitti.h>
#include <cogmap/oracle/oracle_odometry.h>

#include "grid_module_internal.h"  // libs/grid/src: the baseline operator

#include <ctime>

namespace cogmap {
namespace {

std::vector<Odometry> Drive() {
  if (auto shared = io::SharedDataDir()) {
    auto poses = io::ReadKittiPoses(*shared + "/kitti/poses/00.txt");
    poses.resize(1000);
    std::vector<double> times;
    for (std::size_t i = 0; i < poses.size(); ++i) times.push_back(0.1 * i);
    return oracle::OracleSequence(poses, times, {});
  }
  std::vector<Odometry> odo(1000);
  for (std::size_t i = 0; i < odo.size(); ++i) {
    odo[i].frame_seq = i;
    odo[i].dt = 0.1;
    odo[i].v = 10.0;
    odo[i].omega = 0.2;
  }
  return odo;
}

template <typename T>
T Options(const std::string& section) {
  const std::string path =
      std::string(std::getenv("COGMAP_SOURCE_DIR") ? std::getenv("COGMAP_SOURCE_DIR") : ".") +
      "/config/default.yaml";
  return config::ParseSection<T>(path, section);
}

// CPU time of this thread, s.
double ThreadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_NeuralCoreFrame(benchmark::State& state) {
  const auto op =
      state.range(0) == 0 ? grid::GridOperator::kLowRank : grid::GridOperator::kPerNuInverse;
  const auto drive = Drive();
  hd::HdNetwork hd(Options<hd::HdOptions>("hd"));
  const auto grid_options = Options<grid::GridOptions>("grid");
  std::vector<grid::GridModule> grids;
  for (int m = 0; m < 3; ++m) {
    grids.emplace_back(grid_options, m);
    grid::GridModuleAccess::UseOperator(&grids.back(), op);
  }
  dg::DentateGyrus dg(Options<dg::DgOptions>("dg"));
  dg.set_screening(op == grid::GridOperator::kLowRank);
  ViewActivation view;
  view.valid = false;
  std::size_t k = 0;
  double t_hd = 0.0, t_dg = 0.0;
  std::vector<double> t_grid(grids.size(), 0.0);
  for (auto _ : state) {
    Odometry odo = drive[k % drive.size()];
    odo.frame_seq = k;
    double t0 = ThreadSeconds();
    const HdState h = hd.Step(odo, &view);
    double t1 = ThreadSeconds();
    t_hd += t1 - t0;
    std::vector<GridState> g;
    for (std::size_t m = 0; m < grids.size(); ++m) {
      g.push_back(grids[m].Step(odo, h.heading, &view));
      t0 = t1;
      t1 = ThreadSeconds();
      t_grid[m] += t1 - t0;
    }
    for (auto& s : g) s.frame_seq = k;
    const PlaceCode code = dg.Step({&g[0], &g[1], &g[2]});
    t_dg += ThreadSeconds() - t1;
    benchmark::DoNotOptimize(code.ids.data());
    ++k;
  }
  auto per_frame_ms = [](double seconds) {
    return benchmark::Counter(1e3 * seconds, benchmark::Counter::kAvgIterations);
  };
  state.counters["hd_ms"] = per_frame_ms(t_hd);
  for (std::size_t m = 0; m < grids.size(); ++m) {
    state.counters["grid" + std::to_string(m) + "_ms"] = per_frame_ms(t_grid[m]);
  }
  state.counters["dg_ms"] = per_frame_ms(t_dg);
  state.SetLabel(op == grid::GridOperator::kLowRank ? "HD + 3 grid + DG, one 100 ms frame"
                                                    : "baseline: grid kPerNuInverse, DG dense");
}
BENCHMARK(BM_NeuralCoreFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(5.0);

}  // namespace
}  // namespace cogmap
