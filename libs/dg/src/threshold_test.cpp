#include "cogmap/dg/threshold.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "cogmap/dg/options.h"

namespace cogmap::dg {
namespace {

struct Achieved {
  double mean = 0.0, sparsity = 0.0;
  int active = 0;
};

// Statistics of g [h - delta]+ over all M cells, computed independently of the solver's scan.
Achieved Evaluate(const std::vector<float>& h, const ThresholdSolution& s) {
  double sum = 0.0, sum2 = 0.0;
  Achieved a;
  for (float v : h) {
    const double p = s.gain * std::max(0.0, double(v) - s.delta);
    sum += p;
    sum2 += p * p;
    a.active += p > 0.0;
  }
  const double M = static_cast<double>(h.size());
  a.mean = sum / M;
  a.sparsity = (sum / M) * (sum / M) / (sum2 / M);
  return a;
}

std::vector<float> Draw(const std::string& kind, int M, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(3.0f, 0.2f);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::exponential_distribution<float> expo(2.0f);
  std::vector<float> h(M);
  for (float& v : h)
    v = kind == "normal" ? normal(rng) : kind == "uniform" ? uniform(rng) : expo(rng);
  return h;
}

TEST(ThresholdSolver, HitsSparsityAndMeanExactly) {
  ThresholdSolver solver;
  std::vector<std::uint32_t> order;
  for (const std::string kind : {"normal", "uniform", "exponential"}) {
    for (double a : {0.002, 0.01, 0.05, 0.2, 0.6}) {
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const auto h = Draw(kind, 6400, seed);
        const ThresholdSolution s = solver.Solve(h.data(), 6400, a, &order);
        ASSERT_TRUE(s.ok) << kind << " a=" << a;
        const Achieved got = Evaluate(h, s);
        EXPECT_NEAR(got.sparsity, a, 1e-6) << kind << " a=" << a;
        EXPECT_NEAR(got.mean, a, 1e-6) << kind << " a=" << a;
        EXPECT_EQ(got.active, s.n_active);
        ASSERT_EQ(static_cast<int>(order.size()), s.n_active);
        for (std::uint32_t i : order) EXPECT_GT(h[i], s.delta);
      }
    }
  }
}

TEST(ThresholdSolver, OutlierForcesTheFullScan) {
  // One huge input makes the code too sparse unless very many cells join: the solution lies
  // beyond the first candidates and the fallback over all cells must find it.
  auto h = Draw("normal", 6400, 7);
  h[123] = 1000.0f;
  ThresholdSolver solver;
  std::vector<std::uint32_t> order;
  const ThresholdSolution s = solver.Solve(h.data(), 6400, 0.01, &order);
  ASSERT_TRUE(s.ok);
  EXPECT_GT(s.n_active, 8 * 64 + 64);
  const Achieved got = Evaluate(h, s);
  EXPECT_NEAR(got.sparsity, 0.01, 1e-6);
  EXPECT_NEAR(got.mean, 0.01, 1e-6);
}

TEST(ThresholdSolver, UniformInputHasNoSolution) {
  std::vector<float> h(1000, 2.5f);
  ThresholdSolver solver;
  std::vector<std::uint32_t> order;
  EXPECT_FALSE(solver.Solve(h.data(), 1000, 0.01, &order).ok);
  EXPECT_TRUE(order.empty());
}

TEST(ThresholdSolver, GaussianActiveFractionMatchesTheModel) {
  const int M = 200000;
  const auto h = Draw("normal", M, 11);
  ThresholdSolver solver;
  std::vector<std::uint32_t> order;
  for (double a : {0.005, 0.01, 0.05}) {
    const ThresholdSolution s = solver.Solve(h.data(), M, a, &order);
    ASSERT_TRUE(s.ok);
    EXPECT_NEAR(double(s.n_active) / M / ExpectedActiveFraction(a), 1.0, 0.05) << a;
  }
}

}  // namespace
}  // namespace cogmap::dg
