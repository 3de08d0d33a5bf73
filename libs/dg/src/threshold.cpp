#include "cogmap/dg/threshold.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace cogmap::dg {

// Candidates sorted first: a threshold-linear code with sparsity a has roughly 2-3 a M active
// cells on bell-shaped inputs; if the solution lies deeper, the solver falls back to all M.
int ThresholdCandidates(int M, double a) {
  return std::min(M, static_cast<int>(std::ceil(8.0 * a * M)) + 64);
}

bool ThresholdSolver::ScanSorted(const float* h, int n_sorted, int M, double a,
                                 ThresholdSolution* out) const {
  const double aM = a * M;
  // Shift by the largest input so that the variance is not lost to a common offset.
  const double top = h[index_[0]];
  double s1 = 0.0, s2 = 0.0;  // prefix sums of (h - top) and (h - top)^2
  for (int k = 1; k <= n_sorted; ++k) {
    const double hk = h[index_[k - 1]] - top;
    s1 += hk;
    s2 += hk * hk;
    if (k <= aM) continue;  // sparsity <= k/M: fewer cells cannot reach a
    const double mu = s1 / k;
    const double var = std::max(0.0, s2 / k - mu * mu);
    if (var <= 0.0) continue;
    const double delta = mu - std::sqrt(aM * var / (k - aM));
    const double next = k < M ? h[index_[k]] - top : -std::numeric_limits<double>::infinity();
    if (delta <= hk && delta >= next) {
      out->ok = true;
      out->delta = delta + top;
      out->n_active = k;
      out->gain = aM / (s1 - k * delta);
      return true;
    }
  }
  return false;
}

ThresholdSolution ThresholdSolver::Solve(const float* h, int M, double a,
                                         std::vector<std::uint32_t>* order) {
  ThresholdSolution sol;
  order->clear();
  if (M <= 0 || !(a > 0.0) || a > 1.0) return sol;
  index_.resize(M);
  std::iota(index_.begin(), index_.end(), 0u);
  // Descending input, ties broken by index: the result is deterministic.
  auto greater = [h](std::uint32_t i, std::uint32_t j) {
    return h[i] > h[j] || (h[i] == h[j] && i < j);
  };
  int n = ThresholdCandidates(M, a);
  if (n < M) {
    std::nth_element(index_.begin(), index_.begin() + n, index_.end(), greater);
    std::sort(index_.begin(), index_.begin() + n, greater);
  } else {
    std::sort(index_.begin(), index_.end(), greater);
  }
  // The scan over the first n needs h_(n+1): after nth_element it sits at position n.
  if (!ScanSorted(h, n, M, a, &sol) && n < M) {
    sol.full_sort = true;
    std::sort(index_.begin(), index_.end(), greater);
    ScanSorted(h, M, M, a, &sol);
  }
  if (!sol.ok) return sol;
  // Cells exactly at the threshold have zero rate: drop them from the active set.
  int k = sol.n_active;
  while (k > 0 && !(static_cast<double>(h[index_[k - 1]]) > sol.delta)) --k;
  sol.n_active = k;
  order->assign(index_.begin(), index_.begin() + k);
  return sol;
}

}  // namespace cogmap::dg
