#include "cogmap/calib/injection.h"

#include <cmath>
#include <stdexcept>

namespace cogmap::calib {

void ReadOptions(config::Reader& r, InjectionOptions* o) {
  r.Get("strength", &o->strength, 0.0, 1000.0);
  r.Get("frames", &o->frames, 0, 1000);
  r.Get("max_distance_m", &o->max_distance_m, 0.0, 1000.0);
  r.Get("max_yaw_deg", &o->max_yaw_deg, 0.0, 180.0);
}

std::optional<PlanarViewMeasurement> GatedMeasurement(const ViewActivation& view,
                                                      const InjectionOptions& o) {
  if (!view.valid || view.novel || !view.verified) return std::nullopt;
  const PlanarViewMeasurement m = PlanarFromView(view);
  if (!std::isfinite(m.x) || !std::isfinite(m.y) || !std::isfinite(m.yaw)) return std::nullopt;
  if (std::hypot(m.x, m.y) > o.max_distance_m) return std::nullopt;
  if (std::abs(WrapAngle(m.yaw)) > o.max_yaw_deg * M_PI / 180.0) return std::nullopt;
  return m;
}

namespace {

// Shifts `count` rings of `n` samples each, spaced `stride` apart, with ring sample i at
// base + i * step: out(i) = (1 - f) in(i - s0) + f in(i - s0 - 1), shift = s0 + f.
void ShiftRings(const std::vector<float>& in, std::vector<float>* out, int n, int count,
                int ring_stride, int step, double shift) {
  const double whole = std::floor(shift);
  const auto f = static_cast<float>(shift - whole);
  const int s0 = static_cast<int>(std::fmod(whole, n) + n) % n;
  for (int r = 0; r < count; ++r) {
    const std::size_t base = static_cast<std::size_t>(r) * ring_stride;
    for (int i = 0; i < n; ++i) {
      const int a = (i - s0 + n) % n;
      const int b = (a - 1 + n) % n;
      (*out)[base + static_cast<std::size_t>(i) * step] =
          (1.f - f) * in[base + static_cast<std::size_t>(a) * step] +
          f * in[base + static_cast<std::size_t>(b) * step];
    }
  }
}

}  // namespace

std::vector<float> ShiftRing(const std::vector<float>& in, double shift) {
  if (in.empty() || !std::isfinite(shift)) return in;
  std::vector<float> out(in.size());
  ShiftRings(in, &out, static_cast<int>(in.size()), 1, 0, 1, shift);
  return out;
}

std::vector<float> ShiftTorus(const std::vector<float>& in, int n, double shift_x, double shift_y) {
  if (n <= 0 || in.size() != static_cast<std::size_t>(n) * n) {
    throw std::invalid_argument("ShiftTorus: expected n * n values");
  }
  if (!std::isfinite(shift_x) || !std::isfinite(shift_y)) return in;
  std::vector<float> along_x(in.size()), out(in.size());
  ShiftRings(in, &along_x, n, n, n, 1, shift_x);   // rows: ring along x
  ShiftRings(along_x, &out, n, n, 1, n, shift_y);  // columns: ring along y
  return out;
}

}  // namespace cogmap::calib
