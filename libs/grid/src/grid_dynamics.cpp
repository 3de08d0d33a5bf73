#include "grid_dynamics.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace cogmap::grid {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// Distance on the lattice cell of period 2 pi / k: mod(d + pi/k, 2pi/k) - pi/k.
double LatticeDistance(double d, int k) {
  const double period = kTwoPi / k;
  double r = std::fmod(d + 0.5 * period, period);
  if (r < 0) r += period;
  return r - 0.5 * period;
}

// Forward Euler on one row of units: m += alpha (f(h + c + i) - m), f = [.]_+ .
void UpdateRow(const float* __restrict h, const float* __restrict inj, float c, float alpha,
               int len, float* __restrict m) {
  for (int i = 0; i < len; ++i) {
    const float x = h[i] + c + inj[i];
    const float rate = x > 0.f ? x : 0.f;
    m[i] += alpha * (rate - m[i]);
  }
}

}  // namespace

GridDynamics::GridDynamics(const GridOptions& o) : o_(o) {
  if (o.k < 1 || o.n_theta % o.k != 0 || o.n_theta / o.k < 2) {
    throw std::invalid_argument(
        "grid: n_theta must be a multiple of k with at least 2 units per "
        "lattice period");
  }
  if (o.n_nu < 1) throw std::invalid_argument("grid: n_nu must be >= 1");
  N_ = o.n_theta;
  n_ = N_ / o.k;
  nn_ = o.n_nu;
  V_ = nn_ * nn_;
  const int qmax = (n_ - 1) / 2;  // the Nyquist bin of an even n is left out
  hx_ = qmax + 1;
  ny_ = 2 * qmax + 1;
  nb_ = ny_ * hx_;
  nbs_ = (nb_ + 7) / 8 * 8;
  nu_.resize(nn_);
  for (int i = 0; i < nn_; ++i) {
    nu_[i] = nn_ == 1 ? 0.f : static_cast<float>(-o.L_t + 2.0 * o.L_t * i / (nn_ - 1));
  }
  m_.assign(static_cast<std::size_t>(V_) * N_ * N_, 0.f);
  i_nu_.assign(V_, 0.f);
  BuildTransforms();
  BuildMixing();
  f_.setZero(n_ * V_, n_);
  g_.resize(n_ * V_, 2 * hx_);
  y_.resize(2 * ny_, V_ * 2 * hx_);
  m_re_.assign(static_cast<std::size_t>(V_) * nbs_, 0.f);
  m_im_.assign(static_cast<std::size_t>(V_) * nbs_, 0.f);
  p_.setZero(rank_, 2 * nbs_);
  hc_.resize(V_, 2 * nbs_);
  hy_.resize(ny_, V_ * 2 * hx_);
  z_.resize(2 * n_, V_ * 2 * hx_);
  g2_.resize(n_ * V_, 2 * hx_);
  hfold_.resize(n_ * V_, N_);
  zero_view_.assign(static_cast<std::size_t>(N_) * N_, 0.f);
  SetVelocity(0.0, 0.0);
}

// Forward DFT along x (half spectrum, qx = 0..hx-1): g = f * ex_, ex_ = [cos | -sin] (n x 2hx).
// Forward DFT along y (qy = -qmax..qmax): ey_ = [cos; -sin] (2ny x n).
// Inverse along y: einv_ = [cos; sin] (2n x ny). Inverse along x (Hermitian weights c_qx):
// rx_ = [c cos; -c sin] (2hx x n).
void GridDynamics::BuildTransforms() {
  const int qmax = hx_ - 1;
  ex_.resize(n_, 2 * hx_);
  rx_.resize(2 * hx_, N_);  // tiled k times: the last GEMM writes whole rows
  for (int j = 0; j < n_; ++j) {
    for (int q = 0; q < hx_; ++q) {
      const double a = kTwoPi * q * j / n_;
      const double c = q == 0 ? 1.0 : 2.0;
      ex_(j, q) = static_cast<float>(std::cos(a));
      ex_(j, hx_ + q) = static_cast<float>(-std::sin(a));
      for (int t = j; t < N_; t += n_) {
        rx_(q, t) = static_cast<float>(c * std::cos(a));
        rx_(hx_ + q, t) = static_cast<float>(-c * std::sin(a));
      }
    }
  }
  ey_.resize(2 * ny_, n_);
  einv_.resize(2 * n_, ny_);
  for (int iy = 0; iy < ny_; ++iy) {
    const int q = iy - qmax;
    for (int j = 0; j < n_; ++j) {
      const double a = kTwoPi * q * j / n_;
      ey_(iy, j) = static_cast<float>(std::cos(a));
      ey_(ny_ + iy, j) = static_cast<float>(-std::sin(a));
      einv_(j, iy) = static_cast<float>(std::cos(a));
      einv_(n_ + j, iy) = static_cast<float>(std::sin(a));
    }
  }
}

// W[r][v][b] = s_b * lambda_r * u_r(v) * exp(-i w_b . nu_v), s_b = K^(b) / (n^2 N^2 V), and
// U[v][r] = u_r(v), where C = cos(lambda |nu - nu'|) ~ sum_r lambda_r u_r u_r^T.
void GridDynamics::BuildMixing() {
  const int k = o_.k;
  const int qmax = hx_ - 1;
  // Kernel on one lattice cell (n x n samples) and its spectrum on the kept bins.
  std::vector<double> kernel(static_cast<std::size_t>(n_) * n_);
  for (int jy = 0; jy < n_; ++jy) {
    for (int jx = 0; jx < n_; ++jx) {
      const double dx = LatticeDistance(kTwoPi * jx / N_, k);
      const double dy = LatticeDistance(kTwoPi * jy / N_, k);
      kernel[jy * n_ + jx] = o_.Jk * std::cos(k * std::sqrt(dx * dx + dy * dy));
    }
  }
  std::vector<double> khat(nb_);
  for (int iy = 0; iy < ny_; ++iy) {
    for (int qx = 0; qx < hx_; ++qx) {
      double s = 0.0;  // the kernel is even, so its spectrum is real
      for (int jy = 0; jy < n_; ++jy) {
        for (int jx = 0; jx < n_; ++jx) {
          s += kernel[jy * n_ + jx] * std::cos(kTwoPi * (qx * jx + (iy - qmax) * jy) / n_);
        }
      }
      khat[iy * hx_ + qx] = s / (static_cast<double>(n_) * n_ * N_ * N_ * V_);
    }
  }
  // Velocity mixing C and its eigen-expansion, largest |lambda_r| first.
  Eigen::MatrixXd c(V_, V_);
  for (int a = 0; a < V_; ++a) {
    for (int b = 0; b < V_; ++b) {
      const double dx = nu_[a % nn_] - nu_[b % nn_];
      const double dy = nu_[a / nn_] - nu_[b / nn_];
      c(a, b) = std::cos(o_.lambda * std::sqrt(dx * dx + dy * dy));
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
  std::vector<int> order(V_);
  std::iota(order.begin(), order.end(), 0);
  const Eigen::VectorXd ev = eig.eigenvalues();
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return std::abs(ev(a)) > std::abs(ev(b)); });
  const double total = ev.squaredNorm();
  double kept = 0.0;
  rank_ = 0;
  while (rank_ < V_) {
    kept += ev(order[rank_]) * ev(order[rank_]);
    ++rank_;
    if (total - kept <= o_.mixing_tolerance * o_.mixing_tolerance * total) break;
  }
  u_.resize(V_, rank_);
  w_re_.assign(static_cast<std::size_t>(rank_) * V_ * nbs_, 0.f);
  w_im_.assign(w_re_.size(), 0.f);
  for (int r = 0; r < rank_; ++r) {
    const double lam = ev(order[r]);
    for (int v = 0; v < V_; ++v) {
      const double uv = eig.eigenvectors()(v, order[r]);
      u_(v, r) = static_cast<float>(uv);
      const double nux = nu_[v % nn_];
      const double nuy = nu_[v / nn_];
      for (int iy = 0; iy < ny_; ++iy) {
        for (int qx = 0; qx < hx_; ++qx) {
          const int b = iy * hx_ + qx;
          const double phase = -(k * qx * nux + k * (iy - qmax) * nuy);
          const double amp = khat[b] * lam * uv;
          const std::size_t idx = (static_cast<std::size_t>(r) * V_ + v) * nbs_ + b;
          w_re_[idx] = static_cast<float>(amp * std::cos(phase));
          w_im_[idx] = static_cast<float>(amp * std::sin(phase));
        }
      }
    }
  }
}

void GridDynamics::SetVelocity(double ux, double uy) {
  const double two_s2 = 2.0 * o_.sigma_t * o_.sigma_t;
  for (int v = 0; v < V_; ++v) {
    const double dx = nu_[v % nn_] - ux;
    const double dy = nu_[v / nn_] - uy;
    i_nu_[v] = static_cast<float>(
        o_.I_t * (1.0 - o_.epsilon + o_.epsilon * std::exp(-(dx * dx + dy * dy) / two_s2)));
  }
}

void GridDynamics::Fold() {
  f_.setZero();
  for (int v = 0; v < V_; ++v) {
    const float* mv = &m_[static_cast<std::size_t>(v) * N_ * N_];
    for (int ty = 0; ty < N_; ++ty) {
      float* frow = &f_((ty % n_) * V_ + v, 0);
      const float* mrow = mv + ty * N_;
      for (int tx = 0; tx < N_; ++tx) frow[tx % n_] += mrow[tx];
    }
  }
  bias_ = static_cast<float>(o_.J0 * f_.cast<double>().sum() / (double(N_) * N_ * V_));
}

void GridDynamics::ApplyOperator() {
  const int w2 = 2 * hx_;
  // DFT of the folded sheets: x, then y (one GEMM each over all nu).
  g_.noalias() = f_ * ex_;
  y_.noalias() = ey_ * Eigen::Map<const MatF>(g_.data(), n_, V_ * w2);
  for (int iy = 0; iy < ny_; ++iy) {
    const float* a = &y_(iy, 0);
    const float* bb = &y_(ny_ + iy, 0);
    for (int v = 0; v < V_; ++v) {
      float* mr = &m_re_[static_cast<std::size_t>(v) * nbs_ + iy * hx_];
      float* mi = &m_im_[static_cast<std::size_t>(v) * nbs_ + iy * hx_];
      const int o = v * w2;
      for (int qx = 0; qx < hx_; ++qx) {
        mr[qx] = a[o + qx] - bb[o + hx_ + qx];
        mi[qx] = a[o + hx_ + qx] + bb[o + qx];
      }
    }
  }
  // Shift by nu' and the low-rank projection, per bin: P_r = sum_v W[r][v] M[v].
  for (int r = 0; r < rank_; ++r) {
    float* __restrict pr = &p_(r, 0);
    float* __restrict pi = pr + nbs_;
    std::fill(pr, pr + 2 * nbs_, 0.f);
    for (int v = 0; v < V_; ++v) {
      const std::size_t off = (static_cast<std::size_t>(r) * V_ + v) * nbs_;
      const float* __restrict wr = &w_re_[off];
      const float* __restrict wi = &w_im_[off];
      const float* __restrict mr = &m_re_[static_cast<std::size_t>(v) * nbs_];
      const float* __restrict mi = &m_im_[static_cast<std::size_t>(v) * nbs_];
      for (int b = 0; b < nbs_; ++b) {
        pr[b] += wr[b] * mr[b] - wi[b] * mi[b];
        pi[b] += wr[b] * mi[b] + wi[b] * mr[b];
      }
    }
  }
  hc_.noalias() = u_ * p_;  // back onto the nu units
  for (int iy = 0; iy < ny_; ++iy) {
    float* dst = &hy_(iy, 0);
    for (int v = 0; v < V_; ++v) {
      const float* src = &hc_(v, 0);
      for (int qx = 0; qx < hx_; ++qx) {
        dst[v * w2 + qx] = src[iy * hx_ + qx];
        dst[v * w2 + hx_ + qx] = src[nbs_ + iy * hx_ + qx];
      }
    }
  }
  // Inverse DFT: y, then x (Hermitian half spectrum).
  z_.noalias() = einv_ * hy_;
  for (int j = 0; j < n_; ++j) {
    const float* c = &z_(j, 0);
    const float* s = &z_(n_ + j, 0);
    for (int v = 0; v < V_; ++v) {
      float* g = &g2_(j * V_ + v, 0);
      const int o = v * w2;
      for (int qx = 0; qx < hx_; ++qx) {
        g[qx] = c[o + qx] - s[o + hx_ + qx];
        g[hx_ + qx] = c[o + hx_ + qx] + s[o + qx];
      }
    }
  }
  hfold_.noalias() = g2_ * rx_;
}

void GridDynamics::Run(int n, double h, const float* i_view) {
  if (n <= 0) return;
  const float alpha = static_cast<float>(h / o_.tau);
  const float* inj = i_view ? i_view : zero_view_.data();
  Fold();
  for (int step = 0; step < n; ++step) {
    ApplyOperator();
    f_.setZero();
    for (int v = 0; v < V_; ++v) {
      const float cv = bias_ + i_nu_[v];
      float* mv = &m_[static_cast<std::size_t>(v) * N_ * N_];
      for (int ty = 0; ty < N_; ++ty) {
        const int row = (ty % n_) * V_ + v;
        UpdateRow(&hfold_(row, 0), inj + ty * N_, cv, alpha, N_, mv + ty * N_);
        float* __restrict frow = &f_(row, 0);
        const float* __restrict mrow = mv + ty * N_;
        for (int a = 0; a < N_; a += n_) {
          for (int j = 0; j < n_; ++j) frow[j] += mrow[a + j];
        }
      }
    }
    bias_ = static_cast<float>(o_.J0 * f_.cast<double>().sum() / (double(N_) * N_ * V_));
  }
}

std::vector<float> GridDynamics::RecurrentInput() {
  Fold();
  ApplyOperator();
  std::vector<float> h(m_.size());
  for (int v = 0; v < V_; ++v) {
    for (int ty = 0; ty < N_; ++ty) {
      for (int tx = 0; tx < N_; ++tx) {
        h[(static_cast<std::size_t>(v) * N_ + ty) * N_ + tx] =
            hfold_((ty % n_) * V_ + v, tx) + bias_;
      }
    }
  }
  return h;
}

}  // namespace cogmap::grid
