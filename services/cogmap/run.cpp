#include "run.h"

#include <cogmap/config/shipped.h>
#include <cogmap/io/kitti.h>
#include <cogmap/services/progress.h>
#include <cogmap/services/shm_clean.h>
#include <cogmap/services/spawn.h>
#include <cogmap/transport/node.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "graph.h"
#include "launcher.h"
#include "run_files.h"

namespace fs = std::filesystem;

namespace cogmap::cli {
namespace {

using namespace std::chrono_literals;

// Watches FrameDone for the progress bar and keeps the last Health of every region.
class RunMonitor {
 public:
  RunMonitor(int domain, std::uint64_t total) : domain_(domain), bar_("cogmap run", total) {
    Join();
  }
  void Tick() {
    msg::FrameDone d;
    while (done_->Take(&d, 0ms)) {
      // After a recovery the frames since the checkpoint are done again: counted once.
      if (frames_done_ > 0 && d.header().frame_seq() <= last_done_) continue;
      ++frames_done_;
      last_done_ = d.header().frame_seq();
    }
    msg::Health h;
    while (health_->Take(&h, 0ms)) {
      health_by_source_[h.header().source()] = h;
      seen_[h.header().source()] = std::chrono::steady_clock::now();
    }
    bar_.Update(frames_done_);
  }
  // Seconds since the last Health of `source` (published every second by its own thread).
  // After a (re)start a process gets kStartupGrace more: the killed instance's last samples may
  // still be read after it, and a new process needs a while to join the domain (without the
  // grace recovery_test saw a restarted player "stalled"). One not heard from since its start
  // is silent from then on, after kJoinGrace: this reader may discover a restarted process
  // seconds after the others do (3-4 s measured under load), and a process stopped before that
  // (recovery_test's SIGSTOP, 4 s after a restart) was never named and the run timed out.
  double SilentFor(const std::string& source) const {
    const auto it = seen_.find(source);
    const auto from = it == seen_.end() ? restarted_ + kJoinGrace
                                        : std::max(it->second, restarted_ + kStartupGrace);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - from).count();
  }
  void ForgetSeen() {  // every process was started again
    seen_.clear();
    restarted_ = std::chrono::steady_clock::now();
    Join();
  }
  void Finish() { bar_.Finish(); }
  // A participant of its own, joined anew after every restart, as every process of the run is:
  // a long-lived one sometimes did not hear a restarted process for over 13 s while the others
  // did (recovery_test: vo named stalled while the run went on).
  void Join() {
    done_ = nullptr;
    health_ = nullptr;
    node_.reset();
    node_ = std::make_unique<transport::Node>(domain_, "cogmap-run");
    done_ = node_->CreateReader<msg::FrameDone>();
    health_ = node_->CreateReader<msg::Health>();
  }
  std::uint64_t frames_done() const { return frames_done_; }
  std::uint64_t last_done() const { return last_done_; }
  void WriteHealth(const std::string& path) const {
    if (!WriteJsonFile(path, HealthJson(health_by_source_))) {
      std::cerr << "cogmap run: cannot write " << path << "\n";
    }
  }

 private:
  int domain_;
  std::unique_ptr<transport::Node> node_;
  transport::Reader<msg::FrameDone>* done_ = nullptr;
  transport::Reader<msg::Health>* health_ = nullptr;
  services::ProgressBar bar_;
  std::uint64_t frames_done_ = 0, last_done_ = 0;
  std::map<std::string, msg::Health> health_by_source_;
  std::map<std::string, std::chrono::steady_clock::time_point> seen_;
  std::chrono::steady_clock::time_point restarted_ = std::chrono::steady_clock::now();
  static constexpr std::chrono::seconds kStartupGrace{5};
  static constexpr std::chrono::seconds kJoinGrace{10};
};

// The monitor counts FrameDone as it arrives; a short run can finish before its reader has
// discovered the map's writer, so the map's own output (one line per frame) is counted too.
std::uint64_t FramesDone(const RunMonitor& monitor, const std::string& out) {
  std::ifstream in(out + "/map_poses.txt");
  std::uint64_t lines = 0;
  for (std::string l; std::getline(in, l);) lines += l.empty() ? 0 : 1;
  return std::max(monitor.frames_done(), lines);
}

bool MissingExecutables(const Graph& g) {
  bool missing = false;
  for (const auto& p : g.processes) {
    if (!fs::exists(SelfDir() + "/" + p.argv[0])) {
      std::cerr << "cogmap run: " << p.argv[0] << " is not built (expected in " << SelfDir()
                << ")\n";
      missing = true;
    }
  }
  return missing;
}

int RunTool(std::vector<std::string> argv, const std::string& log = "") {
  argv[0] = SelfDir() + "/" + argv[0];
  return services::RunProgram(argv, log);
}

// Every service validates its own section first: all configuration errors before anything runs.
bool CheckConfigs(const Graph& g) {
  bool ok = true;
  for (const auto& p : g.processes) {
    std::vector<std::string> argv = p.argv;
    argv.push_back("--check-config");
    if (RunTool(argv) != 0) {
      std::cerr << "cogmap run: " << p.name << " rejected its configuration (see above)\n";
      ok = false;
    }
  }
  return ok;
}

// A fresh id for this run: its processes publish and subscribe only in its own DDS partition
// (transport::kRunEnv), so that two runs on one domain never take each other's samples.
std::string NewRunId() {
  std::random_device rd;
  std::ostringstream id;
  id << std::hex << std::setw(8) << std::setfill('0') << rd() << "-" << std::dec << getpid();
  return id.str();
}

// map.pb from the regions' checkpoints at their stop, or (recovery_frame) from the recovery
// checkpoints of that frame.
bool AssembleMap(const RunArgs& a, std::optional<std::uint64_t> recovery_frame = std::nullopt) {
  std::vector<std::string> argv{"cogmap-mapfile",
                                "--state-dir",
                                a.out + "/state",
                                "--out",
                                a.out + "/map.pb",
                                "--note",
                                "dataset " + a.dataset + ", odometry " + a.odometry};
  if (recovery_frame) {
    argv.back() += ", after frame " + std::to_string(*recovery_frame) + " (the run stopped early)";
    argv.insert(argv.end(), {"--recovery-frame", std::to_string(*recovery_frame)});
  }
  if (RunTool(argv) == 0) return true;
  std::cerr << "cogmap run: could not assemble " << a.out << "/map.pb\n";
  return false;
}

void WriteRunInfo(const RunArgs& a, const std::string& run_id, std::uint64_t frames, double secs) {
  const std::string path = a.out + "/run_info.json";
  eval::Json j = RunInfoJson(a, frames, secs);
  j["run_id"] = run_id;  // COGMAP_RUN=<run_id> cogmap echo ... watches this run only
  if (!WriteJsonFile(path, j)) {
    std::cerr << "cogmap run: cannot write " << path << "\n";
  }
}

// What a run leaves in --out. An earlier run's are removed first, so that a run that fails
// leaves nothing of another beside its own files; nothing else in the folder is touched.
constexpr const char* kRunOutputs[] = {"trace.csv",    "codes.csv", "loops.csv",   "map_poses.txt",
                                       "vo_poses.txt", "map.pb",    "health.json", "run_info.json",
                                       "metrics.json", "report",    "state",       "logs",
                                       "control"};
// Free space a run needs before it starts: the regions' checkpoints (two recovery ones and the
// last, dg's 30 MB each with the default config) and map.pb.
constexpr std::uintmax_t kMinFreeBytes = 256ull << 20;

// Empties --out of an earlier run's files and checks that it can be written; "" or the error.
std::string PrepareOut(const std::string& out) {
  try {
    fs::create_directories(out);
    for (const char* name : kRunOutputs) fs::remove_all(fs::path(out) / name);
    fs::create_directories(out + "/logs");
    fs::create_directories(out + "/state");
    const fs::space_info space = fs::space(out);
    if (space.available < kMinFreeBytes) {
      return out + " has " + std::to_string(space.available >> 20) + " MB free, a run needs " +
             std::to_string(kMinFreeBytes >> 20) + " MB (checkpoints and map.pb)";
    }
  } catch (const fs::filesystem_error& e) {
    return "cannot write to " + out + ": " + e.code().message();
  }
  return "";
}

// A run to continue: its checkpoints are there and nothing is removed.
std::string CheckResumeOut(const std::string& out) {
  if (!fs::is_directory(out + "/state/recovery")) {
    return out + "/state/recovery not found: no checkpoint to continue from";
  }
  std::error_code ec;
  fs::create_directories(out + "/logs", ec);
  return ec ? "cannot write to " + out + ": " + ec.message() : "";
}

// The run's own options, for `cogmap run --resume OUT` (one per line).
void WriteRunArgs(const RunArgs& a) {
  std::ofstream f(a.out + "/state/" + kRunArgsFile);
  for (const auto& arg : a.command_line) f << arg << "\n";
  if (!f) std::cerr << "cogmap run: cannot write " << a.out << "/state/" << kRunArgsFile << "\n";
}

void ReportDeadShm(const char* when) {
  const services::ShmCleanResult r = services::RemoveDeadShm();
  if (r.files == 0) return;
  std::cerr << "cogmap run: removed " << r.files << " shared-memory files of dead DDS processes ("
            << std::fixed << std::setprecision(1) << r.bytes / 1048576.0 << " MB) " << when << "\n";
}

}  // namespace

int Run(const RunArgs& a) {
  std::size_t total = 0;
  try {
    io::KittiDataset ds(a.dataset);
    if (a.odometry == "oracle" && !ds.has_poses()) {
      std::cerr << "cogmap run: --odometry oracle needs " << a.dataset << "/poses.txt\n";
      return 2;
    }
    total = ds.size() > static_cast<std::size_t>(a.start) ? ds.size() - a.start : 0;
    if (a.frames >= 0) total = std::min<std::size_t>(total, a.frames);
  } catch (const std::exception& e) {
    std::cerr << "cogmap run: " << e.what() << "\n";
    return 2;
  }
  const std::string config = a.config.empty() ? config::ShippedSystemConfig() : a.config;
  if (config.empty() || !fs::exists(config)) {
    std::cerr << "cogmap run: config file not found: "
              << (config.empty() ? "config/default.yaml" : config) << "\n";
    return 2;
  }
  Graph graph;
  try {
    graph = BuildGraph(a, config);
  } catch (const std::exception& e) {
    std::cerr << "cogmap run: invalid configuration:\n" << e.what() << "\n";
    return 2;
  }
  if (MissingExecutables(graph) || !CheckConfigs(graph)) return 2;
  if (const std::string err = a.resume ? CheckResumeOut(a.out) : PrepareOut(a.out); !err.empty()) {
    std::cerr << "cogmap run: " << (a.resume ? "--resume: " : "--out: ") << err << "\n";
    return 2;
  }
  if (!a.resume) WriteRunArgs(a);

  // Before the monitor's participant and every process (they inherit it): this run's partition.
  // A run id given in $COGMAP_RUN is kept (an observer with the same one watches this run).
  const char* given = std::getenv(transport::kRunEnv);
  const std::string run_id = given && *given ? given : NewRunId();
  setenv(transport::kRunEnv, run_id.c_str(), 1);
  const auto t0 = std::chrono::steady_clock::now();
  RunMonitor monitor(a.domain, total);
  LaunchOptions o;
  o.bin_dir = SelfDir();
  o.log_dir = a.out + "/logs";
  o.on_tick = [&] { monitor.Tick(); };
  o.control_dir = a.out + "/control";
  o.state_dir = a.out + "/state";
  o.max_deaths = graph.max_deaths;
  o.last_frame_done = [&] { return monitor.last_done(); };
  o.silent_for = [&](const std::string& name) { return monitor.SilentFor(name); };
  o.on_restart = [&] { monitor.ForgetSeen(); };
  o.stall_timeout_s = graph.stall_timeout_s;
  o.resume = a.resume;
  // Shared memory of DDS processes that died before (this run's own too, e.g. a region killed
  // with -9): never in use, it fills /dev/shm until DDS fails (SIGBUS in a small one).
  ReportDeadShm("before the run");
  const LaunchResult r = Launch(graph, o);
  ReportDeadShm("after the run");
  monitor.Tick();
  monitor.Finish();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  monitor.WriteHealth(a.out + "/health.json");
  const std::uint64_t frames = FramesDone(monitor, a.out);
  WriteRunInfo(a, run_id, frames, secs);
  if (r.exit_code != 0 && !r.outputs_written) {
    std::cerr << "cogmap run: " << r.message << "\n";
    // The map built so far is kept: every region's state at the newest frame all have.
    if (r.map_frame && AssembleMap(a, r.map_frame)) {
      std::cerr << "cogmap run: " << a.out << "/map.pb holds the map after frame " << *r.map_frame
                << " (the newest checkpoint of every region)\n";
    } else if (!r.map_frame) {
      std::cerr << "cogmap run: no map.pb: the run stopped before the first checkpoint of every "
                   "region\n";
    }
    return r.exit_code;
  }
  if (r.exit_code != 0) {
    // Bad input at some frame: the map and the files of every frame before it are kept.
    std::cerr << "cogmap run: " << r.failed << " stopped: " << r.message << "\n";
    return AssembleMap(a) ? r.exit_code : 1;
  }
  std::cerr << "cogmap run: " << frames << " frames in " << std::fixed << std::setprecision(1)
            << secs << " s (" << frames / secs << " frames/s), outputs in " << a.out << "\n";
  if (!AssembleMap(a)) return 1;
  const std::string gt = a.dataset + "/poses.txt";
  if (!a.no_report && fs::exists(gt)) {
    if (RunTool({"cogmap-report", "--run", a.out, "--gt", gt}, a.out + "/logs/report.log") != 0) {
      std::cerr << "cogmap run: report failed (see " << a.out << "/logs/report.log)\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace cogmap::cli
