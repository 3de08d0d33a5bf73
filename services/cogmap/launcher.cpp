#include "launcher.h"

#include <cogmap/services/spawn.h>
#include <cogmap/transport/process.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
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
  ProcessSpec spec;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
  int generation = 0;  ///< how often it was swapped
};

// argv[0] without a folder is resolved against the bin folder; one log per generation.
pid_t Spawn(const ProcessSpec& spec, const LaunchOptions& o, int generation = 0) {
  std::vector<std::string> argv = spec.argv;
  if (argv[0].find('/') == std::string::npos) argv[0] = o.bin_dir + "/" + argv[0];
  return services::Spawn(argv, o.log_dir + "/" + spec.name +
                                   (generation ? "." + std::to_string(generation) : "") + ".log");
}

bool Failed(int status) { return !WIFEXITED(status) || WEXITSTATUS(status) != 0; }

bool EndedOnBadInput(const Child& c) {
  return c.spec.ends_run && WIFEXITED(c.status) &&
         WEXITSTATUS(c.status) == transport::kExitEndedOnBadInput;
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

// Stops the child (SIGTERM: it finishes its step and checkpoints), then starts the replacement.
std::string Swap(std::vector<Child>& children, const SwapRequest& r, const LaunchOptions& o) {
  for (auto& c : children) {
    if (c.spec.name != r.name || c.exited) continue;
    kill(c.pid, SIGTERM);
    waitpid(c.pid, &c.status, 0);
    if (Failed(c.status))
      return r.name + " " + services::DescribeStatus(c.status) + " while stopping for a swap";
    SetArgs(&c.spec.argv, {"--resume"});
    SetArgs(&c.spec.argv, r.extra_args);
    c.generation++;
    c.pid = Spawn(c.spec, o, c.generation);
    c.exited = false;
    return "";
  }
  return "no running process named '" + r.name + "'";
}

}  // namespace

void WriteSwapRequest(const std::string& control_dir, const SwapRequest& r) {
  fs::create_directories(control_dir);
  const std::string tmp = control_dir + "/swap.tmp";
  {
    std::ofstream out(tmp);
    out << r.name << "\n";
    for (const auto& a : r.extra_args) out << a << "\n";
  }
  fs::rename(tmp, control_dir + "/swap");
}

std::string SelfDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? "." : exe.parent_path().string();
}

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
  for (const auto& spec : graph.processes) children.push_back({spec, Spawn(spec, o)});
  LaunchResult result;
  std::optional<std::chrono::steady_clock::time_point> ending;
  while (!AllExited(children)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (o.on_tick) o.on_tick();
    Reap(children);
    if (g_interrupted) {
      StopAll(children);
      return {130, "", "interrupted: all processes stopped"};
    }
    if (g_swap) {
      g_swap = 0;
      if (auto req = ReadSwapRequest(o.control_dir)) {
        const std::string err = Swap(children, *req, o);
        if (!err.empty())
          std::fprintf(stderr, "\ncogmap: swap failed: %s\n", err.c_str());
        else
          std::fprintf(stderr, "\ncogmap: swapped %s\n", req->name.c_str());
      }
    }
    for (const auto& c : children) {
      if (!c.exited || !Failed(c.status)) continue;
      if (EndedOnBadInput(c)) {  // checked on every tick: read its log once
        if (result.failed.empty()) {
          result = {1, c.spec.name, LastError(o.log_dir + "/" + c.spec.name + ".log"), true};
        }
        continue;
      }
      StopAll(children);
      return {1, c.spec.name,
              "process '" + c.spec.name + "' " + services::DescribeStatus(c.status) +
                  " (log: " + o.log_dir + "/" + c.spec.name + ".log); stopped all others"};
    }
    for (const auto& c : children)
      if (c.exited && c.spec.ends_run && !ending) ending = std::chrono::steady_clock::now();
    // (A process that ended the run on bad input leaves `result` failed; the rest finish.)
    if (ending && std::chrono::steady_clock::now() - *ending >
                      std::chrono::milliseconds(static_cast<long>(o.finish_timeout_s * 1000))) {
      std::string late;
      for (const auto& c : children)
        if (!c.exited) late += (late.empty() ? "" : ", ") + c.spec.name;
      StopAll(children);
      return {1, late, "processes did not finish after the end of stream: " + late};
    }
  }
  return result;
}

}  // namespace cogmap::cli
