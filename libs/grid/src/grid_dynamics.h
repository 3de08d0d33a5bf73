#pragma once
// Numerical core of one grid-by-velocity module (see grid_module.h for the model).
// Activity layout m[nuy][nux][ty][tx] (nu index v = nuy * n_nu + nux).
#include <cogmap/grid/grid_module.h>

#include <Eigen/Core>

#include <vector>

namespace cogmap::grid {

using MatF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class GridDynamics {
 public:
  explicit GridDynamics(const GridOptions& o);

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

 private:
  void BuildTransforms();
  void BuildMixing();
  void Fold();
  void ApplyOperator();  // F_ -> hfold_

  GridOptions o_;
  int N_, n_, nn_, V_;      // n_theta, folded side, n_nu, n_nu^2
  int hx_, ny_, nb_, nbs_;  // half-spectrum x bins, y bins, bins, padded bin stride
  int rank_ = 0;
  std::vector<float> nu_;  // velocity coordinates of one axis
  std::vector<float> m_, i_nu_;
  float bias_ = 0.f;  // J0 * mean(m), refreshed by Fold()
  // Transforms (row-major): rows/cols documented in BuildTransforms().
  MatF ex_, ey_, u_, einv_, rx_;
  std::vector<float> w_re_, w_im_;  // [r][v][b]
  // Work buffers.
  MatF f_, g_, y_, p_, hc_, hy_, z_, g2_;
  MatF hfold_;                      // recurrent input, rows (ty mod n, v), all n_theta columns
  std::vector<float> m_re_, m_im_;  // [v][b]
  std::vector<float> zero_view_;    // I_view when nothing is injected
};

}  // namespace cogmap::grid
