#include "launcher.h"

#include <cogmap/core/installed_file.h>
#include <cogmap/services/checkpoint.h>
#include <cogmap/services/shm_clean.h>
#include <cogmap/services/spawn.h>
#include <cogmap/transport/process.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>

namespace fs = std::filesystem;

namespace cogmap::cli {
namespace {

volatile sig_atomic_t g_interrupted = 0;
volatile sig_atomic_t g_swap = 0;
void OnSignal(int) { g_interrupted = 1; }
void OnSwap(int) { g_swap = 1; }

struct Child {
  ProcessSpec spec;  ///< as it runs now (a swap adds --resume and its own options)
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
  int generation = 0;  ///< how often it was started again (swap, recovery): one log each
  int deaths = 0;
  std::vector<std::string> base_argv;   ///< as the graph built it
  std::vector<std::string> swap_extra;  ///< options of the last swap (kept by a recovery)
  std::string stalled;                  ///< why the launcher killed it, if it did
};

std::string LogPath(const Child& c, const LaunchOptions& o) {
  return o.log_dir + "/" + c.spec.name + (c.generation ? "." + std::to_string(c.generation) : "") +
         ".log";
}

// argv[0] without a folder is resolved against the bin folder; one log per generation. The
// child dies with the launcher. One that cannot be started is tried again for start_retry_s,
// then std::runtime_error.
void Start(Child* c, const LaunchOptions& o) {
  std::vector<std::string> argv = c->spec.argv;
  if (argv[0].find('/') == std::string::npos) argv[0] = o.bin_dir + "/" + argv[0];
  const auto give_up = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<long>(o.start_retry_s * 1000));
  while (true) {
    try {
      c->pid = services::Spawn(argv, LogPath(*c, o), true);
      break;
    } catch (const std::runtime_error&) {
      if (std::chrono::steady_clock::now() >= give_up) throw;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  c->exited = false;
  c->status = 0;
  c->stalled.clear();
}

int Code(const Child& c) { return WIFEXITED(c.status) ? WEXITSTATUS(c.status) : -1; }

bool Failed(int status) { return !WIFEXITED(status) || WEXITSTATUS(status) != 0; }

bool EndedOnBadInput(const Child& c) {
  return c.spec.ends_run && Code(c) == transport::kExitEndedOnBadInput;
}

// Deaths a restart may cure: a signal (crash, kill -9), a runtime error, a stop from outside
// (SIGTERM: regions exit kExitStopped, the player 130). Usage and configuration errors (2) and
// lockstep timeouts would only repeat.
bool Recoverable(const Child& c) {
  const int code = Code(c);
  return WIFSIGNALED(c.status) || code == transport::kExitRuntime ||
         code == transport::kExitStopped || code == 128 + SIGTERM;
}

// The first error a process logged (spdlog's "[error] ..."), for the console.
std::string LastError(const std::string& log) {
  std::ifstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    const auto at = line.find("[error] ");
    if (at != std::string::npos) return line.substr(at + 8);
  }
  return "see " + log;
}

void Reap(std::vector<Child>& children) {
  for (auto& c : children) {
    if (c.exited) continue;
    if (waitpid(c.pid, &c.status, WNOHANG) == c.pid) c.exited = true;
  }
}

bool AllExited(const std::vector<Child>& children) {
  for (const auto& c : children)
    if (!c.exited) return false;
  return true;
}

void StopAll(std::vector<Child>& children) {
  for (auto& c : children)
    if (!c.exited) kill(c.pid, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!AllExited(children) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    Reap(children);
  }
  for (auto& c : children) {
    if (!c.exited) {
      kill(c.pid, SIGKILL);
      waitpid(c.pid, &c.status, 0);
      c.exited = true;
    }
  }
}

std::optional<SwapRequest> ReadSwapRequest(const std::string& dir) {
  const std::string path = dir + "/swap";
  std::ifstream in(path);
  if (!in) return std::nullopt;
  SwapRequest r;
  std::getline(in, r.name);
  std::string arg;
  while (std::getline(in, arg))
    if (!arg.empty()) r.extra_args.push_back(arg);
  in.close();
  fs::remove(path);
  return r;
}

// Adds options to a command line; an option already there gets the new value instead (a
// second occurrence of a single-valued option is an error for the services' parsers).
void SetArgs(std::vector<std::string>* argv, const std::vector<std::string>& extra) {
  for (std::size_t i = 0; i < extra.size(); ++i) {
    const bool has_value = i + 1 < extra.size() && extra[i + 1].rfind("--", 0) != 0;
    auto it = std::find(argv->begin(), argv->end(), extra[i]);
    if (it == argv->end()) {
      argv->push_back(extra[i]);
      if (has_value) argv->push_back(extra[i + 1]);
    } else if (has_value && it + 1 != argv->end()) {
      *(it + 1) = extra[i + 1];
    }
    if (has_value) ++i;
  }
}

// The newest frame every stateful process has a recovery checkpoint of.
std::optional<std::uint64_t> CommonRecoveryFrame(const std::vector<Child>& children,
                                                 const std::string& state_dir) {
  std::optional<std::set<std::uint64_t>> common;
  for (const auto& c : children) {
    if (c.spec.state_part.empty()) continue;
    const auto frames = services::RecoveryFrames(state_dir, c.spec.state_part);
    std::set<std::uint64_t> mine(frames.begin(), frames.end());
    if (common) {
      std::set<std::uint64_t> both;
      std::set_intersection(common->begin(), common->end(), mine.begin(), mine.end(),
                            std::inserter(both, both.begin()));
      common = both;
    } else {
      common = mine;
    }
  }
  if (!common || common->empty()) return std::nullopt;
  return *common->rbegin();
}

// Every process again from the checkpoint after `frame` (none: from the start): the regions'
// inputs after it come again only if every region goes back to it, so all do. The others are
// killed, not stopped: a stop would write checkpoints and outputs of frames that come again.
// The command line of a process (re)started from the checkpoint after `frame` (none: from the
// start).
void SetResumeArgs(Child* c, std::optional<std::uint64_t> frame) {
  c->spec.argv = c->base_argv;
  std::vector<std::string> extra;  // a swapped-in implementation stays; its state is its own
  for (const auto& a : c->swap_extra)
    if (a != "--position-only") extra.push_back(a);
  SetArgs(&c->spec.argv, extra);
  if (frame) {
    SetArgs(&c->spec.argv,
            {c->spec.ends_run ? "--resume-after" : "--resume-frame", std::to_string(*frame)});
  }
}

// Recovery checkpoints after the frame every process goes back to (all of them when it goes
// back to the start) belong to the run it leaves: the outputs they point into are rewritten from
// that frame on, so a later restart from one of them would find its files shorter (bvc.csv
// "holds 0 bytes, its checkpoint 170" after a restart from the start, then one from frame 9).
// The new processes write them again, the same.
void DropNewerCheckpoints(const std::vector<Child>& children, std::optional<std::uint64_t> frame,
                          const std::string& state_dir) {
  for (const auto& c : children) {
    if (c.spec.state_part.empty()) continue;
    for (const std::uint64_t f : services::RecoveryFrames(state_dir, c.spec.state_part)) {
      std::error_code ec;
      if (!frame || f > *frame)
        fs::remove(services::RecoveryPath(state_dir, c.spec.state_part, f), ec);
    }
  }
}

void RestartAll(std::vector<Child>& children, std::optional<std::uint64_t> frame,
                const LaunchOptions& o) {
  for (auto& c : children) {
    if (!c.exited) {
      kill(c.pid, SIGKILL);
      waitpid(c.pid, &c.status, 0);
      c.exited = true;
    }
  }
  if (!o.state_dir.empty()) DropNewerCheckpoints(children, frame, o.state_dir);
  // The killed processes' DDS shared memory (held by no one now), before their successors start.
  services::RemoveDeadShm();
  for (auto& c : children) {
    SetResumeArgs(&c, frame);
    c.generation++;
    Start(&c, o);
  }
}

// Stops the child (SIGTERM: it finishes its step and checkpoints), then starts the replacement.
// The player holds no state: it is replaced by a restart of all from the newest recovery
// checkpoint (the frames in flight come again).
std::string Swap(std::vector<Child>& children, const SwapRequest& r, const LaunchOptions& o) {
  for (auto& c : children) {
    if (c.spec.name != r.name || c.exited) continue;
    if (c.spec.ends_run) {
      RestartAll(children, CommonRecoveryFrame(children, o.state_dir), o);
      return "";
    }
    kill(c.pid, SIGTERM);
    waitpid(c.pid, &c.status, 0);
    c.exited = true;
    if (Code(c) != 0 && Code(c) != transport::kExitStopped) {
      return r.name + " " + services::DescribeStatus(c.status) + " while stopping for a swap";
    }
    c.swap_extra = r.extra_args;
    SetArgs(&c.spec.argv, {"--resume"});
    SetArgs(&c.spec.argv, r.extra_args);
    c.generation++;
    Start(&c, o);
    return "";
  }
  return "no running process named '" + r.name + "'";
}

void WriteControlFile(const std::string& dir, const std::string& name, const std::string& text) {
  fs::create_directories(dir);
  const std::string tmp = dir + "/" + name + ".tmp";
  std::ofstream(tmp) << text;
  fs::rename(tmp, dir + "/" + name);
}

}  // namespace

void WriteSwapRequest(const std::string& control_dir, const SwapRequest& r) {
  std::string text = r.name + "\n";
  for (const auto& a : r.extra_args) text += a + "\n";
  fs::remove(control_dir + "/swap.result");
  WriteControlFile(control_dir, "swap", text);
}

std::optional<std::string> TakeSwapResult(const std::string& control_dir) {
  const std::string path = control_dir + "/swap.result";
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::string text((std::istreambuf_iterator<char>(in)), {});
  fs::remove(path);
  return text;
}

std::string SelfDir() {
  const auto dir = ExecutableDir();
  return dir ? dir->string() : ".";
}

namespace {

// A recovery under way: reported once the run is past the frame it had reached.
struct Recovery {
  std::chrono::steady_clock::time_point t0;
  std::uint64_t reached = 0;  ///< last frame done when the process died
  std::optional<std::uint64_t> from;
};

// A run that ends early (its processes stopped): the map it built is that of the newest frame
// every region has a recovery checkpoint of.
LaunchResult Ended(const std::vector<Child>& children, const LaunchOptions& o, int code,
                   const std::string& failed, const std::string& message) {
  return {code, failed, message, false, CommonRecoveryFrame(children, o.state_dir)};
}

// A process died: restarts all from the newest common checkpoint, or ends the run (a death
// that would only repeat, or the max_deaths-th of one process). Returns the failed result or
// nullopt when restarted.
std::optional<LaunchResult> OnDeath(std::vector<Child>& children, Child& dead,
                                    const LaunchOptions& o, std::optional<Recovery>* recovery) {
  const std::string error = LastError(LogPath(dead, o));
  const std::string status = !dead.stalled.empty() ? dead.stalled
                             : Code(dead) == transport::kExitStopped
                                 ? "was stopped by a signal from outside before the end"
                                 : services::DescribeStatus(dead.status);
  const std::string what =
      "process '" + dead.spec.name + "' " + status + " (" +
      (error.rfind("see ", 0) == 0 ? error : error + "; log: " + LogPath(dead, o)) + ")";
  ++dead.deaths;
  if (!Recoverable(dead) || o.state_dir.empty() || dead.deaths >= o.max_deaths) {
    StopAll(children);
    const std::string times =
        dead.deaths > 1 ? "; it died " + std::to_string(dead.deaths) + " times" : "";
    return Ended(children, o, 1, dead.spec.name, what + times + "; stopped all others");
  }
  const auto from = CommonRecoveryFrame(children, o.state_dir);
  // The frame reached: at least the checkpoint's (progress may lag: FrameDone of a restarted
  // map is read once this launcher has discovered it) and that of a recovery not reported yet.
  std::uint64_t reached = std::max(o.last_frame_done ? o.last_frame_done() : 0, from.value_or(0));
  if (*recovery) reached = std::max(reached, (*recovery)->reached);
  std::fprintf(
      stderr, "\ncogmap: %s; restarting every process from %s (death %d of %d)\n", what.c_str(),
      from ? ("the checkpoint after frame " + std::to_string(*from)).c_str() : "the first frame",
      dead.deaths, o.max_deaths);
  *recovery = Recovery{std::chrono::steady_clock::now(), reached, from};
  RestartAll(children, from, o);
  if (o.on_restart) o.on_restart();
  return std::nullopt;
}

// A live process whose Health stopped (SIGSTOP, a hang) is killed, named, and handled as dead.
void KillStalled(std::vector<Child>& children, const LaunchOptions& o) {
  if (!o.silent_for) return;
  for (auto& c : children) {
    const double silent = c.exited ? 0 : o.silent_for(c.spec.name);
    if (silent <= o.stall_timeout_s) continue;
    kill(c.pid, SIGKILL);
    waitpid(c.pid, &c.status, 0);
    c.exited = true;
    c.stalled = "stalled: no Health for " + std::to_string(static_cast<int>(silent)) + " s, killed";
  }
}

void ReportRecovery(const LaunchOptions& o, std::optional<Recovery>* recovery) {
  if (!*recovery || !o.last_frame_done || o.last_frame_done() <= (*recovery)->reached) return;
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - (*recovery)->t0).count();
  const std::uint64_t from = (*recovery)->from ? *(*recovery)->from + 1 : 0;
  std::fprintf(stderr,
               "\ncogmap: recovered: past frame %llu again %.1f s after the restart (%llu frames "
               "stepped again)\n",
               static_cast<unsigned long long>((*recovery)->reached), secs,
               static_cast<unsigned long long>((*recovery)->reached + 1 - from));
  recovery->reset();
}

void HandleSwap(std::vector<Child>& children, const LaunchOptions& o) {
  const auto req = ReadSwapRequest(o.control_dir);
  if (!req) return;
  const std::string err = Swap(children, *req, o);
  if (!err.empty()) {
    std::fprintf(stderr, "\ncogmap: swap failed: %s\n", err.c_str());
  } else {
    std::fprintf(stderr, "\ncogmap: swapped %s\n", req->name.c_str());
  }
  WriteControlFile(o.control_dir, "swap.result", err);
}

}  // namespace

namespace {
LaunchResult Supervise(std::vector<Child>& children, const LaunchOptions& o);
}  // namespace

LaunchResult Launch(const Graph& graph, const LaunchOptions& o) {
  fs::create_directories(o.log_dir);
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  struct sigaction su {};
  su.sa_handler = OnSwap;
  sigaction(SIGUSR1, &su, nullptr);
  if (!o.control_dir.empty()) {
    fs::create_directories(o.control_dir);
    std::ofstream(o.control_dir + "/launcher.pid") << getpid() << "\n";
  }
  std::vector<Child> children;
  for (const auto& spec : graph.processes) {
    Child c;
    c.spec = spec;
    c.base_argv = spec.argv;
    c.exited = true;  // not started yet
    children.push_back(std::move(c));
  }
  if (o.resume) {
    const auto frame = CommonRecoveryFrame(children, o.state_dir);
    if (!frame) {
      return {2, "",
              "nothing to resume: " + o.state_dir +
                  "/recovery holds no checkpoint of one "
                  "frame for every region",
              false, std::nullopt};
    }
    std::fprintf(stderr, "cogmap: resuming every process from the checkpoint after frame %llu\n",
                 static_cast<unsigned long long>(*frame));
    DropNewerCheckpoints(children, frame, o.state_dir);
    for (auto& c : children) {
      SetResumeArgs(&c, frame);
      while (fs::exists(LogPath(c, o))) c.generation++;  // the earlier launcher's logs stay
    }
  }
  try {
    for (auto& c : children) Start(&c, o);
    return Supervise(children, o);
  } catch (const std::runtime_error& e) {
    // (A process that cannot be started, at first or in a restart: the others are stopped, not
    // left running without a launcher.)
    StopAll(children);
    return Ended(children, o, 1, "", std::string(e.what()) + "; stopped all others");
  }
}

namespace {

LaunchResult Supervise(std::vector<Child>& children, const LaunchOptions& o) {
  LaunchResult result;
  bool ended = false;  // the run-ending process exited at `ending`
  std::chrono::steady_clock::time_point ending;
  std::optional<Recovery> recovery;
  while (!AllExited(children)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (o.on_tick) o.on_tick();
    ReportRecovery(o, &recovery);
    Reap(children);
    KillStalled(children, o);
    if (g_interrupted) {
      StopAll(children);
      return Ended(children, o, 130, "", "interrupted: all processes stopped");
    }
    if (g_swap) {
      g_swap = 0;
      HandleSwap(children, o);
    }
    for (auto& c : children) {
      if (!c.exited || !Failed(c.status)) continue;
      if (EndedOnBadInput(c)) {  // checked on every tick: read its log once
        if (result.failed.empty())
          result = {1, c.spec.name, LastError(LogPath(c, o)), true, std::nullopt};
        continue;
      }
      if (auto failed = OnDeath(children, c, o, &recovery)) return *failed;
      ended = false;
      break;  // every process is new
    }
    for (const auto& c : children)
      if (c.exited && c.spec.ends_run && !ended) {
        ended = true;
        ending = std::chrono::steady_clock::now();
      }
    // (A process that ended the run on bad input leaves `result` failed; the rest finish.)
    if (ended && std::chrono::steady_clock::now() - ending >
                     std::chrono::milliseconds(static_cast<long>(o.finish_timeout_s * 1000))) {
      std::string late;
      for (const auto& c : children)
        if (!c.exited) late += (late.empty() ? "" : ", ") + c.spec.name;
      StopAll(children);
      return Ended(children, o, 1, late,
                   "processes did not finish after the end of stream: " + late);
    }
  }
  return result;
}

}  // namespace
}  // namespace cogmap::cli
