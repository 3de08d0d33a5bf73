// cogmap-synth: renders a KITTI-layout stereo dataset along a pose file or the built-in city.
#include <cogmap/config/reader.h>
#include <cogmap/io/kitti.h>
#include <cogmap/synth/city_route.h>
#include <cogmap/synth/dataset_writer.h>
#include <cogmap/synth/renderer.h>
#include <cogmap/synth/world.h>

#include <tbb/global_control.h>
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

namespace {

using Clock = std::chrono::steady_clock;

class ProgressBar {
 public:
  explicit ProgressBar(std::size_t total) : total_(total), start_(Clock::now()), tty_(isatty(2)) {}
  void Update(std::size_t done) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const bool last = done == total_;
    if (!last && elapsed - last_print_ < (tty_ ? 0.25 : 10.0)) return;
    last_print_ = elapsed;
    const double fps = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = fps > 0 ? (total_ - done) / fps : 0.0;
    const int width = 30;
    const int filled = static_cast<int>(width * done / std::max<std::size_t>(total_, 1));
    std::string bar(filled, '#');
    bar.append(width - filled, '-');
    std::fprintf(stderr, "%s[%s] %zu/%zu %5.1f%% %5.1f frames/s ETA %d:%02d%s", tty_ ? "\r" : "",
                 bar.c_str(), done, total_, 100.0 * done / std::max<std::size_t>(total_, 1), fps,
                 static_cast<int>(eta) / 60, static_cast<int>(eta) % 60,
                 (tty_ && !last) ? "" : "\n");
    std::fflush(stderr);
  }
  double Elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  std::size_t total_;
  Clock::time_point start_;
  bool tty_;
  double last_print_ = -1e9;
};

// A motorway: wide road (3 lanes + shoulder), guard rails on both edges, open land with far
// structures, no facades near the road, no parked cars; rays reach 400 m.
void SetHighway(cogmap::synth::WorldOptions* w) {
  w->building_density = 0.0;  // open zones only: far structures, walls, trees
  w->car_density = 0.0;
  w->tree_density = 0.7;
  w->road_half_width = 7.5;
  w->sidewalk_width = 1.0;
  w->guard_rails = true;
  w->lane_width = 3.75;
  w->far_lateral_scale = 2.5;
  w->pole_spacing = 35.0;
  w->max_distance = 400.0;
  w->fog_start = 250.0;
}

// Imperfections of a real stereo rig, mild but all at once.
void SetCameraEffects(cogmap::synth::PhotometricOptions* p) {
  p->right_gain = 1.06;
  p->right_gamma = 0.93;
  p->right_noise_sigma = 2.0;
  p->right_v_offset = 0.3;
  p->motion_blur = 0.3;
  p->blur_samples = 4;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cogmap-synth: render a KITTI-layout stereo dataset of a synthetic street world"};
  std::string poses_file, route, out_dir, calib_file, times_file, config_file, contact_sheet;
  long frames = -1, start = 0, stride = 1;
  double scale = 1.0;
  std::uint64_t seed = 0;
  int width = 1241, height = 376;
  int threads = 0;
  bool no_noise = false, no_vignette = false, no_exposure = false;
  bool highway = false, camera_effects = false;
  double right_gain = -1, right_gamma = -1, right_v_offset = 1e9, right_u_offset = 1e9;
  double motion_blur = -1;
  auto* poses_opt =
      app.add_option("--poses", poses_file, "KITTI pose file (T_w_c per line) to render along");
  auto* route_opt = app.add_option("--route", route, "built-in route instead of --poses")
                        ->check(CLI::IsMember({"city"}));
  poses_opt->excludes(route_opt);
  app.add_option("--out", out_dir, "output dataset directory")->required();
  app.add_option("--frames", frames, "number of frames to render (default: all)")
      ->check(CLI::PositiveNumber);
  app.add_option("--start", start, "first frame of the pose file to render")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--stride", stride, "render every N-th frame only (previews)")
      ->check(CLI::PositiveNumber);
  app.add_option("--scale", scale, "scale factor of the trajectory translations")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "world and noise seed (default: from the config, 1)");
  app.add_option("--calib", calib_file, "KITTI calib.txt (P0, P1); default KITTI 00");
  app.add_option("--width", width, "image width")->check(CLI::Range(16, 8192));
  app.add_option("--height", height, "image height")->check(CLI::Range(16, 8192));
  app.add_option("--times", times_file, "times.txt for the poses (default: 10 Hz)");
  app.add_option("--config", config_file, "YAML options (config/synth.yaml)");
  app.add_option("--contact-sheet", contact_sheet,
                 "also write a PNG contact sheet of sample frames");
  app.add_option("--threads", threads,
                 "worker threads (default 0: all cores); the images do not depend on it")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-noise", no_noise, "disable sensor noise");
  app.add_flag("--no-vignette", no_vignette, "disable vignetting");
  app.add_flag("--no-exposure", no_exposure, "disable the exposure drift");
  app.add_flag("--highway", highway,
               "highway world: open road with guard rails, far structures, few facades, no cars");
  app.add_flag("--camera-effects", camera_effects,
               "a real rig's imperfections: right gain x1.06, gamma 0.93, noise 2.0, 0.3 px "
               "vertical offset, motion blur over 30 % of the frame interval");
  app.add_option("--right-gain", right_gain, "right camera gain relative to the left")
      ->check(CLI::Range(0.5, 2.0));
  app.add_option("--right-gamma", right_gamma, "right camera response exponent")
      ->check(CLI::Range(0.3, 3.0));
  app.add_option("--right-v-offset", right_v_offset, "px, vertical offset of the right camera")
      ->check(CLI::Range(-5.0, 5.0));
  app.add_option("--right-u-offset", right_u_offset,
                 "px, horizontal offset of the right camera (every disparity reads this much "
                 "too large)")
      ->check(CLI::Range(-5.0, 5.0));
  app.add_option("--motion-blur", motion_blur, "shutter time / frame interval (0 = none)")
      ->check(CLI::Range(0.0, 1.0));
  CLI11_PARSE(app, argc, argv);
  if (poses_file.empty() && route.empty()) {
    std::cerr << "cogmap-synth: error: give --poses FILE or --route city\n";
    return 1;
  }
  // Frames, rows of a frame and PNG encoding all run as TBB tasks; this caps them all.
  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0) {
    thread_limit = std::make_unique<tbb::global_control>(
        tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  }
  try {
    namespace synth = cogmap::synth;
    synth::SynthOptions options;
    if (!config_file.empty()) options = cogmap::config::ParseFile<synth::SynthOptions>(config_file);
    if (app.count("--seed")) options.world.seed = options.photometric.seed = seed;
    if (no_noise) options.photometric.noise = false;
    if (no_vignette) options.photometric.vignette = false;
    if (no_exposure) options.photometric.exposure = false;
    if (highway) SetHighway(&options.world);
    if (camera_effects) SetCameraEffects(&options.photometric);
    if (right_gain > 0) options.photometric.right_gain = right_gain;
    if (right_gamma > 0) options.photometric.right_gamma = right_gamma;
    if (right_v_offset < 1e8) options.photometric.right_v_offset = right_v_offset;
    if (right_u_offset < 1e8) options.photometric.right_u_offset = right_u_offset;
    if (motion_blur >= 0) options.photometric.motion_blur = motion_blur;

    cogmap::io::StereoCalib calib;
    if (!calib_file.empty()) calib = cogmap::io::ReadCalib(calib_file);
    calib.width = width;
    calib.height = height;

    std::vector<Eigen::Isometry3d> poses;
    std::vector<double> times;
    if (!route.empty()) {
      synth::Route city = synth::MakeCityRoute(options.city, options.world.camera_height);
      poses = std::move(city.poses);
      times = std::move(city.times);
    } else {
      poses = cogmap::io::ReadKittiPoses(poses_file);
      if (poses.empty()) throw cogmap::io::IoError(poses_file + ": no poses");
      if (!times_file.empty()) {
        times = cogmap::io::ReadTimes(times_file);
        if (times.size() < poses.size()) {
          throw cogmap::io::IoError(times_file + ": " + std::to_string(times.size()) +
                                    " times for " + std::to_string(poses.size()) + " poses");
        }
        times.resize(poses.size());
      } else {
        for (std::size_t i = 0; i < poses.size(); ++i)
          times.push_back(0.1 * static_cast<double>(i));
      }
    }
    for (auto& T : poses) T.translation() *= scale;
    const std::string source = route.empty() ? poses_file : "city route";
    if (static_cast<std::size_t>(start) >= poses.size()) {
      throw cogmap::io::IoError(source + ": --start " + std::to_string(start) + " but only " +
                                std::to_string(poses.size()) + " poses");
    }
    const std::size_t available = (poses.size() - start + stride - 1) / stride;
    const std::size_t count = frames < 0 ? available : std::min<std::size_t>(frames, available);

    // The world comes from the whole route, so any --start/--frames window sees the same world.
    const auto t0 = Clock::now();
    auto world = std::make_shared<const synth::World>(poses, options.world);
    const double build_s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::fprintf(stderr, "cogmap-synth: world of %zu objects along %zu poses built in %.2f s\n",
                 world->shapes().size(), poses.size(), build_s);
    synth::StereoRenderer renderer(world, calib, options.photometric);
    synth::DatasetJob job;
    for (std::size_t k = 0; k < count; ++k) {
      job.poses.push_back(poses[start + k * stride]);
      job.times.push_back(times[start + k * stride]);
    }
    if (static_cast<std::size_t>(start) >= static_cast<std::size_t>(stride)) {
      job.has_pose_before = true;
      job.pose_before = poses[start - stride];
    }
    job.first_frame_index = static_cast<std::uint64_t>(start);
    job.frame_stride = static_cast<std::uint64_t>(stride);
    job.png_compression = options.png_compression;
    ProgressBar bar(count);
    synth::WriteDataset(renderer, job, out_dir,
                        [&](std::size_t done, std::size_t) { bar.Update(done); });
    std::fprintf(
        stderr,
        "cogmap-synth: %zu stereo pairs (%dx%d) in %.1f s (%.2f pairs/s, %d threads) -> %s\n",
        count, width, height, bar.Elapsed(), count / bar.Elapsed(),
        static_cast<int>(
            tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)),
        out_dir.c_str());
    if (!contact_sheet.empty()) {
      const cv::Mat sheet = synth::ContactSheetOfDataset(out_dir, 12, 3, 620);
      if (!cv::imwrite(contact_sheet, sheet)) {
        throw cogmap::io::IoError(contact_sheet + ": cannot write contact sheet");
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "cogmap-synth: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
