#pragma once
// Cheap integer hashing and band-limited value noise. Every octave is faded out once its
// wavelength approaches the pixel footprint, so textures do not alias (flicker) with distance,
// which a direct photometric VO would otherwise see as noise.
#include <cmath>
#include <cstdint>

namespace cogmap::synth::noise {

inline std::uint32_t Mix(std::uint32_t h) {
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  h *= 0x846ca68bU;
  h ^= h >> 16;
  return h;
}

// Cheaper finaliser (one multiply) for the lattice values of the value noise, evaluated 4-8
// times per octave per pixel: its top 24 bits are well mixed, which is all Unit() uses.
inline std::uint32_t MixLattice(std::uint32_t h) {
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  return h;
}

constexpr std::uint32_t kPrimeX = 0x8DA6B343U, kPrimeY = 0xD8163841U, kPrimeZ = 0xCB1AB31FU;

// Lattice hash; one finaliser over a linear combination keeps it cheap (it is evaluated four
// times per noise octave per pixel).
inline std::uint32_t Hash2(std::int32_t x, std::int32_t y, std::uint32_t seed) {
  return Mix(static_cast<std::uint32_t>(x) * kPrimeX + static_cast<std::uint32_t>(y) * kPrimeY +
             seed * 0x9E3779B1U);
}

inline std::uint32_t Hash3(std::int32_t x, std::int32_t y, std::int32_t z, std::uint32_t seed) {
  return Mix(static_cast<std::uint32_t>(x) * kPrimeX + static_cast<std::uint32_t>(y) * kPrimeY +
             static_cast<std::uint32_t>(z) * kPrimeZ + seed * 0x9E3779B1U);
}

// Uniform in [0, 1).
inline float Unit(std::uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }
// Uniform in [-1, 1).
inline float Signed(std::uint32_t h) { return Unit(h) * 2.0f - 1.0f; }

// floor() without a libm call (x86-64 baseline has no SSE4.1 roundss); |x| < 2^31.
inline float Floor(float x) {
  const auto i = static_cast<float>(static_cast<std::int32_t>(x));
  return i > x ? i - 1.0f : i;
}

inline float Smooth(float t) { return t * t * (3.0f - 2.0f * t); }
inline float Lerp(float a, float b, float t) { return a + (b - a) * t; }
inline float Clamp01(float x) { return x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x); }
inline float SmoothStep(float a, float b, float x) { return Smooth(Clamp01((x - a) / (b - a))); }

// 2D value noise in [-1, 1], lattice spacing 1.
inline float Value2(float x, float y, std::uint32_t seed) {
  const float fx = Floor(x), fy = Floor(y);
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
  const float tx = Smooth(x - fx), ty = Smooth(y - fy);
  const std::uint32_t base = static_cast<std::uint32_t>(ix) * kPrimeX +
                             static_cast<std::uint32_t>(iy) * kPrimeY + seed * 0x9E3779B1U;
  const float a = Signed(MixLattice(base)), b = Signed(MixLattice(base + kPrimeX));
  const float c = Signed(MixLattice(base + kPrimeY)),
              d = Signed(MixLattice(base + kPrimeX + kPrimeY));
  return Lerp(Lerp(a, b, tx), Lerp(c, d, tx), ty);
}

// 3D value noise in [-1, 1], lattice spacing 1.
inline float Value3(float x, float y, float z, std::uint32_t seed) {
  const float fx = Floor(x), fy = Floor(y), fz = Floor(z);
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy),
             iz = static_cast<std::int32_t>(fz);
  const float tx = Smooth(x - fx), ty = Smooth(y - fy), tz = Smooth(z - fz);
  std::uint32_t base = static_cast<std::uint32_t>(ix) * kPrimeX +
                       static_cast<std::uint32_t>(iy) * kPrimeY +
                       static_cast<std::uint32_t>(iz) * kPrimeZ + seed * 0x9E3779B1U;
  float layer[2];
  for (int k = 0; k < 2; ++k, base += kPrimeZ) {
    const float a = Signed(MixLattice(base)), b = Signed(MixLattice(base + kPrimeX));
    const float c = Signed(MixLattice(base + kPrimeY)),
                d = Signed(MixLattice(base + kPrimeX + kPrimeY));
    layer[k] = Lerp(Lerp(a, b, tx), Lerp(c, d, tx), ty);
  }
  return Lerp(layer[0], layer[1], tz);
}

// Weight of an octave of wavelength `wavelength` seen with pixel footprint `footprint` (m):
// 1 while the wavelength spans > 4 pixels, 0 below 2 pixels.
inline float OctaveWeight(float wavelength, float footprint) {
  return Clamp01(wavelength / footprint * 0.5f - 1.0f);
}

// Four octaves of a fractal sum are evaluated at once, one per SIMD lane (GCC vector
// extensions: SSE2 on the x86-64 baseline, no target-specific code).
using V4f = float __attribute__((vector_size(16)));
using V4i = std::int32_t __attribute__((vector_size(16)));
using V4u = std::uint32_t __attribute__((vector_size(16)));

inline V4f FloorV(V4f x) {
  const V4f i = __builtin_convertvector(__builtin_convertvector(x, V4i), V4f);
  return i + __builtin_convertvector(i > x, V4f);  // true is -1
}
inline V4f SmoothV(V4f t) { return t * t * (3.0f - 2.0f * t); }
inline V4f LerpV(V4f a, V4f b, V4f t) { return a + (b - a) * t; }
inline V4f SignedV(V4u h) {
  return __builtin_convertvector(reinterpret_cast<V4i>(h >> 8), V4f) * (2.0f / 16777216.0f) - 1.0f;
}
inline V4u MixLatticeV(V4u h) {
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  return h;
}
inline float HorizontalSum(V4f v) { return (v[0] + v[1]) + (v[2] + v[3]); }

// Lane weights w * amp of octaves first..first+3 (0 for lanes >= octaves) and their inverse
// wavelengths; returns false if all four are faded out (and so are all later octaves).
inline bool OctaveLanes(float wavelength, int first, int octaves, float gain, float footprint,
                        V4f* weight, V4f* freq) {
  const float scale = 1.0f / static_cast<float>(1 << first);
  if (wavelength * scale / footprint * 0.5f - 1.0f <= 0.0f) return false;
  float amp = 1.0f;
  for (int i = 0; i < first; ++i) amp *= gain;
  const V4f lane = {0.0f, 1.0f, 2.0f, 3.0f};
  const V4f halving = {1.0f, 0.5f, 0.25f, 0.125f};
  const V4f amps = {amp, amp * gain, amp * gain * gain, amp * gain * gain * gain};
  const V4f wl = wavelength * scale * halving;
  V4f w = wl / footprint * 0.5f - 1.0f;
  w = w < 0.0f ? V4f{} : (w > 1.0f ? V4f{} + 1.0f : w);
  w = lane + static_cast<float>(first) < static_cast<float>(octaves) ? w : V4f{};
  *weight = w * amps;
  *freq = 1.0f / wl;
  return true;
}

inline float OctaveNorm(int octaves, float gain) {
  float norm = 0.0f, amp = 1.0f;
  for (int i = 0; i < octaves; ++i, amp *= gain) norm += amp;
  return norm;
}

// Fractal sum of 2D value noise; first octave has wavelength `wavelength`, each next one half
// as long with amplitude * `gain`. Amplitudes are normalised so the full sum is in [-1, 1].
// Octaves whose wavelength approaches the footprint fade out (OctaveWeight).
inline float Fbm2(float x, float y, float wavelength, int octaves, float gain, float footprint,
                  std::uint32_t seed) {
  V4f sum = {};
  for (int first = 0; first < octaves; first += 4) {
    V4f weight, freq;
    if (!OctaveLanes(wavelength, first, octaves, gain, footprint, &weight, &freq)) break;
    // A per-octave offset decorrelates the lattices of the octaves.
    const V4f oct = V4f{0.0f, 1.0f, 2.0f, 3.0f} + static_cast<float>(first);
    const V4f px = x * freq + 17.3f * oct, py = y * freq - 9.1f * oct;
    const V4f fx = FloorV(px), fy = FloorV(py);
    const V4f tx = SmoothV(px - fx), ty = SmoothV(py - fy);
    const V4u lane_seed = seed + 101U * (V4u{0U, 1U, 2U, 3U} + static_cast<std::uint32_t>(first));
    const V4u base = reinterpret_cast<V4u>(__builtin_convertvector(fx, V4i)) * kPrimeX +
                     reinterpret_cast<V4u>(__builtin_convertvector(fy, V4i)) * kPrimeY +
                     lane_seed * 0x9E3779B1U;
    const V4f a = SignedV(MixLatticeV(base)), b = SignedV(MixLatticeV(base + kPrimeX));
    const V4f c = SignedV(MixLatticeV(base + kPrimeY));
    const V4f d = SignedV(MixLatticeV(base + (kPrimeX + kPrimeY)));
    sum += weight * LerpV(LerpV(a, b, tx), LerpV(c, d, tx), ty);
  }
  return HorizontalSum(sum) / OctaveNorm(octaves, gain);
}

// As Fbm2 in 3D.
inline float Fbm3(float x, float y, float z, float wavelength, int octaves, float gain,
                  float footprint, std::uint32_t seed) {
  V4f sum = {};
  for (int first = 0; first < octaves; first += 4) {
    V4f weight, freq;
    if (!OctaveLanes(wavelength, first, octaves, gain, footprint, &weight, &freq)) break;
    const V4f oct = V4f{0.0f, 1.0f, 2.0f, 3.0f} + static_cast<float>(first);
    const V4f px = x * freq + 5.7f * oct, py = y * freq + 3.3f * oct, pz = z * freq - 7.9f * oct;
    const V4f fx = FloorV(px), fy = FloorV(py), fz = FloorV(pz);
    const V4f tx = SmoothV(px - fx), ty = SmoothV(py - fy), tz = SmoothV(pz - fz);
    const V4u lane_seed = seed + 131U * (V4u{0U, 1U, 2U, 3U} + static_cast<std::uint32_t>(first));
    V4u base = reinterpret_cast<V4u>(__builtin_convertvector(fx, V4i)) * kPrimeX +
               reinterpret_cast<V4u>(__builtin_convertvector(fy, V4i)) * kPrimeY +
               reinterpret_cast<V4u>(__builtin_convertvector(fz, V4i)) * kPrimeZ +
               lane_seed * 0x9E3779B1U;
    V4f layer[2];
    for (int k = 0; k < 2; ++k, base += kPrimeZ) {
      const V4f a = SignedV(MixLatticeV(base)), b = SignedV(MixLatticeV(base + kPrimeX));
      const V4f c = SignedV(MixLatticeV(base + kPrimeY));
      const V4f d = SignedV(MixLatticeV(base + (kPrimeX + kPrimeY)));
      layer[k] = LerpV(LerpV(a, b, tx), LerpV(c, d, tx), ty);
    }
    sum += weight * LerpV(layer[0], layer[1], tz);
  }
  return HorizontalSum(sum) / OctaveNorm(octaves, gain);
}

// Box-filtered indicator of [a, b] on the unit period at coordinate `x` (in periods), for a
// filter width `w` (in periods): anti-aliased window and tile patterns.
inline float Pulse(float x, float a, float b, float w) {
  const float f = x - Floor(x);
  const float hw = 0.5f * w + 1e-4f;
  return Clamp01((f - a) / (2.0f * hw) + 0.5f) - Clamp01((f - b) / (2.0f * hw) + 0.5f);
}

}  // namespace cogmap::synth::noise
