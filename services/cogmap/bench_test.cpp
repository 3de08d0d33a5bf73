#include "bench.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace cogmap::cli {
namespace {

namespace fs = std::filesystem;

TEST(BenchTest, BenchmarkCpuMsByFamilyAndSize) {
  const eval::Json report = eval::Json::parse(R"({"benchmarks": [
    {"name": "BM_ScalingStep/10000", "run_type": "iteration", "cpu_time": 11.2,
     "time_unit": "ms"},
    {"name": "BM_ExpMapFrame/100000/iterations:5000", "run_type": "iteration",
     "cpu_time": 2500, "time_unit": "ns"},
    {"name": "BM_ScalingStep/10000_mean", "run_type": "aggregate", "cpu_time": 99,
     "time_unit": "ms"},
    {"name": "BM_ScalingExhaustive/50000", "error_occurred": true, "cpu_time": 1,
     "time_unit": "ms"},
    {"name": "BM_MakeTemplate", "cpu_time": 1, "time_unit": "ms"}]})");
  const auto t = BenchmarkCpuMs(report);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t.at("BM_ScalingStep").at(10000), 11.2);
  EXPECT_DOUBLE_EQ(t.at("BM_ExpMapFrame").at(100000), 0.0025);
  EXPECT_EQ(t.count("BM_ScalingExhaustive"), 0u);
}

TEST(BenchTest, ParsesHopLatencyAndPlayback) {
  const auto h = ParseHopLatency(
      "rate 30 Hz, 1241x376 stereo pair (0.93 MB)\n"
      "received 200/200 frames  latency p50 0.412 ms  p99 1.250 ms  max 2.000 ms\n");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->received, 200);
  EXPECT_DOUBLE_EQ(h->p50_ms, 0.412);
  EXPECT_DOUBLE_EQ(h->p99_ms, 1.25);
  EXPECT_FALSE(ParseHopLatency("received 0 frames\n"));
  const auto fps = PlayedFramesPerS("[info] played 200 frames in 8.00 s (25.00 frames/s)\n");
  ASSERT_TRUE(fps);
  EXPECT_DOUBLE_EQ(*fps, 25.0);
  EXPECT_FALSE(PlayedFramesPerS("[info] playing frames 0..199\n"));
}

TEST(BenchTest, DifferingOutputsNamesEveryDifference) {
  const fs::path dir = fs::temp_directory_path() / ("bench_test_" + std::to_string(getpid()));
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  auto write = [&](const std::string& run, const std::string& f, const std::string& text) {
    std::ofstream(dir / run / f, std::ios::binary) << text;
  };
  for (const char* run : {"a", "b"}) {
    write(run, "vo_poses.txt", "1 0 0\n");
    write(run, "map_poses.txt", "1 0 0\n");
  }
  EXPECT_TRUE(DifferingOutputs(dir / "a", dir / "b").empty());
  write("b", "map_poses.txt", "1 0 0.000001\n");  // one character
  write("a", "loops.csv", "frame\n");             // only in one run
  EXPECT_EQ(DifferingOutputs(dir / "a", dir / "b"),
            (std::vector<std::string>{"map_poses.txt", "loops.csv"}));
  fs::remove_all(dir);
}

TEST(BenchTest, CpuOfDescendantsByName) {
  // This process's own child, named like a region: its CPU time is found under its --name.
  const pid_t child = fork();
  if (child == 0) {
    execl("/bin/sh", "sh", "-c", "i=0; while [ $i -lt 300000 ]; do i=$((i+1)); done", "--name",
          "busy", static_cast<char*>(nullptr));
    _exit(127);
  }
  RunCpu cpu(getpid());
  for (int i = 0; i < 50 && cpu.Seconds()["busy"] < 0.05; ++i) {
    cpu.Sample();
    usleep(20000);
  }
  kill(child, SIGKILL);
  EXPECT_GE(cpu.Seconds()["busy"], 0.05);
  EXPECT_EQ(cpu.Seconds().count("other"), 0u);
}

TEST(BenchTest, TableAndPlots) {
  eval::Json b = eval::Json::parse(R"({"dataset": "d", "frames": 10,
    "pipeline": {"runs": [
      {"window": 3, "frames_per_s": 20.0, "wall_frames_per_s": 5.0, "cpu_ms_per_frame": 80,
       "regions": {"vo": {"step_ms_p50": 17.5, "step_ms_p99": 40.0, "cpu_ms_per_frame": 19}}},
      {"window": 1, "frames_per_s": 10.0, "wall_frames_per_s": 4.0, "cpu_ms_per_frame": 78,
       "regions": {"vo": {"step_ms_p50": 17.0, "step_ms_p99": 39.0, "cpu_ms_per_frame": 18}}}],
     "outputs_identical": true, "speedup": 2.0},
    "scaling": {"places": [100, 200],
      "expmap": {"frame_ms": [0.003, 0.004], "baseline_ms": [3.5, 7.0],
                 "closure_optimisation_ms": [10, 20], "closure_local_ms": [5, 5]},
      "localview": {"frame_ms": [1, null], "baseline_ms": [2, 4], "no_index_ms": [1.5, 3]}}})");
  const std::string t = BenchTable(b);
  EXPECT_NE(t.find("17.50"), std::string::npos) << t;
  EXPECT_NE(t.find("speedup 2.00x, outputs byte-identical"), std::string::npos) << t;
  EXPECT_NE(t.find("      3.500     7.000"), std::string::npos) << t;
  EXPECT_NE(t.find("expmap closure (bounded)                 5.000     5.000"), std::string::npos)
      << t;
  const fs::path dir = fs::temp_directory_path() / ("bench_plots_" + std::to_string(getpid()));
  fs::create_directories(dir);
  WriteBenchPlots(b, dir);
  for (const char* f :
       {"scaling_expmap.png", "scaling_expmap_closure.png", "scaling_localview.png"})
    EXPECT_GT(fs::file_size(dir / f), 1000u) << f;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cogmap::cli
