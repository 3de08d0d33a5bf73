// Matching cost of one frame against N stored view cells, on one core.
//  BM_StepSynthetic/N: random textures (every stored cell is another place).
//  BM_StepRealKitti/N: cells from the 51 real KITTI 06 frames, each copied with random
//    horizontal shifts and sensor noise, so that many cells are near-matches (little pruning);
//    the query is a further noisy real frame after 9 others (the sequence test runs on their
//    history). Skipped when ../shared/data is absent.
//  BM_NoPruning/N: the same real cells, early termination disabled (brute-force reference).
//  BM_ScalingStep/N, BM_ScalingExhaustive/N: one novel frame against N random-texture cells at
//    the map sizes of core/bench_places.h (10k, 50k, 100k; `cogmap bench`), the matching as the
//    region runs it and the naive baseline (every cell's whole shift search, no pruning); both
//    make the query's template.
//  BM_ExtractFeatures/new: ORB keypoints + stereo depth of one real 1226x370 KITTI 06 pair
//    (what a view cell that keeps keypoints costs: every third new cell).
//  BM_Register/k/new: the registration part of a verification: the view stored at frame 9
//    registered to frame 9 + k (1.2 m per frame), descriptor matching + PnP RANSAC + refinement
//    (new: as for BM_Verify).
//  BM_Verify/k/new: one whole verification of a re-activation at full resolution (ORB keypoints
//    of frame 9 + k, then BM_Register's work). new:0 are the settings before issue 16's speed
//    work (every corner refined, FAST threshold 12, EPnP in cv::solvePnPRansac), new:1 those
//    before the PROSAC loop (AP3P in cv::solvePnPRansac), new:2 those before the quick
//    keypoints (the full set only), new:3 the defaults (quick keypoints first, the full set
//    only if they do not verify).
#include <benchmark/benchmark.h>
#include <cogmap/core/bench_places.h>
#include <cogmap/io/kitti.h>
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/localview/view_geometry.h>

#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <map>
#include <memory>
#include <tuple>

#include "local_view_cells_internal.h"
#include "test_images.h"

namespace cogmap::localview {
namespace {

// One core, as the region runs (services/localview sets the same).
const bool kOneThread = (cv::setNumThreads(1), true);

using testing::Perturb;
using testing::RandomScene;
using testing::ShiftRight;

// The built-in defaults (= config/localview.yaml), or the file named by
// COGMAP_LOCALVIEW_CONFIG (to measure a candidate configuration).
LocalViewOptions BenchOptions() {
  const char* path = std::getenv("COGMAP_LOCALVIEW_CONFIG");
  LocalViewOptions o = path ? config::ParseFile<LocalViewOptions>(path) : LocalViewOptions{};
  o.min_rematch_frames = 0;
  return o;
}

// Fixed per-frame cost: bad-image check + crop + downsample + blur + patch normalisation.
void BM_MakeTemplate(benchmark::State& state) {
  const LocalViewOptions o = BenchOptions();
  const cv::Mat img = RandomScene(42, {1241, 376});
  for (auto _ : state) {
    const ImageQuality q = CheckImage(img(CropRect(img.size(), o)), o);
    benchmark::DoNotOptimize(q);
    benchmark::DoNotOptimize(MakeTemplate(img, o));
  }
  state.SetLabel("1241x376 input");
}

void BM_StepSynthetic(benchmark::State& state) {
  const LocalViewOptions o = BenchOptions();
  LocalViewCells cells(o);
  const int n = static_cast<int>(state.range(0));
  for (int i = 0; i < n; ++i)
    LocalViewCellsAccess::AddCell(&cells, i, MakeTemplate(RandomScene(i, {320, 96}), o));
  const cv::Mat query = RandomScene(123456, {1241, 376});
  std::uint64_t seq = n;
  for (auto _ : state) {
    // Peek = Step without storing the novel query, so the set stays at n cells.
    benchmark::DoNotOptimize(LocalViewCellsAccess::Peek(cells, seq, 0, query));
  }
  state.SetLabel("synthetic random textures");
}

// N random-texture cells (another place each), made once and kept for the larger sizes.
const std::vector<ViewTemplate>& SyntheticTemplates(int n) {
  static std::vector<ViewTemplate> cache;
  const LocalViewOptions o = BenchOptions();
  while (static_cast<int>(cache.size()) < n) {
    cache.push_back(MakeTemplate(RandomScene(static_cast<int>(cache.size()), {320, 96}), o));
  }
  return cache;
}

// LocalViewCells over the first n of `stored` with the coarse index above min_templates cells
// (0: never), built once per (templates, n, min_templates) and kept: a 100k-cell index takes a
// while to build, and the search itself brings it up to date.
LocalViewCells& CellsOf(const std::vector<ViewTemplate>& stored, int n, int min_templates) {
  static std::map<std::tuple<const void*, int, int>, std::unique_ptr<LocalViewCells>> cache;
  auto& c = cache[{&stored, n, min_templates}];
  if (c) return *c;
  LocalViewOptions o = BenchOptions();
  o.index.min_templates = min_templates;
  c = std::make_unique<LocalViewCells>(o);
  for (int i = 0; i < n; ++i) LocalViewCellsAccess::AddCell(c.get(), i, stored[i]);
  LocalViewCellsAccess::Best(*c, n, stored[0]);  // builds the index
  return *c;
}

// mode 0: as the region runs (the index above the configured index.min_templates); 1: every
// cell's whole shift search, no pruning (the naive baseline); 2: the region's pruned search of
// every cell (index off: the matching before the index).
void RunScaling(benchmark::State& state, int mode) {
  const LocalViewOptions o = BenchOptions();
  const int n = static_cast<int>(state.range(0));
  const std::vector<ViewTemplate>& templates = SyntheticTemplates(n);
  const LocalViewCells& cells = CellsOf(templates, n, mode == 0 ? o.index.min_templates : 0);
  const cv::Mat query = RandomScene(123456, {1241, 376});
  for (auto _ : state) {
    if (mode != 1) {
      benchmark::DoNotOptimize(LocalViewCellsAccess::Peek(cells, n, 0, query));
      continue;
    }
    const ViewTemplate q = MakeTemplate(query, o);  // as Peek does
    double best = 2.0;
    for (const ViewCell& c : cells.cells()) {
      const ShiftMatch m = MatchShifted(q, c.view, o.max_shift, o.shift_step, 2.0, o.max_vshift);
      best = std::min(best, m.score);
    }
    benchmark::DoNotOptimize(best);
  }
  state.counters["templates"] = n;
}
void BM_ScalingStep(benchmark::State& state) { RunScaling(state, 0); }
void BM_ScalingExhaustive(benchmark::State& state) { RunScaling(state, 1); }
void BM_ScalingNoIndex(benchmark::State& state) { RunScaling(state, 2); }
BENCHMARK(BM_ScalingStep)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScalingNoIndex)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScalingExhaustive)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);

// Recall of the coarse index (template_index.h) inside LocalViewCells, at the scaling sizes:
// over 100 revisits (stored cells' scenes moved up to +-max_shift_px, sensor noise), recall is
// the share whose best cell with the index (used at every size here) is the best cell of the
// search over every cell; score_recall the share within 2 % of its score. The time is that of a
// novel frame with the index, as BM_ScalingStep; candidates: cells the index hands to the exact
// search. COGMAP_INDEX_NEIGHBOURS / COGMAP_INDEX_EF override index.neighbours / ef_search.
// BM_IndexedStep: the random-texture cells of BM_ScalingStep; BM_IndexedStepReal: the
// real-derived cells of BM_StepRealKitti (51 frames, each stored many times shifted and noisy:
// near-duplicates, the hard case for an index).
void RunIndexed(benchmark::State& state, const std::vector<ViewTemplate>& stored,
                const std::vector<cv::Mat>& scenes, double max_shift_px) {
  LocalViewOptions o = BenchOptions();
  if (const char* k = std::getenv("COGMAP_INDEX_NEIGHBOURS")) o.index.neighbours = std::atoi(k);
  if (const char* e = std::getenv("COGMAP_INDEX_EF")) o.index.ef_search = std::atoi(e);
  const int n = static_cast<int>(state.range(0));
  o.index.min_templates = 1;
  LocalViewCells indexed(o);
  o.index.min_templates = 0;
  LocalViewCells exhaustive(o);
  for (int i = 0; i < n; ++i) {
    LocalViewCellsAccess::AddCell(&indexed, i, stored[i]);
    LocalViewCellsAccess::AddCell(&exhaustive, i, stored[i]);
  }
  cv::RNG rng(11);
  int hits = 0, score_hits = 0;
  const int queries = 100;
  for (int q = 0; q < queries; ++q) {
    const int j = static_cast<int>((q * 104729LL) % static_cast<long long>(scenes.size()));
    const int dx = rng.uniform(-static_cast<int>(max_shift_px), static_cast<int>(max_shift_px) + 1);
    const ViewTemplate t = MakeTemplate(Perturb(ShiftRight(scenes[j], dx), 7000 + q, 3.0), o);
    const auto truth = LocalViewCellsAccess::Best(exhaustive, n, t);
    const auto got = LocalViewCellsAccess::Best(indexed, n, t);
    hits += got.first == truth.first ? 1 : 0;
    score_hits += got.second <= truth.second * 1.02 ? 1 : 0;
  }
  const cv::Mat query = RandomScene(123456, {1241, 376});
  const ViewTemplate qt = MakeTemplate(query, o);
  for (auto _ : state) benchmark::DoNotOptimize(LocalViewCellsAccess::Peek(indexed, n, 0, query));
  state.counters["templates"] = n;
  state.counters["candidates"] =
      static_cast<double>(LocalViewCellsAccess::SearchSet(indexed, n, qt).size());
  state.counters["recall"] = static_cast<double>(hits) / queries;
  state.counters["score_recall"] = static_cast<double>(score_hits) / queries;
}

void BM_IndexedStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<cv::Mat> scenes;
  for (int q = 0; q < 100; ++q) {
    scenes.push_back(RandomScene(static_cast<int>((q * 7919LL) % n), {320, 96}));
  }
  // Revisits of cells (q * 7919) % n: the scene of cell i is RandomScene(i), 5 px per column.
  RunIndexed(state, SyntheticTemplates(n), scenes, 30.0);
}
BENCHMARK(BM_IndexedStep)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Iterations(20)  // one run: the recall part searches every cell 100 times
    ->Unit(benchmark::kMillisecond);

// Real-derived cells, built once per size.
const std::vector<ViewTemplate>* RealTemplates(int n, std::vector<cv::Mat>* frames) {
  static std::vector<cv::Mat> cache_frames;
  static std::vector<ViewTemplate> cache;
  const auto shared = io::SharedDataDir();
  if (!shared) return nullptr;
  if (cache_frames.empty()) {
    io::KittiDataset ds(*shared + "/kitti/images/KITTI_sequence_1");
    for (std::size_t i = 0; i < ds.size(); ++i) cache_frames.push_back(ds.Load(i).left);
  }
  *frames = cache_frames;
  const LocalViewOptions o = BenchOptions();
  cv::RNG rng(7);
  while (static_cast<int>(cache.size()) < n) {
    const int k = static_cast<int>(cache.size());
    const cv::Mat& f = cache_frames[k % cache_frames.size()];
    cache.push_back(MakeTemplate(Perturb(ShiftRight(f, rng.uniform(-60, 61)), k, 3.0), o));
  }
  return &cache;
}

void RunReal(benchmark::State& state, bool pruning) {
  std::vector<cv::Mat> frames;
  const int n = static_cast<int>(state.range(0));
  const std::vector<ViewTemplate>* templates = RealTemplates(n, &frames);
  if (!templates) {
    state.SkipWithError("../shared/data absent");
    return;
  }
  LocalViewOptions o = BenchOptions();
  o.match_threshold = pruning ? o.match_threshold : 1.0;
  LocalViewCells cells(o);
  for (int i = 0; i < n; ++i) LocalViewCellsAccess::AddCell(&cells, i, (*templates)[i]);
  // A sequence history (the frames before the query), so the sequence test runs too.
  for (int k = 0; k < o.sequence_length - 1; ++k)
    cells.Step(n + k, 0, Perturb(frames[16 + k], 500 + k, 3.0));
  const std::uint64_t seq = n + std::max(0, o.sequence_length - 1);
  const cv::Mat query = Perturb(frames[25], 999, 3.0);
  const ViewTemplate q = MakeTemplate(query, o);
  for (auto _ : state) {
    if (pruning) {
      benchmark::DoNotOptimize(LocalViewCellsAccess::Peek(cells, seq, 0, query));
    } else {
      double best = 2.0;
      for (const ViewCell& c : cells.cells()) {
        const ShiftMatch m = MatchShifted(q, c.view, o.max_shift, o.shift_step, 2.0, o.max_vshift);
        best = std::min(best, m.score);
      }
      benchmark::DoNotOptimize(best);
    }
  }
  state.SetLabel("real KITTI 06 frames, shifted + noisy copies");
}

void BM_StepRealKitti(benchmark::State& state) { RunReal(state, true); }
void BM_NoPruning(benchmark::State& state) { RunReal(state, false); }

void BM_IndexedStepReal(benchmark::State& state) {
  std::vector<cv::Mat> frames;
  const std::vector<ViewTemplate>* templates =
      RealTemplates(static_cast<int>(state.range(0)), &frames);
  if (!templates) return state.SkipWithError("../shared/data absent");
  RunIndexed(state, *templates, frames, 60.0);  // 1226 px wide: 19 px per column, +-3 columns
}
BENCHMARK(BM_IndexedStepReal)
    ->Apply(ArgsBenchPlaces<benchmark::internal::Benchmark>)
    ->Iterations(20)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeTemplate)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StepSynthetic)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StepRealKitti)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NoPruning)->Arg(3000)->Unit(benchmark::kMillisecond);

struct RealPairs {
  std::vector<io::StereoPair> pairs;
  io::StereoCalib camera;
};
const RealPairs& Pairs() {
  static const RealPairs r = [] {
    RealPairs out;
    const auto shared = io::SharedDataDir();
    if (!shared) return out;
    io::KittiDataset ds(*shared + "/kitti/images/KITTI_sequence_1");
    for (std::size_t i = 0; i < 16; ++i) out.pairs.push_back(ds.Load(i));
    out.camera = ds.calib();
    return out;
  }();
  return r;
}

// The geometry settings before issue 16's speed work (0), before the PROSAC loop (1), before
// the quick keypoints (2) or the current ones (3).
GeometryOptions Geometry(std::int64_t version) {
  GeometryOptions o = BenchOptions().geometry;
  if (version >= 3) return o;
  o.quick_levels = 0;
  if (version == 2) return o;
  o.ransac_solver = RansacSolver::kAp3p;
  if (version == 1) return o;
  o.refine_corners = CornerRefinement::kAll;
  o.fast_threshold = 12;
  o.ransac_solver = RansacSolver::kEpnp;
  return o;
}

void BM_ExtractFeatures(benchmark::State& state) {
  if (Pairs().pairs.empty()) return state.SkipWithError("../shared/data absent");
  const GeometryOptions o = Geometry(state.range(0));
  const io::StereoPair& p = Pairs().pairs[9];
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        StoredFeatures(ExtractFeatures(p.left, o), p.left, p.right, Pairs().camera, o));
  }
  state.SetLabel("real KITTI 06 pair, 1226x370");
}

void BM_Verify(benchmark::State& state) {
  if (Pairs().pairs.empty()) return state.SkipWithError("../shared/data absent");
  const GeometryOptions o = Geometry(state.range(1));
  const auto& [pairs, cam] = Pairs();
  const ViewFeatures stored =
      StoredFeatures(ExtractFeatures(pairs[9].left, o), pairs[9].left, pairs[9].right, cam, o);
  const cv::Mat& current = pairs[9 + static_cast<std::size_t>(state.range(0))].left;
  int inliers = 0;
  for (auto _ : state) {
    // As LocalViewCells::Step: the quick keypoints first, all of them if those do not verify.
    Registration r;
    if (o.quick_levels > 0) r = Register(stored, ExtractQuickFeatures(current, o), cam, o);
    if (!r.ok) r = Register(stored, ExtractFeatures(current, o), cam, o);
    inliers = r.inliers;
    benchmark::DoNotOptimize(r);
  }
  state.counters["inliers"] = inliers;
  state.SetLabel("real KITTI 06, 1226x370: keypoints + registration");
}

void BM_Register(benchmark::State& state) {
  if (Pairs().pairs.empty()) return state.SkipWithError("../shared/data absent");
  const GeometryOptions o = Geometry(state.range(1));
  const auto& [pairs, cam] = Pairs();
  const ViewFeatures stored =
      StoredFeatures(ExtractFeatures(pairs[9].left, o), pairs[9].left, pairs[9].right, cam, o);
  const std::size_t k = static_cast<std::size_t>(state.range(0));
  const ViewFeatures current = ExtractFeatures(pairs[9 + k].left, o);
  int inliers = 0;
  for (auto _ : state) {
    const Registration r = Register(stored, current, cam, o);
    inliers = r.inliers;
    benchmark::DoNotOptimize(r);
  }
  state.counters["inliers"] = inliers;
}
void BM_DetectOnly(benchmark::State& state) {
  if (Pairs().pairs.empty()) return state.SkipWithError("../shared/data absent");
  const GeometryOptions o = BenchOptions().geometry;
  for (auto _ : state) benchmark::DoNotOptimize(ExtractFeatures(Pairs().pairs[9].left, o));
  state.SetLabel("ORB + sub-pixel corners, no depth");
}
BENCHMARK(BM_DetectOnly)->Unit(benchmark::kMillisecond);

// The same at half resolution (613x185), as the demo runs.
void BM_ExtractFeaturesHalf(benchmark::State& state) {
  if (Pairs().pairs.empty()) return state.SkipWithError("../shared/data absent");
  const GeometryOptions o = BenchOptions().geometry;
  cv::Mat l, r;
  cv::resize(Pairs().pairs[9].left, l, {}, 0.5, 0.5, cv::INTER_AREA);
  cv::resize(Pairs().pairs[9].right, r, {}, 0.5, 0.5, cv::INTER_AREA);
  io::StereoCalib cam = Pairs().camera;
  cam.fx *= 0.5, cam.fy *= 0.5, cam.cx *= 0.5, cam.cy *= 0.5;
  for (auto _ : state) {
    const ViewFeatures f = ExtractFeatures(l, o);
    if (state.range(0)) benchmark::DoNotOptimize(StoredFeatures(f, l, r, cam, o));
  }
  state.SetLabel(state.range(0) ? "detect + stereo depth" : "detect only");
}
BENCHMARK(BM_ExtractFeaturesHalf)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExtractFeatures)->ArgName("new")->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Register)
    ->ArgNames({"k", "new"})
    ->ArgsProduct({{1, 3}, {1, 2}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Verify)
    ->ArgNames({"k", "new"})
    ->ArgsProduct({{1, 3}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMillisecond);
}  // namespace
}  // namespace cogmap::localview
