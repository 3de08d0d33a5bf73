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
  const float a = Signed(Mix(base)), b = Signed(Mix(base + kPrimeX));
  const float c = Signed(Mix(base + kPrimeY)), d = Signed(Mix(base + kPrimeX + kPrimeY));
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
    const float a = Signed(Mix(base)), b = Signed(Mix(base + kPrimeX));
    const float c = Signed(Mix(base + kPrimeY)), d = Signed(Mix(base + kPrimeX + kPrimeY));
    layer[k] = Lerp(Lerp(a, b, tx), Lerp(c, d, tx), ty);
  }
  return Lerp(layer[0], layer[1], tz);
}

// Weight of an octave of wavelength `wavelength` seen with pixel footprint `footprint` (m):
// 1 while the wavelength spans > 4 pixels, 0 below 2 pixels.
inline float OctaveWeight(float wavelength, float footprint) {
  return Clamp01(wavelength / footprint * 0.5f - 1.0f);
}

// Fractal sum of 2D value noise; first octave has wavelength `wavelength`, each next one half
// as long with amplitude * `gain`. Amplitudes are normalised so the full sum is in [-1, 1].
inline float Fbm2(float x, float y, float wavelength, int octaves, float gain, float footprint,
                  std::uint32_t seed) {
  float sum = 0.0f, norm = 0.0f, amp = 1.0f;
  for (int i = 0; i < octaves; ++i) {
    norm += amp;
    const float w = OctaveWeight(wavelength, footprint);
    if (w > 0.0f) {
      const float f = 1.0f / wavelength;
      // A per-octave offset decorrelates the lattices of the octaves.
      sum += w * amp * Value2(x * f + 17.3f * i, y * f - 9.1f * i, seed + 101U * i);
    }
    wavelength *= 0.5f;
    amp *= gain;
  }
  return sum / norm;
}

// As Fbm2 in 3D.
inline float Fbm3(float x, float y, float z, float wavelength, int octaves, float gain,
                  float footprint, std::uint32_t seed) {
  float sum = 0.0f, norm = 0.0f, amp = 1.0f;
  for (int i = 0; i < octaves; ++i) {
    norm += amp;
    const float w = OctaveWeight(wavelength, footprint);
    if (w > 0.0f) {
      const float f = 1.0f / wavelength;
      sum +=
          w * amp * Value3(x * f + 5.7f * i, y * f + 3.3f * i, z * f - 7.9f * i, seed + 131U * i);
    }
    wavelength *= 0.5f;
    amp *= gain;
  }
  return sum / norm;
}

// Box-filtered indicator of [a, b] on the unit period at coordinate `x` (in periods), for a
// filter width `w` (in periods): anti-aliased window and tile patterns.
inline float Pulse(float x, float a, float b, float w) {
  const float f = x - Floor(x);
  const float hw = 0.5f * w + 1e-4f;
  return Clamp01((f - a) / (2.0f * hw) + 0.5f) - Clamp01((f - b) / (2.0f * hw) + 0.5f);
}

}  // namespace cogmap::synth::noise
