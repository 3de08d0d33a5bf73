#include "cogmap/localview/view_geometry.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/hal/hal.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace cogmap::localview {

void ReadOptions(config::Reader& r, GeometryOptions* o) {
  r.Get("verify", &o->verify);
  r.Get("max_features", &o->max_features, 50, 20000);
  r.Get("max_stored", &o->max_stored, 10, 20000);
  r.Get("fast_threshold", &o->fast_threshold, 1, 100);
  r.Get("orb_levels", &o->orb_levels, 1, 12);
  r.Get("quick_levels", &o->quick_levels, 0, 12);
  r.Get("quick_fast_threshold", &o->quick_fast_threshold, 1, 100);
  r.Get("quick_features", &o->quick_features, 50, 20000);
  r.GetEnum("refine_corners", &o->refine_corners,
            {{"all", CornerRefinement::kAll},
             {"used", CornerRefinement::kUsed},
             {"none", CornerRefinement::kNone}});
  r.Get("stereo_patch", &o->stereo_patch, 3, 31);
  r.Get("min_depth_m", &o->min_depth_m, 0.1, 1000.0);
  r.Get("max_depth_m", &o->max_depth_m, 0.2, 10000.0);
  r.Get("store_every", &o->store_every, 1, 100);
  r.Get("stereo_max_cost", &o->stereo_max_cost, 0.0, 4.0);
  r.Get("stereo_uniqueness", &o->stereo_uniqueness, 0.0, 1.0);
  r.Get("match_ratio", &o->match_ratio, 0.0, 1.0);
  r.Get("max_hamming", &o->max_hamming, 1, 256);
  r.Get("guided_radius_px", &o->guided_radius_px, 0.5, 100.0);
  r.Get("max_hamming_guided", &o->max_hamming_guided, 1, 256);
  r.Get("ransac_reprojection_px", &o->ransac_reprojection_px, 0.1, 50.0);
  r.Get("ransac_iterations", &o->ransac_iterations, 10, 100000);
  r.GetEnum("ransac_solver", &o->ransac_solver,
            {{"ap3p", RansacSolver::kAp3p},
             {"epnp", RansacSolver::kEpnp},
             {"prosac", RansacSolver::kProsac}});
  r.Get("min_inliers", &o->min_inliers, 6, 100000);
  r.Get("min_inlier_ratio", &o->min_inlier_ratio, 0.0, 1.0);
  r.Get("max_rms_px", &o->max_rms_px, 0.01, 50.0);
  r.Get("max_translation_m", &o->max_translation_m, 0.0, 1000.0);
  r.Get("max_height_m", &o->max_height_m, 0.0, 1000.0);
  r.Get("max_tilt_rad", &o->max_tilt_rad, 0.0, 3.2);
  if (o->stereo_patch % 2 == 0) r.Fail("stereo_patch", "must be odd");
  if (o->max_depth_m <= o->min_depth_m) r.Fail("max_depth_m", "must be greater than min_depth_m");
  if (o->max_stored > o->max_features) r.Fail("max_stored", "must not exceed max_features");
}

namespace {

// 1 - zero-mean normalised cross-correlation of `patch` (n x n, float) with every n-wide window
// of `strip` (n rows, float), left to right: robust to the two cameras' different gains. The
// window sums come from running column sums, so only the cross term costs n^2 per window.
std::vector<float> ZnccCosts(const cv::Mat& patch, const cv::Mat& strip) {
  const int n = patch.rows, w = strip.cols, windows = w - n + 1;
  std::vector<double> col(w, 0.0), col2(w, 0.0);
  for (int y = 0; y < n; ++y) {
    const float* q = strip.ptr<float>(y);
    for (int x = 0; x < w; ++x) col[x] += q[x], col2[x] += q[x] * q[x];
  }
  double sp = 0, spp = 0;
  for (int y = 0; y < n; ++y) {
    const float* p = patch.ptr<float>(y);
    for (int x = 0; x < n; ++x) sp += p[x], spp += p[x] * p[x];
  }
  const double m = n * n, vp = spp - sp * sp / m;
  std::vector<float> cost(static_cast<std::size_t>(std::max(0, windows)), 2.0f);
  // Cross terms of every window at once: the inner loop runs along the strip (vectorised).
  std::vector<float> cross(cost.size(), 0.0f);
  for (int y = 0; y < n; ++y) {
    const float* p = patch.ptr<float>(y);
    for (int x = 0; x < n; ++x) {
      const float px = p[x];
      const float* q = strip.ptr<float>(y) + x;
      for (int k = 0; k < windows; ++k) cross[k] += px * q[k];
    }
  }
  double ss = 0, sss = 0;
  for (int x = 0; x < n; ++x) ss += col[x], sss += col2[x];
  for (int k = 0; k < windows; ++k) {
    if (k > 0) {
      ss += col[k + n - 1] - col[k - 1];
      sss += col2[k + n - 1] - col2[k - 1];
    }
    const double vs = sss - ss * ss / m;
    if (vp > 1e-6 && vs > 1e-6) {
      cost[k] = static_cast<float>(1.0 - (cross[k] - sp * ss / m) / std::sqrt(vp * vs));
    }
  }
  return cost;
}

// Disparity of left point p by ZNCC along the same (sub-pixel) row of `right`, refined by a
// parabola through the three costs around the minimum; NaN when ambiguous or out of range.
// Patches are sampled at p's sub-pixel position, so the disparity belongs to p.
double StereoDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Point2f& p, double fb,
                       const GeometryOptions& o) {
  const int h = o.stereo_patch / 2;
  if (p.y - h < 1 || p.y + h >= left.rows - 1 || p.x - h < 1 || p.x + h >= left.cols - 1) {
    return NAN;
  }
  // The depth range in disparities of this camera (half resolution searches half as far).
  const int d_max =
      std::min(static_cast<int>(std::ceil(fb / o.min_depth_m)), static_cast<int>(p.x) - h - 1);
  const int d_min = static_cast<int>(std::floor(fb / o.max_depth_m));
  if (d_max - d_min < 3) return NAN;
  cv::Mat patch, strip;
  cv::getRectSubPix(left, cv::Size(2 * h + 1, 2 * h + 1), p, patch, CV_32F);
  // The strip holds the windows of disparities d_max .. d_min (left to right).
  const int w = d_max - d_min + 2 * h + 1;
  const cv::Point2f centre(p.x - 0.5f * static_cast<float>(d_max + d_min), p.y);
  cv::getRectSubPix(right, cv::Size(w, 2 * h + 1), centre, strip, CV_32F);
  // cost[k] belongs to disparity d_max - k.
  const std::vector<float> cost = ZnccCosts(patch, strip);
  const int best = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  const float c0 = cost[best];
  const int last = static_cast<int>(cost.size()) - 1;
  if (c0 > o.stereo_max_cost || best == 0 || best == last) return NAN;
  float other = 1e9f;
  for (int k = 0; k <= last; ++k) {
    if (std::abs(k - best) > 2) other = std::min(other, cost[k]);
  }
  if (c0 >= o.stereo_uniqueness * other) return NAN;
  const double cm = cost[best - 1], cp = cost[best + 1];
  const double denom = cm - 2.0 * c0 + cp;
  const double sub = denom > 1e-12 ? 0.5 * (cm - cp) / denom : 0.0;
  // Increasing k is decreasing disparity.
  return static_cast<double>(d_max - best) - sub;
}

// Corner positions refined to sub-pixel at full resolution: ORB places a corner found on a
// coarse pyramid level only to that level's pixel, and the same corner seen from another
// distance is found on another level, which would bias every registration by a pixel.
void RefineCorners(const cv::Mat& image, std::vector<cv::Point2f>* pts) {
  if (pts->empty()) return;
  const std::vector<cv::Point2f> before = *pts;
  cv::cornerSubPix(image, *pts, cv::Size(3, 3), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.01));
  for (std::size_t i = 0; i < pts->size(); ++i) {
    // A corner that wanders off was not a corner at this scale: keep ORB's position.
    if (cv::norm((*pts)[i] - before[i]) >= 1.5) (*pts)[i] = before[i];
  }
}

cv::Ptr<cv::ORB> MakeOrb(const GeometryOptions& o) {
  return cv::ORB::create(o.max_features, 1.2f, o.orb_levels, 31, 0, 2, cv::ORB::FAST_SCORE, 31,
                         o.fast_threshold);
}

}  // namespace

ViewFeatures ExtractFeatures(const cv::Mat& left, const GeometryOptions& o) {
  if (left.type() != CV_8UC1) throw std::invalid_argument("ExtractFeatures: need CV_8UC1");
  std::vector<cv::KeyPoint> kps;
  cv::Mat descriptors;
  MakeOrb(o)->detectAndCompute(left, cv::noArray(), kps, descriptors);
  // Strongest first, so a stored subset keeps the most repeatable corners; stable_sort keeps
  // the order deterministic among equals.
  std::vector<int> order(kps.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return kps[a].response > kps[b].response; });
  ViewFeatures f;
  f.descriptors = cv::Mat(static_cast<int>(kps.size()), descriptors.cols, descriptors.type());
  for (std::size_t i = 0; i < order.size(); ++i) {
    descriptors.row(order[i]).copyTo(f.descriptors.row(static_cast<int>(i)));
    f.pixels.push_back(kps[order[i]].pt);
  }
  if (o.refine_corners == CornerRefinement::kAll) RefineCorners(left, &f.pixels);
  f.image = left;
  return f;
}

ViewFeatures ExtractQuickFeatures(const cv::Mat& left, const GeometryOptions& o) {
  GeometryOptions quick = o;
  quick.orb_levels = std::max(1, o.quick_levels);
  quick.fast_threshold = o.quick_fast_threshold;
  quick.max_features = o.quick_features;
  return ExtractFeatures(left, quick);
}

ViewFeatures StoredFeatures(const ViewFeatures& f, const cv::Mat& left, const cv::Mat& right,
                            const io::StereoCalib& cam, const GeometryOptions& o) {
  if (right.type() != CV_8UC1 || left.size() != right.size()) {
    throw std::invalid_argument("StoredFeatures: need two CV_8UC1 images of one size");
  }
  ViewFeatures out;
  const double fb = cam.fx * cam.baseline;
  const bool refine = o.refine_corners == CornerRefinement::kUsed;
  // In chunks of max_stored candidates, strongest first: only the corners that may be stored
  // are refined (most of them get a depth).
  for (std::size_t begin = 0; begin < f.size() && static_cast<int>(out.size()) < o.max_stored;
       begin += static_cast<std::size_t>(o.max_stored)) {
    const std::size_t end = std::min(f.size(), begin + static_cast<std::size_t>(o.max_stored));
    std::vector<cv::Point2f> chunk(f.pixels.begin() + begin, f.pixels.begin() + end);
    if (refine) RefineCorners(left, &chunk);
    for (std::size_t i = begin; i < end && static_cast<int>(out.size()) < o.max_stored; ++i) {
      const cv::Point2f& px = chunk[i - begin];
      const double d = StereoDisparity(left, right, px, fb, o);
      if (!(std::isfinite(d) && d > 0.0)) continue;
      const double z = fb / d;
      if (z < o.min_depth_m || z > o.max_depth_m) continue;
      out.pixels.push_back(px);
      out.points.emplace_back(static_cast<float>((px.x - cam.cx) * z / cam.fx),
                              static_cast<float>((px.y - cam.cy) * z / cam.fy),
                              static_cast<float>(z));
      out.descriptors.push_back(f.descriptors.row(static_cast<int>(i)));
    }
  }
  return out;
}

namespace {

cv::Matx33d CameraMatrix(const io::StereoCalib& cam) {
  return {cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0};
}

// Hamming distances of every stored descriptor to every current one, keeping the best two
// (lowest index first among equals). ORB descriptors are 32 bytes: four 64-bit popcounts,
// with the popcnt instruction where the CPU has it (the same integers either way).
#if defined(__GNUC__) && defined(__x86_64__)
__attribute__((target_clones("popcnt", "default")))
#endif
void BestTwo(const cv::Mat& stored, const cv::Mat& current, std::vector<cv::Vec4i>* out) {
  out->assign(stored.rows, cv::Vec4i(-1, 1 << 20, -1, 1 << 20));
  for (int i = 0; i < stored.rows; ++i) {
    std::uint64_t a[4];
    std::memcpy(a, stored.ptr(i), 32);
    int b0 = 1 << 20, b1 = 1 << 20, j0 = -1, j1 = -1;
    for (int j = 0; j < current.rows; ++j) {
      std::uint64_t b[4];
      std::memcpy(b, current.ptr(j), 32);
      const int d = __builtin_popcountll(a[0] ^ b[0]) + __builtin_popcountll(a[1] ^ b[1]) +
                    __builtin_popcountll(a[2] ^ b[2]) + __builtin_popcountll(a[3] ^ b[3]);
      if (d < b0) {
        b1 = b0, j1 = j0, b0 = d, j0 = j;
      } else if (d < b1) {
        b1 = d, j1 = j;
      }
    }
    (*out)[i] = cv::Vec4i(j0, b0, j1, b1);
  }
}

// Stored index -> current index pairs passing the ratio test and the distance cap, with their
// descriptor distances in `distances`.
std::vector<std::pair<int, int>> MatchDescriptors(const ViewFeatures& stored,
                                                  const ViewFeatures& current,
                                                  const GeometryOptions& o,
                                                  std::vector<int>* distances) {
  std::vector<std::pair<int, int>> out;
  if (stored.descriptors.empty() || current.descriptors.rows < 2) return out;
  std::vector<cv::Vec4i> best;
  BestTwo(stored.descriptors, current.descriptors, &best);
  std::vector<int> used(current.size(), -1);
  for (int i = 0; i < static_cast<int>(best.size()); ++i) {
    const cv::Vec4i& m = best[i];
    if (m[0] < 0 || m[1] > o.max_hamming || m[1] >= o.match_ratio * m[3]) continue;
    if (used[m[0]] >= 0) continue;  // one current keypoint serves one stored point
    used[m[0]] = i;
    out.emplace_back(i, m[0]);
    distances->push_back(m[1]);
  }
  return out;
}

Eigen::Isometry3d IsometryOf(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R(r, c);
    T.translation()(r) = tvec(r);
  }
  return T;
}

// 6-vector [t, r] of T_view_cur relative to `base` (right perturbation).
Eigen::Matrix<double, 6, 1> Tangent(const Eigen::Isometry3d& base, const Eigen::Isometry3d& T) {
  Eigen::Matrix<double, 6, 1> x;
  x.head<3>() = T.translation();
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(base.linear().transpose() * T.linear()));
  x.tail<3>() = aa.angle() * aa.axis();
  return x;
}

// Covariance of T_view_cur from the reprojection Jacobian of the inliers: sigma^2 (J^T J)^-1 in
// (rvec, tvec) of T_cur_view, carried to T_view_cur's [t, r] by numeric differentiation.
Eigen::Matrix<double, 6, 6> PoseCovariance(const std::vector<cv::Point3f>& obj,
                                           const std::vector<cv::Point2f>& img,
                                           const cv::Vec3d& rvec, const cv::Vec3d& tvec,
                                           const io::StereoCalib& cam, double* rms) {
  std::vector<cv::Point2f> proj;
  cv::Mat J;
  cv::projectPoints(obj, rvec, tvec, CameraMatrix(cam), cv::noArray(), proj, J);
  double ss = 0.0;
  for (std::size_t i = 0; i < img.size(); ++i) {
    const cv::Point2f e = proj[i] - img[i];
    ss += e.x * e.x + e.y * e.y;
  }
  *rms = std::sqrt(ss / std::max<std::size_t>(1, img.size()));
  const double dof = std::max(1.0, 2.0 * static_cast<double>(img.size()) - 6.0);
  const double sigma2 = std::max(ss / dof, 0.25 * 0.25);  // a quarter pixel at least
  Eigen::MatrixXd Je(J.rows, 6);
  for (int r = 0; r < J.rows; ++r) {
    for (int c = 0; c < 6; ++c) Je(r, c) = J.at<double>(r, c);  // columns: rvec, tvec
  }
  const Eigen::Matrix<double, 6, 6> info = Je.transpose() * Je;
  const Eigen::Matrix<double, 6, 6> cov_params = sigma2 * info.inverse();
  // d [t, r](T_view_cur) / d (rvec, tvec).
  const Eigen::Isometry3d T0 = IsometryOf(rvec, tvec).inverse();
  Eigen::Matrix<double, 6, 6> D;
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    cv::Vec3d r = rvec, t = tvec;
    if (k < 3)
      r[k] += h;
    else
      t[k - 3] += h;
    D.col(k) = (Tangent(T0, IsometryOf(r, t).inverse()) - Tangent(T0, T0)) / h;
  }
  return D * cov_params * D.transpose();
}

// Keypoint indices bucketed on a grid of `cell`-sized squares (cell (x / cell, y / cell),
// truncated), each bucket in ascending index order: a flat table, not a map of buckets.
class KeypointGrid {
 public:
  KeypointGrid(const std::vector<cv::Point2f>& pixels, double cell) : cell_(cell) {
    std::vector<int> gx(pixels.size()), gy(pixels.size());
    for (std::size_t j = 0; j < pixels.size(); ++j) {
      gx[j] = Cell(pixels[j].x), gy[j] = Cell(pixels[j].y);
      x0_ = std::min(x0_, gx[j]), x1_ = std::max(x1_, gx[j]);
      y0_ = std::min(y0_, gy[j]), y1_ = std::max(y1_, gy[j]);
    }
    if (pixels.empty()) return;
    width_ = x1_ - x0_ + 1;
    start_.assign(static_cast<std::size_t>(width_) * (y1_ - y0_ + 1) + 1, 0);
    for (std::size_t j = 0; j < pixels.size(); ++j) ++start_[Index(gx[j], gy[j]) + 1];
    for (std::size_t b = 1; b < start_.size(); ++b) start_[b] += start_[b - 1];
    items_.resize(pixels.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t j = 0; j < pixels.size(); ++j) {
      items_[fill[Index(gx[j], gy[j])]++] = static_cast<int>(j);
    }
  }
  int Cell(float v) const { return static_cast<int>(v / cell_); }
  // The keypoints of bucket (gx, gy); none outside the occupied range.
  cv::Range Bucket(int gx, int gy) const {
    if (width_ == 0 || gx < x0_ || gx > x1_ || gy < y0_ || gy > y1_) return {0, 0};
    const std::size_t b = Index(gx, gy);
    return {start_[b], start_[b + 1]};
  }
  struct Span {
    const int* b;
    const int* e;
    const int* begin() const { return b; }
    const int* end() const { return e; }
  };
  Span At(int gx, int gy) const {
    const cv::Range r = Bucket(gx, gy);
    return {items_.data() + r.start, items_.data() + r.end};
  }

 private:
  std::size_t Index(int gx, int gy) const {
    return static_cast<std::size_t>(gy - y0_) * width_ + (gx - x0_);
  }
  double cell_;
  int x0_ = std::numeric_limits<int>::max(), x1_ = std::numeric_limits<int>::min();
  int y0_ = std::numeric_limits<int>::max(), y1_ = std::numeric_limits<int>::min();
  int width_ = 0;
  std::vector<int> start_, items_;
};

// Stored index -> current index pairs found by projecting every stored point with the pose
// (rvec, tvec) and taking the most similar current keypoint within `radius` px: once RANSAC
// has found the pose, far more points can be matched than the ratio test let through, and the
// refinement averages over all of them.
std::vector<std::pair<int, int>> GuidedMatches(const ViewFeatures& stored,
                                               const ViewFeatures& current, const cv::Vec3d& rvec,
                                               const cv::Vec3d& tvec, const io::StereoCalib& cam,
                                               double radius, int max_hamming) {
  std::vector<cv::Point2f> proj;
  cv::projectPoints(stored.points, rvec, tvec, CameraMatrix(cam), cv::noArray(), proj);
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  const KeypointGrid grid(current.pixels, std::max(1.0, radius));
  std::vector<int> owner(current.size(), -1), owner_dist(current.size(), 1 << 30);
  for (std::size_t i = 0; i < stored.size(); ++i) {
    const cv::Point3f& X = stored.points[i];
    const double z = R(2, 0) * X.x + R(2, 1) * X.y + R(2, 2) * X.z + tvec[2];
    if (z <= 0.1) continue;
    // Far outside the image (or NaN): no keypoint is near it.
    if (!(std::abs(proj[i].x) < 1e6f && std::abs(proj[i].y) < 1e6f)) continue;
    const int cx = grid.Cell(proj[i].x), cy = grid.Cell(proj[i].y);
    int best = -1, best_dist = max_hamming + 1;
    for (int gy = cy - 1; gy <= cy + 1; ++gy) {
      for (int gx = cx - 1; gx <= cx + 1; ++gx) {
        for (const int j : grid.At(gx, gy)) {
          if (cv::norm(current.pixels[j] - proj[i]) > radius) continue;
          const int d =
              cv::hal::normHamming(stored.descriptors.ptr<uchar>(static_cast<int>(i)),
                                   current.descriptors.ptr<uchar>(j), stored.descriptors.cols);
          if (d < best_dist) best = j, best_dist = d;
        }
      }
    }
    if (best >= 0 && best_dist < owner_dist[best])
      owner[best] = static_cast<int>(i), owner_dist[best] = best_dist;
  }
  std::vector<std::pair<int, int>> out;
  for (std::size_t j = 0; j < current.size(); ++j) {
    if (owner[j] >= 0) out.emplace_back(owner[j], static_cast<int>(j));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Levenberg-Marquardt on the correspondences, dropping those off by more than `threshold` px
// and refining again; fills the inlier points.
void RefineOnInliers(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
                     const io::StereoCalib& cam, double threshold, cv::Vec3d* rvec, cv::Vec3d* tvec,
                     std::vector<cv::Point3f>* obj_in, std::vector<cv::Point2f>* img_in) {
  obj_in->clear();
  img_in->clear();
  if (obj.empty()) return;  // no guided match: nothing to refine (the caller refuses)
  for (int round = 0; round < 2; ++round) {
    std::vector<cv::Point2f> proj;
    cv::projectPoints(obj, *rvec, *tvec, CameraMatrix(cam), cv::noArray(), proj);
    obj_in->clear();
    img_in->clear();
    for (std::size_t i = 0; i < obj.size(); ++i) {
      if (cv::norm(proj[i] - img[i]) > threshold) continue;
      obj_in->push_back(obj[i]);
      img_in->push_back(img[i]);
    }
    if (obj_in->size() < 6) return;
    cv::solvePnPRefineLM(*obj_in, *img_in, CameraMatrix(cam), cv::noArray(), *rvec, *tvec);
  }
}

// Squared reprojection errors below thr2 (points in front of the camera) under x_cur = R X + t.
int CountInliers(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
                 const cv::Matx33d& R, const cv::Vec3d& t, const io::StereoCalib& cam, double thr2,
                 std::vector<int>* inliers) {
  if (inliers) inliers->clear();
  int n = 0;
  for (std::size_t i = 0; i < obj.size(); ++i) {
    const cv::Vec3d X(obj[i].x, obj[i].y, obj[i].z);
    const cv::Vec3d x = R * X + t;
    if (!(x[2] > 0.1)) continue;  // written so that a NaN pose counts nothing
    const double du = cam.fx * x[0] / x[2] + cam.cx - img[i].x;
    const double dv = cam.fy * x[1] / x[2] + cam.cy - img[i].y;
    if (!(du * du + dv * dv <= thr2)) continue;
    ++n;
    if (inliers) inliers->push_back(static_cast<int>(i));
  }
  return n;
}

// RANSAC over AP3P hypotheses (3 points, up to 4 poses each, every pose scored on all
// correspondences) whose samples come from the best matches in `order` first (PROSAC): the
// pool starts at the 8 best and grows by one correspondence per hypothesis, so a view that
// registers is usually found within a few dozen hypotheses, and after |obj| - 8 of them
// sampling is uniform, as in plain RANSAC.
// Stops when another hypothesis is unlikely to find more inliers (confidence 0.999). A fixed
// LCG seed: a replay draws the same samples.
bool ProsacPnp(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
               const std::vector<int>& order, const io::StereoCalib& cam, const GeometryOptions& o,
               cv::Vec3d* rvec, cv::Vec3d* tvec, std::vector<int>* inliers) {
  const int n = static_cast<int>(obj.size());
  if (n < 4) return false;
  const double thr2 = o.ransac_reprojection_px * o.ransac_reprojection_px;
  cv::RNG rng(0x5eed);
  int best = 0, pool = std::min(n, 8);
  std::vector<cv::Point3f> o3(3);
  std::vector<cv::Point2f> i3(3);
  std::vector<cv::Mat> rvecs, tvecs;
  for (int it = 0; it < o.ransac_iterations; ++it) {
    if (best > 0) {  // the standard stop, on the overall inlier ratio
      const double w = static_cast<double>(best) / n;
      const double miss = 1.0 - w * w * w;
      if (miss <= 0.0 || it >= std::log(1e-3) / std::log(miss)) break;
    }
    int s[3];
    for (int k = 0; k < 3; ++k) {
      do {
        s[k] = static_cast<int>(rng.uniform(0, pool));
      } while ((k > 0 && s[k] == s[0]) || (k > 1 && s[k] == s[1]));
      o3[k] = obj[order[s[k]]];
      i3[k] = img[order[s[k]]];
    }
    const int solutions =
        cv::solveP3P(o3, i3, CameraMatrix(cam), cv::noArray(), rvecs, tvecs, cv::SOLVEPNP_AP3P);
    for (int k = 0; k < solutions; ++k) {
      cv::Mat r64, t64;
      rvecs[k].convertTo(r64, CV_64F);
      tvecs[k].convertTo(t64, CV_64F);
      const cv::Vec3d r(r64.ptr<double>()), t(t64.ptr<double>());
      cv::Matx33d R;
      cv::Rodrigues(r, R);
      const int count = CountInliers(obj, img, R, t, cam, thr2, nullptr);
      if (count > best) best = count, *rvec = r, *tvec = t;
    }
    if (pool < n) ++pool;
  }
  if (best < 6) return false;
  cv::Matx33d R;
  cv::Rodrigues(*rvec, R);
  CountInliers(obj, img, R, *tvec, cam, thr2, inliers);
  // A pose from three points is only as good as they are: refined on the inliers (as
  // solvePnPRansac does) before it guides the matching, and the inliers counted again.
  std::vector<cv::Point3f> obj_in;
  std::vector<cv::Point2f> img_in;
  for (const int i : *inliers) obj_in.push_back(obj[i]), img_in.push_back(img[i]);
  cv::Vec3d r = *rvec, t = *tvec;
  cv::solvePnPRefineLM(obj_in, img_in, CameraMatrix(cam), cv::noArray(), r, t);
  if (cv::checkRange(r) && cv::checkRange(t)) *rvec = r, *tvec = t;
  cv::Rodrigues(*rvec, R);
  CountInliers(obj, img, R, *tvec, cam, thr2, inliers);
  return true;
}

// Reasons a registered transform cannot be a vehicle's relative pose.
std::string Implausible(const Eigen::Isometry3d& T, const GeometryOptions& o) {
  const Eigen::Vector3d t = T.translation();
  if (t.norm() > o.max_translation_m) return "translation too large";
  if (std::abs(t.y()) > o.max_height_m) return "height change too large";
  // Camera y is down: relative pitch turns z towards y, roll turns x towards y.
  const Eigen::Matrix3d R = T.linear();
  const double pitch = std::asin(std::clamp(R(1, 2), -1.0, 1.0));
  const double roll = std::asin(std::clamp(R(1, 0), -1.0, 1.0));
  if (std::abs(pitch) > o.max_tilt_rad || std::abs(roll) > o.max_tilt_rad) return "tilted";
  return "";
}

}  // namespace

Registration Register(const ViewFeatures& stored, const ViewFeatures& current,
                      const io::StereoCalib& cam, const GeometryOptions& o) {
  Registration reg;
  std::vector<int> distances;
  const auto pairs = MatchDescriptors(stored, current, o, &distances);
  reg.matches = static_cast<int>(pairs.size());
  if (reg.matches < o.min_inliers) {
    reg.reason = "too few matches";
    return reg;
  }
  std::vector<cv::Point3f> obj;
  std::vector<cv::Point2f> img;
  for (const auto& [s, c] : pairs) {
    obj.push_back(stored.points[s]);
    img.push_back(current.pixels[c]);
  }
  cv::Vec3d rvec, tvec;
  std::vector<int> inl;
  bool found = false;
  if (o.ransac_solver == RansacSolver::kProsac) {
    // Best descriptor distance first; stable, so ties keep the stored order.
    std::vector<int> order(pairs.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return distances[a] < distances[b]; });
    found = ProsacPnp(obj, img, order, cam, o, &rvec, &tvec, &inl);
  } else {
    cv::setRNGSeed(1);  // RANSAC's sampling, so a replay draws the same hypotheses
    found = cv::solvePnPRansac(
        obj, img, CameraMatrix(cam), cv::noArray(), rvec, tvec, false, o.ransac_iterations,
        o.ransac_reprojection_px, 0.999, inl,
        o.ransac_solver == RansacSolver::kAp3p ? cv::SOLVEPNP_AP3P : cv::SOLVEPNP_EPNP);
  }
  reg.inliers = static_cast<int>(inl.size());
  if (!found || reg.inliers < o.min_inliers ||
      reg.inliers < o.min_inlier_ratio * static_cast<double>(reg.matches)) {
    reg.reason = "too few inliers";
    return reg;
  }
  std::vector<cv::Point3f> obj_in;
  std::vector<cv::Point2f> img_in;
  const auto guided =
      GuidedMatches(stored, current, rvec, tvec, cam, o.guided_radius_px, o.max_hamming_guided);
  obj.clear();
  img.clear();
  for (const auto& [s, c] : guided) {
    obj.push_back(stored.points[s]);
    img.push_back(current.pixels[c]);
  }
  // The measurement rests on these corners: refine them (only them) before the final fit.
  if (o.refine_corners == CornerRefinement::kUsed && !current.image.empty()) {
    RefineCorners(current.image, &img);
  }
  RefineOnInliers(obj, img, cam, o.ransac_reprojection_px, &rvec, &tvec, &obj_in, &img_in);
  reg.inliers = static_cast<int>(obj_in.size());
  if (reg.inliers < o.min_inliers) {
    reg.reason = "too few inliers after refinement";
    return reg;
  }
  reg.T_view_cur = IsometryOf(rvec, tvec).inverse();
  reg.covariance = PoseCovariance(obj_in, img_in, rvec, tvec, cam, &reg.rms_px);
  if (reg.rms_px > o.max_rms_px) {
    reg.reason = "reprojection error too large";
    return reg;
  }
  reg.reason = Implausible(reg.T_view_cur, o);
  reg.ok = reg.reason.empty();
  return reg;
}

void FeaturesToBytes(const ViewFeatures& f, std::string* points, std::string* descriptors) {
  static_assert(sizeof(float) == 4, "float must be 32-bit");
  points->resize(f.points.size() * 3 * sizeof(float));
  char* p = points->data();
  for (const cv::Point3f& x : f.points) {
    for (const float v : {x.x, x.y, x.z}) {
      std::uint32_t bits;
      std::memcpy(&bits, &v, 4);
      for (int b = 0; b < 4; ++b) *p++ = static_cast<char>((bits >> (8 * b)) & 0xffu);
    }
  }
  const cv::Mat d = f.descriptors.isContinuous() ? f.descriptors : f.descriptors.clone();
  descriptors->assign(reinterpret_cast<const char*>(d.data), d.total() * d.elemSize());
}

ViewFeatures FeaturesFromBytes(const std::string& points, const std::string& descriptors) {
  constexpr std::size_t kDesc = 32;  // ORB
  if (points.size() % 12 != 0 || descriptors.size() != points.size() / 12 * kDesc) {
    throw std::runtime_error("view features: " + std::to_string(points.size()) +
                             " point bytes do not fit " + std::to_string(descriptors.size()) +
                             " descriptor bytes");
  }
  ViewFeatures f;
  const std::size_t n = points.size() / 12;
  const auto* p = reinterpret_cast<const unsigned char*>(points.data());
  for (std::size_t i = 0; i < n; ++i) {
    float v[3];
    for (float& x : v) {
      std::uint32_t bits = 0;
      for (int b = 0; b < 4; ++b) bits |= static_cast<std::uint32_t>(*p++) << (8 * b);
      std::memcpy(&x, &bits, 4);
    }
    f.points.emplace_back(v[0], v[1], v[2]);
    f.pixels.emplace_back(0.0f, 0.0f);  // not stored: a stored view only provides 3-D points
  }
  f.descriptors = cv::Mat(static_cast<int>(n), static_cast<int>(kDesc), CV_8U);
  if (n > 0) std::memcpy(f.descriptors.data, descriptors.data(), descriptors.size());
  return f;
}

}  // namespace cogmap::localview
