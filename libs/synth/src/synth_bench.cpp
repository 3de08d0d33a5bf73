// Speed of the synthetic renderer at KITTI size (1241 x 376) along the built-in city route.
// BM_DatasetPairs is the end-to-end number (render + PNG encode + write, frames in parallel).
#include <benchmark/benchmark.h>
#include <cogmap/synth/city_route.h>
#include <cogmap/synth/dataset_writer.h>
#include <cogmap/synth/renderer.h>

#include <filesystem>
#include <memory>

namespace {

using cogmap::synth::Route;
using cogmap::synth::StereoRenderer;

struct Fixture {
  Route route;
  std::unique_ptr<StereoRenderer> renderer;
  Fixture() {
    cogmap::synth::SynthOptions o;
    route = cogmap::synth::MakeCityRoute(o.city, o.world.camera_height);
    auto world = std::make_shared<const cogmap::synth::World>(route.poses, o.world);
    renderer = std::make_unique<StereoRenderer>(world, cogmap::io::StereoCalib{}, o.photometric);
  }
};
const Fixture& Get() {
  static const Fixture f;
  return f;
}

void BM_WorldBuildCity(benchmark::State& state) {
  const Route& route = Get().route;
  for (auto _ : state) {
    cogmap::synth::World world(route.poses, cogmap::synth::WorldOptions{});
    benchmark::DoNotOptimize(world.shapes().size());
  }
}
BENCHMARK(BM_WorldBuildCity)->Unit(benchmark::kMillisecond);

void BM_RenderPair(benchmark::State& state) {
  const Fixture& f = Get();
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = (k++ * 97) % f.route.poses.size();
    auto frame = f.renderer->Render(i, f.route.poses[i]);
    benchmark::DoNotOptimize(frame.left.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderPair)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_EncodePngPair(benchmark::State& state) {
  const Fixture& f = Get();
  const auto frame = f.renderer->Render(100, f.route.poses[100]);
  for (auto _ : state) {
    auto a = cogmap::synth::EncodePng(frame.left, 1);
    auto b = cogmap::synth::EncodePng(frame.right, 1);
    benchmark::DoNotOptimize(a.data());
    benchmark::DoNotOptimize(b.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EncodePngPair)->Unit(benchmark::kMillisecond);

void BM_DatasetPairs(benchmark::State& state) {
  const Fixture& f = Get();
  const std::string dir = (std::filesystem::temp_directory_path() / "cogmap_synth_bench").string();
  const std::size_t n = 16;
  std::size_t k = 0;
  for (auto _ : state) {
    cogmap::synth::DatasetJob job;
    const std::size_t first = (k++ * 613) % (f.route.poses.size() - n);
    job.poses.assign(f.route.poses.begin() + first, f.route.poses.begin() + first + n);
    job.times.assign(f.route.times.begin() + first, f.route.times.begin() + first + n);
    job.first_frame_index = first;
    cogmap::synth::WriteDataset(*f.renderer, job, dir);
  }
  state.SetItemsProcessed(state.iterations() * n);
  std::filesystem::remove_all(dir);
}
// CPU column = whole-process CPU (all threads): on a shared, loaded machine the wall time
// depends on the other jobs, CPU time per pair does not (2 cores -> pairs/s <= 2 / cpu_per_pair).
BENCHMARK(BM_DatasetPairs)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Iterations(2);

}  // namespace
