#pragma once
// KITTI odometry layout: image_0/ image_1/ (or image_l/ image_r/), calib.txt, times.txt,
// optional poses.txt. Errors name the file and what is wrong.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace cogmap::io {

class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Rectified stereo pinhole pair: left camera is the reference (camera 0).
struct StereoCalib {
  double fx = 718.856;
  double fy = 718.856;
  double cx = 607.1928;
  double cy = 185.2157;
  double baseline = 0.53716;  ///< metres, from P1's tx = -fx * b
  int width = 1241;
  int height = 376;
};

using Poses = std::vector<Eigen::Isometry3d>;  // T_w_c per frame

struct StereoPair {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  cv::Mat left;   ///< CV_8UC1
  cv::Mat right;  ///< CV_8UC1
};

class KittiDataset {
 public:
  // Reads calib, times, the image lists and (if present) poses. Throws IoError.
  explicit KittiDataset(const std::string& dir);
  std::size_t size() const { return left_files_.size(); }
  const StereoCalib& calib() const { return calib_; }
  const std::vector<double>& times() const { return times_; }
  bool has_poses() const { return !poses_.empty(); }
  const Poses& poses() const { return poses_; }
  const std::string& dir() const { return dir_; }
  // Loads pair i; throws IoError naming the image on a corrupt file or a size mismatch.
  StereoPair Load(std::size_t i) const;

 private:
  std::string dir_;
  StereoCalib calib_;
  std::vector<double> times_;
  Poses poses_;
  std::vector<std::string> left_files_, right_files_;
};

// calib.txt: lines "P0: 12 numbers" ... (labels optional, as in some copies).
StereoCalib ReadCalib(const std::string& path);
void WriteCalib(const std::string& path, const StereoCalib& calib);
std::vector<double> ReadTimes(const std::string& path);
void WriteTimes(const std::string& path, const std::vector<double>& times);

// KITTI pose files: one line per frame, row-major 3x4 [R|t].
Poses ReadKittiPoses(const std::string& path);
void WriteKittiPoses(const std::string& path, const Poses& poses);
std::string FormatKittiPose(const Eigen::Isometry3d& T);
// TUM: "t tx ty tz qx qy qz qw".
Poses ReadTumPoses(const std::string& path, std::vector<double>* times);
void WriteTumPoses(const std::string& path, const Poses& poses, const std::vector<double>& times);

// Where the shared KITTI data lives ($COGMAP_SHARED_DATA or ../shared/data), if present.
// Absent with COGMAP_REQUIRE_DATA=1 (CI): throws IoError, so a test that needs it fails.
std::optional<std::string> SharedDataDir();

}  // namespace cogmap::io
