// A new region is one library and one short adapter: the example region (tests/example_region,
// a 34-line main.cpp) goes through the same recipe as every region service: exit codes of
// --check-config and the command line, a real DDS node on a private domain, lockstep steps,
// published states, the end of stream, and a checkpoint it resumes from.
#include <cogmap/services/convert.h>
#include <cogmap/services/spawn.h>
#include <cogmap/transport/node.h>
#include <cogmap/transport/process.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "process_util.h"

namespace cogmap {
namespace {

using namespace std::chrono_literals;
constexpr int kDomain = 47;

std::string Exe() { return test::TestBinDir() + "/cogmap-example"; }

std::string Config(const std::string& dir, const std::string& name, const std::string& body) {
  const std::string path = dir + "/" + name + ".yaml";
  std::ofstream(path) << body;
  return path;
}

TEST(ExampleRegion, SameExitCodesAsEveryRegion) {
  const std::string dir = test::TempDir("example_codes");
  const auto run = [](std::vector<std::string> argv) {
    argv.insert(argv.begin(), Exe());
    return services::RunProgram(argv, "");
  };
  EXPECT_EQ(run({"--config", Config(dir, "ok", "example:\n  gain: 2.0\n"), "--check-config"}), 0);
  // Rejected by the model (the reader accepts 0): --check-config builds the model.
  EXPECT_EQ(run({"--config", Config(dir, "zero", "example:\n  gain: 0\n"), "--check-config"}), 2);
  EXPECT_EQ(run({"--config", Config(dir, "typo", "example:\n  gian: 1\n"), "--check-config"}), 2);
  EXPECT_EQ(run({"--config", Config(dir, "range", "example:\n  gain: 99\n"), "--check-config"}), 2);
  EXPECT_EQ(run({"--no-such-flag"}), 2);
  EXPECT_EQ(run({"--help"}), 0);
}

class Driver {
 public:
  Driver()
      : node_(kDomain, "driver"),
        odo_(node_.CreateWriter<msg::Odometry>()),
        control_(node_.CreateWriter<msg::Control>()),
        states_(node_.CreateReader<msg::HdState>()),
        health_(node_.CreateReader<msg::Health>()) {}

  bool WaitRunning() {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    msg::Health h;
    while (std::chrono::steady_clock::now() < deadline) {
      if (health_->Take(&h, 50ms) && h.header().source() == "example" &&
          transport::IsReady(h.state()))
        return odo_.WaitForMatched(1, 30s);
    }
    return false;
  }
  // Publishes frame k and waits for the region's state of it (lockstep).
  std::optional<HdState> Step(std::uint64_t k) {
    Odometry o;
    o.frame_seq = k;
    o.t_ns = static_cast<std::int64_t>(k) * 100'000'000;
    o.dt = 0.1;
    o.omega = 0.5;
    odo_.Write(services::ToMsg(o, "driver"));
    msg::HdState m;
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < deadline) {
      if (!states_->Take(&m, 50ms) || m.header().frame_seq() != k) continue;
      HdState s;
      if (!services::FromMsg(m, &s).empty()) return std::nullopt;
      return s;
    }
    return std::nullopt;
  }
  void End(std::uint64_t last) {
    msg::Control c;
    c.header(services::MakeHeader(last + 1, 0, "driver"));
    c.command(msg::END_OF_STREAM);
    c.last_frame(last);
    control_.Write(c);
  }

 private:
  transport::Node node_;
  transport::Writer<msg::Odometry> odo_;
  transport::Writer<msg::Control> control_;
  transport::Reader<msg::HdState>* states_;
  transport::Reader<msg::Health>* health_;
};

TEST(ExampleRegion, StepsInLockstepPublishesAndResumes) {
  const std::string dir = test::TempDir("example_run");
  const std::string config = Config(dir, "ok", "example:\n  gain: 2.0\n");
  const std::vector<std::string> argv{
      Exe(),         "--config",    config, "--domain", std::to_string(kDomain),
      "--state-dir", dir + "/state"};
  {
    Driver driver;
    test::Process region(argv, dir + "/first.log");
    ASSERT_TRUE(driver.WaitRunning()) << test::ReadFile(dir + "/first.log");
    for (std::uint64_t k = 0; k < 4; ++k) {
      const auto s = driver.Step(k);
      ASSERT_TRUE(s) << "frame " << k << ": " << test::ReadFile(dir + "/first.log");
      EXPECT_NEAR(s->heading, 2.0 * 0.5 * 0.1 * (k + 1), 1e-9);
    }
    driver.End(3);
    ASSERT_EQ(region.Wait(30), 0) << test::ReadFile(dir + "/first.log");
  }
  ASSERT_FALSE(std::filesystem::is_empty(dir + "/state"));
  // Resumed: continues after frame 3 with the checkpointed heading. A new driver: the first
  // one's Control END_OF_STREAM (kept for late joiners) must not reach the second instance.
  Driver driver;
  std::vector<std::string> resume = argv;
  resume.push_back("--resume");
  test::Process region(resume, dir + "/second.log");
  ASSERT_TRUE(driver.WaitRunning()) << test::ReadFile(dir + "/second.log");
  const auto s = driver.Step(4);
  ASSERT_TRUE(s) << test::ReadFile(dir + "/second.log");
  EXPECT_NEAR(s->heading, 2.0 * 0.5 * 0.1 * 5, 1e-6);
  driver.End(4);
  EXPECT_EQ(region.Wait(30), 0) << test::ReadFile(dir + "/second.log");
}

}  // namespace
}  // namespace cogmap
