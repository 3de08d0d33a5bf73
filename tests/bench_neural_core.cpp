// The neural core per 100 ms frame at paper sizes on one core: HD (256 x 41), three grid
// modules (20x20 x 7x7 each), DG (6400 x 1200) with learning, fed by oracle odometry of
// KITTI 00 (or a constant 10 m/s, 0.2 rad/s drive without the shared data). docs/architecture.md
// §11: <= 3 ms.
#include <benchmark/benchmark.h>
#include <cogmap/config/reader.h>
#include <cogmap/dg/dentate_gyrus.h>
#include <cogmap/grid/grid_module.h>
#include <cogmap/hd/hd_network.h>
#include <cogmap/io/kitti.h>
#include <cogmap/oracle/oracle_odometry.h>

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

void BM_NeuralCoreFrame(benchmark::State& state) {
  const auto drive = Drive();
  hd::HdNetwork hd(Options<hd::HdOptions>("hd"));
  const auto grid_options = Options<grid::GridOptions>("grid");
  std::vector<grid::GridModule> grids;
  for (int m = 0; m < 3; ++m) grids.emplace_back(grid_options, m);
  dg::DentateGyrus dg(Options<dg::DgOptions>("dg"));
  ViewActivation view;
  view.valid = false;
  std::size_t k = 0;
  for (auto _ : state) {
    Odometry odo = drive[k % drive.size()];
    odo.frame_seq = k;
    const HdState h = hd.Step(odo, &view);
    std::vector<GridState> g;
    for (auto& module : grids) g.push_back(module.Step(odo, h.heading, &view));
    for (auto& s : g) s.frame_seq = k;
    const PlaceCode code = dg.Step({&g[0], &g[1], &g[2]});
    benchmark::DoNotOptimize(code.ids.data());
    ++k;
  }
  state.SetLabel("HD + 3 grid modules + DG, one 100 ms frame");
}
BENCHMARK(BM_NeuralCoreFrame)->Unit(benchmark::kMillisecond)->MinTime(5.0);

}  // namespace
}  // namespace cogmap
