// 2-D registration of boundary maps: the stored map becomes a distance field
// (cv::distanceTransform); a correlative search over yaw and translation scores the current cells
// on it (Olson 2009, "Real-time correlative scan matching"), and Gauss-Newton on the field refines
// the best pose.
#include <cogmap/bvc/boundary.h>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace cogmap::bvc {
namespace {

// Field resolution relative to the inlier distance: fine enough that the field's own
// quantisation stays well below an inlier's distance.
constexpr double kCellsPerInlier = 2.5;
// Cells scored per pose of the coarse search (the refinement uses all of them).
constexpr std::size_t kCoarsePoints = 400;
// Half-width of the uncertainty's translation grid, in inlier distances (+-4 m by default):
// farther rivals are the margin's business.
constexpr int kPlateauSteps = 8;

class DistanceField {
 public:
  DistanceField(const Points2& points, double half_extent_m, double res_m)
      : res_(res_m), half_(half_extent_m) {
    const int n = static_cast<int>(std::ceil(2.0 * half_extent_m / res_m)) + 1;
    cv::Mat occupied(n, n, CV_8UC1, cv::Scalar(255));
    for (const auto& p : points) {
      const int u = static_cast<int>(std::lround((p.x() + half_) / res_));
      const int v = static_cast<int>(std::lround((p.y() + half_) / res_));
      if (u >= 0 && v >= 0 && u < n && v < n) occupied.at<std::uint8_t>(v, u) = 0;
    }
    cv::distanceTransform(occupied, field_, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    field_ *= static_cast<float>(res_);
  }
  // The soft inlier score of every pixel for a tolerance (1 on a stored cell, 0 from `tol` on),
  // looked up at the nearest pixel by the correlative search.
  cv::Mat ScoreImage(double tol) const {
    cv::Mat d = field_ / static_cast<float>(tol);
    cv::Mat s = 1.0f - d.mul(d);
    return cv::max(s, 0.0f);
  }
  // The nearest pixel of (x, y), or false outside.
  bool Pixel(double x, double y, int* u, int* v) const {
    *u = static_cast<int>(std::lround((x + half_) / res_));
    *v = static_cast<int>(std::lround((y + half_) / res_));
    return *u >= 0 && *v >= 0 && *u < field_.cols && *v < field_.rows;
  }
  double res() const { return res_; }
  // Distance (m) to the nearest stored cell, bilinear; `far` outside the field.
  double At(double x, double y, double far, Eigen::Vector2d* grad = nullptr) const {
    const double u = (x + half_) / res_, v = (y + half_) / res_;
    const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
    if (u0 < 0 || v0 < 0 || u0 + 1 >= field_.cols || v0 + 1 >= field_.rows) return far;
    const double a = u - u0, b = v - v0;
    const float* r0 = field_.ptr<float>(v0);
    const float* r1 = field_.ptr<float>(v0 + 1);
    const double f00 = r0[u0], f01 = r0[u0 + 1], f10 = r1[u0], f11 = r1[u0 + 1];
    if (grad) {
      (*grad)(0) = ((1 - b) * (f01 - f00) + b * (f11 - f10)) / res_;
      (*grad)(1) = ((1 - a) * (f10 - f00) + a * (f11 - f01)) / res_;
    }
    return (1 - b) * ((1 - a) * f00 + a * f01) + b * ((1 - a) * f10 + a * f11);
  }

 private:
  double res_, half_;
  cv::Mat field_;
};

struct Pose {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

Points2 Transform(const Points2& pts, const Pose& p) {
  const float c = static_cast<float>(std::cos(p.yaw)), s = static_cast<float>(std::sin(p.yaw));
  Points2 out;
  out.reserve(pts.size());
  for (const auto& q : pts) {
    out.emplace_back(c * q.x() - s * q.y() + static_cast<float>(p.x),
                     s * q.x() + c * q.y() + static_cast<float>(p.y));
  }
  return out;
}

// Soft inlier count of points at (tx, ty) + the pixel offsets `pixels` (x, y pixel pairs of the
// rotated points relative to the origin), on a score image.
double Score(const cv::Mat& score, const std::vector<int>& pixels, int tu, int tv) {
  double s = 0.0;
  for (std::size_t k = 0; k < pixels.size(); k += 2) {
    const int u = pixels[k] + tu, v = pixels[k + 1] + tv;
    if (u >= 0 && v >= 0 && u < score.cols && v < score.rows) s += score.at<float>(v, u);
  }
  return s;
}

// Gauss-Newton on the distance field, the cells within two inlier distances taking part.
Pose Refine(const DistanceField& f, const Points2& pts, Pose p, double inlier) {
  for (int it = 0; it < 10; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    for (const auto& q : pts) {
      const double x = c * q.x() - s * q.y() + p.x, y = s * q.x() + c * q.y() + p.y;
      Eigen::Vector2d grad = Eigen::Vector2d::Zero();
      const double d = f.At(x, y, 1e9, &grad);
      if (d > 2.0 * inlier) continue;
      const Eigen::Vector3d J(
          grad(0), grad(1), grad(0) * (-s * q.x() - c * q.y()) + grad(1) * (c * q.x() - s * q.y()));
      H += J * J.transpose();
      g += J * d;
    }
    if (H.determinant() < 1e-9) break;
    const Eigen::Vector3d step = -H.ldlt().solve(g);
    p.x += step(0);
    p.y += step(1);
    p.yaw += step(2);
    if (step.head<2>().norm() < 1e-4 && std::fabs(step(2)) < 1e-5) break;
  }
  return p;
}

Points2 Subsample(const Points2& pts, std::size_t n) {
  if (pts.size() <= n) return pts;
  Points2 out;
  const double stride = static_cast<double>(pts.size()) / n;
  for (std::size_t k = 0; k < n; ++k) out.push_back(pts[static_cast<std::size_t>(k * stride)]);
  return out;
}

// The best soft score per translation of a square grid (half-width n steps around `centre`)
// over the yaws yaw0 + k yaw_step, |k| <= n_yaw, with the yaw that gives it.
struct SearchGrid {
  int n = 0;
  double step = 0.0;
  Pose centre;
  std::vector<double> score, yaw;
  std::size_t Best() const {
    return static_cast<std::size_t>(std::max_element(score.begin(), score.end()) - score.begin());
  }
  Pose At(std::size_t cell) const {
    const int side = 2 * n + 1;
    return {centre.x + (static_cast<int>(cell) / side - n) * step,
            centre.y + (static_cast<int>(cell) % side - n) * step, yaw[cell]};
  }
};

SearchGrid Search(const DistanceField& f, const Points2& pts, const Pose& centre, int n,
                  double step, int n_yaw, double yaw_step, double tol) {
  SearchGrid g{n, step, centre, {}, {}};
  const int side = 2 * n + 1;
  g.score.assign(static_cast<std::size_t>(side * side), 0.0);
  g.yaw.assign(g.score.size(), centre.yaw);
  const cv::Mat score = f.ScoreImage(tol);
  int u0 = 0, v0 = 0;
  f.Pixel(0.0, 0.0, &u0, &v0);
  const int px_step = std::max(1, static_cast<int>(std::lround(step / f.res())));
  g.step = px_step * f.res();  // the grid is the field's pixels
  std::vector<int> pixels;
  for (int k = -n_yaw; k <= n_yaw; ++k) {
    const double yaw = centre.yaw + k * yaw_step;
    pixels.clear();
    for (const auto& q : Transform(pts, {centre.x, centre.y, yaw})) {
      int u = 0, v = 0;
      f.Pixel(q.x(), q.y(), &u, &v);
      pixels.push_back(u - u0);
      pixels.push_back(v - v0);
    }
    for (int a = -n; a <= n; ++a) {
      for (int b = -n; b <= n; ++b) {
        const double s = Score(score, pixels, u0 + a * px_step, v0 + b * px_step);
        const std::size_t cell = static_cast<std::size_t>((a + n) * side + (b + n));
        if (s > g.score[cell]) {
          g.score[cell] = s;
          g.yaw[cell] = yaw;
        }
      }
    }
  }
  return g;
}

// Best score farther than `distance` from the best cell (another place that fits as well).
double Rival(const SearchGrid& g, double distance) {
  const Pose best = g.At(g.Best());
  double rival = 0.0;
  for (std::size_t c = 0; c < g.score.size(); ++c) {
    const Pose p = g.At(c);
    if (std::hypot(p.x - best.x, p.y - best.y) > distance) rival = std::max(rival, g.score[c]);
  }
  return rival;
}

// How far the fit slides: the translations within +-kPlateauSteps inlier distances of `p` (its
// yaw) on the field's pixels, scored as the fine search; those within `share` of the best are
// poses the maps cannot tell apart. Their second moment about the best gives the weak axis and
// the sigmas (with the pixel's quantisation). (A normal matrix of the field's gradient would be
// cheaper, but the gradient is ill-defined on a rasterised boundary, where the registered cells
// lie: on a diagonal corridor its weak axis pointed anywhere; so would a few 1-D profiles, which
// leave the corridor unless they follow it exactly.)
void Plateau(const DistanceField& f, const Points2& pts, const Pose& p, double inlier, double share,
             Registration* out) {
  const int n = static_cast<int>(std::lround(kPlateauSteps * inlier / f.res()));
  const SearchGrid g = Search(f, pts, p, n, f.res(), 0, 0.0, inlier);
  const double floor = (1.0 - share) * g.score[g.Best()];
  const Pose best = g.At(g.Best());
  Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
  int count = 0;
  for (std::size_t c = 0; c < g.score.size(); ++c) {
    if (g.score[c] < floor) continue;
    const Pose q = g.At(c);
    const Eigen::Vector2d d(q.x - best.x, q.y - best.y);
    m += d * d.transpose();
    ++count;
  }
  m /= std::max(1, count);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(m);  // ascending eigenvalues
  const double quantum = g.step * g.step / 12.0;
  out->along_yaw = std::atan2(es.eigenvectors()(1, 1), es.eigenvectors()(0, 1));
  out->sigma_along_m = std::sqrt(std::max(0.0, es.eigenvalues()(1)) + quantum);
  out->sigma_across_m = std::sqrt(std::max(0.0, es.eigenvalues()(0)) + quantum);
}

}  // namespace

Registration Register(const Points2& current, const Points2& stored, double yaw0,
                      const MatchOptions& o, double radius_m) {
  Registration out;
  if (current.empty() || stored.empty()) return out;
  const double inlier = o.inlier_m;
  const DistanceField field(stored, radius_m + o.search_xy_m + 2.0 * o.search_step_m,
                            inlier / kCellsPerInlier);
  const Points2 coarse = Subsample(current, kCoarsePoints);
  const int n_yaw = static_cast<int>(std::floor(o.search_yaw_rad / o.search_yaw_step_rad));
  // Coarse: the whole translation range at search_step_m, scored with a tolerance of one step
  // so that the peak is not missed between grid points; the ambiguity check compares places.
  const SearchGrid wide =
      Search(field, coarse, {0.0, 0.0, yaw0}, static_cast<int>(o.search_xy_m / o.search_step_m),
             o.search_step_m, n_yaw, o.search_yaw_step_rad, o.search_step_m);
  out.margin =
      (wide.score[wide.Best()] - Rival(wide, o.ambiguity_m)) / static_cast<double>(coarse.size());
  // Fine: one coarse step around the best at a quarter step, scored with the inlier distance.
  const SearchGrid fine = Search(field, coarse, wide.At(wide.Best()), 4, o.search_step_m / 4.0, 2,
                                 o.search_yaw_step_rad / 2.0, inlier);
  const Pose p = Refine(field, current, fine.At(fine.Best()), inlier);
  Plateau(field, coarse, p, inlier, o.plateau_share, &out);
  out.x = p.x;
  out.y = p.y;
  out.yaw = WrapAngle(p.yaw);
  std::size_t inliers = 0;
  double sq = 0.0;
  for (const auto& q : Transform(current, p)) {
    const double d = field.At(q.x(), q.y(), 1e9);
    if (d < inlier) {
      ++inliers;
      sq += d * d;
    }
  }
  out.fitness = static_cast<double>(inliers) / static_cast<double>(current.size());
  out.rms_m = inliers ? std::sqrt(sq / static_cast<double>(inliers)) : 0.0;
  out.ok = out.fitness >= o.min_fitness && out.margin >= o.min_margin &&
           (o.max_sigma_along_m <= 0.0 || out.sigma_along_m <= o.max_sigma_along_m);
  return out;
}

}  // namespace cogmap::bvc
