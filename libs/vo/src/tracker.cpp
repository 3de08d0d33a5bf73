#include "cogmap/vo/tracker.h"

#include <Eigen/Cholesky>

#include <cmath>
#include <unordered_set>

namespace cogmap::vo {
namespace {

// Left-multiplied update: T <- exp(delta) * T with delta = (translation, rotation vector).
Eigen::Isometry3d ApplyUpdate(const Eigen::Matrix<double, 6, 1>& delta,
                              const Eigen::Isometry3d& T) {
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = delta.tail<3>();
  const double angle = w.norm();
  if (angle > 1e-12) D.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  D.translation() = delta.head<3>();
  Eigen::Isometry3d out = D * T;
  // Re-orthonormalise against accumulated round-off.
  out.linear() = Eigen::Quaterniond(out.linear()).normalized().toRotationMatrix();
  return out;
}

}  // namespace

void FrameTracker::SetReference(const Keyframe& kf) {
  const int n_levels = std::min<int>(options_.levels, static_cast<int>(kf.left.size()));
  camera0_ = kf.left[0].camera;
  levels_.assign(n_levels, {});
  const float c2 = options_.gradient_c * options_.gradient_c;
  for (int l = 0; l < n_levels; ++l) {
    const ImageLevel& img = kf.left[l];
    const float scale = 1.0f / static_cast<float>(1 << l);
    std::unordered_set<int> taken;
    for (const KeyframePoint& p : kf.points) {
      if (!(p.idepth > 0)) continue;
      const float u = (p.u + 0.5f) * scale - 0.5f;
      const float v = (p.v + 0.5f) * scale - 0.5f;
      if (!img.Inside(u, v, 3)) continue;
      // Coarse levels: one point per pixel is enough, the rest would repeat the same residuals.
      if (l > 0 &&
          !taken.insert(static_cast<int>(v + 0.5f) * img.width + static_cast<int>(u + 0.5f))
               .second) {
        continue;
      }
      RefPoint rp;
      rp.u = u;
      rp.v = v;
      rp.idepth = p.idepth;
      rp.bearing = {(u - img.camera.cx) / img.camera.fx, (v - img.camera.cy) / img.camera.fy, 1.0f};
      for (int k = 0; k < kPatternSize; ++k) {
        const Eigen::Vector3f s = img.Interpolate(u + kPattern[k][0], v + kPattern[k][1]);
        rp.intensity[k] = s[0];
        rp.weight[k] = c2 / (c2 + s[1] * s[1] + s[2] * s[2]);
      }
      levels_[l].push_back(rp);
      if (static_cast<int>(levels_[l].size()) >= options_.max_points_per_level && l > 0) break;
    }
  }
}

void FrameTracker::Linearize(int level, const ImageLevel& image, const Eigen::Isometry3d& T,
                             double a, double b, float cutoff, Accumulator* acc) const {
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float fx = image.camera.fx, fy = image.camera.fy;
  const float cx = image.camera.cx, cy = image.camera.cy;
  const float ea = static_cast<float>(std::exp(a));
  const float bf = static_cast<float>(b);
  const float huber = options_.huber;
  Eigen::Matrix<float, 8, 8> H = Eigen::Matrix<float, 8, 8>::Zero();
  Eigen::Matrix<float, 8, 1> g = Eigen::Matrix<float, 8, 1>::Zero();
  Eigen::Matrix<float, 8, 1> J;
  int since_flush = 0;
  for (const RefPoint& p : levels_[level]) {
    const Eigen::Vector3f q = R * p.bearing + t * p.idepth;
    if (q.z() <= 1e-4f) continue;
    const float iz = 1.0f / q.z();
    const float x = q.x() * iz, y = q.y() * iz;
    const float u = fx * x + cx, v = fy * y + cy;
    if (!image.Inside(u, v, 3)) continue;
    ++acc->visible;
    const float id_iz = p.idepth * iz;
    // d(u,v)/d(t, w), the pattern shares the centre's projection Jacobian (as DSO).
    const float du[6] = {fx * id_iz, 0, -fx * id_iz * x, -fx * x * y, fx * (1 + x * x), -fx * y};
    const float dv[6] = {0, fy * id_iz, -fy * id_iz * y, -fy * (1 + y * y), fy * x * y, fy * x};
    for (int k = 0; k < kPatternSize; ++k) {
      const Eigen::Vector3f s = image.Interpolate(u + kPattern[k][0], v + kPattern[k][1]);
      const float r = s[0] - (ea * p.intensity[k] + bf);
      ++acc->residuals;
      const float ar = std::abs(r);
      if (ar > cutoff) {
        // Outliers cost a constant so that energies of different poses stay comparable.
        acc->energy += p.weight[k] * (2 * huber * cutoff - huber * huber);
        continue;
      }
      ++acc->inliers;
      acc->inlier_sq += r * r;
      const float hw = ar < huber ? 1.0f : huber / ar;
      const float w = hw * p.weight[k];
      acc->energy += p.weight[k] * (ar < huber ? r * r : 2 * huber * ar - huber * huber);
      for (int j = 0; j < 6; ++j) J[j] = s[1] * du[j] + s[2] * dv[j];
      J[6] = -ea * p.intensity[k];
      J[7] = -1.0f;
      H.noalias() += (w * J) * J.transpose();
      g.noalias() += (w * r) * J;
    }
    // Flush the float accumulators often: single precision over 10^4 terms loses digits.
    if (++since_flush == 64) {
      acc->H += H.cast<double>();
      acc->g += g.cast<double>();
      H.setZero();
      g.setZero();
      since_flush = 0;
    }
  }
  acc->H += H.cast<double>();
  acc->g += g.cast<double>();
}

TrackResult FrameTracker::Track(const Pyramid& frame, const Eigen::Isometry3d& T_cur_ref_guess,
                                double a_guess, double b_guess) const {
  Eigen::Isometry3d T = T_cur_ref_guess;
  double a = a_guess, b = b_guess;
  const int n_levels =
      std::min<int>(static_cast<int>(levels_.size()), static_cast<int>(frame.size()));
  Accumulator last;
  for (int l = n_levels - 1; l >= 0; --l) {
    const int iterations = l < static_cast<int>(options_.iterations.size())
                               ? options_.iterations[l]
                               : options_.iterations.back();
    float cutoff = options_.outlier_cutoff;
    Accumulator acc;
    Linearize(l, frame[l], T, a, b, cutoff, &acc);
    // As DSO: when most residuals are outliers the basin is far; widen the cutoff once or twice.
    for (int widen = 0; widen < 2 && acc.residuals > 0 && acc.inliers < 0.6 * acc.residuals;
         ++widen) {
      cutoff *= 2;
      acc = Accumulator();
      Linearize(l, frame[l], T, a, b, cutoff, &acc);
    }
    double lambda = 1e-3;
    for (int it = 0; it < iterations && acc.inliers > 8; ++it) {
      Eigen::Matrix<double, 8, 8> A = acc.H;
      for (int j = 0; j < 8; ++j) A(j, j) *= (1 + lambda);
      A(6, 6) += 1e-3;  // keep the affine block invertible on textureless input
      A(7, 7) += 1e-3;
      const Eigen::Matrix<double, 8, 1> delta = A.ldlt().solve(-acc.g);
      if (!delta.allFinite()) break;
      const Eigen::Isometry3d T_new = ApplyUpdate(delta.head<6>(), T);
      const double a_new = a + delta[6], b_new = b + delta[7];
      Accumulator trial;
      Linearize(l, frame[l], T_new, a_new, b_new, cutoff, &trial);
      // Compare normalised energies: the number of visible residuals may change with the pose.
      const double e_old = acc.energy / std::max(1, acc.residuals);
      const double e_new = trial.energy / std::max(1, trial.residuals);
      if (e_new < e_old && trial.inliers > 8) {
        T = T_new;
        a = a_new;
        b = b_new;
        acc = trial;
        lambda = std::max(1e-6, lambda * 0.5);
        if (delta.head<6>().norm() < options_.min_step) break;
      } else {
        lambda *= 4;
        if (lambda > 1e4) break;
      }
    }
    last = acc;
  }
  TrackResult r;
  r.T_cur_ref = T;
  r.a = a;
  r.b = b;
  r.residuals = last.residuals;
  r.inlier_fraction = last.residuals > 0 ? static_cast<double>(last.inliers) / last.residuals : 0.0;
  r.rms = last.inliers > 0 ? std::sqrt(last.inlier_sq / last.inliers) : 1e9;
  r.visible_fraction = levels_.empty() || levels_[0].empty()
                           ? 0.0
                           : static_cast<double>(last.visible) / levels_[0].size();
  if (last.inliers > 8) {
    Eigen::Matrix<double, 8, 8> A = last.H;
    A(6, 6) += 1e-3;
    A(7, 7) += 1e-3;
    const Eigen::Matrix<double, 8, 8> cov = A.ldlt().solve(Eigen::Matrix<double, 8, 8>::Identity());
    r.yaw_sigma = cov(4, 4) > 0 ? r.rms * std::sqrt(cov(4, 4)) : 1e9;
  }
  ComputeFlow(T, &r);
  return r;
}

void FrameTracker::ComputeFlow(const Eigen::Isometry3d& T, TrackResult* r) const {
  if (levels_.empty() || levels_[0].empty()) return;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  double sum = 0, sum_t = 0;
  int n = 0;
  for (const RefPoint& p : levels_[0]) {
    const Eigen::Vector3f q = R * p.bearing + t * p.idepth;
    const Eigen::Vector3f qt = p.bearing + t * p.idepth;
    if (q.z() <= 1e-4f || qt.z() <= 1e-4f) continue;
    const float du = camera0_.fx * q.x() / q.z() + camera0_.cx - p.u;
    const float dv = camera0_.fy * q.y() / q.z() + camera0_.cy - p.v;
    const float dut = camera0_.fx * qt.x() / qt.z() + camera0_.cx - p.u;
    const float dvt = camera0_.fy * qt.y() / qt.z() + camera0_.cy - p.v;
    sum += du * du + dv * dv;
    sum_t += dut * dut + dvt * dvt;
    ++n;
  }
  r->flow_rms = n > 0 ? std::sqrt(sum / n) : 0.0;
  r->flow_t_rms = n > 0 ? std::sqrt(sum_t / n) : 0.0;
}

}  // namespace cogmap::vo
