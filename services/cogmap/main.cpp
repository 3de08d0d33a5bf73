// cogmap: the umbrella command. `cogmap run|topics|echo|swap` are built in; any other
// subcommand X runs the program cogmap-X next to this one (synth, eval, report, ...).
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>
#include <thread>

#include "echo.h"
#include "launcher.h"
#include "run.h"

namespace fs = std::filesystem;
using namespace cogmap::cli;

namespace {

int Passthrough(const std::string& sub, int argc, char** argv) {
  const std::string exe = SelfDir() + "/cogmap-" + sub;
  if (!fs::exists(exe)) {
    std::cerr << "cogmap: unknown command '" << sub << "' (see cogmap --help)\n";
    return 2;
  }
  std::vector<char*> args{const_cast<char*>(exe.c_str())};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  execv(exe.c_str(), args.data());
  std::cerr << "cogmap: cannot execute " << exe << "\n";
  return 127;
}

int SwapCommand(const std::string& run, const std::string& region, const std::string& impl) {
  const std::string control = run + "/control";
  std::ifstream pid_file(control + "/launcher.pid");
  long pid = 0;
  if (!(pid_file >> pid) || kill(static_cast<pid_t>(pid), 0) != 0) {
    std::cerr << "cogmap swap: no running `cogmap run` for " << run << "\n";
    return 2;
  }
  SwapRequest req{region, {}};
  if (!impl.empty()) req.extra_args = {"--impl", impl, "--position-only"};
  WriteSwapRequest(control, req);
  kill(static_cast<pid_t>(pid), SIGUSR1);
  std::cerr << "cogmap swap: asked the launcher (pid " << pid << ") to replace " << region << "\n";
  // The launcher answers once the old instance has stopped and the new one is started.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto err = TakeSwapResult(control)) {
      if (err->empty()) return 0;
      std::cerr << "cogmap swap: failed: " << *err << "\n";
      return 1;
    }
    if (kill(static_cast<pid_t>(pid), 0) != 0) {
      std::cerr << "cogmap swap: the launcher exited before it answered\n";
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::cerr << "cogmap swap: no answer from the launcher after 120 s\n";
  return 1;
}

// The options of `cogmap run` (also read back from a run's folder by --resume).
void AddRunOptions(CLI::App* cmd, RunArgs* run) {
  cmd->add_option("--dataset", run->dataset, "KITTI odometry folder (required)");
  cmd->add_option("--out", run->out, "output folder (required)");
  cmd->add_option("--frames", run->frames, "number of frames (default: all)");
  cmd->add_option("--start", run->start, "first frame");
  cmd->add_option("--config", run->config, "system YAML (default config/default.yaml)");
  cmd->add_flag("--realtime", run->realtime, "free-running at the dataset's rate");
  cmd->add_option("--rate", run->rate, "free-running speed factor");
  cmd->add_option("--odometry", run->odometry, "vo or oracle (from poses.txt)")
      ->check(CLI::IsMember({"vo", "oracle"}));
  cmd->add_option("--oracle-v-noise", run->oracle_v_noise, "oracle speed noise, m/s");
  cmd->add_option("--oracle-omega-noise", run->oracle_omega_noise, "oracle yaw-rate noise");
  cmd->add_option("--load-map", run->load_map, "continue from a saved map.pb");
  cmd->add_flag("--localise", run->localise, "with --load-map: localise only, learn nothing");
  cmd->add_option("--dg-impl", run->dg_impl, "learned or flyhash")
      ->check(CLI::IsMember({"learned", "flyhash"}));
  cmd->add_option("--domain", run->domain, "DDS domain id")->check(CLI::Range(0, 232));
  cmd->add_option("--timeout", run->timeout_s, "lockstep timeout per frame, s");
  cmd->add_option("--window", run->window,
                  "lockstep frames in flight (default 3; outputs do not depend on it)")
      ->check(CLI::Range(1, 8));
  cmd->add_flag("--no-report", run->no_report, "skip metrics.json and report/");
}

// `cogmap run --resume OUT`: the options OUT's run was started with (OUT/state/run_args.txt);
// nullopt after printing why not.
std::optional<RunArgs> ResumedRun(const std::string& out) {
  const std::string path = out + "/state/" + kRunArgsFile;
  std::ifstream in(path);
  if (!in) {
    std::cerr << "cogmap run: --resume: " << path << " not found (no run to continue there)\n";
    return std::nullopt;
  }
  std::vector<std::string> args;
  for (std::string line; std::getline(in, line);) args.push_back(line);
  std::reverse(args.begin(), args.end());  // (CLI11 takes a vector last argument first)
  RunArgs run;
  CLI::App app{"cogmap run"};
  AddRunOptions(&app, &run);
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    std::cerr << "cogmap run: --resume: " << path << ": " << e.what() << "\n";
    return std::nullopt;
  }
  run.out = out;
  run.resume = true;
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  static const std::set<std::string> builtin{"run", "topics", "echo", "swap", "-h", "--help"};
  if (argc >= 2 && argv[1][0] != '-' && !builtin.count(argv[1])) {
    return Passthrough(argv[1], argc, argv);
  }
  CLI::App app{
      "cogmap: brain-inspired cognitive mapping (HD, grid, DG place cells, local view cells, "
      "experience map), one Fast DDS process per brain region.\n"
      "Other commands: synth (render a stereo dataset), eval (trajectory metrics), report."};
  app.require_subcommand(1);

  RunArgs run;
  auto* run_cmd = app.add_subcommand("run", "run every region as its own process on a dataset");
  AddRunOptions(run_cmd, &run);
  std::string resume;
  run_cmd->add_option("--resume", resume,
                      "continue the run in this --out folder (its launcher was killed) with its "
                      "own options, from the newest checkpoint of every region");

  int domain = 0, count = -1;
  double wait_s = 2.0, timeout_s = 0;
  bool full = false, json = false, all_topics = false;
  std::vector<std::string> echo_topics, topic_names{"all"};
  for (const auto& t : KnownTopics()) topic_names.push_back(t.name);
  auto* topics_cmd = app.add_subcommand("topics", "list live topics with their types");
  topics_cmd->add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  topics_cmd->add_option("--wait", wait_s, "discovery time, s");
  topics_cmd->add_flag("--all", all_topics,
                       "every cogmap topic with its type and QoS profiles, live or not");
  auto* echo_cmd = app.add_subcommand(
      "echo", "print samples of topics (any type of idl/cogmap.idl), as text or JSON lines");
  echo_cmd->add_option("topic", echo_topics, "topic names, e.g. cogmap/hd/state, or all")
      ->required()
      ->check(CLI::IsMember(topic_names));
  echo_cmd->add_option("--count", count, "stop after N samples of each topic");
  echo_cmd->add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  echo_cmd->add_option("--timeout", timeout_s, "give up after S seconds (0: never)");
  echo_cmd->add_flag("--json", json, "one JSON object per line (docs/outside-tools.md)");
  echo_cmd->add_flag("--full", full, "print whole arrays and images");

  std::string swap_run, swap_region, swap_impl;
  auto* swap_cmd = app.add_subcommand(
      "swap", "replace a running region: it checkpoints and a new instance resumes from it");
  swap_cmd->add_option("region", swap_region, "process name: dg, hd, grid0..2, localview, ...")
      ->required();
  swap_cmd->add_option("--run", swap_run, "output folder of the running `cogmap run`")->required();
  swap_cmd->add_option("--impl", swap_impl, "dg only: start this implementation instead")
      ->check(CLI::IsMember({"learned", "flyhash"}));

  CLI11_PARSE(app, argc, argv);
  if (*swap_cmd) return SwapCommand(swap_run, swap_region, swap_impl);
  if (*run_cmd) {
    if (!resume.empty()) {
      const auto resumed = ResumedRun(resume);
      return resumed ? Run(*resumed) : 2;
    }
    if (run.dataset.empty() || run.out.empty()) {
      std::cerr << "cogmap run: --dataset and --out are required (or --resume OUT)\n";
      return 2;
    }
    run.command_line.assign(argv + 2, argv + argc);
    return Run(run);
  }
  if (*topics_cmd) return Topics(domain, wait_s, all_topics);
  if (*echo_cmd) {
    return Echo(domain, echo_topics, count, json ? Format::kJson : Format::kHuman, full, timeout_s);
  }
  return 2;
}
