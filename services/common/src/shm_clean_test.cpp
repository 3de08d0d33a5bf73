#include "cogmap/services/shm_clean.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace cogmap::services {
namespace {

namespace fs = std::filesystem;

class ShmCleanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cogmap_shm_clean_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (held_ >= 0) close(held_);
    fs::remove_all(dir_);
  }
  void Touch(const std::string& name, std::size_t bytes = 0) {
    std::ofstream(dir_ / name) << std::string(bytes, 'x');
  }
  // Holds the flock of `name` as a live Fast DDS participant does.
  void Hold(const std::string& name) {
    held_ = open((dir_ / name).c_str(), O_RDWR);
    ASSERT_GE(held_, 0);
    ASSERT_EQ(flock(held_, LOCK_EX | LOCK_NB), 0);
  }
  bool Exists(const std::string& name) const { return fs::exists(dir_ / name); }

  fs::path dir_;
  int held_ = -1;
};

TEST_F(ShmCleanTest, FilesOfDeadOwnersGoThoseOfLiveOnesStay) {
  // A dead participant's segment and a dead port (no one holds their lock files) ...
  Touch("fastrtps_00860d1571046c8d", 8192);
  Touch("fastrtps_00860d1571046c8d_el");
  Touch("fastrtps_port7411", 4096);
  Touch("fastrtps_port7411_el");
  Touch("sem.fastrtps_port7411_mutex");
  // ... a live participant's segment, and files that are not Fast DDS's.
  Touch("fastrtps_69d968519c066e2a", 8192);
  Touch("fastrtps_69d968519c066e2a_el");
  Hold("fastrtps_69d968519c066e2a_el");
  Touch("other_el");
  Touch("fastrtps_port7412");  // a port without a lock file: not known to be dead

  const ShmCleanResult r = RemoveDeadShm(dir_.string());

  EXPECT_EQ(r.files, 5);
  EXPECT_GE(r.bytes, 8192u + 4096u);
  for (const char* gone :
       {"fastrtps_00860d1571046c8d", "fastrtps_00860d1571046c8d_el", "fastrtps_port7411",
        "fastrtps_port7411_el", "sem.fastrtps_port7411_mutex"}) {
    EXPECT_FALSE(Exists(gone)) << gone;
  }
  for (const char* kept : {"fastrtps_69d968519c066e2a", "fastrtps_69d968519c066e2a_el", "other_el",
                           "fastrtps_port7412"}) {
    EXPECT_TRUE(Exists(kept)) << kept;
  }
  // The live owner still holds its lock after the check.
  const int other = open((dir_ / "fastrtps_69d968519c066e2a_el").c_str(), O_RDWR);
  ASSERT_GE(other, 0);
  EXPECT_NE(flock(other, LOCK_EX | LOCK_NB), 0);
  close(other);
}

TEST_F(ShmCleanTest, AMissingFolderRemovesNothing) {
  EXPECT_EQ(RemoveDeadShm((dir_ / "absent").string()).files, 0);
}

}  // namespace
}  // namespace cogmap::services
