// 2-D registration of boundary maps: the stored map becomes a distance field
// (cv::distanceTransform); a correlative search over yaw and translation scores the current cells
// on it (Olson 2009, "Real-time correlative scan matching"), and Gauss-Newton on the field refines
// the best pose.
#include <cogmap/bvc/boundary.h>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <stdexcept>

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
  // The field of the grid's pixels that hold a stored cell (sorted indices v size + u).
  DistanceField(const std::vector<std::uint32_t>& pixels, const FieldGrid& grid)
      : res_(grid.res_m), half_(grid.half_m) {
    cv::Mat occupied(grid.size, grid.size, CV_8UC1, cv::Scalar(255));
    for (const std::uint32_t k : pixels) occupied.data[k] = 0;  // continuous: one row after another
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

int FloorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }  // b > 0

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

// Each translation's score is the sum of the rotated points' scores in point order (as a sum
// per translation would be; the same doubles), accumulated point by point over the translations
// in a row of the score image: independent sums, one image row at a time, not a chain of
// dependent additions scattered over the image.
SearchGrid Search(const DistanceField& f, const cv::Mat& score, const Points2& pts,
                  const Pose& centre, int n, double step, int n_yaw, double yaw_step) {
  SearchGrid g{n, step, centre, {}, {}};
  const int side = 2 * n + 1;
  g.score.assign(static_cast<std::size_t>(side * side), 0.0);
  g.yaw.assign(g.score.size(), centre.yaw);
  int u0 = 0, v0 = 0;
  f.Pixel(0.0, 0.0, &u0, &v0);
  const int px_step = std::max(1, static_cast<int>(std::lround(step / f.res())));
  g.step = px_step * f.res();  // the grid is the field's pixels
  std::vector<double> sum(g.score.size());
  // The translations k with 0 <= p + (k - n) px_step < limit: [*lo, *hi).
  const auto range = [&](int p, int limit, int* lo, int* hi) {
    *lo = std::max(0, n - FloorDiv(p, px_step));
    *hi = std::min(side, n + FloorDiv(limit - 1 - p, px_step) + 1);
  };
  for (int k = -n_yaw; k <= n_yaw; ++k) {
    const double yaw = centre.yaw + k * yaw_step;
    std::fill(sum.begin(), sum.end(), 0.0);
    for (const auto& q : Transform(pts, {centre.x, centre.y, yaw})) {
      int u = 0, v = 0;
      f.Pixel(q.x(), q.y(), &u, &v);
      int a_lo = 0, a_hi = 0, b_lo = 0, b_hi = 0;
      range(u, score.cols, &a_lo, &a_hi);
      range(v, score.rows, &b_lo, &b_hi);
      for (int b = b_lo; b < b_hi; ++b) {
        const float* row = score.ptr<float>(v + (b - n) * px_step) + u - n * px_step;
        double* s = &sum[static_cast<std::size_t>(b)];
        for (int a = a_lo; a < a_hi; ++a) s[a * side] += row[a * px_step];
      }
    }
    for (std::size_t cell = 0; cell < sum.size(); ++cell) {
      if (sum[cell] > g.score[cell]) {
        g.score[cell] = sum[cell];
        g.yaw[cell] = yaw;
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
void Plateau(const DistanceField& f, const cv::Mat& score, const Points2& pts, const Pose& p,
             double inlier, double share, Registration* out) {
  const int n = static_cast<int>(std::lround(kPlateauSteps * inlier / f.res()));
  const SearchGrid g = Search(f, score, pts, p, n, f.res(), 0, 0.0);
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

PackedMap::PackedMap(const Points2& points, const FieldGrid& grid)
    : grid_(grid), cells_(static_cast<std::uint32_t>(points.size())) {
  if (static_cast<std::uint64_t>(grid.size) * static_cast<std::uint64_t>(grid.size) > UINT32_MAX) {
    throw std::invalid_argument("bvc: the registration's field has too many pixels to index");
  }
  std::vector<std::uint32_t> pixels;
  pixels.reserve(points.size());
  for (const auto& p : points) {  // the pixel the field puts the point on
    const long u = std::lround((p.x() + grid.half_m) / grid.res_m);
    const long v = std::lround((p.y() + grid.half_m) / grid.res_m);
    if (u >= 0 && v >= 0 && u < grid.size && v < grid.size) {
      pixels.push_back(static_cast<std::uint32_t>(v * grid.size + u));
    }
  }
  std::sort(pixels.begin(), pixels.end());
  pixels.erase(std::unique(pixels.begin(), pixels.end()), pixels.end());
  pixels_ = static_cast<std::uint32_t>(pixels.size());
  std::uint32_t last = 0;
  for (const std::uint32_t k : pixels) {
    for (std::uint32_t d = k - last;; d >>= 7) {  // LEB128: 7 bits a byte, low first
      bytes_.push_back(static_cast<char>(d < 0x80 ? d : (d & 0x7f) | 0x80));
      if (d < 0x80) break;
    }
    last = k;
  }
  bytes_.shrink_to_fit();
}

PackedMap::PackedMap(std::string bytes, std::uint32_t pixels, std::uint32_t cells,
                     const FieldGrid& grid)
    : grid_(grid), bytes_(std::move(bytes)), pixels_(pixels), cells_(cells) {
  const std::vector<std::uint32_t> decoded = Pixels();
  const auto n = static_cast<std::uint64_t>(grid.size) * static_cast<std::uint64_t>(grid.size);
  if (decoded.size() != pixels || pixels > cells || (!decoded.empty() && decoded.back() >= n) ||
      (!bytes_.empty() && (static_cast<std::uint8_t>(bytes_.back()) & 0x80)) ||
      std::adjacent_find(decoded.begin(), decoded.end(), std::greater_equal<>()) != decoded.end()) {
    throw std::invalid_argument("packed boundary map: not " + std::to_string(pixels) +
                                " increasing pixels of its grid");
  }
}

std::vector<std::uint32_t> PackedMap::Pixels() const {
  std::vector<std::uint32_t> out;
  out.reserve(pixels_);
  std::uint64_t last = 0, d = 0;
  int shift = 0;
  for (const char c : bytes_) {
    const auto b = static_cast<std::uint8_t>(c);
    if (shift < 35) d |= static_cast<std::uint64_t>(b & 0x7f) << shift;
    shift += 7;
    if (b & 0x80) continue;
    last += d;
    out.push_back(static_cast<std::uint32_t>(std::min<std::uint64_t>(last, UINT32_MAX)));
    d = 0;
    shift = 0;
  }
  return out;
}

PackedMap PackedMap::OnGrid(const FieldGrid& grid) const {
  if (grid == grid_) return *this;
  PackedMap m(PixelCentres(), grid);
  m.cells_ = std::max(m.pixels_, cells_);
  return m;
}

Points2 PackedMap::PixelCentres() const {
  Points2 out;
  for (const std::uint32_t k : Pixels()) {
    const auto u = static_cast<int>(k % static_cast<std::uint32_t>(grid_.size));
    const auto v = static_cast<int>(k / static_cast<std::uint32_t>(grid_.size));
    out.emplace_back(static_cast<float>(u * grid_.res_m - grid_.half_m),
                     static_cast<float>(v * grid_.res_m - grid_.half_m));
  }
  return out;
}

Registration Register(const Points2& current, const Points2& stored, double yaw0,
                      const MatchOptions& o, double radius_m) {
  return Register(current, PackedMap(stored, FieldGridFor(o, radius_m)), yaw0, o);
}

FieldGrid FieldGridFor(const MatchOptions& o, double radius_m) {
  FieldGrid g;
  g.res_m = o.inlier_m / kCellsPerInlier;
  g.half_m = radius_m + o.search_xy_m + 2.0 * o.search_step_m;
  g.size = static_cast<int>(std::ceil(2.0 * g.half_m / g.res_m)) + 1;
  return g;
}

// The field and its two score images: what a registration computes of the stored map alone.
struct RegistrationTarget::Impl {
  Impl(const PackedMap& stored, const MatchOptions& o)
      : field(stored.Pixels(), stored.grid()),
        coarse_score(field.ScoreImage(o.search_step_m)),
        fine_score(field.ScoreImage(o.inlier_m)) {}
  DistanceField field;
  cv::Mat coarse_score, fine_score;
};

RegistrationTarget::RegistrationTarget(const PackedMap& stored, const MatchOptions& o)
    : impl_(stored.pixels() ? std::make_unique<Impl>(stored, o) : nullptr) {}
RegistrationTarget::~RegistrationTarget() = default;

Registration Register(const Points2& current, const PackedMap& stored, double yaw0,
                      const MatchOptions& o) {
  return Register(current, RegistrationTarget(stored, o), yaw0, o);
}

Registration Register(const Points2& current, const RegistrationTarget& target, double yaw0,
                      const MatchOptions& o) {
  Registration out;
  if (current.empty() || !target.impl_) return out;
  const double inlier = o.inlier_m;
  const DistanceField& field = target.impl_->field;
  const cv::Mat& fine_score = target.impl_->fine_score;
  const Points2 coarse = Subsample(current, kCoarsePoints);
  const int n_yaw = static_cast<int>(std::floor(o.search_yaw_rad / o.search_yaw_step_rad));
  // Coarse: the whole translation range at search_step_m, scored with a tolerance of one step
  // so that the peak is not missed between grid points; the ambiguity check compares places.
  const SearchGrid wide = Search(field, target.impl_->coarse_score, coarse, {0.0, 0.0, yaw0},
                                 static_cast<int>(o.search_xy_m / o.search_step_m), o.search_step_m,
                                 n_yaw, o.search_yaw_step_rad);
  out.margin =
      (wide.score[wide.Best()] - Rival(wide, o.ambiguity_m)) / static_cast<double>(coarse.size());
  // Fine: one coarse step around the best at a quarter step, scored with the inlier distance.
  const SearchGrid fine = Search(field, fine_score, coarse, wide.At(wide.Best()), 4,
                                 o.search_step_m / 4.0, 2, o.search_yaw_step_rad / 2.0);
  const Pose p = Refine(field, current, fine.At(fine.Best()), inlier);
  Plateau(field, fine_score, coarse, p, inlier, o.plateau_share, &out);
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
