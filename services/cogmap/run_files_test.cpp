// health.json and run_info.json are real JSON whatever the names in them: a path or a region
// name with a quote, a backslash or a newline reads back unchanged, keys in the written order.
#include "run_files.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace cogmap::cli {
namespace {

const std::string kAwkward = "a \"quoted\" dir\\with\nnewline\ttab";

eval::Json WriteAndParse(const eval::Json& j, const std::string& name) {
  const std::string path =
      (std::filesystem::path(::testing::TempDir()) / ("run_files_test_" + name)).string();
  EXPECT_TRUE(WriteJsonFile(path, j));
  std::ifstream in(path);
  return eval::Json::parse(in);  // throws (and fails the test) on malformed JSON
}

std::vector<std::string> Keys(const eval::Json& j) {
  std::vector<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.push_back(key);
  return keys;
}

TEST(RunFiles, RunInfoRoundTripsAwkwardStrings) {
  RunArgs a;
  a.dataset = "/data/" + kAwkward;
  a.out = "/tmp/out";
  a.odometry = "oracle";
  a.dg_impl = kAwkward;
  const eval::Json j = WriteAndParse(RunInfoJson(a, 640, 32.0), "run_info.json");
  EXPECT_EQ(Keys(j), (std::vector<std::string>{"dataset", "odometry", "oracle_odometry", "dg_impl",
                                               "mode", "frames", "wall_s", "frames_per_s"}));
  EXPECT_EQ(j["dataset"], a.dataset);
  EXPECT_EQ(j["dg_impl"], kAwkward);
  EXPECT_EQ(j["oracle_odometry"], true);
  EXPECT_EQ(j["mode"], "lockstep");
  EXPECT_EQ(j["frames"], 640);
  EXPECT_DOUBLE_EQ(j["frames_per_s"].get<double>(), 20.0);
}

TEST(RunFiles, RunInfoOfAnInstantRunHasZeroRate) {
  RunArgs a;
  a.realtime = true;
  const eval::Json j = WriteAndParse(RunInfoJson(a, 0, 0.0), "run_info_zero.json");
  EXPECT_EQ(j["mode"], "realtime");
  EXPECT_EQ(j["oracle_odometry"], false);
  EXPECT_EQ(j["frames_per_s"], 0.0);
}

TEST(RunFiles, HealthRoundTripsAwkwardSourceNames) {
  std::map<std::string, msg::Health> by_source;
  msg::Health h;
  h.frames_processed(12);
  h.frames_dropped(1);
  h.bad_messages(2);
  h.step_ms_p50(0.5);
  h.step_ms_p99(std::nan(""));  // JSON has no NaN: null
  by_source[kAwkward] = h;
  by_source["vo"] = h;
  const eval::Json j = WriteAndParse(HealthJson(by_source), "health.json");
  EXPECT_EQ(Keys(j), (std::vector<std::string>{kAwkward, "vo"}));
  const eval::Json& e = j[kAwkward];
  EXPECT_EQ(Keys(e), (std::vector<std::string>{"frames_processed", "frames_dropped", "bad_messages",
                                               "step_ms_p50", "step_ms_p99"}));
  EXPECT_EQ(e["frames_processed"], 12);
  EXPECT_EQ(e["frames_dropped"], 1);
  EXPECT_EQ(e["bad_messages"], 2);
  EXPECT_EQ(e["step_ms_p50"], 0.5);
  EXPECT_TRUE(e["step_ms_p99"].is_null());
}

TEST(RunFiles, UnwritablePathIsReported) {
  EXPECT_FALSE(WriteJsonFile("/nonexistent-dir/run_info.json", eval::Json::object()));
}

}  // namespace
}  // namespace cogmap::cli
