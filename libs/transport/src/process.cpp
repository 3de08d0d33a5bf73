#include "cogmap/transport/process.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>

namespace cogmap::transport {
namespace {
std::atomic<bool> g_shutdown{false};
void OnSignal(int) { g_shutdown = true; }
}  // namespace

void InstallSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}
bool ShutdownRequested() { return g_shutdown; }
void RequestShutdown() { g_shutdown = true; }

void StepStats::Add(double ms) {
  std::lock_guard<std::mutex> lock(mutex_);
  constexpr std::size_t kWindow = 2000;
  if (ring_.size() < kWindow) {
    ring_.push_back(ms);
  } else {
    ring_[next_] = ms;
    next_ = (next_ + 1) % kWindow;
  }
  ++count_;
}

double StepStats::Percentile(double p) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (ring_.empty()) return 0.0;
  std::vector<double> v = ring_;
  const auto k = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * (v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

namespace {

// One table for both spellings, so a new state is named once.
struct HealthStateNames {
  msg::HealthState state;
  const char* idl;
  const char* lower;
};
constexpr HealthStateNames kHealthStateNames[] = {
    {msg::STARTING, "STARTING", "starting"},
    {msg::WAITING, "WAITING", "waiting"},
    {msg::RUNNING, "RUNNING", "running"},
    {msg::STOPPING, "STOPPING", "stopping"},
};

const HealthStateNames* FindHealthState(msg::HealthState state) {
  for (const auto& names : kHealthStateNames) {
    if (names.state == state) return &names;
  }
  return nullptr;  // a newer peer's state
}

}  // namespace

const char* HealthStateName(msg::HealthState state) {
  const HealthStateNames* names = FindHealthState(state);
  return names != nullptr ? names->lower : "unknown";
}

const char* IdlName(msg::HealthState state) {
  const HealthStateNames* names = FindHealthState(state);
  return names != nullptr ? names->idl : "UNKNOWN";
}

const char* IdlName(msg::ControlCommand command) {
  switch (command) {
    case msg::END_OF_STREAM:
      return "END_OF_STREAM";
  }
  return "UNKNOWN";
}

HealthReporter::HealthReporter(Node* node, std::string source)
    : writer_(node->CreateWriter<msg::Health>()), source_(std::move(source)) {
  thread_ = std::thread([this] { Loop(); });
}

HealthReporter::~HealthReporter() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void HealthReporter::SetState(msg::HealthState state) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = state;
  }
  PublishNow();
}

void HealthReporter::StepDone(std::uint64_t frame_seq, double ms) {
  ++processed_;
  last_frame_ = frame_seq;
  stats_.Add(ms);
  // Besides the 1 Hz heartbeat, report progress soon after steps so that the lockstep player
  // can name a region that died young.
  const auto now = std::chrono::steady_clock::now();
  const auto since = now - std::chrono::steady_clock::time_point(
                               std::chrono::steady_clock::duration(last_publish_.load()));
  if (processed_ == 1 || since > std::chrono::milliseconds(250)) PublishNow();
}

void HealthReporter::PublishNow() {
  std::lock_guard<std::mutex> publish_lock(publish_mutex_);
  last_publish_ = std::chrono::steady_clock::now().time_since_epoch().count();
  msg::Health h;
  h.header().source(source_);
  h.header().frame_seq(last_frame_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    h.state(state_);
  }
  h.frames_processed(processed_);
  h.last_frame(last_frame_);
  h.frames_dropped(dropped_);
  h.bad_messages(bad_);
  h.step_ms_p50(stats_.Percentile(0.5));
  h.step_ms_p99(stats_.Percentile(0.99));
  writer_.Write(h);
}

void HealthReporter::Loop() {
  auto next = std::chrono::steady_clock::now();
  while (!stop_) {
    next += std::chrono::seconds(1);
    while (!stop_ && std::chrono::steady_clock::now() < next) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!stop_) PublishNow();
  }
}

void AddCommonOptions(CLI::App& app, CommonArgs* a) {
  app.add_option("--config", a->config, "whole-system YAML config (this service reads its section)")
      ->check(CLI::ExistingFile);
  app.add_option("--domain", a->domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--name", a->name, "instance name used in headers and health");
  app.add_option("--state-dir", a->state_dir, "checkpoint folder (written on exit)");
  app.add_flag("--resume", a->resume, "resume from the checkpoint in --state-dir");
  app.add_flag("--check-config", a->check_config, "validate the configuration and exit");
  app.add_flag("--realtime", a->realtime, "free-running: drop frames instead of waiting");
}

double MillisecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // app.exit prints the help or the usage error; any error is a usage error.
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  return std::nullopt;
}

}  // namespace cogmap::transport
