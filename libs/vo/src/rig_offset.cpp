#include "cogmap/vo/rig_offset.h"

#include <cogmap/vo/image.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace cogmap::vo {
namespace {

struct MatchState {
  StereoMatch match;
  float d0 = 0;  ///< whole-pixel part of the disparity: fixes the two sampling fractions' split
  float e = 0;   ///< current disparity - d0
  bool active = true;
};

// Normal equations of one match in (e, dv), its patch affine solved at the current point.
struct MatchSystem {
  double hee = 0, hev = 0, hvv = 0, ge = 0, gv = 0, rms = 0;
  bool valid = false;
};

constexpr int kMaxPatch = 121;  // (2 * 5 + 1)^2

MatchSystem Linearise(const ImageLevel& left, const ImageLevel& right, const MatchState& s,
                      double dv, int r) {
  MatchSystem sys;
  const float xl = s.match.u + 0.5f * s.e, yl = s.match.v - 0.5f * static_cast<float>(dv);
  const float xr = s.match.u - s.d0 - 0.5f * s.e, yr = s.match.v + 0.5f * static_cast<float>(dv);
  const float margin = static_cast<float>(r + 2);
  if (!left.Inside(xl, yl, margin) || !right.Inside(xr, yr, margin)) return sys;
  Eigen::Vector3f lv[kMaxPatch], rv[kMaxPatch];
  int n = 0;
  double sl = 0, sr = 0, srr = 0, slr = 0;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx, ++n) {
      lv[n] = left.Interpolate(xl + dx, yl + dy);
      rv[n] = right.Interpolate(xr + dx, yr + dy);
      sl += lv[n][0];
      sr += rv[n][0];
      srr += rv[n][0] * rv[n][0];
      slr += lv[n][0] * rv[n][0];
    }
  }
  const double var_r = srr - sr * sr / n;
  if (var_r < 1e-3) return sys;
  // Gain and offset of the patch: the cameras' response differs (gain, gamma).
  const double alpha = std::clamp((slr - sl * sr / n) / var_r, 0.5, 2.0);
  const double beta = (sl - alpha * sr) / n;
  double sq = 0;
  for (int k = 0; k < n; ++k) {
    const double res = lv[k][0] - alpha * rv[k][0] - beta;
    // Residual L(x + e/2, y - dv/2) - alpha R(x - d0 - e/2, y + dv/2) - beta.
    const double je = 0.5 * (lv[k][1] + alpha * rv[k][1]);
    const double jv = -0.5 * (lv[k][2] + alpha * rv[k][2]);
    sys.hee += je * je;
    sys.hev += je * jv;
    sys.hvv += jv * jv;
    sys.ge += je * res;
    sys.gv += jv * res;
    sq += res * res;
  }
  sys.rms = std::sqrt(sq / n);
  // A little damping on the disparity: matches on horizontal edges have none of it.
  sys.hee += 1e-3 * (sys.hee + sys.hvv) + 1e-6;
  sys.valid = true;
  return sys;
}

// Level-0 image with gradients, smoothed by sigma (px) first.
ImageLevel SmoothedLevel(const cv::Mat& img, double sigma) {
  // A fresh destination: blurring into a header of `img` would blur the caller's image.
  cv::Mat smooth;
  if (sigma > 0) {
    cv::GaussianBlur(img, smooth, cv::Size(0, 0), sigma);
  } else {
    smooth = img;
  }
  return std::move(BuildPyramid(smooth, PinholeCamera(), 1)[0]);
}

}  // namespace

RowOffsetEstimate EstimateRowOffset(const cv::Mat& left_image, const cv::Mat& right_image,
                                    const std::vector<StereoMatch>& matches, double start,
                                    const RowOffsetOptions& options) {
  const ImageLevel left = SmoothedLevel(left_image, options.smoothing);
  const ImageLevel right = SmoothedLevel(right_image, options.smoothing);
  const int r = std::clamp(options.patch_radius, 1, 5);
  std::vector<MatchState> states;
  states.reserve(matches.size());
  for (const StereoMatch& m : matches) {
    MatchState s;
    s.match = m;
    s.d0 = std::round(m.disparity);
    s.e = m.disparity - s.d0;
    states.push_back(s);
  }
  RowOffsetEstimate est;
  double dv = start;
  std::vector<MatchSystem> systems(states.size());
  for (int it = 0; it < options.iterations; ++it) {
    double h = 0, g = 0;
    int used = 0;
    for (std::size_t i = 0; i < states.size(); ++i) {
      if (!states[i].active) continue;
      MatchSystem& sys = systems[i] = Linearise(left, right, states[i], dv, r);
      if (!sys.valid) {
        states[i].active = false;
        continue;
      }
      // dv's information of this match once its disparity is free (Schur complement).
      const double hvv = sys.hvv - sys.hev * sys.hev / sys.hee;
      const double gv = sys.gv - sys.hev * sys.ge / sys.hee;
      // Robust weights: a bad patch fit (occlusion, wrong match), and a match that pulls dv
      // far from the others (Cauchy on its own one-step estimate, scale 1 px).
      double w = sys.rms <= options.max_rms ? 1.0 : options.max_rms / sys.rms;
      if (hvv > 1e-9) {
        const double innovation = gv / hvv;
        w /= 1.0 + innovation * innovation;
      }
      h += w * hvv;
      g += w * gv;
      ++used;
    }
    if (h <= 1e-9) break;
    const double step = -g / h;
    const double max = options.max_offset;
    const double dv_new = std::clamp(dv + step, -max, max);
    for (std::size_t i = 0; i < states.size(); ++i) {
      MatchState& s = states[i];
      if (!s.active) continue;
      const MatchSystem& sys = systems[i];
      s.e += static_cast<float>(-(sys.ge + sys.hev * (dv_new - dv)) / sys.hee);
      if (std::abs(s.e) > 1.5f) s.active = false;  // left the bracket of its whole-pixel match
    }
    dv = dv_new;
    est.information = h;
    est.matches = used;
    if (std::abs(step) < 1e-4) break;
  }
  est.offset = dv;
  return est;
}

}  // namespace cogmap::vo
