#pragma once
// Process plumbing shared by every service: signals, step timing, the Health heartbeat,
// common command-line options.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cogmap/transport/node.h"

namespace CLI {
class App;
}

namespace cogmap::transport {

// SIGINT/SIGTERM set a flag that the main loops poll: a clean shutdown, never a kill mid-step.
void InstallSignalHandlers();
bool ShutdownRequested();
void RequestShutdown();

// Rolling step-time statistics (last 2000 steps).
class StepStats {
 public:
  void Add(double ms);
  double Percentile(double p) const;
  std::uint64_t count() const { return count_; }

 private:
  mutable std::mutex mutex_;
  std::vector<double> ring_;
  std::size_t next_ = 0;
  std::uint64_t count_ = 0;
};

// Lower-case state names, as health.json, the viewer and the logs show them.
const char* HealthStateName(msg::HealthState state);
// The IDL enumerator names, as `cogmap echo` prints them (an outside tool sees these).
const char* IdlName(msg::HealthState state);
const char* IdlName(msg::ControlCommand command);
// Past start-up: its readers exist, so frames sent now are not lost.
inline bool IsReady(msg::HealthState state) {
  return state == msg::WAITING || state == msg::RUNNING;
}

// Publishes Health once per second from its own thread.
class HealthReporter {
 public:
  HealthReporter(Node* node, std::string source);
  ~HealthReporter();
  void SetState(msg::HealthState state);
  void StepDone(std::uint64_t frame_seq, double ms);
  void AddDropped(std::uint64_t n) { dropped_ += n; }
  void AddBad(std::uint64_t n = 1) { bad_ += n; }
  std::uint64_t bad() const { return bad_; }
  const StepStats& stats() const { return stats_; }
  void PublishNow();

 private:
  void Loop();
  Writer<msg::Health> writer_;
  std::string source_;
  std::mutex mutex_;
  msg::HealthState state_ = msg::STARTING;
  std::atomic<std::uint64_t> processed_{0}, last_frame_{0}, dropped_{0}, bad_{0};
  StepStats stats_;
  std::atomic<bool> stop_{false};
  std::mutex publish_mutex_;
  std::atomic<std::chrono::steady_clock::rep> last_publish_{0};  ///< read by StepDone unlocked
  std::thread thread_;
};

// Exit code of the process that ends a run (the player) when its input went bad at some frame:
// it has announced the end of the stream before that frame, so the regions finish and write
// their outputs for what came before, and the launcher then fails the run naming the reason.
inline constexpr int kExitEndedOnBadInput = 3;
// Exit code of a region stopped by SIGINT/SIGTERM before the end of the stream (it wrote its
// checkpoint): the launcher tells a stop on request (a swap) from a region that finished.
inline constexpr int kExitStopped = 4;

struct CommonArgs {
  std::string config;         ///< whole-system YAML; the service reads its own section
  int domain = 0;             ///< DDS domain id
  std::string name;           ///< instance name (Header.source, Health)
  std::string state_dir;      ///< where checkpoints are written on exit / read with --resume
  bool resume = false;        ///< continue from the checkpoint in state_dir
  bool check_config = false;  ///< validate the config and exit
  bool realtime = false;      ///< free-running: skip frames instead of waiting
};
void AddCommonOptions(CLI::App& app, CommonArgs* args);

// Exit codes of every cogmap process: 0 ok, 1 runtime error (after the configuration was
// accepted), 2 bad usage or configuration (including --check-config rejecting it).
enum ExitCode : int { kExitOk = 0, kExitRuntime = 1, kExitUsage = 2 };
// Parses the command line. nullopt: go on; otherwise the exit code (--help: 0, usage: 2).
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv);

double MillisecondsSince(std::chrono::steady_clock::time_point t0);

}  // namespace cogmap::transport
