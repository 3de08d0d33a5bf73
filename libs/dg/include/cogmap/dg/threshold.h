#pragma once
// Exact threshold and gain of the threshold-linear place code
//   p_i = g [h_i - delta]+,   mean(p) = a,   <p>^2 / <p^2> = a.
// The sparsity does not depend on g and decreases monotonically with delta (its derivative is
// 2u(u^2 - k v)/v^2 <= 0 by Cauchy-Schwarz, u = sum (h-delta)+, v = sum (h-delta)+^2, k active),
// so with the inputs sorted descending there is one active count k for which
//   (k/M) x^2 / (x^2 + V_k) = a,   x = mu_k - delta,
// where mu_k, V_k are the mean and variance of the k largest inputs: x = sqrt(a M V_k/(k - a M)).
// The solver scans k with prefix sums and accepts the k whose delta lies in
// [h_(k+1), h_(k)]; then g = a M / sum (h - delta)+. No iteration, no tolerance.
#include <cstdint>
#include <vector>

namespace cogmap::dg {

struct ThresholdSolution {
  bool ok = false;     ///< false when no threshold exists (e.g. all inputs equal)
  double delta = 0.0;  ///< threshold
  double gain = 0.0;   ///< g
  int n_active = 0;    ///< cells with h_i > delta
  /// The solution is not among the ThresholdCandidates(M, a) largest inputs: all were sorted.
  bool full_sort = false;
};

// How many of the largest inputs the solver sorts first: without full_sort, Solve reads only
// these and the next largest input.
int ThresholdCandidates(int M, double a);

class ThresholdSolver {
 public:
  // Solves for inputs h[0..M) and target a in (0, 1]. `order` receives the indices of the
  // n_active largest inputs (descending input). Reuses internal scratch: not thread-safe.
  ThresholdSolution Solve(const float* h, int M, double a, std::vector<std::uint32_t>* order);

 private:
  bool ScanSorted(const float* h, int n_sorted, int M, double a, ThresholdSolution* out) const;
  std::vector<std::uint32_t> index_;
};

}  // namespace cogmap::dg
