// libFuzzer: the dataset's text files (calib.txt, times.txt, poses.txt) as a user may give them.
// The first byte picks the parser; the rest is the file. A parser may refuse the file (IoError or
// another std::exception, with the file and line), never crash or read out of bounds.
#include <cogmap/io/kitti.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("fuzz_kitti." + std::to_string(getpid()) + ".txt"))
          .string();
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
  } else {
    return 0;
  }
  try {
    switch (data[0] % 4) {
      case 0:
        cogmap::io::ReadCalib(path);
        break;
      case 1:
        cogmap::io::ReadTimes(path);
        break;
      case 2:
        cogmap::io::ReadKittiPoses(path);
        break;
      default: {
        std::vector<double> times;
        cogmap::io::ReadTumPoses(path, &times);
      }
    }
  } catch (const std::exception&) {
  }
  return 0;
}
