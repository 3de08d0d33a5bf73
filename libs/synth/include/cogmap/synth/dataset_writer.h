#pragma once
// Writes a KITTI odometry folder: image_0/ and image_1/ (8-bit grey PNG, 000000.png ...),
// calib.txt, times.txt and poses.txt. Frames are rendered and encoded in parallel (TBB);
// the bytes do not depend on the scheduling.
#include <cogmap/synth/renderer.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cogmap::synth {

struct DatasetJob {
  std::vector<Eigen::Isometry3d> poses;  ///< T_w_c of the frames to render, written to poses.txt
  std::vector<double> times;             ///< s, one per pose, written to times.txt
  std::uint64_t first_frame_index = 0;   ///< frame index (noise, exposure) of poses[0]
  std::uint64_t frame_stride = 1;        ///< frame index step between consecutive poses
  int png_compression = 1;               ///< zlib level 0..9 (see EncodePng)
  bool has_pose_before = false;          ///< pose_before is the frame before poses[0]
  Eigen::Isometry3d pose_before = Eigen::Isometry3d::Identity();  ///< for motion blur
};

// Called after each finished frame with (frames done, total), from a worker thread, serialised.
using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;

// Renders `job` into `out_dir` (created if missing). Throws io::IoError naming the file on a
// write failure, std::invalid_argument when poses and times differ in length.
void WriteDataset(const StereoRenderer& renderer, const DatasetJob& job, const std::string& out_dir,
                  const ProgressFn& progress = {});

// PNG encoding with zlib level `compression` (0..9); 8-bit grey images use the Sub row filter
// and, at levels 1-3, Huffman-only coding (fast; lossless like any PNG).
std::vector<std::uint8_t> EncodePng(const cv::Mat& image, int compression);

// A grid of `images` (grey), each scaled to `tile_width`, `columns` per row, with a thin gap.
cv::Mat MakeContactSheet(const std::vector<cv::Mat>& images, int columns, int tile_width);

// Reads evenly spaced left images (count of them) of a written dataset and tiles them.
cv::Mat ContactSheetOfDataset(const std::string& dataset_dir, int count, int columns,
                              int tile_width);

}  // namespace cogmap::synth
