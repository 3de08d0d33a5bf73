// Player -> consumer over real DDS: lockstep order and pixel integrity, free-running mode, and a
// killed consumer reported by the lockstep player instead of a hang.
#include <cogmap/io/kitti.h>
#include <cogmap/services/convert.h>
#include <cogmap/transport/node.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "process_util.h"

namespace cogmap::test {
namespace {

std::string Clip() {
  auto shared = io::SharedDataDir();
  return shared ? *shared + "/kitti/images/KITTI_sequence_1" : "";
}

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream is(s);
  std::string l;
  while (std::getline(is, l))
    if (!l.empty()) out.push_back(l);
  return out;
}

TEST(Transport, LockstepDeliversAllFramesInOrderIntact) {
  const std::string clip = Clip();
  if (clip.empty()) GTEST_SKIP() << "../shared/data absent: real clip not available";
  const std::string dir = TempDir("lockstep");
  Process sink({TestBinDir() + "/frame_sink", "--domain", "21", "--out", dir + "/frames.txt"},
               dir + "/sink.log");
  Process player({BinDir() + "/cogmap-player", "--dataset", clip, "--domain", "21"},
                 dir + "/player.log");
  ASSERT_EQ(player.Wait(120), 0) << ReadFile(dir + "/player.log");
  ASSERT_EQ(sink.Wait(30), 0) << ReadFile(dir + "/sink.log");
  io::KittiDataset ds(clip);
  const auto lines = Lines(ReadFile(dir + "/frames.txt"));
  ASSERT_EQ(lines.size(), 51u);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    auto pair = ds.Load(i);
    std::ostringstream expect;
    expect << i << " " << services::Crc32(pair.left, pair.right) << " 1226x370";
    EXPECT_EQ(lines[i], expect.str());
  }
  EXPECT_TRUE(std::filesystem::is_empty("/dev/shm") ||
              ReadFile(dir + "/player.log").find("Error") == std::string::npos);
}

TEST(Transport, FreeRunningDropsButKeepsOrder) {
  const std::string clip = Clip();
  if (clip.empty()) GTEST_SKIP() << "../shared/data absent";
  const std::string dir = TempDir("realtime");
  // A consumer slower than the player's 4x rate must drop frames, never reorder them.
  Process sink({TestBinDir() + "/frame_sink", "--domain", "22", "--out", dir + "/frames.txt",
                "--realtime", "--delay-ms", "60"},
               dir + "/sink.log");
  Process player({BinDir() + "/cogmap-player", "--dataset", clip, "--domain", "22", "--realtime",
                  "--rate", "4"},
                 dir + "/player.log");
  ASSERT_EQ(player.Wait(120), 0) << ReadFile(dir + "/player.log");
  ASSERT_EQ(sink.Wait(30), 0) << ReadFile(dir + "/sink.log");
  const auto lines = Lines(ReadFile(dir + "/frames.txt"));
  ASSERT_GT(lines.size(), 5u);
  long prev = -1;
  for (const auto& l : lines) {
    const long seq = std::stol(l);
    EXPECT_GT(seq, prev);
    prev = seq;
  }
}

TEST(Transport, KilledConsumerIsNamedByLockstepPlayer) {
  const std::string clip = Clip();
  if (clip.empty()) GTEST_SKIP() << "../shared/data absent";
  const std::string dir = TempDir("killed");
  Process sink({TestBinDir() + "/frame_sink", "--domain", "23", "--out", dir + "/frames.txt",
                "--die-after", "10", "--delay-ms", "100", "--name", "sinkregion"},
               dir + "/sink.log");
  Process player(
      {BinDir() + "/cogmap-player", "--dataset", clip, "--domain", "23", "--timeout", "5"},
      dir + "/player.log");
  const int rc = player.Wait(60);
  EXPECT_NE(rc, -1) << "player hung";
  EXPECT_NE(rc, 0);
  const std::string log = ReadFile(dir + "/player.log");
  EXPECT_NE(log.find("lockstep timeout at frame 10"), std::string::npos) << log;
  EXPECT_NE(log.find("sinkregion"), std::string::npos) << log;
}

TEST(Transport, PlayerStartsOnlyWhenTheNamedRegionsRun) {
  const std::string clip = Clip();
  if (clip.empty()) GTEST_SKIP() << "../shared/data absent";
  const std::string dir = TempDir("waitregions");
  // A matched frame reader (here: a region that is running) is not enough when another named
  // region has not reported ready ("waiting" or "running"): an outside viewer must not start the
  // pipeline early.
  Process sink({TestBinDir() + "/frame_sink", "--domain", "26", "--out", dir + "/frames.txt",
                "--name", "sinkok"},
               dir + "/sink.log");
  Process early({BinDir() + "/cogmap-player", "--dataset", clip, "--domain", "26", "--wait-regions",
                 "sinkok,ghost", "--startup-timeout", "3"},
                dir + "/early.log");
  EXPECT_EQ(early.Wait(60), 2);
  const std::string early_log = ReadFile(dir + "/early.log");
  EXPECT_NE(early_log.find("not running after 3 s: ghost"), std::string::npos) << early_log;
  EXPECT_FALSE(std::filesystem::exists(dir + "/frames.txt") &&
               !ReadFile(dir + "/frames.txt").empty())
      << "frames were played before every region ran";
  Process player({BinDir() + "/cogmap-player", "--dataset", clip, "--domain", "26",
                  "--wait-regions", "sinkok", "--startup-timeout", "30"},
                 dir + "/player.log");
  ASSERT_EQ(player.Wait(120), 0) << ReadFile(dir + "/player.log");
  ASSERT_EQ(sink.Wait(30), 0) << ReadFile(dir + "/sink.log");
  EXPECT_EQ(Lines(ReadFile(dir + "/frames.txt")).size(), 51u);
}

TEST(Transport, PlayerRejectsBadDatasetWithOneLine) {
  const std::string dir = TempDir("baddata");
  std::filesystem::create_directories(dir + "/ds/image_0");
  std::filesystem::create_directories(dir + "/ds/image_1");
  Process player({BinDir() + "/cogmap-player", "--dataset", dir + "/ds", "--domain", "24"},
                 dir + "/player.log");
  EXPECT_EQ(player.Wait(30), 1);
  EXPECT_NE(ReadFile(dir + "/player.log").find("no PNG images"), std::string::npos);
}

}  // namespace
}  // namespace cogmap::test

namespace cogmap::test {
namespace {

TEST(Transport, MalformedSampleIsDroppedAndCountedInHealth) {
  const std::string dir = TempDir("malformed");
  Process sink({TestBinDir() + "/frame_sink", "--domain", "25", "--out", dir + "/frames.txt",
                "--name", "sinkbad"},
               dir + "/sink.log");
  transport::Node node(25, "injector");
  auto writer = node.CreateWriter<msg::StereoFrame>();
  auto* health = node.CreateReader<msg::Health>();
  ASSERT_TRUE(writer.WaitForMatched(1, std::chrono::seconds(30)));
  io::StereoPair pair;
  pair.left = cv::Mat(8, 16, CV_8UC1, cv::Scalar(7));
  pair.right = pair.left.clone();
  msg::StereoFrame bad = services::ToMsg(pair, io::StereoCalib{}, "injector");
  bad.checksum(bad.checksum() ^ 1u);  // corrupted in transit
  writer.Write(bad);
  std::uint64_t bad_count = 0;
  msg::Health h;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (bad_count == 0 && std::chrono::steady_clock::now() < deadline) {
    if (health->Take(&h, std::chrono::milliseconds(200)) && h.header().source() == "sinkbad") {
      bad_count = h.bad_messages();
    }
  }
  EXPECT_EQ(bad_count, 1u) << ReadFile(dir + "/sink.log");
  EXPECT_TRUE(sink.Running()) << "a malformed sample must not stop the region";
  EXPECT_EQ(ReadFile(dir + "/frames.txt"), "") << "the malformed frame was processed";
  EXPECT_NE(ReadFile(dir + "/sink.log").find("checksum mismatch"), std::string::npos);
  sink.Signal(SIGTERM);
  EXPECT_EQ(sink.Wait(30), 0);
}

}  // namespace
}  // namespace cogmap::test
