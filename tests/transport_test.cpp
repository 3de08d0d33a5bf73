// Player -> consumer over real DDS: lockstep order and pixel integrity, free-running mode, and a
// killed consumer reported by the lockstep player instead of a hang.
#include <cogmap/io/kitti.h>
#include <cogmap/services/convert.h>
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
