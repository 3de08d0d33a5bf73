#include <cogmap/synth/renderer.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "noise.h"

namespace cogmap::synth {
namespace {

using noise::Clamp01;
using noise::Fbm2;
using noise::Fbm3;
using noise::Hash2;
using noise::Lerp;
using noise::Mix;
using noise::Pulse;
using noise::SmoothStep;
using noise::Unit;
using noise::Value2;

constexpr float kTwoPi = 6.28318530718f;
const Eigen::Vector3f kSun = Eigen::Vector3f(-0.35f, -0.8f, 0.45f).normalized();  // y is down
constexpr float kSkyHorizon = 0.82f;
constexpr float kSkyZenith = 0.58f;

float Lighting(const Eigen::Vector3f& n) { return 0.58f + 0.5f * std::max(0.0f, n.dot(kSun)); }

// Style parameter k (0..7) of a shape, uniform in [lo, hi].
float StyleParam(const Shape& s, int k, float lo, float hi) { return lo + (hi - lo) * s.param[k]; }

// A pulse that fades to its mean when the period, the pulse or the gap between pulses gets
// narrower than ~2-3 pixels (`width` is the pixel footprint in periods): point sampling of
// narrower features would alias and shift their apparent position between the two cameras.
float FilteredPulse(float x, float a, float b, float width) {
  const float narrow = std::min(b - a, 1.0f - (b - a)) / width;  // in pixels
  const float fade = std::max(Clamp01(width * 3.0f - 0.5f), Clamp01(3.0f - narrow));
  return Lerp(Pulse(x, a, b, width), b - a, fade);
}

float Facade(const Shape& s, float u, float v, float fp, std::uint32_t seed) {
  const std::uint32_t st = s.style;
  const float base = StyleParam(s, 0, 0.32f, 0.78f);
  const float period_u = StyleParam(s, 1, 1.8f, 3.6f);
  const float period_v = StyleParam(s, 2, 2.8f, 3.7f);
  const float win_w = StyleParam(s, 3, 0.3f, 0.7f);
  const float win_h = StyleParam(s, 4, 0.35f, 0.65f);
  const float glass = StyleParam(s, 5, 0.14f, 0.45f);
  const int kind = static_cast<int>(Mix(st ^ 0xABCDU) % 4U);
  float a = base * (1.0f + 0.3f * Fbm2(u, v, 4.0f, 6, 0.72f, fp, seed ^ st));
  // Plaster grain and brick / panel joints at fine scale (texture for stereo and direct VO).
  a *= 1.0f + 0.18f * Fbm2(u, v, 0.6f, 3, 0.7f, fp, seed + 11);
  // Stack-bond joints: both directions band-limited, no hard steps (they would quantise the
  // stereo disparity of an edge to whole pixels).
  a *= 1.0f - 0.12f * std::max(FilteredPulse(v / 0.3f, 0.0f, 0.15f, fp / 0.3f),
                               FilteredPulse(u / 0.9f, 0.0f, 0.05f, fp / 0.9f));
  const float cu = u / period_u, cv = v / period_v;
  float window = 0.0f;
  if (kind == 0 || kind == 3) {  // window grid
    const float lo_u = 0.5f - 0.5f * win_w, lo_v = 0.5f - 0.5f * win_h;
    window = FilteredPulse(cu, lo_u, 1 - lo_u, fp / period_u) *
             FilteredPulse(cv, lo_v, 1 - lo_v, fp / period_v);
  } else if (kind == 1) {  // ribbon windows
    // Mullions interrupt the glass; the pane (below) changes in the middle of a mullion.
    window = FilteredPulse(cv, 0.25f, 0.25f + win_h, fp / period_v) *
             (1.0f - FilteredPulse(cu, 0.0f, 0.08f, fp / period_u));
  } else {  // sparse tall windows
    window = FilteredPulse(cu * 0.5f, 0.4f, 0.4f + 0.25f * win_w, fp / (2 * period_u)) *
             FilteredPulse(cv, 0.15f, 0.85f, fp / period_v);
  }
  if (v < 0) window = 0.0f;
  // Each window has its own curtains / reflections. The pane index must change outside the
  // glass (or under a mullion), never inside it: a hard step would quantise stereo disparity.
  const float pane_u = kind == 1 ? cu - 0.04f : (kind == 2 ? cu * 0.5f : cu);
  const auto wi = static_cast<std::int32_t>(noise::Floor(pane_u));
  const auto wj = static_cast<std::int32_t>(noise::Floor(cv));
  // Glass texture only where there is glass (Lerp with weight 0 is exact: same bytes).
  const float shop_w =
      kind == 3 && v < 3.2f ? FilteredPulse(u / 6.0f, 0.1f, 0.8f, fp / 6.0f) : 0.0f;
  const float glass_grain =
      window > 0.0f || shop_w > 0.0f ? 1.0f + 0.6f * Fbm2(u, v, 1.5f, 3, 0.6f, fp, seed + 7) : 0.0f;
  if (window > 0.0f) {
    const float pane = glass * (0.7f + 0.6f * Unit(Hash2(wi, wj, st)));
    a = Lerp(a, pane * glass_grain, window);
  }
  if (shop_w > 0.0f) {
    const float shop =
        glass *
        (0.7f + 0.6f * Unit(Hash2(static_cast<std::int32_t>(noise::Floor(u / 6.0f)), -7, st)));
    a = Lerp(a, shop * glass_grain, shop_w);
  }
  // Ground-floor shop band and plinth.
  a *= 1.0f - 0.25f * SmoothStep(0.6f, 0.0f, v);
  return a;
}

float CarPaint(const Shape& s, const Eigen::Vector3f& p, float fp, std::uint32_t seed, bool cabin) {
  const float paint = StyleParam(s, 0, 0.08f, 0.85f);
  if (cabin) {
    const float h = (s.y_bottom - p.y()) / std::max(0.1f, s.y_bottom - s.y_top);
    const float glass = 0.1f + 0.08f * Fbm2(p.x() + p.z(), p.y(), 0.8f, 3, 0.5f, fp, seed);
    return h > 0.85f ? paint : glass;
  }
  const float from_bottom = s.y_bottom - p.y();
  if (from_bottom < 0.35f) return 0.07f;  // tyres and shadow
  return paint * (1.0f + 0.22f * Fbm2(p.x() - p.y(), p.z() + p.y(), 0.8f, 3, 0.6f, fp, seed));
}

// Weight of the dashed lane lines at distance d from the route (halfway between the lanes'
// centres: the route drives in the middle of a lane) and world z.
float LaneDashes(float d, float z, float fp, const WorldOptions& wo) {
  const float lane = static_cast<float>(wo.lane_width);
  const float k = noise::Floor(d / lane);
  const float off = d - (k + 0.5f) * lane;  // distance to the nearest lane line
  if ((k + 0.5f) * lane > static_cast<float>(wo.road_half_width) - 0.6f) return 0.0f;
  const float hw = 0.075f + 0.5f * fp;
  const float across = SmoothStep(hw + fp, hw - fp * 0.5f, std::abs(off));
  if (across <= 0.0f) return 0.0f;
  const float along = FilteredPulse(z / 12.0f, 0.0f, 0.5f, fp / 12.0f);
  return across * along * Clamp01(1.5f - fp * 4);
}

}  // namespace

StereoRenderer::StereoRenderer(std::shared_ptr<const World> world, const io::StereoCalib& calib,
                               const PhotometricOptions& photometric)
    : world_(std::move(world)),
      calib_(calib),
      photo_(photometric),
      texture_seed_(
          Mix(static_cast<std::uint32_t>(world_->options().seed * 2654435761ULL) ^ 0x5EED)) {
  if (calib_.width <= 0 || calib_.height <= 0 || calib_.fx <= 0 || calib_.fy <= 0) {
    throw std::invalid_argument("synth::StereoRenderer: calibration needs positive size and focal");
  }
}

float StereoRenderer::ShadeGround(const Eigen::Vector3f& p, float fp) const {
  const WorldOptions& wo = world_->options();
  const float x = p.x(), z = p.z();
  const float d = world_->RouteDistance(x, z);
  const float road = static_cast<float>(wo.road_half_width);
  const float walk = static_cast<float>(wo.sidewalk_width);
  const std::uint32_t seed = texture_seed_;
  const float edge = 0.05f + fp;
  // Blend weights of asphalt | kerb | sidewalk | verge across the street; only the layers with
  // a non-zero weight are evaluated.
  const float w_kerb = SmoothStep(road - edge, road + edge, d);
  const float w_walk = SmoothStep(road + 0.3f - edge, road + 0.3f + edge, d);
  const float w_verge = SmoothStep(road + walk - edge, road + walk + edge, d);
  // Large-scale tone changes from street to street (asphalt and verge only).
  const float region =
      w_kerb < 1.0f || w_verge > 0.0f ? Value2(x / 70.0f, z / 70.0f, seed + 1) : 0.0f;
  float a = 0.0f;
  if (w_kerb < 1.0f) {
    // Asphalt: multi-scale grain, blotchy repairs and a worn edge line.
    float asphalt =
        (0.30f + 0.06f * region) * (1.0f + 0.75f * Fbm2(x, z, 3.0f, 6, 0.85f, fp, seed + 2));
    const float blot = Value2(x / 3.0f, z / 3.0f, seed + 3);
    asphalt *= 1.0f + 0.25f * SmoothStep(0.35f, 0.45f + fp, blot) -
               0.15f * SmoothStep(-0.35f, -0.45f - fp, blot);
    const float c = road - 0.5f, hw = 0.08f + 0.5f * fp;
    const float line = SmoothStep(c - 0.09f - hw, c - 0.09f + hw, d) *
                       SmoothStep(c + 0.09f + hw, c + 0.09f - hw, d);
    const float line_w = line * Clamp01(1.5f - fp * 4);
    if (line_w > 0.0f)
      asphalt = Lerp(asphalt, 0.7f + 0.1f * Value2(x / 0.7f, z / 0.7f, seed + 4), line_w);
    if (wo.lane_width > 0) asphalt = Lerp(asphalt, 0.72f, LaneDashes(d, z, fp, wo));
    a = asphalt;
  }
  if (w_kerb > 0.0f && w_walk < 1.0f) {
    const float kerb = 0.62f + 0.1f * Value2(x / 0.5f, z / 0.5f, seed + 9);
    a = Lerp(a, kerb, w_kerb);
  }
  if (w_walk > 0.0f && w_verge < 1.0f) {
    // Sidewalk: slabs on a world-aligned grid, each slab its own tone, dark joints.
    const float slab = 0.75f + 0.1f * Value2(x / 3.0f, z / 3.0f, seed + 10);
    // Tile index changes in the middle of a joint, where the joint hides the step.
    const auto tx = static_cast<std::int32_t>(noise::Floor(x / 0.6f - 0.03f)),
               tz = static_cast<std::int32_t>(noise::Floor(z / 0.6f - 0.03f));
    float walkway = 0.5f * slab *
                    (1.0f + 0.2f * (Unit(Hash2(tx, tz, seed + 5)) - 0.5f) * Clamp01(1.2f - fp * 3));
    walkway *= 1.0f - 0.3f * FilteredPulse(x / 0.6f, 0.0f, 0.06f, fp / 0.6f) -
               0.3f * FilteredPulse(z / 0.6f, 0.0f, 0.06f, fp / 0.6f);
    walkway *= 1.0f + 0.15f * Fbm2(x, z, 4.0f, 4, 0.55f, fp, seed + 6);
    a = Lerp(a, walkway, w_walk);
  }
  if (w_verge > 0.0f) {
    // Verge: grass / gravel / soil patches, distinct per region.
    const float verge =
        (0.34f + 0.1f * region) * (1.0f + 0.5f * Fbm2(x, z, 8.0f, 7, 0.7f, fp, seed + 8));
    a = Lerp(a, verge, w_verge);
  }
  return a;
}

float StereoRenderer::ShadeShape(const Shape& s, const Hit& hit, const Eigen::Vector3f& p,
                                 float fp) const {
  const std::uint32_t seed = texture_seed_;
  const float lx = (p.x() - s.cx) * s.cos_yaw + (p.z() - s.cz) * s.sin_yaw;
  const float lz = -(p.x() - s.cx) * s.sin_yaw + (p.z() - s.cz) * s.cos_yaw;
  switch (s.material) {
    case Material::kBuilding: {
      if (hit.face == 2) return 0.25f * (1.0f + 0.3f * Fbm2(p.x(), p.z(), 4.0f, 4, 0.5f, fp, seed));
      // Face coordinates: along the face and height above the street; faces differ by offset.
      const float side = hit.face == 0 ? (lx > 0 ? 1.0f : 2.0f) : (lz > 0 ? 3.0f : 4.0f);
      const float u = (hit.face == 0 ? lz : lx) + 53.0f * side;
      const float v = (s.y_bottom - 1.0f) - p.y();
      return Facade(s, u, v, fp, seed);
    }
    case Material::kWall: {
      const float u = hit.face == 0 ? lz : lx;
      const float v = s.y_bottom - p.y();
      const float base = StyleParam(s, 0, 0.3f, 0.7f);
      const float slats = FilteredPulse(u / StyleParam(s, 1, 0.12f, 0.4f), 0.0f, 0.3f, fp / 0.12f);
      return base * (1.0f + 0.3f * Fbm2(u, v, 2.0f, 5, 0.6f, fp, seed ^ s.style) - 0.25f * slats);
    }
    case Material::kRail: {
      // Galvanised W-beam (0.35 m band) with two grooves and weathering along it.
      const float u = hit.face == 0 ? lz : lx;
      const float h = s.y_bottom - p.y();
      const float grain = 1.0f + 0.3f * Fbm2(u, h, 1.5f, 5, 0.7f, fp, seed ^ s.style);
      const float groove = FilteredPulse(h / 0.12f, 0.0f, 0.3f, fp / 0.12f);
      return grain * (0.62f - 0.22f * groove);
    }
    case Material::kCar:
      return CarPaint(s, p, fp, seed ^ s.style, s.y_bottom - s.y_top < 0.8f);
    case Material::kPole: {
      const float v = s.y_bottom - p.y();
      return 0.45f + 0.2f * FilteredPulse(v / 1.3f, 0.0f, 0.1f, fp / 1.3f) +
             0.06f * Value2(std::atan2(lz, lx) * 2.0f, v * 3.0f, seed);
    }
    case Material::kTrunk:
      return 0.22f * (1.0f + 0.4f * Fbm2(std::atan2(lz, lx) * s.half_x * 4.0f, p.y() * 0.5f, 0.6f,
                                         3, 0.5f, fp, seed ^ s.style));
    case Material::kCrown: {
      const float base = StyleParam(s, 0, 0.22f, 0.4f);
      return base * (1.0f + 1.1f * Fbm3(p.x(), p.y(), p.z(), 1.2f, 5, 0.7f, fp, seed ^ s.style));
    }
  }
  return 0.5f;
}

float StereoRenderer::ShadeSky(const Eigen::Vector3f& o, const Eigen::Vector3f& d,
                               float d_norm) const {
  const float up = -d.y() / d_norm;
  float sky = Lerp(kSkyHorizon, kSkyZenith, Clamp01(up * 2.5f));
  if (up > 0.02f) {
    // Clouds on a plane 400 m above the camera: consistent 3D structure, fading at the horizon.
    const float k = 400.0f / -d.y();
    const float cx = o.x() + k * d.x(), cz = o.z() + k * d.z();
    const float fp = k * d_norm / static_cast<float>(calib_.fx);
    const float cloud = Fbm2(cx, cz, 350.0f, 4, 0.55f, fp, texture_seed_ + 77);
    sky += 0.16f * SmoothStep(-0.1f, 0.5f, cloud) * Clamp01((up - 0.02f) * 8.0f);
  }
  return 255.0f * sky;
}

float StereoRenderer::Radiance(const RayOrigin& origin, const Eigen::Vector3f& d,
                               float footprint_per_t, float* t_out) const {
  const WorldOptions& wo = world_->options();
  const Eigen::Vector3f& o = origin.o;
  const float d_norm = d.norm();
  const float t_max = static_cast<float>(wo.max_distance) / d_norm;
  const Hit hit = world_->Trace(origin, d, t_max);
  if (hit.kind == HitKind::kSky) {
    *t_out = 0;
    return ShadeSky(o, d, d_norm);
  }
  *t_out = hit.t;
  const Eigen::Vector3f p = o + hit.t * d;
  // Footprint between the isotropic and the fully anisotropic one: keeps detail across the
  // view direction on grazing surfaces (the road) at the price of mild aliasing along it.
  const float cos_incidence = std::max(0.05f, std::abs(hit.normal.dot(d)) / d_norm);
  const float fp = hit.t * footprint_per_t / std::sqrt(cos_incidence);
  const float albedo = hit.kind == HitKind::kGround
                           ? ShadeGround(p, fp)
                           : ShadeShape(world_->shapes()[hit.shape], hit, p, fp);
  const float lit = 255.0f * std::min(albedo, 1.0f) * Lighting(hit.normal);
  const float fog = SmoothStep(static_cast<float>(wo.fog_start),
                               static_cast<float>(wo.max_distance), hit.t * d_norm);
  return Lerp(lit, 255.0f * kSkyHorizon, 0.9f * fog);
}

Exposure StereoRenderer::ExposureAt(std::uint64_t frame_index) const {
  Exposure e;
  if (!photo_.exposure) return e;
  // Two incommensurate slow sinusoids per parameter, phases from the seed.
  const auto s = static_cast<std::uint32_t>(photo_.seed);
  const float k = static_cast<float>(frame_index) / static_cast<float>(photo_.exposure_period);
  auto wave = [&](int i) {
    const float ph1 = kTwoPi * Unit(Mix(s * 7919U + 11U * i)),
                ph2 = kTwoPi * Unit(Mix(s * 104729U + 13U * i));
    return 0.65f * std::sin(kTwoPi * k + ph1) + 0.35f * std::sin(kTwoPi * 2.618f * k + ph2);
  };
  e.gain = 1.0f + static_cast<float>(photo_.gain_amplitude) * wave(0);
  e.bias = static_cast<float>(photo_.bias_amplitude) * wave(1);
  return e;
}

std::vector<StereoRenderer::ShutterPose> StereoRenderer::ShutterPoses(
    const Eigen::Isometry3d& T_w_cam, const Eigen::Isometry3d* T_w_prev) const {
  std::vector<ShutterPose> out;
  if (!(photo_.motion_blur > 0) || !T_w_prev || photo_.blur_samples < 2) return out;
  // The shutter closes at the frame's pose; it opened motion_blur of the way back to the
  // previous frame's. The frame's own pose is the last sample (rendered by the caller).
  const Eigen::Quaterniond q1(T_w_cam.linear()), q0(T_w_prev->linear());
  const int n = photo_.blur_samples;
  for (int k = 0; k + 1 < n; ++k) {
    const double back = photo_.motion_blur * (1.0 - static_cast<double>(k) / (n - 1));
    const Eigen::Vector3d t =
        T_w_cam.translation() + back * (T_w_prev->translation() - T_w_cam.translation());
    ShutterPose sp;
    sp.R = q1.slerp(back, q0).toRotationMatrix().cast<float>();
    sp.origin = world_->ImageOrigin(t.cast<float>());
    out.push_back(std::move(sp));
  }
  return out;
}

cv::Mat StereoRenderer::RenderView(std::uint64_t frame_index, int camera,
                                   const Eigen::Isometry3d& T_w_cam, cv::Mat* depth,
                                   const Eigen::Isometry3d* T_w_prev) const {
  const int w = calib_.width, h = calib_.height;
  cv::Mat image(h, w, CV_8UC1);
  if (depth) depth->create(h, w, CV_32F);
  const Eigen::Matrix3f R = T_w_cam.linear().cast<float>();
  const RayOrigin origin = world_->ImageOrigin(T_w_cam.translation().cast<float>());
  const float fx = static_cast<float>(calib_.fx), fy = static_cast<float>(calib_.fy);
  const float cx = static_cast<float>(calib_.cx), cy = static_cast<float>(calib_.cy);
  const Exposure exposure = ExposureAt(frame_index);
  const float r2_max =
      std::max(cx * cx, (w - cx) * (w - cx)) + std::max(cy * cy, (h - cy) * (h - cy));
  const float vig = photo_.vignette ? static_cast<float>(photo_.vignette_strength) / r2_max : 0.0f;
  const bool right = camera == 1;
  float sigma = photo_.noise ? static_cast<float>(photo_.noise_sigma) : 0.0f;
  if (photo_.noise && right && photo_.right_noise_sigma >= 0)
    sigma = static_cast<float>(photo_.right_noise_sigma);
  const float gain_c = right ? static_cast<float>(photo_.right_gain) : 1.0f;
  const float gamma_c = static_cast<float>(right ? photo_.right_gamma : photo_.left_gamma);
  const bool response = gain_c != 1.0f || gamma_c != 1.0f;
  // A vertical rectification error shifts the right camera's rays by a fraction of a row.
  const float v_offset = right ? static_cast<float>(photo_.right_v_offset) : 0.0f;
  const float u_offset = right ? static_cast<float>(photo_.right_u_offset) : 0.0f;
  const std::vector<ShutterPose> shutter = ShutterPoses(T_w_cam, T_w_prev);
  const std::uint32_t noise_seed =
      Mix(static_cast<std::uint32_t>(photo_.seed) * 0x9E3779B1U ^
          Mix(static_cast<std::uint32_t>(frame_index) * 2U + static_cast<std::uint32_t>(camera)));
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      auto* out = image.ptr<std::uint8_t>(v);
      float* dout = depth ? depth->ptr<float>(v) : nullptr;
      const float yn = (static_cast<float>(v) + v_offset - cy) / fy;
      for (int u = 0; u < w; ++u) {
        const float xn = (static_cast<float>(u) + u_offset - cx) / fx;
        const Eigen::Vector3f d = R * Eigen::Vector3f(xn, yn, 1.0f);
        float t;
        float value = Radiance(origin, d, d.norm() / fx, &t);
        if (dout) dout[u] = t;
        if (!shutter.empty()) {
          // Motion blur: the mean radiance over the poses the camera passes while exposing.
          const Eigen::Vector3f local(xn, yn, 1.0f);
          for (const ShutterPose& sp : shutter) {
            const Eigen::Vector3f ds = sp.R * local;
            float ts;
            value += Radiance(sp.origin, ds, ds.norm() / fx, &ts);
          }
          value /= static_cast<float>(shutter.size() + 1);
        }
        const float du = static_cast<float>(u) - cx, dv = static_cast<float>(v) - cy;
        value *= 1.0f - vig * (du * du + dv * dv);
        value = exposure.gain * value + exposure.bias;
        if (response) value = 255.0f * std::pow(std::max(0.0f, gain_c * value) / 255.0f, gamma_c);
        if (sigma > 0) {
          // Approximately Gaussian: sum of four uniform bytes (Irwin-Hall), unit variance.
          const std::uint32_t hsh = Hash2(u, v, noise_seed);
          const float sum = static_cast<float>((hsh & 255U) + ((hsh >> 8) & 255U) +
                                               ((hsh >> 16) & 255U) + (hsh >> 24));
          value += sigma * (sum - 510.0f) * (1.0f / 147.8f);
        }
        out[u] = static_cast<std::uint8_t>(std::clamp(value, 0.0f, 255.0f) + 0.5f);
      }
    }
  });
  return image;
}

StereoFrame StereoRenderer::Render(std::uint64_t frame_index, const Eigen::Isometry3d& T_w_c,
                                   bool with_depth, const Eigen::Isometry3d* T_w_prev) const {
  StereoFrame f;
  auto right_of = [&](const Eigen::Isometry3d& T) {
    Eigen::Isometry3d T_w_r = T;
    T_w_r.translation() += T.linear() * Eigen::Vector3d(calib_.baseline, 0, 0);
    return T_w_r;
  };
  const Eigen::Isometry3d T_w_r = right_of(T_w_c);
  f.left = RenderView(frame_index, 0, T_w_c, with_depth ? &f.depth : nullptr, T_w_prev);
  if (T_w_prev) {
    const Eigen::Isometry3d T_w_r_prev = right_of(*T_w_prev);
    f.right = RenderView(frame_index, 1, T_w_r, nullptr, &T_w_r_prev);
  } else {
    f.right = RenderView(frame_index, 1, T_w_r, nullptr);
  }
  return f;
}

}  // namespace cogmap::synth
