// The process graph of `cogmap run` (module count from the config, argv passed verbatim),
// deploy/compose.yaml against it, and the one spawner that starts every process.
#include "graph.h"

#include <cogmap/services/checkpoint.h>
#include <cogmap/services/spawn.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "launcher.h"

namespace cogmap::cli {
namespace {

namespace fs = std::filesystem;

const std::string kConfig = std::string(COGMAP_SOURCE_DIR) + "/config/default.yaml";

std::string Dir(const std::string& name) {
  const std::string d = "/tmp/cogmap_graph_test_" + std::to_string(getpid()) + "/" + name;
  fs::create_directories(d);
  return d;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> Names(const Graph& g) {
  std::vector<std::string> names;
  for (const auto& p : g.processes) names.push_back(p.name);
  return names;
}

// Value after `option` in argv, or "" when absent.
std::string ValueOf(const std::vector<std::string>& argv, const std::string& option) {
  for (std::size_t i = 0; i + 1 < argv.size(); ++i)
    if (argv[i] == option) return argv[i + 1];
  return "";
}

// "${VAR:-default}" as docker compose reads it: VAR from `env`, else the default.
std::string ComposeValue(const std::string& s, const std::map<std::string, std::string>& env) {
  const auto a = s.find("${"), b = s.find(":-"), e = s.rfind('}');
  if (a != 0 || b == std::string::npos || e != s.size() - 1) return s;
  const auto it = env.find(s.substr(2, b - 2));
  return it != env.end() ? it->second : s.substr(b + 2, e - b - 2);
}

RunArgs Args() {
  RunArgs a;
  a.dataset = "/data";
  a.out = "/out";
  return a;
}

TEST(Graph, OneGridProcessPerConfiguredModule) {
  const Graph g = BuildGraph(Args(), kConfig);
  EXPECT_EQ(Names(g), (std::vector<std::string>{"vo", "localview", "hd", "grid0", "grid1", "grid2",
                                                "dg", "bvc", "expmap", "player"}));
  const std::string two = Dir("two") + "/two.yaml";
  std::ofstream(two) << "grid:\n  modules:\n    - {S: 20.0, time_compression: 1.4}\n"
                        "    - {S: 28.0, time_compression: 1.96}\n";
  const Graph g2 = BuildGraph(Args(), two);
  EXPECT_EQ(Names(g2), (std::vector<std::string>{"vo", "localview", "hd", "grid0", "grid1", "dg",
                                                 "bvc", "expmap", "player"}));
  EXPECT_EQ(ValueOf(g2.processes.back().argv, "--wait-regions"),
            "vo,localview,hd,grid0,grid1,dg,bvc,expmap");
  EXPECT_EQ(ValueOf(g2.processes[4].argv, "--module"), "1");
  for (const auto& p : g2.processes) EXPECT_EQ(p.ends_run, p.name == "player") << p.name;
}

TEST(Graph, ArgumentsAreNotQuoted) {
  RunArgs a = Args();
  a.dataset = "/tmp/it's a \"dataset\"";
  a.odometry = "oracle";
  const Graph g = BuildGraph(a, kConfig);
  EXPECT_EQ(g.processes.front().name, "oracle");
  EXPECT_EQ(ValueOf(g.processes.front().argv, "--dataset"), a.dataset);
  EXPECT_EQ(ValueOf(g.processes.back().argv, "--dataset"), a.dataset);
}

TEST(Graph, InvalidGridSectionIsAConfigError) {
  const std::string bad = Dir("bad") + "/bad.yaml";
  std::ofstream(bad) << "grid:\n  modules: 3\n";
  EXPECT_THROW(BuildGraph(Args(), bad), std::exception);
}

// deploy/compose.yaml runs the same graph: a service per process with the same program and the
// same identity options (name, module, implementation, who the player waits for).
TEST(Graph, ComposeFollowsTheGraph) {
  const YAML::Node services =
      YAML::LoadFile(std::string(COGMAP_SOURCE_DIR) + "/deploy/compose.yaml")["services"];
  for (const std::string odometry : {"vo", "oracle"}) {
    RunArgs a = Args();
    a.odometry = odometry;
    const Graph g = BuildGraph(a, kConfig);
    for (const auto& p : g.processes) {
      SCOPED_TRACE(p.name);
      ASSERT_TRUE(services[p.name]) << "compose.yaml has no service " << p.name;
      std::vector<std::string> cmd;
      for (const auto& c : services[p.name]["command"]) {
        cmd.push_back(ComposeValue(c.as<std::string>(), {{"COGMAP_ODOMETRY", odometry}}));
      }
      ASSERT_FALSE(cmd.empty());
      EXPECT_EQ(cmd[0], p.argv[0]);
      for (const std::string key : {"--name", "--module", "--impl", "--odometry-source",
                                    "--wait-subscribers", "--dataset", "--out", "--state-dir"}) {
        EXPECT_EQ(ValueOf(cmd, key), ValueOf(p.argv, key)) << key;
      }
      if (p.name == "player" && odometry == "vo") {
        EXPECT_EQ(ValueOf(cmd, "--wait-regions"), ValueOf(p.argv, "--wait-regions"));
      }
    }
  }
}

TEST(Spawn, PassesArgumentsVerbatim) {
  const std::string dir = Dir("it's \"quoted\" $HOME");
  const std::string arg = "it's a \"path\" with $HOME and `ls`";
  EXPECT_EQ(services::RunProgram({"/usr/bin/printf", "%s", arg}, dir + "/out.log"), 0);
  EXPECT_EQ(Slurp(dir + "/out.log"), arg);
}

TEST(Spawn, ExitCodesAndTimeouts) {
  EXPECT_EQ(services::RunProgram({"/bin/false"}), 1);
  EXPECT_EQ(services::RunProgram({"/nonexistent/program"}), 127);
  EXPECT_THROW(services::Spawn({"/nonexistent/program"}), std::runtime_error);
  services::Child sleeper({"/bin/sleep", "30"}, "");
  EXPECT_EQ(sleeper.Wait(0.1), -1);
  sleeper.Signal(SIGTERM);
  EXPECT_EQ(sleeper.Wait(10), 128 + SIGTERM);
}

// A launcher killed outright leaves no process of its run behind (they would keep its DDS domain
// and its files busy): a child spawned dying-with-parent is killed with it.
TEST(Spawn, ChildDiesWithItsParent) {
  EXPECT_THROW(services::Spawn({"/nonexistent/program"}, "", true), std::runtime_error);
  const std::string dir = Dir("pdeathsig");
  EXPECT_EQ(services::ExitCode([&] {
              int status = 0;
              waitpid(services::Spawn({"/usr/bin/printf", "%s", "x y"}, dir + "/out.log", true),
                      &status, 0);
              return status;
            }()),
            0);
  EXPECT_EQ(Slurp(dir + "/out.log"), "x y");
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t parent = fork();
  ASSERT_GE(parent, 0);
  if (parent == 0) {
    pid_t child = -1;
    try {
      child = services::Spawn({"/bin/sleep", "60"}, "", true);
    } catch (...) {
    }
    _exit(write(fds[1], &child, sizeof child) == sizeof child ? 0 : 1);
  }
  pid_t child = -1;
  ASSERT_EQ(read(fds[0], &child, sizeof child), static_cast<ssize_t>(sizeof child));
  waitpid(parent, nullptr, 0);
  ASSERT_GT(child, 0);
  bool dead = false;  // gone, or a zombie until init reaps it
  for (int i = 0; i < 200 && !dead; ++i) {
    std::ifstream stat("/proc/" + std::to_string(child) + "/stat");
    std::string pid, comm, state;
    dead = !(stat >> pid >> comm >> state) || state == "Z";
    if (!dead) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(dead) << "pid " << child << " outlived its parent";
  if (!dead) kill(child, SIGKILL);
}

TEST(Launch, NamesTheFailedProcessAndStopsTheOthers) {
  Graph g;
  g.processes.push_back({"sleeper", {"/bin/sleep", "30"}, false, ""});
  g.processes.push_back({"failing", {"/bin/sh", "-c", "echo failing; exit 3"}, false, ""});
  LaunchOptions o;
  o.log_dir = Dir("launch");
  const auto t0 = std::chrono::steady_clock::now();
  const LaunchResult r = Launch(g, o);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.failed, "failing");
  EXPECT_NE(r.message.find("exited with code 3"), std::string::npos) << r.message;
  EXPECT_EQ(Slurp(o.log_dir + "/failing.log"), "failing\n");
}

// A process killed by a signal is started again with every other (here from the first frame:
// there are no checkpoints); one that keeps dying ends the run with its reason.
TEST(Launch, RestartsEveryProcessAfterADeath) {
  const std::string dir = Dir("recover");
  Graph g;
  g.processes.push_back(
      {"steady", {"/bin/sh", "-c", "echo started >> " + dir + "/steady"}, false, "steady"});
  g.processes.push_back(
      {"flaky",
       {"/bin/sh", "-c",
        "test -e " + dir + "/marker && exit 0; touch " + dir + "/marker; kill -9 $$"},
       false,
       "flaky"});
  LaunchOptions o;
  o.log_dir = dir + "/logs";
  o.state_dir = dir + "/state";
  services::Checkpoint old;  // of the steady one only: the restart is from the first frame
  old.last_frame = 9;
  services::WriteRecoveryCheckpoint(o.state_dir, "steady", old);
  const LaunchResult r = Launch(g, o);
  EXPECT_EQ(r.exit_code, 0) << r.message;
  EXPECT_EQ(Slurp(dir + "/steady"), "started\nstarted\n");
  // Its checkpoint belongs to the run before the restart (whose outputs start anew): dropped.
  EXPECT_TRUE(services::RecoveryFrames(o.state_dir, "steady").empty());
  EXPECT_TRUE(std::filesystem::exists(o.log_dir + "/flaky.1.log"));

  Graph dying;
  dying.processes.push_back(
      {"dying", {"/bin/sh", "-c", "echo '[error] out of luck'; kill -9 $$"}, false, "dying"});
  for (const std::uint64_t frame : {3, 7}) {  // the map it built: that of the newest checkpoint
    services::Checkpoint c;
    c.last_frame = frame;
    services::WriteRecoveryCheckpoint(o.state_dir, "dying", c);
  }
  const LaunchResult d = Launch(dying, o);
  EXPECT_EQ(d.map_frame, std::optional<std::uint64_t>(7));
  EXPECT_EQ(d.exit_code, 1);
  EXPECT_EQ(d.failed, "dying");
  EXPECT_NE(d.message.find("killed by signal 9"), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("out of luck"), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("it died 3 times"), std::string::npos) << d.message;
  EXPECT_TRUE(std::filesystem::exists(o.log_dir + "/dying.2.log"));
}

// A process that cannot be started again after a death (here its executable is gone) ends the
// run with the reason, the others stopped: the launcher neither aborts nor leaves them running.
TEST(Launch, EndsTheRunWhenARestartCannotStart) {
  const std::string dir = Dir("vanishing");
  const std::string exe = dir + "/vanishing.sh";
  std::ofstream(exe) << "#!/bin/sh\nrm -f \"$0\"\nkill -9 $$\n";
  fs::permissions(exe, fs::perms::owner_all);
  Graph g;
  g.processes.push_back({"sleeper", {"/bin/sleep", "30"}, false, ""});
  g.processes.push_back({"vanishing", {exe}, false, "vanishing"});
  LaunchOptions o;
  o.log_dir = dir + "/logs";
  o.state_dir = dir + "/state";
  o.start_retry_s = 0.5;
  const LaunchResult r = Launch(g, o);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.message.find("cannot execute " + exe), std::string::npos) << r.message;
  EXPECT_FALSE(r.map_frame);
}

}  // namespace
}  // namespace cogmap::cli
