#include "cogmap/eval/metrics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

namespace cogmap::eval {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

void CheckSameLength(const Poses& gt, const Poses& est, std::size_t min_size) {
  if (gt.size() != est.size()) {
    throw EvalError("trajectory lengths differ: ground truth has " + std::to_string(gt.size()) +
                    " poses, estimate has " + std::to_string(est.size()));
  }
  if (gt.size() < min_size) {
    throw EvalError("need at least " + std::to_string(min_size) + " poses, got " +
                    std::to_string(gt.size()));
  }
}

// Devkit: cumulative GT path length, kept in float as evaluate_odometry.cpp does.
std::vector<float> DevkitDistances(const Poses& gt) {
  std::vector<float> dist(gt.size(), 0.0f);
  for (std::size_t i = 1; i < gt.size(); ++i) {
    const Eigen::Vector3d d = gt[i].translation() - gt[i - 1].translation();
    dist[i] = dist[i - 1] + static_cast<float>(d.norm());
  }
  return dist;
}

int LastFrameFromSegmentLength(const std::vector<float>& dist, std::size_t first, float len) {
  for (std::size_t i = first; i < dist.size(); ++i) {
    if (dist[i] > dist[first] + len) return static_cast<int>(i);
  }
  return -1;
}

double RotationAngle(const Eigen::Matrix3d& R) {
  const double d = 0.5 * (R.trace() - 1.0);
  return std::acos(std::clamp(d, -1.0, 1.0));
}

Eigen::Matrix3Xd Positions(const Poses& poses) {
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(poses.size()));
  for (std::size_t i = 0; i < poses.size(); ++i)
    p.col(static_cast<Eigen::Index>(i)) = poses[i].translation();
  return p;
}

double Rms(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2), v.end());
  const double hi = v[n / 2];
  if (n % 2) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2));
  return 0.5 * (lo + hi);
}

}  // namespace

double PathLength(const Poses& poses) {
  double len = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    len += (poses[i].translation() - poses[i - 1].translation()).norm();
  }
  return len;
}

KittiErrors KittiDevkitErrors(const Poses& gt, const Poses& est, int step) {
  CheckSameLength(gt, est, 1);
  if (step < 1) throw EvalError("KITTI step must be >= 1");
  static const float kLengths[] = {100, 200, 300, 400, 500, 600, 700, 800};
  const std::vector<float> dist = DevkitDistances(gt);
  KittiErrors out;
  std::vector<double> t_sum(8, 0.0), r_sum(8, 0.0);
  std::vector<int> count(8, 0);
  for (std::size_t first = 0; first < gt.size(); first += static_cast<std::size_t>(step)) {
    for (int k = 0; k < 8; ++k) {
      const float len = kLengths[k];
      const int last = LastFrameFromSegmentLength(dist, first, len);
      if (last < 0) continue;
      const Eigen::Isometry3d delta_gt = gt[first].inverse() * gt[static_cast<std::size_t>(last)];
      const Eigen::Isometry3d delta_est =
          est[first].inverse() * est[static_cast<std::size_t>(last)];
      const Eigen::Isometry3d err = delta_est.inverse() * delta_gt;
      t_sum[static_cast<std::size_t>(k)] += err.translation().norm() / len;
      r_sum[static_cast<std::size_t>(k)] += RotationAngle(err.linear()) / len;
      ++count[static_cast<std::size_t>(k)];
    }
  }
  double t_all = 0.0, r_all = 0.0;
  for (std::size_t k = 0; k < 8; ++k) {
    KittiLengthError le;
    le.length_m = kLengths[k];
    le.segments = count[k];
    if (count[k] > 0) {
      le.t_err_pct = 100.0 * t_sum[k] / count[k];
      le.r_err_deg_per_100m = 100.0 * kRadToDeg * r_sum[k] / count[k];
    }
    out.per_length.push_back(le);
    out.segments += count[k];
    t_all += t_sum[k];
    r_all += r_sum[k];
  }
  if (out.segments > 0) {
    out.t_err_pct = 100.0 * t_all / out.segments;
    out.r_err_deg_per_100m = 100.0 * kRadToDeg * r_all / out.segments;
  }
  return out;
}

Alignment UmeyamaAlignment(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                           bool with_scale) {
  if (src.cols() != dst.cols() || src.cols() < 3) {
    throw EvalError("Umeyama alignment needs >= 3 corresponding points");
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, with_scale);
  Alignment a;
  // umeyama returns [sR t; 0 1]; split the scale off the rotation.
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  a.scale = with_scale ? std::cbrt(sR.determinant()) : 1.0;
  a.R = sR / a.scale;
  a.t = T.topRightCorner<3, 1>();
  return a;
}

AteResult AbsoluteTrajectoryError(const Poses& gt, const Poses& est, AlignMode mode) {
  CheckSameLength(gt, est, mode == AlignMode::kNone ? 1 : 3);
  const Eigen::Matrix3Xd p_gt = Positions(gt);
  const Eigen::Matrix3Xd p_est = Positions(est);
  AteResult r;
  if (mode != AlignMode::kNone) {
    r.alignment = UmeyamaAlignment(p_est, p_gt, mode == AlignMode::kSim3);
  }
  std::vector<double> err(gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    err[i] = (r.alignment.Apply(p_est.col(c)) - p_gt.col(c)).norm();
  }
  r.poses = static_cast<int>(gt.size());
  r.rmse = Rms(err);
  r.mean = std::accumulate(err.begin(), err.end(), 0.0) / static_cast<double>(err.size());
  r.median = Median(err);
  r.max = *std::max_element(err.begin(), err.end());
  return r;
}

std::vector<std::pair<int, int>> RpePairsByPath(const Poses& poses, double delta_m) {
  std::vector<int> ids;
  double path = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (i > 0) path += (poses[i].translation() - poses[i - 1].translation()).norm();
    if (path >= delta_m) {
      ids.push_back(static_cast<int>(i));
      path = 0.0;
    }
  }
  std::vector<std::pair<int, int>> pairs;
  for (std::size_t k = 1; k < ids.size(); ++k) pairs.emplace_back(ids[k - 1], ids[k]);
  return pairs;
}

RpeResult RelativePoseError(const Poses& gt, const Poses& est, const RpeOptions& options) {
  CheckSameLength(gt, est, 2);
  if (!(options.delta_m > 0.0)) throw EvalError("RPE delta must be > 0 m");
  const auto pairs = RpePairsByPath(options.pairs_from_reference ? gt : est, options.delta_m);
  RpeResult r;
  std::vector<double> trans, rot;
  for (const auto& [i, j] : pairs) {
    const Eigen::Isometry3d rel_gt =
        gt[static_cast<std::size_t>(i)].inverse() * gt[static_cast<std::size_t>(j)];
    const Eigen::Isometry3d rel_est =
        est[static_cast<std::size_t>(i)].inverse() * est[static_cast<std::size_t>(j)];
    const Eigen::Isometry3d E = rel_gt.inverse() * rel_est;
    trans.push_back(E.translation().norm());
    rot.push_back(RotationAngle(E.linear()) * kRadToDeg);
  }
  r.pairs = static_cast<int>(pairs.size());
  if (!trans.empty()) {
    r.trans_rmse = Rms(trans);
    r.trans_mean =
        std::accumulate(trans.begin(), trans.end(), 0.0) / static_cast<double>(trans.size());
    r.trans_max = *std::max_element(trans.begin(), trans.end());
    r.rot_rmse_deg = Rms(rot);
  }
  return r;
}

EvalResult Evaluate(const Poses& gt, const Poses& est, const RpeOptions& rpe) {
  CheckSameLength(gt, est, 3);
  EvalResult r;
  r.poses = static_cast<int>(gt.size());
  r.gt_length_m = PathLength(gt);
  r.kitti = KittiDevkitErrors(gt, est);
  r.ate_se3 = AbsoluteTrajectoryError(gt, est, AlignMode::kSe3);
  r.ate_sim3 = AbsoluteTrajectoryError(gt, est, AlignMode::kSim3);
  r.rpe_options = rpe;
  r.rpe = RelativePoseError(gt, est, rpe);
  return r;
}

namespace {
Json AteJson(const AteResult& a) {
  Json j = Json::object();
  j["rmse_m"] = a.rmse;
  j["mean_m"] = a.mean;
  j["median_m"] = a.median;
  j["max_m"] = a.max;
  j["scale"] = a.alignment.scale;
  return j;
}
}  // namespace

Json ToJson(const EvalResult& r) {
  Json j = Json::object();
  j["poses"] = r.poses;
  j["gt_length_m"] = r.gt_length_m;
  Json& k = j["kitti"];
  k["segments"] = r.kitti.segments;
  k["t_err_pct"] = r.kitti.t_err_pct;
  k["r_err_deg_per_100m"] = r.kitti.r_err_deg_per_100m;
  Json table = Json::array();
  for (const auto& le : r.kitti.per_length) {
    Json row = Json::object();
    row["length_m"] = le.length_m;
    row["segments"] = le.segments;
    row["t_err_pct"] = le.t_err_pct;
    row["r_err_deg_per_100m"] = le.r_err_deg_per_100m;
    table.push_back(row);
  }
  k["per_length"] = table;
  j["ate_se3"] = AteJson(r.ate_se3);
  j["ate_sim3"] = AteJson(r.ate_sim3);
  Json& p = j["rpe"];
  p["delta_m"] = r.rpe_options.delta_m;
  p["pairs_from"] = r.rpe_options.pairs_from_reference ? "reference" : "estimate";
  p["pairs"] = r.rpe.pairs;
  p["trans_rmse_m"] = r.rpe.trans_rmse;
  p["trans_mean_m"] = r.rpe.trans_mean;
  p["trans_max_m"] = r.rpe.trans_max;
  p["rot_rmse_deg"] = r.rpe.rot_rmse_deg;
  return j;
}

std::string ToText(const EvalResult& r) {
  std::ostringstream os;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "poses            %d (ground-truth path %.1f m)\n", r.poses,
                r.gt_length_m);
  os << buf;
  std::snprintf(buf, sizeof(buf),
                "KITTI devkit     t_err %.4f %%   r_err %.4f deg/100m   (%d segments)\n",
                r.kitti.t_err_pct, r.kitti.r_err_deg_per_100m, r.kitti.segments);
  os << buf;
  for (const auto& le : r.kitti.per_length) {
    std::snprintf(buf, sizeof(buf),
                  "  L=%4.0f m  %5d segments  t_err %.4f %%  r_err %.4f deg/100m\n", le.length_m,
                  le.segments, le.t_err_pct, le.r_err_deg_per_100m);
    os << buf;
  }
  std::snprintf(buf, sizeof(buf),
                "ATE SE(3)        rmse %.4f m  mean %.4f  median %.4f  max %.4f\n", r.ate_se3.rmse,
                r.ate_se3.mean, r.ate_se3.median, r.ate_se3.max);
  os << buf;
  std::snprintf(buf, sizeof(buf),
                "ATE Sim(3)       rmse %.4f m  mean %.4f  median %.4f  max %.4f  scale %.5f\n",
                r.ate_sim3.rmse, r.ate_sim3.mean, r.ate_sim3.median, r.ate_sim3.max,
                r.ate_sim3.alignment.scale);
  os << buf;
  std::snprintf(buf, sizeof(buf),
                "RPE delta %.3g m  trans rmse %.5f m  mean %.5f  max %.5f  rot rmse %.4f deg  "
                "(%d pairs from %s)\n",
                r.rpe_options.delta_m, r.rpe.trans_rmse, r.rpe.trans_mean, r.rpe.trans_max,
                r.rpe.rot_rmse_deg, r.rpe.pairs,
                r.rpe_options.pairs_from_reference ? "reference" : "estimate");
  os << buf;
  return os.str();
}

}  // namespace cogmap::eval
