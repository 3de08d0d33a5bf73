#pragma once
// Numerical core of one grid-by-velocity module (see grid_module.h for the model).
// Activity layout m[nuy][nux][ty][tx] (nu index v = nuy * n_nu + nux).
#include <cogmap/grid/grid_module.h>

#include <Eigen/Core>

#include <vector>

namespace cogmap::grid {

using MatF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// How the recurrent input is evaluated; both compute the same operator (to float rounding).
enum class GridOperator {
  // Per bin the fixed operator K C diag(exp(-i w.nu')), C = sum_r lambda_r u_r u_r^T: the
  // shifted spectra are projected onto the r eigenvectors, only the r projections go through
  // the inverse DFT, and U maps them back onto the nu units in space.
  kLowRank,
  // The previous evaluation, kept as the benchmarks' baseline: the projections are mapped back
  // onto all V nu units in the spectrum, then V inverse DFTs.
  kPerNuInverse,
};

// dst = lhs * rhs (row-major, dst sized by the caller) with every sum in the order of Eigen 3.4's
// SSE product kernel (gebp, float: 8 x 4 register blocks, see the .cpp), so its values are
// Eigen's bit for bit, while the loops run on AVX2 where the CPU has it (simd::Dispatch; no FMA).
void ProductInEigenOrder(const MatF& lhs, const MatF& rhs, MatF* dst);
void ProductInEigenOrder(const float* lhs, int lhs_stride, const float* rhs, int rhs_stride,
                         int rows, int cols, int depth, float* dst, int dst_stride);

class GridDynamics {
 public:
  explicit GridDynamics(const GridOptions& o, GridOperator op = GridOperator::kLowRank);

  // Sets the velocity input I_nu for the neural velocity (ux, uy) (rad).
  void SetVelocity(double ux, double uy);
  // n forward-Euler substeps of length h (s) with per-theta injection i_view ([ty][tx], or
  // nullptr for none).
  void Run(int n, double h, const float* i_view);
  // Recurrent input (without I_nu, I_view) of the current activity, full layout; for tests.
  std::vector<float> RecurrentInput();

  std::vector<float>& m() { return m_; }
  const std::vector<float>& m() const { return m_; }
  int rank() const { return rank_; }
  const std::vector<float>& nu() const { return nu_; }
  GridOperator op() const { return op_; }

 private:
  void BuildTransforms();
  void BuildMixing();
  void Fold();               // m_ -> f_, bias_
  void ApplyOperator();      // f_ -> hfold_ (either operator)
  void ApplyLowRank();       // GridOperator::kLowRank
  void ApplyPerNuInverse();  // GridOperator::kPerNuInverse
  // Rows of spectra [re bins | im bins] to hy_: one row per qy, columns (row, [re | im] qx).
  void BinsToColumns(const MatF& spectra);
  // Recurrent input of the nu sheet v plus c, tiled to n_theta x n_theta, into hsheet_.
  void TiledSheet(int v, float c);
  // The same for the first n rows only (kLowRank; the other row blocks repeat them).
  void TiledBlock(int v, float c);
  // One Euler substep of every unit from hfold_, then the fold of the new activity into f_.
  void StepLowRank(float alpha, const float* i_view);
  void StepPerNuInverse(float alpha, const float* i_view);  // the previous loops

  GridOptions o_;
  GridOperator op_;
  int N_, n_, nn_, V_;      // n_theta, folded side, n_nu, n_nu^2
  int hx_, ny_, nb_, nbs_;  // half-spectrum x bins, y bins, bins, padded bin stride
  int rank_ = 0;
  std::vector<float> nu_;  // velocity coordinates of one axis
  std::vector<float> m_, i_nu_;
  float bias_ = 0.f;  // J0 * mean(m), refreshed by Fold()
  // Transforms (row-major), shapes per operator: see BuildTransforms().
  MatF ex_, ey_, einv_, rx_;
  MatF u_;                          // u_r(v), V x r
  MatF ut_;                         // kLowRank: lambda_r u_r(v), r x V
  MatF ph_;                         // kLowRank: s_b exp(-i w_b . nu_v), V x 2 nbs ([re | im])
  std::vector<float> w_re_, w_im_;  // kPerNuInverse: W[r][v][b] = s_b lambda_r u_r(v) exp(..)
  // Work buffers (shapes per operator).
  MatF f_;            // folded sheets, rows (jy, v), n columns
  MatF g_, y_;        // forward DFT along x, then y
  MatF a_;            // kLowRank: shifted weighted spectra, V x 2 nbs
  MatF p_;            // projections P_r, r x 2 nbs
  MatF hc_;           // kPerNuInverse: spectra back on the nu units, V x 2 nbs
  MatF hy_, z_, g2_;  // inverse DFT along y, then x
  MatF r_;            // kLowRank: the r projections in space, (r, jy) x n
  MatF hfold_;        // recurrent input: kLowRank V x n^2 ([v][jy][jx]); kPerNuInverse (jy, v) x N
  std::vector<float> m_re_, m_im_;  // kPerNuInverse: spectra [v][b]
  std::vector<float> hsheet_;       // TiledSheet's output
  std::vector<float> tile_;         // StepLowRank: a sheet folded along y
  std::vector<float> zero_view_;    // kPerNuInverse: I_view when nothing is injected
};

}  // namespace cogmap::grid
