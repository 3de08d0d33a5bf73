// cogmap-player: publishes a KITTI-layout folder as StereoFrames. Lockstep (default): frame k
// only after FrameDone(k - window), with a timeout that names the late region. Free-running
// (--realtime): at the dataset's rate times --rate.
#include <cogmap/core/heap.h>
#include <cogmap/io/kitti.h>
#include <cogmap/services/convert.h>
#include <cogmap/services/progress.h>
#include <cogmap/transport/prefetch.h>
#include <cogmap/transport/process.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <map>
#include <sstream>
#include <thread>

namespace cogmap {
namespace {

using namespace std::chrono_literals;
using transport::Reader;
using transport::Writer;

// Lockstep frames in flight: frame k is sent once FrameDone(k - window) came back. Regions
// still step in frame_seq order, so outputs do not depend on it; at most the frame writer's
// history depth (8 in deploy/dds/profiles.xml), or RELIABLE KEEP_LAST could overwrite a frame
// a slow reader has not taken yet.
constexpr int kDefaultWindow = 3;
constexpr int kMaxWindow = 8;

struct PlayerArgs {
  transport::CommonArgs common;
  std::string dataset;
  std::int64_t frames = -1;
  std::int64_t start = 0;
  double rate = 1.0;
  double timeout_s = 30.0;
  double startup_timeout_s = 120.0;
  int wait_subscribers = 1;
  int window = kDefaultWindow;
  std::vector<std::string> wait_regions;
  bool progress = false;
  std::int64_t resume_after = -1;  ///< >= 0: the regions resumed after this frame; send the next
};

struct RegionHealth {
  msg::Health last;
  std::chrono::steady_clock::time_point seen;
};

class Player {
 public:
  Player(const PlayerArgs& args, transport::Node* node, transport::HealthReporter* health)
      : args_(args),
        health_reporter_(health),
        dataset_(args.dataset),
        frames_(node->CreateWriter<msg::StereoFrame>()),
        control_(node->CreateWriter<msg::Control>()),
        done_(node->CreateReader<msg::FrameDone>()),
        health_(node->CreateReader<msg::Health>()) {}

  int Run() {
    std::uint64_t first = static_cast<std::uint64_t>(args_.start);
    std::uint64_t last = dataset_.size();
    if (args_.frames >= 0) last = std::min<std::uint64_t>(last, first + args_.frames);
    end_ = last;
    // The run's last frame stays where --start and --frames put it.
    if (args_.resume_after >= 0) first = std::max<std::uint64_t>(first, args_.resume_after + 1);
    if (first >= last && args_.resume_after < 0) {
      spdlog::error("{}: no frames to play (start {}, {} frames)", args_.dataset, first,
                    dataset_.size());
      return 1;
    }
    spdlog::info("playing {} frames {}..{} of {} ({})", args_.dataset, first, last - 1,
                 dataset_.size(), args_.common.realtime ? "free-running" : "lockstep");
    // Decoding (PNG) and conversion run on their own thread, ahead of the window, from start-up
    // on: the next frame is ready when FrameDone opens the window.
    transport::Prefetcher<msg::StereoFrame> ahead(
        first, last, std::max(2, args_.window), [this](std::uint64_t k) {
          return services::ToMsg(dataset_.Load(k), dataset_.calib(), args_.common.name);
        });
    if (!frames_.WaitForMatched(args_.wait_subscribers, Seconds(args_.startup_timeout_s))) {
      spdlog::error("no subscriber for {} after {} s", transport::Topic<msg::StereoFrame>::kName,
                    args_.startup_timeout_s);
      return 2;
    }
    // A viewer or another outside reader counts as a frame subscriber too: only the regions'
    // own "waiting"/"running" reports say that every region's readers exist.
    if (!WaitForRegions(args_.startup_timeout_s)) return 2;
    services::ProgressBar bar("cogmap", last - first, args_.progress);
    const auto t0 = std::chrono::steady_clock::now();
    for (std::uint64_t k = first; k < last; ++k) {
      if (transport::ShutdownRequested()) return Stop(k, "interrupted", 130);
      msg::StereoFrame frame;
      try {
        frame = ahead.Next();
      } catch (const io::IoError& e) {
        spdlog::error("{}", e.what());
        return Stop(k, "bad input", transport::kExitEndedOnBadInput);
      }
      if (args_.common.realtime) PaceTo(k, first, t0);
      frames_.Write(frame);
      if (!args_.common.realtime && k + 1 >= first + args_.window) {
        const std::uint64_t oldest = k + 1 - args_.window;
        if (!WaitLockstep(oldest, first)) return Stop(oldest, "timeout", 2);
        bar.Update(oldest + 1 - first);
      }
    }
    if (args_.common.realtime) {
      WaitDone(last - 1, 5.0);
    } else {
      const std::uint64_t in_flight = std::min<std::uint64_t>(last - first, args_.window - 1);
      for (std::uint64_t j = last - in_flight; j < last; ++j) {
        if (!WaitLockstep(j, first)) return Stop(j, "timeout", 2);
        bar.Update(j + 1 - first);
      }
    }
    bar.Finish();
    const double secs = transport::MillisecondsSince(t0) / 1000.0;
    spdlog::info("played {} frames in {:.2f} s ({:.2f} frames/s)", last - first, secs,
                 (last - first) / secs);
    return Stop(last, "done", 0);
  }

 private:
  static std::chrono::milliseconds Seconds(double s) {
    return std::chrono::milliseconds(static_cast<std::int64_t>(s * 1000));
  }

  void PaceTo(std::uint64_t k, std::uint64_t first, std::chrono::steady_clock::time_point t0) {
    const double dt = (dataset_.times()[k] - dataset_.times()[first]) / args_.rate;
    std::this_thread::sleep_until(t0 + std::chrono::microseconds(static_cast<long>(dt * 1e6)));
  }

  bool WaitLockstep(std::uint64_t k, std::uint64_t first) {
    const double timeout = k == first ? args_.startup_timeout_s : args_.timeout_s;
    if (WaitDone(k, timeout)) return true;
    spdlog::error("lockstep timeout at frame {} after {} s: {}", k, timeout, LateRegions(k));
    return false;
  }

  // Waits for FrameDone(k); keeps health up to date meanwhile.
  bool WaitDone(std::uint64_t k, double timeout_s) {
    const auto deadline = std::chrono::steady_clock::now() + Seconds(timeout_s);
    msg::FrameDone done;
    while (std::chrono::steady_clock::now() < deadline) {
      DrainHealth();
      if (transport::ShutdownRequested()) return false;
      if (!done_->Take(&done, 20ms)) continue;
      if (done.header().frame_seq() >= end_) {  // not of this run's frames: dropped, counted
        health_reporter_->AddBad();
        spdlog::warn("dropped FrameDone for frame {} from {}: the run ends before frame {}",
                     done.header().frame_seq(), done.header().source(), end_);
        continue;
      }
      if (done.header().frame_seq() >= k) return true;
    }
    return false;
  }

  bool WaitForRegions(double timeout_s) {
    const auto deadline = std::chrono::steady_clock::now() + Seconds(timeout_s);
    std::vector<std::string> missing = args_.wait_regions;
    while (!missing.empty()) {
      DrainHealth();
      missing.erase(std::remove_if(missing.begin(), missing.end(),
                                   [this](const std::string& name) {
                                     const auto it = health_by_source_.find(name);
                                     return it != health_by_source_.end() &&
                                            transport::IsReady(it->second.last.state());
                                   }),
                    missing.end());
      if (missing.empty()) break;
      if (transport::ShutdownRequested()) return false;
      if (std::chrono::steady_clock::now() > deadline) {
        std::string names;
        for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
        spdlog::error("region(s) not running after {} s: {}", timeout_s, names);
        return false;
      }
      std::this_thread::sleep_for(20ms);
    }
    return true;
  }

  void DrainHealth() {
    msg::Health h;
    while (health_->Take(&h, 0ms)) {
      health_by_source_[h.header().source()] = {h, std::chrono::steady_clock::now()};
    }
  }

  std::string LateRegions(std::uint64_t k) {
    DrainHealth();
    std::ostringstream os;
    const auto now = std::chrono::steady_clock::now();
    for (const auto& [source, rh] : health_by_source_) {
      if (source == args_.common.name) continue;
      const double silent = std::chrono::duration<double>(now - rh.seen).count();
      if (silent > 3.0) {
        os << source << " (silent for " << static_cast<int>(silent) << " s, last frame "
           << rh.last.last_frame() << ") ";
      } else if (rh.last.frames_processed() == 0 || rh.last.last_frame() < k) {
        os << source << " (last frame "
           << (rh.last.frames_processed() ? std::to_string(rh.last.last_frame()) : "none") << ", "
           << transport::HealthStateName(rh.last.state()) << ") ";
      }
    }
    const std::string s = os.str();
    return s.empty() ? "no region reported health: is the pipeline running?"
                     : "late region(s): " + s;
  }

  // Announces the end of the stream: regions write their outputs for frames before `next`.
  int Stop(std::uint64_t next, const std::string& why, int code) {
    msg::Control c;
    c.header(services::MakeHeader(next, 0, args_.common.name));
    c.command(msg::END_OF_STREAM);
    c.last_frame(next == 0 ? 0 : next - 1);
    control_.Write(c);
    spdlog::info("end of stream ({}), last frame {}", why, c.last_frame());
    // Reliable delivery repairs a lost sample only while its writer lives: wait until every
    // region has acknowledged the end (under 5 % UDP loss a grid once never got it and never
    // stopped). A region that died does not acknowledge: bounded.
    if (!control_.WaitForAcknowledged(5s)) {
      spdlog::warn("end of stream: not acknowledged by every reader within 5 s");
    }
    return code;
  }

  PlayerArgs args_;
  transport::HealthReporter* health_reporter_;
  io::KittiDataset dataset_;
  Writer<msg::StereoFrame> frames_;
  Writer<msg::Control> control_;
  Reader<msg::FrameDone>* done_;
  std::uint64_t end_ = 0;  ///< one past the run's last frame
  Reader<msg::Health>* health_;
  std::map<std::string, RegionHealth> health_by_source_;
};

}  // namespace
}  // namespace cogmap

int main(int argc, char** argv) {
  using namespace cogmap;
  PlayerArgs args;
  args.common.name = "player";
  CLI::App app{"cogmap-player: publishes a KITTI odometry folder as StereoFrames"};
  transport::AddCommonOptions(app, &args.common);
  app.add_option("--dataset", args.dataset, "KITTI-layout folder")->required();
  app.add_option("--frames", args.frames, "number of frames (default: all)");
  app.add_option("--start", args.start, "first frame")->check(CLI::NonNegativeNumber);
  app.add_option("--rate", args.rate, "free-running speed factor")->check(CLI::PositiveNumber);
  app.add_option("--timeout", args.timeout_s, "lockstep timeout per frame, s");
  app.add_option("--startup-timeout", args.startup_timeout_s, "timeout for the first frame, s");
  app.add_option("--wait-subscribers", args.wait_subscribers, "frame subscribers to wait for");
  app.add_option("--window", args.window,
                 "lockstep: frames in flight (1 = one frame at a time; outputs are the same)")
      ->check(CLI::Range(1, kMaxWindow));
  app.add_option(
         "--wait-regions", args.wait_regions,
         "regions (Health source names) that must report ready (waiting or running) before frame 0")
      ->delimiter(',');
  app.add_flag("--progress", args.progress, "force the progress bar even when not a terminal");
  app.add_option("--resume-after", args.resume_after,
                 "the regions resumed after this frame (crash recovery): send the frames after it")
      ->check(CLI::NonNegativeNumber);
  if (auto rc = transport::ParseCommandLine(app, argc, argv)) return *rc;
  transport::InstallSignalHandlers();
  core::KeepLargeBlocksInHeap();
  try {
    transport::Node node(args.common.domain, args.common.name);
    transport::HealthReporter health(&node, args.common.name);
    Player player(args, &node, &health);
    if (args.common.check_config) return 0;
    health.SetState(msg::RUNNING);
    const int rc = player.Run();
    health.SetState(msg::STOPPING);
    return rc;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
