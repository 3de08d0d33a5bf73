// End to end, sized for CI: a stretch of the built-in synthetic city with a revisit, rendered at
// half KITTI resolution, run through every region as its own process in lockstep.
// - two runs give byte-identical outputs (determinism);
// - outputs exist, have one line per frame and meet scaled-down accuracy bounds;
// - swapping cogmap-dg (and cogmap-hd) mid-run for a new instance resuming from its checkpoint
//   gives the outputs of an uninterrupted run; swapping in the fly hash loses no frame.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <filesystem>

#include "process_util.h"

namespace cogmap::test {
namespace {

constexpr int kStart = 1178;  // the route returns to frame 1178's street at frame ~1676
constexpr int kFrames = 640;  // ... and drives it again for ~100 frames
const char* kFiles[] = {"vo_poses.txt", "map_poses.txt", "loops.csv", "trace.csv", "codes.csv"};

class EndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(TempDir("e2e"));
    const std::string calib = *dir_ + "/calib_half.txt";
    std::ofstream(calib) << "P0: 359.428 0 303.5964 0 0 359.428 92.60785 0 0 0 1 0\n"
                         << "P1: 359.428 0 303.5964 -193.0724 0 359.428 92.60785 0 0 0 1 0\n";
    Process synth({BinDir() + "/cogmap", "synth", "--route", "city", "--out", *dir_ + "/city",
                   "--start", std::to_string(kStart), "--frames", std::to_string(kFrames),
                   "--calib", calib, "--width", "620", "--height", "188"},
                  *dir_ + "/synth.log");
    ASSERT_EQ(synth.Wait(900), 0) << ReadFile(*dir_ + "/synth.log");
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::vector<std::string> RunArgs(const std::string& out, int domain) {
    return {BinDir() + "/cogmap", "run",      "--dataset",           *dir_ + "/city", "--out",
            *dir_ + "/" + out,    "--domain", std::to_string(domain)};
  }
  static void RunPipeline(const std::string& out, int domain) {
    Process run(RunArgs(out, domain), *dir_ + "/" + out + ".log");
    ASSERT_EQ(run.Wait(900), 0) << ReadFile(*dir_ + "/" + out + ".log");
  }
  // Runs with a swap of `region` once the run is about a third through.
  static void RunWithSwap(const std::string& out, int domain, const std::string& region,
                          const std::string& impl) {
    Process run(RunArgs(out, domain), *dir_ + "/" + out + ".log");
    const std::string trace = *dir_ + "/" + out + "/trace.csv";
    while (run.Running() && LineCount(trace) < kFrames / 3) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::vector<std::string> swap{BinDir() + "/cogmap", "swap", region, "--run", *dir_ + "/" + out};
    if (!impl.empty()) swap.insert(swap.end(), {"--impl", impl});
    Process s(swap, *dir_ + "/" + out + "_swap.log");
    EXPECT_EQ(s.Wait(30), 0) << ReadFile(*dir_ + "/" + out + "_swap.log");
    ASSERT_EQ(run.Wait(900), 0) << ReadFile(*dir_ + "/" + out + ".log");
    EXPECT_TRUE(std::filesystem::exists(*dir_ + "/" + out + "/logs/" + region + ".1.log"))
        << "no replacement instance of " << region << " was started";
  }
  static long LineCount(const std::string& path) {
    std::ifstream in(path);
    long n = 0;
    std::string l;
    while (std::getline(in, l)) ++n;
    return n;
  }
  // x and z (the ground plane) of each KITTI pose line.
  static std::vector<std::array<double, 2>> GroundPositions(const std::string& path) {
    std::ifstream in(path);
    std::vector<std::array<double, 2>> xz;
    std::array<double, 12> m{};
    while (in >> m[0]) {
      for (int k = 1; k < 12; ++k) in >> m[k];
      xz.push_back({m[3], m[11]});
    }
    return xz;
  }
  static std::string Out(const std::string& run, const std::string& file) {
    return *dir_ + "/" + run + "/" + file;
  }
  static std::string* dir_;
};
std::string* EndToEnd::dir_ = nullptr;

TEST_F(EndToEnd, LockstepRunsAreByteIdenticalAndAccurate) {
  RunPipeline("a", 41);
  RunPipeline("b", 41);
  for (const char* f : kFiles) {
    EXPECT_EQ(ReadFile(Out("a", f)), ReadFile(Out("b", f))) << f << " differs between runs";
  }
  EXPECT_EQ(LineCount(Out("a", "vo_poses.txt")), kFrames);
  EXPECT_EQ(LineCount(Out("a", "map_poses.txt")), kFrames);
  EXPECT_EQ(LineCount(Out("a", "trace.csv")), kFrames + 1);
  EXPECT_EQ(LineCount(Out("a", "codes.csv")), kFrames + 1);
  EXPECT_TRUE(std::filesystem::exists(Out("a", "map.pb")));
  EXPECT_TRUE(std::filesystem::exists(Out("a", "report/map_vs_gt.png")));

  const YAML::Node m = YAML::LoadFile(Out("a", "metrics.json"));
  // Scaled-down bars: half resolution, 640 frames (~570 m) with one revisit.
  EXPECT_LT(m["vo"]["ate_se3"]["rmse_m"].as<double>(), 2.0);
  EXPECT_EQ(m["loops"]["incorrect"].as<int>(), 0) << "a loop closure joined places > 10 m apart";
  // The window's revisit is short (17 frames within 10 m): closing it is not required here;
  // recall is measured on the full synthetic KITTI 00 run (README).
  EXPECT_EQ(m["revisits"]["stretches"].as<int>(), 1);
  EXPECT_LT(m["map"]["ate_se3"]["rmse_m"].as<double>(), 5.0);
}

TEST_F(EndToEnd, LoadMapLocalisesInTheStoredMap) {
  // Session 1 maps the first 300 frames; session 2 starts again at frame 150, facing 90 degrees
  // away from session 1's start, with only the stored map.pb to go on.
  std::vector<std::string> map1 = RunArgs("map1", 44);
  map1.insert(map1.end(), {"--frames", "300"});
  Process first(map1, *dir_ + "/map1.log");
  ASSERT_EQ(first.Wait(900), 0) << ReadFile(*dir_ + "/map1.log");
  std::vector<std::string> args = RunArgs("map2", 44);
  args.insert(args.end(),
              {"--start", "150", "--frames", "150", "--load-map", Out("map1", "map.pb")});
  Process second(args, *dir_ + "/map2.log");
  ASSERT_EQ(second.Wait(900), 0) << ReadFile(*dir_ + "/map2.log");
  EXPECT_GE(LineCount(Out("map2", "loops.csv")), 2) << "session 2 never closed into the stored map";
  // Its frames land where session 1 put the same frames: in the stored map's frame.
  const auto stored = GroundPositions(Out("map1", "map_poses.txt"));
  const auto again = GroundPositions(Out("map2", "map_poses.txt"));
  ASSERT_EQ(stored.size(), 300u);
  ASSERT_EQ(again.size(), 150u);
  double worst = 0.0;
  for (std::size_t k = 0; k < again.size(); ++k) {
    worst = std::max(
        worst, std::hypot(again[k][0] - stored[150 + k][0], again[k][1] - stored[150 + k][1]));
  }
  EXPECT_LT(worst, 4.0) << "session 2 is not in the stored map's frame";
}

TEST_F(EndToEnd, SwappingDgOrHdResumesExactly) {
  RunPipeline("ref", 42);
  RunWithSwap("dgswap", 42, "dg", "");
  for (const char* f : kFiles) {
    EXPECT_EQ(ReadFile(Out("ref", f)), ReadFile(Out("dgswap", f))) << f << " differs after dg swap";
  }
  RunWithSwap("hdswap", 42, "hd", "");
  for (const char* f : kFiles) {
    EXPECT_EQ(ReadFile(Out("ref", f)), ReadFile(Out("hdswap", f))) << f << " differs after hd swap";
  }
}

TEST_F(EndToEnd, SwappingInTheFlyHashLosesNoFrame) {
  RunWithSwap("fly", 43, "dg", "flyhash");
  EXPECT_EQ(LineCount(Out("fly", "codes.csv")), kFrames + 1);
  EXPECT_EQ(LineCount(Out("fly", "map_poses.txt")), kFrames);
  EXPECT_NE(ReadFile(Out("fly", "logs/dg.1.log")).find("fresh state"), std::string::npos);
}

}  // namespace
}  // namespace cogmap::test
