// libFuzzer: an image of a dataset as the player loads it (KittiDataset::Load: OpenCV's PNG
// decoder, then the grey 8-bit and size checks). A two-frame dataset is made once in /tmp with a
// valid first frame; each input becomes the left image of frame 1. Refusing it (io::IoError
// naming the image) is fine; crashing or reading out of bounds is not.
#include <cogmap/io/kitti.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;

void WriteBytes(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
}

// The dataset folder: calib.txt, times.txt, image_0/ and image_1/ with two 16x8 frames.
std::unique_ptr<cogmap::io::KittiDataset> MakeDataset(const fs::path& dir) {
  fs::create_directories(dir / "image_0");
  fs::create_directories(dir / "image_1");
  cogmap::io::WriteCalib((dir / "calib.txt").string(), cogmap::io::StereoCalib{});
  cogmap::io::WriteTimes((dir / "times.txt").string(), {0.0, 0.1});
  const cv::Mat grey(8, 16, CV_8UC1, cv::Scalar(128));
  for (const char* side : {"image_0", "image_1"}) {
    for (const char* name : {"000000.png", "000001.png"}) {
      cv::imwrite((dir / side / name).string(), grey);
    }
  }
  return std::make_unique<cogmap::io::KittiDataset>(dir.string());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fs::path dir = fs::temp_directory_path() / ("fuzz_png." + std::to_string(getpid()));
  static const std::unique_ptr<cogmap::io::KittiDataset> dataset = MakeDataset(dir);
  WriteBytes(dir / "image_0" / "000001.png", data, size);
  try {
    const cogmap::io::StereoPair p = dataset->Load(1);
    if (p.left.type() != CV_8UC1 || p.left.size() != p.right.size()) __builtin_trap();
  } catch (const std::exception&) {
  }
  return 0;
}
