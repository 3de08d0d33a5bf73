#pragma once
// The one SSE2 sum of absolute byte differences (psadbw) that the exact shift search
// (ShiftedSad) and the coarse index (template_index.cpp) both compare templates with.
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>

namespace cogmap::localview {

// acc + the SAD of `blocks` 16-byte blocks of a and b (two 64-bit partial sums).
inline __m128i AccumulateSad(__m128i acc, const std::uint8_t* a, const std::uint8_t* b,
                             int blocks) {
  for (int k = 0; k < blocks; ++k) {
    const __m128i va = _mm_loadu_si128(reinterpret_cast<const __m128i*>(a + 16 * k));
    const __m128i vb = _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + 16 * k));
    acc = _mm_add_epi64(acc, _mm_sad_epu8(va, vb));
  }
  return acc;
}

// The total of AccumulateSad's two partial sums.
inline std::uint32_t SadTotal(__m128i acc) {
  return static_cast<std::uint32_t>(_mm_cvtsi128_si32(acc) +
                                    _mm_cvtsi128_si32(_mm_srli_si128(acc, 8)));
}

}  // namespace cogmap::localview
#endif
