#include "cogmap/services/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace cogmap::services {
namespace {

namespace fs = std::filesystem;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("cogmap_ckpt_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
};

TEST_F(CheckpointTest, HoldsTheRegionsPartAndTheFrame) {
  EXPECT_FALSE(ReadCheckpoint(dir_, "dg"));
  WriteCheckpoint(dir_, "dg", {412, std::string("w\0eights", 8), ""});
  const auto c = ReadCheckpoint(dir_, "dg");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->last_frame, 412u);
  EXPECT_EQ(c->state, std::string("w\0eights", 8));
  // A state container like map.pb: the region's part under its own name, plus the frame.
  const state::Container file = state::Load(CheckpointPath(dir_, "dg"));
  EXPECT_EQ(file.parts().size(), 2u);
  EXPECT_EQ(file.Get("dg"), c->state);
  EXPECT_EQ(file.GetU64(kLastFramePart), 412u);
}

TEST_F(CheckpointTest, AnotherRegionsCheckpointIsRejectedByName) {
  WriteCheckpoint(dir_, "hd", {3, "heading", ""});
  fs::rename(CheckpointPath(dir_, "hd"), CheckpointPath(dir_, "grid0"));
  try {
    ReadCheckpoint(dir_, "grid0");
    FAIL() << "read hd's state as grid0's";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("grid0.ckpt: holds no part 'grid0' (parts: hd, "),
              std::string::npos)
        << e.what();
  }
}

TEST_F(CheckpointTest, RecoveryCheckpointsKeepTheNewestTwoOfAPart) {
  for (std::uint64_t f : {49u, 99u, 149u})
    WriteRecoveryCheckpoint(dir_, "hd", {f, "s" + std::to_string(f), ""});
  WriteRecoveryCheckpoint(dir_, "grid0", {49, "g", ""});
  EXPECT_EQ(RecoveryFrames(dir_, "hd"), (std::vector<std::uint64_t>{99, 149}));
  EXPECT_EQ(RecoveryFrames(dir_, "grid0"), std::vector<std::uint64_t>{49});
  EXPECT_EQ(RecoveryFrames(dir_, "grid"), std::vector<std::uint64_t>{});
  EXPECT_EQ(ReadRecoveryCheckpoint(dir_, "hd", 99).state, "s99");
  EXPECT_THROW(ReadRecoveryCheckpoint(dir_, "hd", 49), CheckpointError);
  EXPECT_FALSE(ReadCheckpoint(dir_, "hd"));  // the stop checkpoint is another file
}

TEST_F(CheckpointTest, ARunPositionAloneLeavesNoPartForTheMap) {
  WriteCheckpoint(dir_, "vo", {7, "", "0"});
  const auto c = ReadCheckpoint(dir_, "vo");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->last_frame, 7u);
  EXPECT_EQ(c->state, "");
  EXPECT_EQ(c->run, "0");
  EXPECT_FALSE(state::Load(CheckpointPath(dir_, "vo")).Has("vo"));
}

}  // namespace
}  // namespace cogmap::services
