#pragma once
// The loop every region service runs: drain its readers into a FrameJoiner, step on each
// complete frame in frame_seq order, publish, report Health; stop on the player's
// END_OF_STREAM (after the last frame) or on SIGINT/SIGTERM, then write outputs/checkpoint.
#include <cogmap/services/fill.h>
#include <cogmap/transport/joiner.h>
#include <cogmap/transport/process.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace cogmap::services {

enum class StopReason { kEndOfStream, kSignal };

template <typename Set>
class Region {
 public:
  using StepFn = std::function<void(std::uint64_t frame_seq, Set& inputs)>;

  Region(transport::Node* node, const transport::CommonArgs& args,
         transport::HealthReporter* health)
      : node_(node), args_(args), health_(health), control_(node->CreateReader<msg::Control>()) {
    control_->SetNotify([this] { Wake(); });
  }

  // Adds an input topic. fill(msg, set) stores the sample in the frame's set and says whether
  // it was stored, a duplicate, or malformed (dropped and counted as bad). `writers`: how many
  // upstream writers the topic has (the grid modules' GridState: one per module); the region
  // reports ready only once its reader has matched them all.
  template <typename Msg>
  void Input(std::function<FillResult(const Msg&, Set*)> fill, int writers = 1) {
    auto* reader = node_->CreateReader<Msg>();
    reader->SetNotify([this] { Wake(); });
    upstream_.push_back(
        {transport::Topic<Msg>::kName, writers, [reader] { return reader->Matched(); }});
    pollers_.push_back([this, reader, fill] {
      Msg m;
      bool any = false;
      while (reader->Take(&m, std::chrono::milliseconds(0))) {
        any = true;
        if (const std::string why = OutOfWindow(m.header().frame_seq()); !why.empty()) {
          Bad(m.header(), why);
          continue;
        }
        Set* slot = joiner_.Slot(m.header().frame_seq());
        if (!slot) continue;
        const FillResult r = fill(m, slot);
        if (r.kind == FillResult::Kind::kDuplicate) {
          joiner_.CountDuplicate();
        } else if (r.kind == FillResult::Kind::kMalformed) {
          Bad(m.header(), r.why);
        }
      }
      return any;
    });
  }

  transport::FrameJoiner<Set>& joiner() { return joiner_; }

  // Runs until the end of the stream or a signal; returns why it stopped.
  StopReason Run(const StepFn& step) {
    if (!WaitForUpstream()) return StopReason::kSignal;
    // Ready from here on: every input is matched, so the player may start (see ReportActivity).
    health_->SetState(msg::WAITING);
    auto idle_since = std::chrono::steady_clock::now();
    std::optional<std::chrono::steady_clock::time_point> last_step;
    while (true) {
      if (transport::ShutdownRequested()) return StopReason::kSignal;
      bool progressed = false;
      for (auto& poll : pollers_) progressed |= poll();
      PollControl();
      while (auto ready = joiner_.PopReady(args_.realtime)) {
        const auto t0 = std::chrono::steady_clock::now();
        step(ready->first, ready->second);
        health_->StepDone(ready->first, transport::MillisecondsSince(t0));
        progressed = true;
        last_step = std::chrono::steady_clock::now();
        if (transport::ShutdownRequested()) return StopReason::kSignal;
      }
      ReportActivity(last_step);
      ReportDrops();
      if (progressed) idle_since = std::chrono::steady_clock::now();
      if (end_frame_ && Finished(idle_since)) return StopReason::kEndOfStream;
      WaitForWork();
    }
  }

 private:
  // Until every input reader has matched its writers (not the player's Control: a region fed by
  // an outside writer, with no player, must still step and count bad samples); then the region
  // reports ready and the player (--wait-regions) sends frame 0, so a match that never comes is
  // named by the region that waits for it. With DDS Security (Fast DDS 2.9.1, a loaded machine)
  // runs lost one: expmap's reader of cogmap/vo/odometry stayed at 0 of 1 for 60 s (hd and the
  // grids had matched vo's writer), and a new reader every 5 s did not match either: the pair of
  // participants, not the endpoint, failed. False on a signal.
  bool WaitForUpstream() {
    const auto t0 = std::chrono::steady_clock::now();
    bool warned = false;
    while (true) {
      std::string missing;
      for (const auto& u : upstream_) {
        if (u.matched() < u.writers) {
          missing += std::string(missing.empty() ? "" : ", ") + u.topic + " (" +
                     std::to_string(u.matched()) + " of " + std::to_string(u.writers) + ")";
        }
      }
      if (missing.empty()) return true;
      if (transport::ShutdownRequested()) return false;
      if (!warned && std::chrono::steady_clock::now() - t0 > std::chrono::seconds(5)) {
        spdlog::warn("not ready after 5 s: no writer matched yet for {}; participants seen: {}",
                     missing, Joined(node_->Peers()));
        warned = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  static std::string Joined(const std::vector<std::string>& names) {
    std::string s;
    for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
    return s.empty() ? "none" : s;
  }
  void Bad(const msg::Header& h, const std::string& why) {
    health_->AddBad();
    spdlog::warn("dropped malformed sample from {} (frame {}): {}", h.source(), h.frame_seq(), why);
  }
  // Lockstep keeps every input within the player's window of the next frame to step (the window
  // is below the joiner's capacity): a frame_seq far beyond it is not from this run's stream, and
  // held in the joiner it would evict the frames the region waits for (a stall).
  std::string OutOfWindow(std::uint64_t seq) const {
    const auto next = joiner_.next();
    if (args_.realtime || !next || seq < *next + joiner_.capacity()) return "";
    return "frame_seq " + std::to_string(seq) + " is far ahead of the next frame " +
           std::to_string(*next);
  }
  void Wake() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++wakeups_;
    }
    cv_.notify_one();
  }
  void WaitForWork() {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::milliseconds(50), [&] { return wakeups_ != seen_; });
    seen_ = wakeups_;
  }
  void PollControl() {
    msg::Control c;
    while (control_->Take(&c, std::chrono::milliseconds(0))) {
      if (c.command() == msg::END_OF_STREAM) end_frame_ = c.last_frame();
    }
  }
  // Done when every frame up to the announced last one was stepped, or (free-running, or the
  // stream ended early) when nothing arrived for a while.
  bool Finished(std::chrono::steady_clock::time_point idle_since) const {
    if (joiner_.next() && *joiner_.next() > *end_frame_) return true;
    return std::chrono::steady_clock::now() - idle_since > std::chrono::seconds(3);
  }
  // RUNNING while frames complete; WAITING before the first one and after a second without
  // one (an input missing or slow), so that a stalled pipeline shows where it waits.
  void ReportActivity(std::optional<std::chrono::steady_clock::time_point> last_step) {
    const bool stepping =
        last_step && std::chrono::steady_clock::now() - *last_step < std::chrono::seconds(1);
    if (stepping == stepping_) return;
    stepping_ = stepping;
    health_->SetState(stepping ? msg::RUNNING : msg::WAITING);
  }
  void ReportDrops() {
    const auto& c = joiner_.counters();
    if (c.dropped > reported_drops_) {
      health_->AddDropped(c.dropped - reported_drops_);
      reported_drops_ = c.dropped;
    }
  }

  transport::Node* node_;
  transport::CommonArgs args_;
  transport::HealthReporter* health_;
  transport::Reader<msg::Control>* control_;
  transport::FrameJoiner<Set> joiner_;
  std::vector<std::function<bool()>> pollers_;
  struct Upstream {
    const char* topic;
    int writers;
    std::function<int()> matched;
  };
  std::vector<Upstream> upstream_;
  std::optional<std::uint64_t> end_frame_;
  std::uint64_t reported_drops_ = 0;
  bool stepping_ = false;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t wakeups_ = 0, seen_ = 0;
};

}  // namespace cogmap::services
