// Runs the cogmap-eval program on small files: text/JSON output and the error messages.
#include <cogmap/io/kitti.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

namespace fs = std::filesystem;

struct RunResult {
  int code = 0;
  std::string output;
};

RunResult RunEval(const std::string& args) {
  const char* bin = std::getenv("COGMAP_BIN_DIR");
  const std::string cmd = std::string(bin ? bin : "build/bin") + "/cogmap-eval " + args + " 2>&1";
  RunResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  char buf[4096];
  while (std::fgets(buf, sizeof(buf), p)) r.output += buf;
  const int status = pclose(p);
  r.code = WEXITSTATUS(status);
  return r;
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* bin = std::getenv("COGMAP_BIN_DIR");
    if (!bin || !fs::exists(std::string(bin) + "/cogmap-eval")) {
      GTEST_SKIP() << "cogmap-eval not built (COGMAP_BIN_DIR unset)";
    }
    dir_ = fs::temp_directory_path() / ("cogmap_eval_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    cogmap::io::Poses gt, est;
    for (int i = 0; i < 200; ++i) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(0.01 * i, 0, i * 1.0);
      gt.push_back(T);
      T.translation().z() *= 1.02;
      est.push_back(T);
    }
    cogmap::io::WriteKittiPoses((dir_ / "gt.txt").string(), gt);
    cogmap::io::WriteKittiPoses((dir_ / "est.txt").string(), est);
    est.pop_back();
    cogmap::io::WriteKittiPoses((dir_ / "short.txt").string(), est);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::string P(const char* name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(EvalCli, PrintsTextAndJson) {
  auto r = RunEval("--gt " + P("gt.txt") + " --est " + P("est.txt"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("t_err 2.0"), std::string::npos) << r.output;
  r = RunEval("--gt " + P("gt.txt") + " --est " + P("est.txt") + " --json --rpe-delta 5");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("\"t_err_pct\": 2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"delta_m\": 5"), std::string::npos) << r.output;
}

TEST_F(EvalCli, ReportsMismatchedLengthsAndMissingFiles) {
  auto r = RunEval("--gt " + P("gt.txt") + " --est " + P("short.txt"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("200 poses"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("199"), std::string::npos) << r.output;
  r = RunEval("--gt " + P("gt.txt") + " --est " + P("short.txt") + " --truncate");
  EXPECT_EQ(r.code, 0) << r.output;
  r = RunEval("--gt " + P("missing.txt") + " --est " + P("est.txt"));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("missing.txt"), std::string::npos) << r.output;
}

}  // namespace
