#pragma once
// The two overlaps of sparse place codes (ascending lists of active cell ids) in use. They
// differ when the codes have different sizes, so every figure and table names the one it shows.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cogmap {

// |A n B| of two ascending id lists.
inline std::size_t CommonIds(const std::vector<std::uint32_t>& a,
                             const std::vector<std::uint32_t>& b) {
  std::size_t i = 0, j = 0, common = 0;
  while (i < a.size() && j < b.size()) {
    if (a[i] < b[j]) {
      ++i;
    } else if (b[j] < a[i]) {
      ++j;
    } else {
      ++common, ++i, ++j;
    }
  }
  return common;
}

// Cosine overlap |A n B| / sqrt(|A| |B|): the cosine of the binary codes (equals |A n B| / |A|
// when both have the same size). 0 if either is empty. The dentate gyrus evidence uses it.
inline double CosineOverlap(const std::vector<std::uint32_t>& a,
                            const std::vector<std::uint32_t>& b) {
  if (a.empty() || b.empty()) return 0.0;
  return CommonIds(a, b) / std::sqrt(static_cast<double>(a.size()) * b.size());
}

// Max-norm overlap |A n B| / max(|A|, |B|): the shared share of the larger code. 0 if either is
// empty. The experience map (vertex and follow tests) and the run report use it.
inline double MaxNormOverlap(const std::vector<std::uint32_t>& a,
                             const std::vector<std::uint32_t>& b) {
  if (a.empty() || b.empty()) return 0.0;
  return static_cast<double>(CommonIds(a, b)) / static_cast<double>(std::max(a.size(), b.size()));
}

}  // namespace cogmap
