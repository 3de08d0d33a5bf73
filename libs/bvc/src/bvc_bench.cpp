// Cost of the BVC region on one core.
//  BM_BoundaryPoints/D/N: stereo depth (StereoBM at 1/D size, N disparities) of one synthetic
//    00 full-resolution pair and its points above the ground (/work/data/synth00_full or
//    $COGMAP_BVC_BENCH_DATA; skipped when absent).
//  BM_StepPlain: a frame that stores nothing (points into the boundary map).
//  BM_StepStore/N: a frame that stores a code and queries N stored places, every one a
//    candidate (the key ranks them; match.candidates of them are registered), on the synthetic
//    street.
#include <benchmark/benchmark.h>
#include <cogmap/bvc/bvc_cells.h>
#include <cogmap/io/kitti.h>

#include <cstdlib>
#include <filesystem>

#include "synthetic_street.h"

namespace cogmap::bvc {
namespace {

const bool kOneThread = (cv::setNumThreads(1), true);

void BM_BoundaryPoints(benchmark::State& state) {
  const char* env = std::getenv("COGMAP_BVC_BENCH_DATA");
  const std::string dir = env ? env : "/work/data/synth00_full";
  if (!std::filesystem::exists(dir + "/calib.txt")) {
    state.SkipWithError("no dataset");
    return;
  }
  const io::KittiDataset data(dir);
  const io::StereoPair pair = data.Load(1400);
  DepthOptions o;
  o.downscale = static_cast<int>(state.range(0));
  o.num_disparities = static_cast<int>(state.range(1));
  std::size_t n = 0;
  for (auto _ : state) n = BoundaryPoints(pair.left, pair.right, data.calib(), o).size();
  state.counters["points"] = static_cast<double>(n);
}
BENCHMARK(BM_BoundaryPoints)
    ->Args({2, 64})
    ->Args({3, 48})
    ->Args({4, 32})
    ->Unit(benchmark::kMillisecond);

// A model that has driven `stored` store intervals along the street (with the agent back at
// the start, so that every stored place is a candidate).
void Drive(BvcCells* cells, const Points2& street, int metres, std::uint64_t* seq) {
  for (int x = 0; x < metres; ++x) {
    const Pose2 p{double(x), -2.0, 0.0};
    cells->Step((*seq)++, 0, testing::ViewFrom(street, p), CameraFromPlanar(p), 0.0);
  }
}

void BM_StepPlain(benchmark::State& state) {
  const Points2 street = testing::SyntheticStreet(400.0, 5);
  BvcOptions o;
  o.match.store_every_m = 1e6;
  BvcCells cells(o);
  std::uint64_t seq = 0;
  Drive(&cells, street, 60, &seq);
  const Points2 view = testing::ViewFrom(street, {60.0, -2.0, 0.0});
  for (auto _ : state) {
    cells.Step(seq++, 0, view, CameraFromPlanar({60.0, -2.0, 0.0}), 0.0);
  }
}
BENCHMARK(BM_StepPlain)->Unit(benchmark::kMillisecond);

void BM_StepStore(benchmark::State& state) {
  const Points2 street = testing::SyntheticStreet(400.0, 5);
  BvcOptions o;
  o.match.exclude_recent_m = 0.0;
  o.match.max_vo_distance_m = 0.0;  // every stored place is a candidate
  const int metres = static_cast<int>(state.range(0) * o.match.store_every_m);
  std::uint64_t seq = 0;
  BvcCells base(o);
  Drive(&base, street, metres + 40, &seq);
  const std::string bytes = base.SerializeState();
  BvcCells cells(o);
  const Pose2 p{metres + 43.0, -2.0, 0.0};
  const Points2 view = testing::ViewFrom(street, p);
  BvcActivation a;
  for (auto _ : state) {
    state.PauseTiming();
    cells.DeserializeState(bytes);
    state.ResumeTiming();
    // The next metres of the drive, far enough from the last stored place to store again.
    a = cells.Step(seq, 0, view, CameraFromPlanar(p), p.yaw);
  }
  state.counters["stored"] = a.stored;
  state.counters["matched"] = a.matched;
  state.counters["cells"] = a.n_points;
}
BENCHMARK(BM_StepStore)->Arg(10)->Arg(100)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cogmap::bvc
