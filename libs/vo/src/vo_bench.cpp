// VO speed at KITTI's 1241x376 on one core: the real KITTI 06 clip (51 frames) resized from
// 1226x370, the whole Step() pipeline and its parts.
#include <benchmark/benchmark.h>
#include <cogmap/io/kitti.h>
#include <cogmap/vo/vo.h>

#include <opencv2/imgproc.hpp>

#include <ctime>
#include <memory>
#include <vector>

namespace {

using cogmap::vo::StereoVo;
using cogmap::vo::VoOptions;

struct Clip {
  cogmap::io::StereoCalib calib;
  std::vector<cogmap::io::StereoPair> pairs;
};

const Clip* LoadClip() {
  static std::unique_ptr<Clip> clip = [] {
    auto c = std::make_unique<Clip>();
    const auto shared = cogmap::io::SharedDataDir();
    if (!shared) return c;
    const cogmap::io::KittiDataset data(*shared + "/kitti/images/KITTI_sequence_1");
    c->calib = data.calib();
    const double sx = 1241.0 / data.calib().width, sy = 376.0 / data.calib().height;
    c->calib.fx *= sx;
    c->calib.cx = (c->calib.cx + 0.5) * sx - 0.5;
    c->calib.fy *= sy;
    c->calib.cy = (c->calib.cy + 0.5) * sy - 0.5;
    c->calib.width = 1241;
    c->calib.height = 376;
    for (std::size_t i = 0; i < data.size(); ++i) {
      cogmap::io::StereoPair p = data.Load(i);
      cv::resize(p.left, p.left, cv::Size(1241, 376), 0, 0, cv::INTER_LINEAR);
      cv::resize(p.right, p.right, cv::Size(1241, 376), 0, 0, cv::INTER_LINEAR);
      c->pairs.push_back(p);
    }
    return c;
  }();
  return clip.get();
}

void RunClip(benchmark::State& state, const VoOptions& options) {
  const Clip* clip = LoadClip();
  if (clip->pairs.empty()) {
    state.SkipWithError("shared KITTI data not found");
    return;
  }
  // Process CPU time (one thread) per pair, printed as a plain number of milliseconds.
  double cpu_ms = 0;
  std::size_t pairs = 0;
  for (auto _ : state) {
    const std::clock_t c0 = std::clock();
    StereoVo vo(options, clip->calib);
    for (const auto& p : clip->pairs) benchmark::DoNotOptimize(vo.Step(p));
    cpu_ms += 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    pairs += clip->pairs.size();
  }
  state.counters["cpu_ms_per_pair"] = cpu_ms / static_cast<double>(pairs);
}

// The full pipeline (tracking, keyframes, stereo, Ceres window) per stereo pair.
void BM_VoStepFull(benchmark::State& state) { RunClip(state, VoOptions()); }
BENCHMARK(BM_VoStepFull)->Unit(benchmark::kMillisecond)->Iterations(2);

// The same with the rig taken as rectified: the online vertical offset estimate (first five
// keyframes) is the difference.
void BM_VoStepFullFixedRig(benchmark::State& state) {
  VoOptions options;
  options.stereo.estimate_vertical_offset = false;
  RunClip(state, options);
}
BENCHMARK(BM_VoStepFullFixedRig)->Unit(benchmark::kMillisecond)->Iterations(2);

// The front end alone (window optimisation off).
void BM_VoStepFrontEnd(benchmark::State& state) {
  VoOptions o;
  o.window.enabled = false;
  RunClip(state, o);
}
BENCHMARK(BM_VoStepFrontEnd)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_Pyramid(benchmark::State& state) {
  const Clip* clip = LoadClip();
  if (clip->pairs.empty()) return state.SkipWithError("shared KITTI data not found");
  const auto cam = cogmap::vo::CameraFromCalib(clip->calib);
  for (auto _ : state)
    benchmark::DoNotOptimize(cogmap::vo::BuildPyramid(clip->pairs[0].left, cam, 4));
}
BENCHMARK(BM_Pyramid)->Unit(benchmark::kMillisecond);

void BM_SelectAndStereo(benchmark::State& state) {
  const Clip* clip = LoadClip();
  if (clip->pairs.empty()) return state.SkipWithError("shared KITTI data not found");
  const auto cam = cogmap::vo::CameraFromCalib(clip->calib);
  const auto pyr = cogmap::vo::BuildPyramid(clip->pairs[0].left, cam, 1);
  const VoOptions o;
  for (auto _ : state) {
    int n = 0;
    for (const auto& px : cogmap::vo::SelectPoints(pyr[0], o.selection)) {
      n += cogmap::vo::MatchDisparity(clip->pairs[0].left, clip->pairs[0].right, px.x(), px.y(),
                                      o.stereo) > 0;
    }
    benchmark::DoNotOptimize(n);
  }
}
BENCHMARK(BM_SelectAndStereo)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// One windowed joint optimisation on a full 6-keyframe window of the real clip, by the native
// solver (arg 0, the default) and by Ceres (arg 1, the baseline it replaced), in the same run.
void BM_WindowOptimize(benchmark::State& state) {
  const Clip* clip = LoadClip();
  if (clip->pairs.empty()) return state.SkipWithError("shared KITTI data not found");
  VoOptions o;
  o.window.enabled = false;  // collect keyframes without optimising them
  StereoVo vo(o, clip->calib);
  for (std::size_t i = 0; i < clip->pairs.size() && vo.num_keyframes_created() < 8; ++i) {
    vo.Step(clip->pairs[i]);
  }
  cogmap::vo::WindowOptions window_options = VoOptions().window;
  window_options.solver =
      state.range(0) == 0 ? cogmap::vo::WindowSolver::kNative : cogmap::vo::WindowSolver::kCeres;
  state.SetLabel(state.range(0) == 0 ? "native" : "ceres");
  int residuals = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::deque<std::shared_ptr<cogmap::vo::Keyframe>> window;
    for (const auto& kf : vo.window())
      window.push_back(std::make_shared<cogmap::vo::Keyframe>(*kf));
    cogmap::vo::WindowOptimizer optimizer(window_options, clip->calib.baseline,
                                          VoOptions().stereo.disparity_offset);
    state.ResumeTiming();
    residuals = optimizer.Optimize(&window).temporal_residuals;
  }
  state.counters["keyframes"] = static_cast<double>(vo.window().size());
  state.counters["temporal_residuals"] = residuals;
}
BENCHMARK(BM_WindowOptimize)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
