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
  const float ea2 = ea * ea;
  // Every residual of a point's pattern shares the centre's projection Jacobian D (2x6), so its
  // pose Jacobian is D^T (gx, gy) (as DSO): per point only the 14 weighted sums below are
  // accumulated over the pattern, and the 8x8 normal equations are expanded once per point,
  // not once per residual. The same H and g as summing J J^T per residual, in fewer flops.
  Eigen::Matrix<double, 8, 8> H = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 8, 1> g = Eigen::Matrix<double, 8, 1>::Zero();
  Eigen::Matrix<float, 2, 6> D;
  for (const RefPoint& p : levels_[level]) {
    const Eigen::Vector3f q = R * p.bearing + t * p.idepth;
    if (q.z() <= 1e-4f) continue;
    const float iz = 1.0f / q.z();
    const float x = q.x() * iz, y = q.y() * iz;
    const float u = fx * x + cx, v = fy * y + cy;
    if (!image.Inside(u, v, 3)) continue;
    ++acc->visible;
    float sxx = 0, sxy = 0, syy = 0, sxi = 0, syi = 0, sx = 0, sy = 0;
    float sii = 0, si = 0, s1 = 0, rx = 0, ry = 0, ri = 0, r1 = 0;
    int inliers = 0;
    for (int k = 0; k < kPatternSize; ++k) {
      const Eigen::Vector3f s = image.Interpolate(u + kPattern[k][0], v + kPattern[k][1]);
      const float ik = p.intensity[k];
      const float r = s[0] - (ea * ik + bf);
      const float ar = std::abs(r);
      if (ar > cutoff) {
        // Outliers cost a constant so that energies of different poses stay comparable.
        acc->energy += p.weight[k] * (2 * huber * cutoff - huber * huber);
        continue;
      }
      ++inliers;
      acc->inlier_sq += r * r;
      const float hw = ar < huber ? 1.0f : huber / ar;
      const float w = hw * p.weight[k];
      acc->energy += p.weight[k] * (ar < huber ? r * r : 2 * huber * ar - huber * huber);
      const float wgx = w * s[1], wgy = w * s[2];
      sxx += wgx * s[1];
      sxy += wgx * s[2];
      syy += wgy * s[2];
      sxi += wgx * ik;
      syi += wgy * ik;
      sx += wgx;
      sy += wgy;
      sii += w * ik * ik;
      si += w * ik;
      s1 += w;
      rx += wgx * r;
      ry += wgy * r;
      ri += w * r * ik;
      r1 += w * r;
    }
    acc->residuals += kPatternSize;
    acc->inliers += inliers;
    if (inliers == 0) continue;
    const float id_iz = p.idepth * iz;
    // d(u,v)/d(t, w), the pattern shares the centre's projection Jacobian (as DSO).
    D << fx * id_iz, 0, -fx * id_iz * x, -fx * x * y, fx * (1 + x * x), -fx * y,  //
        0, fy * id_iz, -fy * id_iz * y, -fy * (1 + y * y), fy * x * y, fy * x;
    Eigen::Matrix2f S;
    S << sxx, sxy, sxy, syy;
    const Eigen::Matrix<float, 6, 6> h_pose = D.transpose() * S * D;
    H.topLeftCorner<6, 6>() += h_pose.cast<double>();
    const Eigen::Matrix<float, 6, 1> ha = -ea * (D.transpose() * Eigen::Vector2f(sxi, syi));
    const Eigen::Matrix<float, 6, 1> hb = -(D.transpose() * Eigen::Vector2f(sx, sy));
    H.block<6, 1>(0, 6) += ha.cast<double>();
    H.block<6, 1>(0, 7) += hb.cast<double>();
    H(6, 6) += ea2 * sii;
    H(6, 7) += ea * si;
    H(7, 7) += s1;
    g.head<6>() += (D.transpose() * Eigen::Vector2f(rx, ry)).cast<double>();
    g(6) += -ea * ri;
    g(7) += -r1;
  }
  // Only the upper triangle was accumulated.
  H.bottomLeftCorner<2, 6>() = H.topRightCorner<6, 2>().transpose();
  H(7, 6) = H(6, 7);
  acc->H += H;
  acc->g += g;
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
        if (l > 0 && e_old - e_new < options_.coarse_min_improvement * e_old) break;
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
