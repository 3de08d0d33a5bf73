#pragma once
// `cogmap bench` (issue "Performance", item 6): the pipeline on a short dataset at W = 1 and at
// the default W in one invocation (outputs byte-identical), per-region step times and CPU per
// frame, hop latency of a stereo pair, and the scaling curves of the experience map and the
// local view cells at 10k/50k/100k stored places against the naive baselines they replaced.
// Prints a table and writes OUT/bench.json and OUT/*.png.
#include <cogmap/eval/json.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace cogmap::cli {

struct BenchArgs {
  std::string dataset;
  std::string out;
  long frames = 200;
  int window = 3;  ///< the default of `cogmap run` (the player's kDefaultWindow)
  int domain = 0;
  std::string places = "10000,50000,100000";  ///< stored places of the scaling curves
  int transport_frames = 200;
  double transport_rate = 30.0;
  bool no_scaling = false;
  bool no_transport = false;
};

int Bench(const BenchArgs& args);

// ---- pieces (bench_test) ----

// A Google Benchmark JSON report as {benchmark family: {size: CPU ms per iteration}}: the family
// is the name up to the first '/', the size its first argument ("BM_X/10000/iterations:3").
// Runs that failed are left out.
std::map<std::string, std::map<int, double>> BenchmarkCpuMs(const eval::Json& report);

struct HopLatency {
  int received = 0;
  double p50_ms = 0.0, p99_ms = 0.0;
};
// The result line of bench_transport ("received N/M frames  latency p50 X ms  p99 Y ms ...").
std::optional<HopLatency> ParseHopLatency(const std::string& output);

// "played N frames in S s" of the player's log: frames/s of the playback alone (the run's
// wall time also holds start-up, discovery and the map file).
std::optional<double> PlayedFramesPerS(const std::string& player_log);

// The region outputs of run folder `a` that are not byte-identical to `b`'s (a file present
// in only one of them differs; one present in neither is skipped, bvc.csv without a bvc).
std::vector<std::string> DifferingOutputs(const std::string& a, const std::string& b);

// CPU seconds (user + system) of the processes of a run, by their --name, from /proc: sampled
// while they run (a process's time after its last sample is missed: at most one period).
class RunCpu {
 public:
  explicit RunCpu(int root_pid) : root_(root_pid) {}
  void Sample();
  std::map<std::string, double> Seconds() const;

 private:
  int root_;
  std::map<int, std::pair<std::string, long>> ticks_;  ///< pid -> (name, utime + stime)
};

// The table `cogmap bench` prints.
std::string BenchTable(const eval::Json& bench);
// OUT/scaling_expmap.png and OUT/scaling_localview.png from bench.json's "scaling".
void WriteBenchPlots(const eval::Json& bench, const std::string& dir);

}  // namespace cogmap::cli
