#include "cogmap/io/kitti.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;

namespace cogmap::io {
namespace {

std::string Clip() {
  auto shared = SharedDataDir();
  if (!shared) return "";
  return *shared + "/kitti/images/KITTI_sequence_1";
}

TEST(Kitti, RealClip06) {
  const std::string dir = Clip();
  if (dir.empty()) GTEST_SKIP() << "../shared/data absent: real KITTI clip not tested";
  KittiDataset ds(dir);
  EXPECT_EQ(ds.size(), 51u);
  EXPECT_NEAR(ds.calib().fx, 707.0912, 1e-4);
  EXPECT_NEAR(ds.calib().baseline, 0.53715, 1e-4);
  EXPECT_EQ(ds.calib().width, 1226);
  EXPECT_EQ(ds.calib().height, 370);
  ASSERT_TRUE(ds.has_poses());
  auto p = ds.Load(50);
  EXPECT_EQ(p.left.cols, 1226);
  EXPECT_EQ(p.right.rows, 370);
}

TEST(Kitti, Seq00GroundTruthAndCalib) {
  auto shared = SharedDataDir();
  if (!shared) GTEST_SKIP() << "../shared/data absent";
  auto poses = ReadKittiPoses(*shared + "/kitti/poses/00.txt");
  EXPECT_EQ(poses.size(), 4541u);
  auto c = ReadCalib(*shared + "/kitti/sequences/00/calib.txt");
  EXPECT_NEAR(c.baseline, 0.53716, 1e-5);
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cogmap_io_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "image_0");
    fs::create_directories(dir_ / "image_1");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void WriteImages(int n, cv::Size left, cv::Size right) {
    for (int i = 0; i < n; ++i) {
      char name[16];
      std::snprintf(name, sizeof(name), "%06d.png", i);
      cv::imwrite((dir_ / "image_0" / name).string(), cv::Mat(left, CV_8UC1, cv::Scalar(i)));
      cv::imwrite((dir_ / "image_1" / name).string(), cv::Mat(right, CV_8UC1, cv::Scalar(i)));
    }
  }
  fs::path dir_;
};

TEST_F(TempDir, MissingCalibNamesFile) {
  WriteImages(2, {8, 4}, {8, 4});
  try {
    KittiDataset ds(dir_.string());
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("calib.txt"), std::string::npos) << e.what();
  }
}

TEST_F(TempDir, CorruptPngNamesFile) {
  WriteImages(2, {8, 4}, {8, 4});
  WriteCalib((dir_ / "calib.txt").string(), StereoCalib{});
  std::ofstream((dir_ / "image_0" / "000001.png").string()) << "not a png";
  KittiDataset ds(dir_.string());
  try {
    ds.Load(1);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("000001.png"), std::string::npos) << e.what();
  }
}

TEST_F(TempDir, NonFiniteCalibIsRefusedNamingTheFile) {
  const std::string path = (dir_ / "calib.txt").string();
  std::ofstream(path) << "P0: 718 0 607 0 0 718 185 0 0 0 1 0\n"
                      << "P1: 718 0 607 -inf 0 718 185 0 0 0 1 0\n";
  try {
    ReadCalib(path);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("calib.txt:2"), std::string::npos) << e.what();
  }
}

TEST_F(TempDir, TimesMustBeFiniteAndIncrease) {
  const std::string path = (dir_ / "times.txt").string();
  for (const char* text : {"0\n0.1\nnan\n", "0\n0.2\n0.1\n", "0\n0\n"}) {
    std::ofstream(path) << text;
    EXPECT_THROW(ReadTimes(path), IoError) << text;
  }
  std::ofstream(path) << "0\n0.1\n0.2\n";
  EXPECT_EQ(ReadTimes(path).size(), 3u);
}

TEST_F(TempDir, MismatchedSizes) {
  WriteImages(1, {8, 4}, {6, 4});
  WriteCalib((dir_ / "calib.txt").string(), StereoCalib{});
  KittiDataset ds(dir_.string());
  EXPECT_THROW(ds.Load(0), IoError);
}

TEST_F(TempDir, PoseAndCalibRoundTrip) {
  Poses poses(3, Eigen::Isometry3d::Identity());
  poses[1].translation() << 1.5, -2, 3.25;
  poses[2].linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  WriteKittiPoses((dir_ / "p.txt").string(), poses);
  auto back = ReadKittiPoses((dir_ / "p.txt").string());
  ASSERT_EQ(back.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(back[i].isApprox(poses[i], 1e-8));
  std::vector<double> t{0, 0.1, 0.2}, tb;
  WriteTumPoses((dir_ / "p.tum").string(), poses, t);
  auto tum = ReadTumPoses((dir_ / "p.tum").string(), &tb);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(tum[i].isApprox(poses[i], 1e-7));
  StereoCalib c;
  c.fx = 707.0912;
  c.baseline = 0.53715;
  WriteCalib((dir_ / "calib.txt").string(), c);
  auto cb = ReadCalib((dir_ / "calib.txt").string());
  EXPECT_NEAR(cb.baseline, c.baseline, 1e-9);
}

}  // namespace
}  // namespace cogmap::io
