#include "bench.h"

#include <cogmap/plot/figure.h>
#include <cogmap/services/spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <regex>
#include <sstream>
#include <thread>

#include "launcher.h"
#include "run_files.h"

namespace fs = std::filesystem;

namespace cogmap::cli {
namespace {

// What a run writes per frame (the lockstep outputs that must not depend on W).
constexpr const char* kOutputs[] = {"vo_poses.txt", "map_poses.txt", "loops.csv",    "trace.csv",
                                    "codes.csv",    "bvc.csv",       "bvc_codes.csv"};

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

eval::Json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": not found");
  return eval::Json::parse(in);
}

double ToMs(double t, const std::string& unit) {
  if (unit == "ns") return t * 1e-6;
  if (unit == "us") return t * 1e-3;
  if (unit == "s") return t * 1e3;
  return t;  // ms
}

double TimevalS(const timeval& t) { return t.tv_sec + t.tv_usec * 1e-6; }

// A finished child: its wait status, the CPU seconds of its whole process tree (its own and
// every descendant's it waited for) and, sampled from /proc, per --name. With `started`, also
// the per-name CPU seconds at the first sample it was true, so that start-up (configuration,
// DDS discovery) can be left out.
struct Sampled {
  int status = 0;
  double tree_cpu_s = 0.0;
  std::map<std::string, double> cpu_s;
  std::map<std::string, double> cpu_s_at_start;
  bool started = false;
};

Sampled RunSampled(const std::vector<std::string>& argv, const std::string& log,
                   const std::function<bool()>& started = {}) {
  const pid_t pid = services::Spawn(argv, log, true);
  RunCpu cpu(pid);
  Sampled s;
  rusage usage{};
  while (true) {
    const pid_t r = wait4(pid, &s.status, WNOHANG, &usage);
    if (r == pid) break;
    if (r < 0) throw std::runtime_error("waiting for " + argv[0] + " failed");
    cpu.Sample();
    if (started && !s.started && started()) {
      s.started = true;
      s.cpu_s_at_start = cpu.Seconds();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  s.tree_cpu_s = TimevalS(usage.ru_utime) + TimevalS(usage.ru_stime);
  s.cpu_s = cpu.Seconds();
  return s;
}

// One `cogmap run` at window W: {window, frames, frames_per_s, wall_frames_per_s,
// cpu_ms_per_frame, regions: {name: {step_ms_p50, step_ms_p99, cpu_ms_per_frame}}}. A region's
// CPU per frame is its CPU time from the start of playback (every region has joined: the
// player's "playing" line) to its exit, over the frames (start-up left out, the final checkpoint
// and outputs in); cpu_ms_per_frame of the run is that of every process, start-up included.
eval::Json PipelineRun(const BenchArgs& a, int window, const std::string& out) {
  std::cerr << "cogmap bench: cogmap run --window " << window << " (" << a.frames
            << " frames), log " << out << ".log\n";
  const Sampled run = RunSampled(
      {SelfDir() + "/cogmap", "run", "--dataset", a.dataset, "--out", out, "--frames",
       std::to_string(a.frames), "--window", std::to_string(window), "--domain",
       std::to_string(a.domain), "--no-report"},
      out + ".log",
      [&] { return ReadAll(out + "/logs/player.log").find("] playing ") != std::string::npos; });
  if (services::ExitCode(run.status) != 0) {
    throw std::runtime_error("cogmap run --window " + std::to_string(window) + " " +
                             services::DescribeStatus(run.status) + " (see " + out + ".log)");
  }
  const eval::Json info = ReadJson(out + "/run_info.json");
  const eval::Json health = ReadJson(out + "/health.json");
  const double frames = info["frames"].get<double>();
  eval::Json j;
  j["window"] = window;
  j["frames"] = info["frames"];
  const auto played = PlayedFramesPerS(ReadAll(out + "/logs/player.log"));
  j["frames_per_s"] = played ? *played : info["frames_per_s"].get<double>();
  j["wall_frames_per_s"] = info["frames_per_s"];
  j["cpu_ms_per_frame"] = frames > 0 ? 1e3 * run.tree_cpu_s / frames : 0.0;
  eval::Json regions = eval::Json::object();
  for (const auto& [name, h] : health.items()) {
    const auto end = run.cpu_s.find(name);
    const auto start = run.cpu_s_at_start.find(name);
    const double cpu = (end != run.cpu_s.end() ? end->second : 0.0) -
                       (start != run.cpu_s_at_start.end() ? start->second : 0.0);
    regions[name] = {{"step_ms_p50", h["step_ms_p50"]},
                     {"step_ms_p99", h["step_ms_p99"]},
                     {"cpu_ms_per_frame", frames > 0 ? 1e3 * cpu / frames : 0.0}};
  }
  j["regions"] = regions;
  return j;
}

eval::Json Pipeline(const BenchArgs& a) {
  // The default W first, W = 1 second: a cache warmed by the first run favours W = 1.
  const std::vector<int> windows =
      a.window == 1 ? std::vector<int>{1} : std::vector<int>{a.window, 1};
  eval::Json runs = eval::Json::array();
  std::vector<std::string> dirs;
  for (int w : windows) {
    dirs.push_back(a.out + "/run_w" + std::to_string(w));
    runs.push_back(PipelineRun(a, w, dirs.back()));
  }
  eval::Json j;
  j["runs"] = runs;
  const std::vector<std::string> differing =
      dirs.size() > 1 ? DifferingOutputs(dirs[0], dirs[1]) : std::vector<std::string>{};
  j["outputs_identical"] = differing.empty();
  j["differing_outputs"] = differing;
  const double base = runs.back()["frames_per_s"].get<double>();
  j["speedup"] = base > 0 ? runs.front()["frames_per_s"].get<double>() / base : 0.0;
  return j;
}

eval::Json Transport(const BenchArgs& a) {
  const std::string log = a.out + "/bench_transport.log";
  std::cerr << "cogmap bench: bench_transport (" << a.transport_frames << " 1241x376 pairs at "
            << a.transport_rate << " Hz)\n";
  const int rc = services::ExitCode(
      RunSampled({SelfDir() + "/bench_transport", "--frames", std::to_string(a.transport_frames),
                  "--rate", std::to_string(a.transport_rate), "--domain", std::to_string(a.domain)},
                 log)
          .status);
  const auto hop = ParseHopLatency(ReadAll(log));
  if (rc != 0 || !hop) throw std::runtime_error("bench_transport failed (see " + log + ")");
  return {{"width", 1241},
          {"height", 376},
          {"rate_hz", a.transport_rate},
          {"sent", a.transport_frames},
          {"received", hop->received},
          {"p50_ms", hop->p50_ms},
          {"p99_ms", hop->p99_ms}};
}

// Runs a Google Benchmark binary on the families in `filter` with the sizes of --places.
std::map<std::string, std::map<int, double>> RunBenchmark(const BenchArgs& a,
                                                          const std::string& exe,
                                                          const std::string& filter) {
  const std::string json = a.out + "/" + exe + ".json";
  std::cerr << "cogmap bench: " << exe << " at " << a.places << " stored places\n";
  setenv("COGMAP_BENCH_PLACES", a.places.c_str(), 1);  // inherited by the benchmark
  const int rc =
      services::ExitCode(RunSampled({SelfDir() + "/" + exe, "--benchmark_filter=" + filter,
                                     "--benchmark_out=" + json, "--benchmark_out_format=json"},
                                    a.out + "/" + exe + ".log")
                             .status);
  if (rc != 0) throw std::runtime_error(exe + " failed (see " + a.out + "/" + exe + ".log)");
  return BenchmarkCpuMs(ReadJson(json));
}

std::vector<double> Curve(const std::map<std::string, std::map<int, double>>& times,
                          const std::string& family, const std::vector<int>& places) {
  std::vector<double> v;
  const auto it = times.find(family);
  for (int n : places) {
    const bool has = it != times.end() && it->second.count(n);
    v.push_back(has ? it->second.at(n) : std::nan(""));
  }
  return v;
}

eval::Json Scaling(const BenchArgs& a) {
  std::vector<int> places;
  std::stringstream in(a.places);
  for (std::string s; std::getline(in, s, ',');) places.push_back(std::stoi(s));
  const auto em =
      RunBenchmark(a, "bench_expmap", "BM_ExpMapFrame|BM_WholeMapCodeSearch|BM_ExpMapClosure");
  const auto lv = RunBenchmark(a, "bench_localview", "BM_Scaling");
  eval::Json j;
  j["places"] = places;
  j["expmap"] = {{"frame_ms", Curve(em, "BM_ExpMapFrame", places)},
                 {"baseline_ms", Curve(em, "BM_WholeMapCodeSearch", places)},
                 {"baseline", "whole-map code search (inverted index of every vertex)"},
                 {"closure_optimisation_ms", Curve(em, "BM_ExpMapClosureOptimisation", places)},
                 {"closure_local_ms", Curve(em, "BM_ExpMapClosureLocal", places)}};
  j["localview"] = {{"frame_ms", Curve(lv, "BM_ScalingStep", places)},
                    {"baseline_ms", Curve(lv, "BM_ScalingExhaustive", places)},
                    {"no_index_ms", Curve(lv, "BM_ScalingNoIndex", places)},
                    {"baseline", "exhaustive shift search of every template, no pruning"}};
  return j;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string Num(const eval::Json& v, int digits) {
  return v.is_number() ? Fixed(v.get<double>(), digits) : "-";
}

}  // namespace

std::map<std::string, std::map<int, double>> BenchmarkCpuMs(const eval::Json& report) {
  std::map<std::string, std::map<int, double>> out;
  if (!report.contains("benchmarks")) return out;
  for (const auto& b : report["benchmarks"]) {
    if (b.value("error_occurred", false) || b.value("run_type", "iteration") != "iteration") {
      continue;
    }
    const std::string name = b.value("name", "");
    const auto slash = name.find('/');
    if (slash == std::string::npos) continue;
    const std::string family = name.substr(0, slash);
    const int size = std::atoi(name.c_str() + slash + 1);
    out[family][size] = ToMs(b.value("cpu_time", 0.0), b.value("time_unit", "ns"));
  }
  return out;
}

std::optional<HopLatency> ParseHopLatency(const std::string& output) {
  static const std::regex re(
      R"(received (\d+)/\d+ frames\s+latency p50 ([0-9.]+) ms\s+p99 ([0-9.]+) ms)");
  std::smatch m;
  if (!std::regex_search(output, m, re)) return std::nullopt;
  return HopLatency{std::stoi(m[1]), std::stod(m[2]), std::stod(m[3])};
}

std::optional<double> PlayedFramesPerS(const std::string& player_log) {
  static const std::regex re(R"(played (\d+) frames in ([0-9.]+) s)");
  std::smatch m;
  if (!std::regex_search(player_log, m, re)) return std::nullopt;
  const double s = std::stod(m[2]);
  return s > 0 ? std::optional<double>(std::stod(m[1]) / s) : std::nullopt;
}

std::vector<std::string> DifferingOutputs(const std::string& a, const std::string& b) {
  std::vector<std::string> out;
  for (const char* f : kOutputs) {
    const bool in_a = fs::exists(fs::path(a) / f), in_b = fs::exists(fs::path(b) / f);
    if (!in_a && !in_b) continue;
    if (in_a != in_b || ReadAll(a + "/" + f) != ReadAll(b + "/" + f)) out.emplace_back(f);
  }
  return out;
}

void RunCpu::Sample() {
  // Parent of every process, to find the run's descendants.
  std::map<int, int> parent;
  std::map<int, long> ticks;
  for (const auto& e : fs::directory_iterator(
           "/proc", std::filesystem::directory_options::skip_permission_denied)) {
    const std::string pid_s = e.path().filename();
    if (pid_s.empty() || !std::all_of(pid_s.begin(), pid_s.end(), ::isdigit)) continue;
    const std::string stat = ReadAll(e.path() / "stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream in(stat.substr(close + 2));
    std::string state;
    int ppid = 0;
    in >> state >> ppid;
    std::string skip;
    for (int i = 0; i < 9; ++i) in >> skip;  // fields 5..13
    long utime = 0, stime = 0;
    in >> utime >> stime;
    const int pid = std::stoi(pid_s);
    parent[pid] = ppid;
    ticks[pid] = utime + stime;
  }
  for (const auto& [pid, t] : ticks) {
    int p = pid;
    for (int depth = 0; depth < 8 && p > 1 && p != root_; ++depth)
      p = parent.count(p) ? parent[p] : 0;
    if (p != root_ || pid == root_) continue;
    auto& entry = ticks_[pid];
    if (entry.first.empty() || entry.first == "other") {
      // The process's --name (every region and the player has one); read again until it has
      // one: a child sampled between its fork and its exec still shows its parent's command.
      std::string cmdline = ReadAll("/proc/" + std::to_string(pid) + "/cmdline");
      std::vector<std::string> args;
      std::stringstream s(cmdline);
      for (std::string arg; std::getline(s, arg, '\0');) args.push_back(arg);
      const auto it = std::find(args.begin(), args.end(), "--name");
      entry.first = it != args.end() && it + 1 != args.end() ? *(it + 1) : "other";
    }
    entry.second = std::max(entry.second, t);
  }
}

std::map<std::string, double> RunCpu::Seconds() const {
  std::map<std::string, double> out;
  const double hz = static_cast<double>(sysconf(_SC_CLK_TCK));
  for (const auto& [pid, e] : ticks_) out[e.first] += e.second / hz;
  return out;
}

std::string BenchTable(const eval::Json& b) {
  std::ostringstream t;
  if (b.contains("pipeline")) {
    const eval::Json& p = b["pipeline"];
    t << "pipeline: " << b["dataset"].get<std::string>() << ", " << b["frames"] << " frames\n";
    t << "  " << std::left << std::setw(12) << "region";
    for (const auto& r : p["runs"]) {
      const std::string w = "W=" + std::to_string(r["window"].get<int>());
      t << std::right << std::setw(11) << w + " p50" << std::setw(9) << "p99" << std::setw(10)
        << "cpu/frame";
    }
    t << "   (ms)\n";
    for (const auto& [name, unused] : p["runs"][0]["regions"].items()) {
      t << "  " << std::left << std::setw(12) << name << std::right;
      for (const auto& r : p["runs"]) {
        const eval::Json& g = r["regions"].contains(name) ? r["regions"][name] : eval::Json();
        t << std::setw(11) << Num(g.value("step_ms_p50", eval::Json()), 2) << std::setw(9)
          << Num(g.value("step_ms_p99", eval::Json()), 2) << std::setw(10)
          << Num(g.value("cpu_ms_per_frame", eval::Json()), 2);
      }
      t << "\n";
    }
    for (const auto& r : p["runs"]) {
      t << "  W=" << r["window"] << ": " << Num(r["frames_per_s"], 1) << " frames/s ("
        << Num(r["wall_frames_per_s"], 1) << " with start-up), CPU "
        << Num(r["cpu_ms_per_frame"], 1) << " ms/frame (all processes)\n";
    }
    t << "  speedup " << Num(p["speedup"], 2) << "x, outputs "
      << (p["outputs_identical"].get<bool>() ? "byte-identical" : "DIFFER") << "\n";
  }
  if (b.contains("hop_latency")) {
    const eval::Json& h = b["hop_latency"];
    t << "hop latency (1241x376 stereo pair, " << Num(h["rate_hz"], 0) << " Hz): p50 "
      << Num(h["p50_ms"], 3) << " ms, p99 " << Num(h["p99_ms"], 3) << " ms (" << h["received"]
      << "/" << h["sent"] << ")\n";
  }
  if (b.contains("scaling")) {
    const eval::Json& s = b["scaling"];
    t << "scaling (ms per frame, CPU)  " << std::setw(10) << "places";
    for (const auto& n : s["places"]) t << std::setw(10) << n.get<int>();
    t << "\n";
    auto row = [&](const std::string& label, const eval::Json& v) {
      t << "  " << std::left << std::setw(36) << label << std::right;
      for (const auto& x : v) t << std::setw(10) << Num(x, 3);
      t << "\n";
    };
    row("expmap frame", s["expmap"]["frame_ms"]);
    row("expmap baseline (whole-map search)", s["expmap"]["baseline_ms"]);
    row("expmap closure (bounded)", s["expmap"]["closure_local_ms"]);
    row("expmap closure baseline (whole map)", s["expmap"]["closure_optimisation_ms"]);
    row("localview frame (index)", s["localview"]["frame_ms"]);
    row("localview pruned search, no index", s["localview"]["no_index_ms"]);
    row("localview baseline (exhaustive)", s["localview"]["baseline_ms"]);
  }
  return t.str();
}

void WriteBenchPlots(const eval::Json& b, const std::string& dir) {
  if (!b.contains("scaling")) return;
  const eval::Json& s = b["scaling"];
  std::vector<double> x;
  for (const auto& n : s["places"]) x.push_back(n.get<double>() / 1000.0);
  auto curve = [&](const eval::Json& v) {
    std::vector<double> y;
    for (const auto& e : v) y.push_back(e.is_number() ? e.get<double>() : 0.0);
    return y;
  };
  auto figure = [&](const std::string& title, const std::string& file,
                    const std::vector<std::pair<std::string, const eval::Json*>>& series) {
    plot::Figure f(820, 560, title);
    f.XLabel("stored places (thousands)");
    f.YLabel("ms per frame (CPU)");
    const cv::Scalar colors[] = {plot::kBlue, plot::kRed, plot::kOrange};
    for (std::size_t i = 0; i < series.size(); ++i) {
      const auto y = curve(*series[i].second);
      f.Line(x, y, colors[i % 3], 2, series[i].first);
      f.Scatter(x, y, colors[i % 3], 4);
    }
    f.Save(dir + "/" + file);
  };
  figure("Experience map: cost of one frame as the map grows", "scaling_expmap.png",
         {{"frame (windowed loop search)", &s["expmap"]["frame_ms"]},
          {"baseline: whole-map code search", &s["expmap"]["baseline_ms"]}});
  figure("Experience map: optimisation a closure starts", "scaling_expmap_closure.png",
         {{"closure: bounded optimisation (Ceres)", &s["expmap"]["closure_local_ms"]},
          {"baseline: whole-map optimisation", &s["expmap"]["closure_optimisation_ms"]}});
  figure("Local view cells: matching one frame as the map grows", "scaling_localview.png",
         {{"frame (coarse index + pruned shift search)", &s["localview"]["frame_ms"]},
          {"baseline: exhaustive shift search", &s["localview"]["baseline_ms"]},
          {"pruned shift search, no index", &s["localview"]["no_index_ms"]}});
}

int Bench(const BenchArgs& a) {
  try {
    fs::create_directories(a.out);
    eval::Json b;
    b["dataset"] = a.dataset;
    b["frames"] = a.frames;
    b["cores"] = static_cast<int>(std::thread::hardware_concurrency());
    b["pipeline"] = Pipeline(a);
    if (!a.no_transport) b["hop_latency"] = Transport(a);
    if (!a.no_scaling) b["scaling"] = Scaling(a);
    if (!WriteJsonFile(a.out + "/bench.json", b)) {
      std::cerr << "cogmap bench: cannot write " << a.out << "/bench.json\n";
      return 1;
    }
    WriteBenchPlots(b, a.out);
    std::cout << BenchTable(b) << std::flush;
    if (!b["pipeline"]["outputs_identical"].get<bool>()) {
      std::cerr << "cogmap bench: the outputs at W=" << a.window
                << " and W=1 differ: " << eval::DumpJson(b["pipeline"]["differing_outputs"], -1)
                << "\n";
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cogmap bench: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cogmap::cli
