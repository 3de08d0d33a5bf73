#include <cogmap/bvc/boundary.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace cogmap::bvc {

void ReadOptions(config::Reader& r, DepthOptions* o) {
  r.Get("downscale", &o->downscale, 1, 8);
  r.Get("num_disparities", &o->num_disparities, 16, 256);
  r.Get("block_size", &o->block_size, 5, 31);
  r.Get("pixel_step", &o->pixel_step, 1, 16);
  r.Get("min_depth_m", &o->min_depth_m, 0.1, 100.0);
  r.Get("max_depth_m", &o->max_depth_m, 1.0, 200.0);
  r.Get("camera_height_m", &o->camera_height_m, 0.0, 10.0);
  r.Get("min_height_m", &o->min_height_m, 0.0, 10.0);
  r.Get("max_height_m", &o->max_height_m, 0.0, 50.0);
  if (o->num_disparities % 16 != 0) r.Fail("num_disparities", "must be a multiple of 16");
  if (o->block_size % 2 == 0) r.Fail("block_size", "must be odd");
  if (o->max_depth_m <= o->min_depth_m) r.Fail("max_depth_m", "must exceed min_depth_m");
  if (o->max_height_m <= o->min_height_m) r.Fail("max_height_m", "must exceed min_height_m");
}

void ReadOptions(config::Reader& r, MapOptions* o) {
  r.Get("cell_m", &o->cell_m, 0.05, 2.0);
  r.Get("trail_m", &o->trail_m, 1.0, 500.0);
  r.Get("radius_m", &o->radius_m, 1.0, 200.0);
  r.Get("lag_m", &o->lag_m, 0.0, 200.0);
}

void ReadOptions(config::Reader& r, CodeOptions* o) {
  r.Get("n_directions", &o->n_directions, 4, 720);
  r.Get("n_distances", &o->n_distances, 1, 100);
  r.Get("d_min_m", &o->d_min_m, 0.1, 100.0);
  r.Get("d_max_m", &o->d_max_m, 0.2, 500.0);
  r.Get("sigma0_m", &o->sigma0_m, 0.01, 10.0);
  r.Get("beta_m", &o->beta_m, 0.1, 1000.0);
  r.Get("sigma_dir_rad", &o->sigma_dir_rad, 0.001, 1.0);
  if (o->d_max_m <= o->d_min_m) r.Fail("d_max_m", "must exceed d_min_m");
}

void ReadOptions(config::Reader& r, MatchOptions* o) {
  r.Get("store_every_m", &o->store_every_m, 0.1, 100.0);
  r.Get("cover_m", &o->cover_m, 0.0, 100.0);
  r.Get("cover_fitness", &o->cover_fitness, 0.0, 1.0);
  r.Get("exclude_recent_m", &o->exclude_recent_m, 0.0, 10000.0);
  r.Get("max_vo_distance_m", &o->max_vo_distance_m, 0.0, 10000.0);
  r.Get("candidates", &o->candidates, 1, 100);
  r.Get("rank_by_vo", &o->rank_by_vo);
  r.Get("max_heading_error_rad", &o->max_heading_error_rad, 0.0, M_PI);
  r.Get("min_code_similarity", &o->min_code_similarity, -1.0, 1.0);
  r.Get("min_points", &o->min_points, 1, 100000);
  r.Get("search_xy_m", &o->search_xy_m, 0.0, 50.0);
  r.Get("search_step_m", &o->search_step_m, 0.01, 10.0);
  r.Get("search_yaw_rad", &o->search_yaw_rad, 0.0, 3.2);
  r.Get("search_yaw_step_rad", &o->search_yaw_step_rad, 0.001, 1.0);
  r.Get("inlier_m", &o->inlier_m, 0.01, 10.0);
  r.Get("min_fitness", &o->min_fitness, 0.0, 1.0);
  r.Get("min_margin", &o->min_margin, 0.0, 1.0);
  r.Get("ambiguity_m", &o->ambiguity_m, 0.0, 100.0);
  r.Get("plateau_share", &o->plateau_share, 0.0, 1.0);
  r.Get("max_sigma_along_m", &o->max_sigma_along_m, 0.0, 100.0);
  r.Get("max_relative_yaw_rad", &o->max_relative_yaw_rad, 0.0, M_PI);
  r.Get("opposite_lag_m", &o->opposite_lag_m, 0.0, 200.0);
  r.Get("opposite_near_m", &o->opposite_near_m, 0.1, 200.0);
  r.Get("opposite_radius_m", &o->opposite_radius_m, 1.0, 200.0);
}

void ReadOptions(config::Reader& r, BvcOptions* o) {
  config::Reader depth = r.Child("depth");
  ReadOptions(depth, &o->depth);
  config::Reader map = r.Child("map");
  ReadOptions(map, &o->map);
  config::Reader code = r.Child("code");
  ReadOptions(code, &o->code);
  config::Reader match = r.Child("match");
  ReadOptions(match, &o->match);
}

Points2 BoundaryPoints(const cv::Mat& left, const cv::Mat& right, const io::StereoCalib& calib,
                       const DepthOptions& o) {
  cv::Mat l = left, r = right;
  const double s = 1.0 / o.downscale;
  if (o.downscale > 1) {
    cv::resize(left, l, cv::Size(), s, s, cv::INTER_AREA);
    cv::resize(right, r, cv::Size(), s, s, cv::INTER_AREA);
  }
  // Block matching is a few times faster than SGBM; holes in weak texture do not matter here,
  // the map needs the boundaries' positions, not a dense surface.
  thread_local cv::Ptr<cv::StereoBM> bm;
  if (!bm || bm->getNumDisparities() != o.num_disparities || bm->getBlockSize() != o.block_size) {
    bm = cv::StereoBM::create(o.num_disparities, o.block_size);
    bm->setUniquenessRatio(10);
    bm->setTextureThreshold(10);
    bm->setSpeckleWindowSize(50);
    bm->setSpeckleRange(2);
  }
  cv::Mat disp;  // CV_16S, 1/16 px
  bm->compute(l, r, disp);
  const double fx = calib.fx * s, fy = calib.fy * s, cx = calib.cx * s, cy = calib.cy * s;
  const double fb = fx * calib.baseline;
  Points2 out;
  for (int v = 0; v < disp.rows; v += o.pixel_step) {
    const auto* row = disp.ptr<std::int16_t>(v);
    for (int u = 0; u < disp.cols; u += o.pixel_step) {
      if (row[u] <= 0) continue;
      const double z = fb / (row[u] / 16.0);
      if (z < o.min_depth_m || z > o.max_depth_m) continue;
      const double y = (v - cy) * z / fy;  // camera y points down
      const double height = o.camera_height_m - y;
      if (height < o.min_height_m || height > o.max_height_m) continue;
      const double x = (u - cx) * z / fx;
      out.emplace_back(static_cast<float>(z), static_cast<float>(-x));
    }
  }
  return out;
}

BvcEncoder::BvcEncoder(const CodeOptions& o) : o_(o) {
  const double ratio = std::pow(o.d_max_m / o.d_min_m, 1.0 / std::max(1, o.n_distances - 1));
  for (int j = 0; j < o.n_distances; ++j) distances_.push_back(o.d_min_m * std::pow(ratio, j));
}

double BvcEncoder::bin_rad() const { return 2.0 * M_PI / o_.n_directions; }

std::vector<float> BvcEncoder::Encode(const Points2& points) const {
  const int nd = o_.n_directions, nr = o_.n_distances;
  std::vector<double> rates(static_cast<std::size_t>(nd * nr), 0.0);
  const double bin = bin_rad();
  const int reach = static_cast<int>(std::ceil(3.0 * o_.sigma_dir_rad / bin));
  std::vector<double> dist_gain(static_cast<std::size_t>(nr));
  for (const auto& p : points) {
    const double r = p.norm();
    if (r <= 0.0) continue;
    for (int j = 0; j < nr; ++j) {
      // Tuning width grows with the preferred distance (Hartley et al. 2000).
      const double sigma = o_.sigma0_m * (1.0 + distances_[j] / o_.beta_m);
      const double d = (r - distances_[j]) / sigma;
      dist_gain[j] = d * d < 18.0 ? std::exp(-0.5 * d * d) / sigma : 0.0;
    }
    const double theta = std::atan2(p.y(), p.x());
    const int centre = static_cast<int>(std::lround(theta / bin));
    for (int k = centre - reach; k <= centre + reach; ++k) {
      const double a = (theta - k * bin) / o_.sigma_dir_rad;
      const double g = std::exp(-0.5 * a * a);
      const int i = ((k % nd) + nd) % nd;
      double* row = &rates[static_cast<std::size_t>(i * nr)];
      for (int j = 0; j < nr; ++j) row[j] += g * dist_gain[j];
    }
  }
  const double norm = std::sqrt(std::inner_product(rates.begin(), rates.end(), rates.begin(), 0.0));
  std::vector<float> code(rates.size(), 0.0f);
  if (norm > 0.0) {
    for (std::size_t k = 0; k < rates.size(); ++k) code[k] = static_cast<float>(rates[k] / norm);
  }
  return code;
}

std::vector<float> BvcEncoder::Key(const std::vector<float>& code) const {
  const int nd = o_.n_directions, nr = o_.n_distances;
  std::vector<float> key(static_cast<std::size_t>(nr), 0.0f);
  for (int i = 0; i < nd; ++i) {
    for (int j = 0; j < nr; ++j) key[j] += code[static_cast<std::size_t>(i * nr + j)];
  }
  double norm = 0.0;
  for (float k : key) norm += static_cast<double>(k) * k;
  norm = std::sqrt(norm);
  if (norm > 0.0) {
    for (float& k : key) k = static_cast<float>(k / norm);
  }
  return key;
}

std::pair<int, double> BvcEncoder::BestShift(const std::vector<float>& a,
                                             const std::vector<float>& b, int max_shift) const {
  const int nd = o_.n_directions, nr = o_.n_distances;
  max_shift = std::min(max_shift, nd / 2);
  int best = 0;
  double best_sim = -2.0;
  for (int s = -max_shift; s <= max_shift; ++s) {
    double sim = 0.0;
    for (int i = 0; i < nd; ++i) {
      const float* ra = &a[static_cast<std::size_t>(i * nr)];
      const float* rb = &b[static_cast<std::size_t>((((i - s) % nd + nd) % nd) * nr)];
      for (int j = 0; j < nr; ++j) sim += static_cast<double>(ra[j]) * rb[j];
    }
    if (sim > best_sim) {
      best_sim = sim;
      best = s;
    }
  }
  return {best, best_sim};
}

}  // namespace cogmap::bvc
