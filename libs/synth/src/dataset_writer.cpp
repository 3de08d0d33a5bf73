#include <cogmap/synth/dataset_writer.h>

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <zlib.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>

namespace cogmap::synth {
namespace fs = std::filesystem;

namespace {

void Put32(std::vector<std::uint8_t>* out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8)
    out->push_back(static_cast<std::uint8_t>(v >> shift));
}

void PutChunk(std::vector<std::uint8_t>* out, const char* type, const std::uint8_t* data,
              std::size_t size) {
  Put32(out, static_cast<std::uint32_t>(size));
  const std::size_t start = out->size();
  out->insert(out->end(), type, type + 4);
  if (size > 0) out->insert(out->end(), data, data + size);
  Put32(out,
        static_cast<std::uint32_t>(crc32(0, out->data() + start, static_cast<uInt>(size + 4))));
}

}  // namespace

// 8-bit grey PNG written with zlib directly: OpenCV's encoder lets libpng try all five row
// filters per row and gives no choice of filter, which costs more than the deflate itself. The
// Sub filter (difference to the left neighbour) suits these smooth, noisy images, and the
// sensor noise leaves LZ77 almost nothing to match, so levels 1-3 code Huffman-only: ~2x faster
// than cv::imencode at level 1 and ~12 % smaller. Other image types go through OpenCV.
std::vector<std::uint8_t> EncodePng(const cv::Mat& image, int compression) {
  if (image.type() != CV_8UC1 || image.empty()) {
    std::vector<std::uint8_t> bytes;
    if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, compression})) {
      throw io::IoError("PNG encoding failed");
    }
    return bytes;
  }
  const int w = image.cols, h = image.rows;
  const int filter = compression == 0 ? 0 : 1;  // stored data: no filter (None)
  std::vector<std::uint8_t> rows(static_cast<std::size_t>(w + 1) * h);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* in = image.ptr<std::uint8_t>(y);
    std::uint8_t* out = rows.data() + static_cast<std::size_t>(y) * (w + 1);
    out[0] = static_cast<std::uint8_t>(filter);
    out[1] = in[0];
    for (int x = 1; x < w; ++x)
      out[x + 1] = filter ? static_cast<std::uint8_t>(in[x] - in[x - 1]) : in[x];
  }
  z_stream z{};
  const int strategy = compression >= 1 && compression <= 3 ? Z_HUFFMAN_ONLY : Z_DEFAULT_STRATEGY;
  if (deflateInit2(&z, std::clamp(compression, 0, 9), Z_DEFLATED, 15, 8, strategy) != Z_OK) {
    throw io::IoError("PNG encoding failed: deflateInit2");
  }
  std::vector<std::uint8_t> idat(deflateBound(&z, static_cast<uLong>(rows.size())));
  z.next_in = rows.data();
  z.avail_in = static_cast<uInt>(rows.size());
  z.next_out = idat.data();
  z.avail_out = static_cast<uInt>(idat.size());
  const int status = deflate(&z, Z_FINISH);
  idat.resize(z.total_out);
  deflateEnd(&z);
  if (status != Z_STREAM_END) throw io::IoError("PNG encoding failed: deflate");
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  png.reserve(idat.size() + 64);
  std::vector<std::uint8_t> ihdr;
  Put32(&ihdr, static_cast<std::uint32_t>(w));
  Put32(&ihdr, static_cast<std::uint32_t>(h));
  ihdr.insert(ihdr.end(), {8, 0, 0, 0, 0});  // 8 bit, grey, deflate, filter set 0, no interlace
  PutChunk(&png, "IHDR", ihdr.data(), ihdr.size());
  PutChunk(&png, "IDAT", idat.data(), idat.size());
  PutChunk(&png, "IEND", nullptr, 0);
  return png;
}

namespace {

void WriteBytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) throw io::IoError(path.string() + ": cannot write image");
}

std::string FrameName(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06zu.png", i);
  return buf;
}

}  // namespace

void WriteDataset(const StereoRenderer& renderer, const DatasetJob& job, const std::string& out_dir,
                  const ProgressFn& progress) {
  if (job.poses.size() != job.times.size()) {
    throw std::invalid_argument("WriteDataset: " + std::to_string(job.poses.size()) +
                                " poses but " + std::to_string(job.times.size()) + " times");
  }
  const fs::path root(out_dir);
  std::error_code ec;
  for (const char* sub : {"image_0", "image_1"}) {
    fs::create_directories(root / sub, ec);
    if (ec) throw io::IoError((root / sub).string() + ": cannot create directory: " + ec.message());
  }
  io::WriteCalib((root / "calib.txt").string(), renderer.calib());
  io::WriteTimes((root / "times.txt").string(), job.times);
  io::WriteKittiPoses((root / "poses.txt").string(), job.poses);
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const std::size_t total = job.poses.size();
  tbb::parallel_for(std::size_t{0}, total, [&](std::size_t i) {
    const StereoFrame f = renderer.Render(
        job.first_frame_index + i * job.frame_stride, job.poses[i], false,
        i > 0 ? &job.poses[i - 1] : (job.has_pose_before ? &job.pose_before : nullptr));
    std::vector<std::uint8_t> left, right;
    tbb::parallel_invoke([&] { left = EncodePng(f.left, job.png_compression); },
                         [&] { right = EncodePng(f.right, job.png_compression); });
    WriteBytes(root / "image_0" / FrameName(i), left);
    WriteBytes(root / "image_1" / FrameName(i), right);
    const std::size_t n = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(n, total);
    }
  });
}

cv::Mat MakeContactSheet(const std::vector<cv::Mat>& images, int columns, int tile_width) {
  if (images.empty() || columns <= 0 || tile_width <= 0) return {};
  const int gap = 4;
  const double aspect = static_cast<double>(images[0].rows) / images[0].cols;
  const int tile_height = static_cast<int>(std::lround(tile_width * aspect));
  const int rows = (static_cast<int>(images.size()) + columns - 1) / columns;
  cv::Mat sheet(rows * (tile_height + gap) + gap, columns * (tile_width + gap) + gap, CV_8UC1,
                cv::Scalar(255));
  for (std::size_t k = 0; k < images.size(); ++k) {
    cv::Mat tile;
    cv::resize(images[k], tile, cv::Size(tile_width, tile_height), 0, 0, cv::INTER_AREA);
    const int r = static_cast<int>(k) / columns, c = static_cast<int>(k) % columns;
    tile.copyTo(sheet(cv::Rect(gap + c * (tile_width + gap), gap + r * (tile_height + gap),
                               tile_width, tile_height)));
  }
  return sheet;
}

cv::Mat ContactSheetOfDataset(const std::string& dataset_dir, int count, int columns,
                              int tile_width) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(fs::path(dataset_dir) / "image_0"))
    if (e.path().extension() == ".png") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw io::IoError(dataset_dir + "/image_0: no PNG images");
  std::vector<cv::Mat> images;
  const int n = std::min<int>(count, static_cast<int>(files.size()));
  for (int k = 0; k < n; ++k) {
    const std::size_t i = n == 1 ? 0 : (files.size() - 1) * static_cast<std::size_t>(k) / (n - 1);
    cv::Mat img = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw io::IoError(files[i] + ": cannot read image");
    images.push_back(img);
  }
  return MakeContactSheet(images, columns, tile_width);
}

}  // namespace cogmap::synth
