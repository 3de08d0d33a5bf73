#include "cogmap/io/kitti.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace fs = std::filesystem;

namespace cogmap::io {
namespace {

std::vector<std::string> SortedPngs(const fs::path& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".png") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

fs::path FirstExisting(const fs::path& dir, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    if (fs::is_directory(dir / n)) return dir / n;
  }
  return {};
}

std::vector<double> ParseNumbers(const std::string& line, const std::string& file, int lineno) {
  std::istringstream is(line);
  std::vector<double> v;
  std::string tok;
  while (is >> tok) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size() || !std::isfinite(v.back())) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      throw IoError(file + ":" + std::to_string(lineno) + ": not a finite number: '" + tok + "'");
    }
  }
  return v;
}

Eigen::Isometry3d PoseFromRow(const std::vector<double>& v) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = v[r * 4 + c];
  Eigen::Isometry3d T;
  T.matrix() = m;
  return T;
}

cv::Mat ReadGrey(const std::string& path) {
  cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw IoError(path + ": cannot decode image (missing or corrupt PNG)");
  if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
  if (img.channels() != 1 || img.depth() != CV_8U) {
    throw IoError(path + ": expected an 8-bit grey image");
  }
  return img;
}

std::ofstream OpenOut(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw IoError(path + ": cannot open for writing");
  return out;
}

}  // namespace

StereoCalib ReadCalib(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open calibration file");
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto colon = line.find(':');
    std::string label = colon == std::string::npos ? "" : line.substr(0, colon);
    std::string body = colon == std::string::npos ? line : line.substr(colon + 1);
    if (!label.empty() && label != "P0" && label != "P1") continue;
    auto v = ParseNumbers(body, path, lineno);
    if (v.empty()) continue;
    if (v.size() != 12) {
      throw IoError(path + ":" + std::to_string(lineno) +
                    ": projection matrix needs 12 numbers, got " + std::to_string(v.size()));
    }
    rows.push_back(v);
  }
  if (rows.size() < 2) throw IoError(path + ": needs P0 and P1 projection matrices");
  StereoCalib c;
  c.fx = rows[0][0];
  c.fy = rows[0][5];
  c.cx = rows[0][2];
  c.cy = rows[0][6];
  if (c.fx <= 0) throw IoError(path + ": P0 focal length must be positive");
  c.baseline = -(rows[1][3] - rows[0][3]) / c.fx;
  if (c.baseline <= 0) throw IoError(path + ": P1 gives a non-positive baseline");
  c.width = 0;
  c.height = 0;
  return c;
}

void WriteCalib(const std::string& path, const StereoCalib& c) {
  auto out = OpenOut(path);
  out << std::setprecision(12);
  for (int i = 0; i < 2; ++i) {
    const double tx = i == 0 ? 0.0 : -c.fx * c.baseline;
    out << "P" << i << ": " << c.fx << " 0 " << c.cx << " " << tx << " 0 " << c.fy << " " << c.cy
        << " 0 0 0 1 0\n";
  }
}

std::vector<double> ReadTimes(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open times file");
  std::vector<double> t;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    auto v = ParseNumbers(line, path, lineno);
    if (v.empty()) continue;
    if (v.size() != 1) throw IoError(path + ":" + std::to_string(lineno) + ": expected one time");
    if (!t.empty() && v[0] <= t.back()) {
      throw IoError(path + ":" + std::to_string(lineno) + ": time " + std::to_string(v[0]) +
                    " s does not follow " + std::to_string(t.back()) + " s (times must increase)");
    }
    t.push_back(v[0]);
  }
  return t;
}

void WriteTimes(const std::string& path, const std::vector<double>& times) {
  auto out = OpenOut(path);
  out << std::scientific << std::setprecision(6);
  for (double t : times) out << t << "\n";
}

Poses ReadKittiPoses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open pose file");
  Poses poses;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    auto v = ParseNumbers(line, path, lineno);
    if (v.empty()) continue;
    if (v.size() != 12) {
      throw IoError(path + ":" + std::to_string(lineno) + ": KITTI pose needs 12 numbers, got " +
                    std::to_string(v.size()));
    }
    poses.push_back(PoseFromRow(v));
  }
  return poses;
}

std::string FormatKittiPose(const Eigen::Isometry3d& T) {
  std::ostringstream os;
  os << std::setprecision(9) << std::scientific;
  const Eigen::Matrix4d m = T.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) os << (r || c ? " " : "") << m(r, c);
  return os.str();
}

void WriteKittiPoses(const std::string& path, const Poses& poses) {
  auto out = OpenOut(path);
  for (const auto& T : poses) out << FormatKittiPose(T) << "\n";
}

Poses ReadTumPoses(const std::string& path, std::vector<double>* times) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open pose file");
  Poses poses;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    auto v = ParseNumbers(line, path, lineno);
    if (v.size() != 8)
      throw IoError(path + ":" + std::to_string(lineno) + ": TUM pose needs 8 numbers");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(v[7], v[4], v[5], v[6]).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(T);
    if (times) times->push_back(v[0]);
  }
  return poses;
}

void WriteTumPoses(const std::string& path, const Poses& poses, const std::vector<double>& times) {
  auto out = OpenOut(path);
  out << std::setprecision(9);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Quaterniond q(poses[i].linear());
    const Eigen::Vector3d t = poses[i].translation();
    out << (i < times.size() ? times[i] : 0.1 * i) << " " << t.x() << " " << t.y() << " " << t.z()
        << " " << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
  }
}

KittiDataset::KittiDataset(const std::string& dir) : dir_(dir) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw IoError(dir + ": dataset folder does not exist");
  const fs::path left = FirstExisting(root, {"image_0", "image_l"});
  const fs::path right = FirstExisting(root, {"image_1", "image_r"});
  if (left.empty()) throw IoError(dir + ": missing image_0/ (left images)");
  if (right.empty()) throw IoError(dir + ": missing image_1/ (right images)");
  left_files_ = SortedPngs(left);
  right_files_ = SortedPngs(right);
  if (left_files_.empty()) throw IoError(left.string() + ": no PNG images");
  if (left_files_.size() != right_files_.size()) {
    throw IoError(dir + ": " + std::to_string(left_files_.size()) + " left but " +
                  std::to_string(right_files_.size()) + " right images");
  }
  calib_ = ReadCalib((root / "calib.txt").string());
  const cv::Mat first = ReadGrey(left_files_[0]);
  calib_.width = first.cols;
  calib_.height = first.rows;
  if (fs::exists(root / "times.txt")) {
    times_ = ReadTimes((root / "times.txt").string());
    if (times_.size() < left_files_.size()) {
      throw IoError((root / "times.txt").string() + ": " + std::to_string(times_.size()) +
                    " times for " + std::to_string(left_files_.size()) + " frames");
    }
    times_.resize(left_files_.size());
  } else {
    for (std::size_t i = 0; i < left_files_.size(); ++i) times_.push_back(0.1 * i);
  }
  if (fs::exists(root / "poses.txt")) {
    poses_ = ReadKittiPoses((root / "poses.txt").string());
    if (poses_.size() < left_files_.size()) {
      throw IoError((root / "poses.txt").string() + ": " + std::to_string(poses_.size()) +
                    " poses for " + std::to_string(left_files_.size()) + " frames");
    }
    poses_.resize(left_files_.size());
  }
}

StereoPair KittiDataset::Load(std::size_t i) const {
  if (i >= size()) throw IoError(dir_ + ": frame " + std::to_string(i) + " out of range");
  StereoPair p;
  p.frame_seq = i;
  p.t_ns = static_cast<std::int64_t>(std::llround(times_[i] * 1e9));
  p.left = ReadGrey(left_files_[i]);
  p.right = ReadGrey(right_files_[i]);
  if (p.left.size() != p.right.size()) {
    throw IoError(right_files_[i] + ": size differs from its left image " + left_files_[i]);
  }
  if (p.left.cols != calib_.width || p.left.rows != calib_.height) {
    throw IoError(left_files_[i] + ": size " + std::to_string(p.left.cols) + "x" +
                  std::to_string(p.left.rows) + " differs from the first frame");
  }
  return p;
}

std::optional<std::string> SharedDataDir() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("COGMAP_SHARED_DATA")) candidates.push_back(env);
  candidates.push_back("../shared/data");
  for (const auto& c : candidates) {
    if (fs::is_directory(fs::path(c) / "kitti")) return fs::absolute(c).lexically_normal().string();
  }
  // CI sets this (scripts/test.sh): there, tests that need the data must fail, not skip.
  const char* require = std::getenv("COGMAP_REQUIRE_DATA");
  if (require && std::string(require) == "1") {
    std::string tried;
    for (const auto& c : candidates) tried += (tried.empty() ? "" : ", ") + c;
    throw IoError("COGMAP_REQUIRE_DATA=1 but no shared data (a folder with kitti/) at " + tried);
  }
  return std::nullopt;
}

}  // namespace cogmap::io
