#include "grid_dynamics.h"

#include <cogmap/core/simd_dispatch.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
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

inline float Relu(float x) { return x > 0.f ? x : 0.f; }

// Forward Euler on one row of units, m += alpha (f(h + c + i) - m), f = [.]_+: the loop of
// GridOperator::kPerNuInverse.
void UpdateRowPlusC(const float* __restrict h, const float* __restrict inj, float c, float alpha,
                    int len, float* __restrict m) {
  for (int i = 0; i < len; ++i) m[i] += alpha * (Relu(h[i] + c + inj[i]) - m[i]);
}

// GCC vector types: element-wise IEEE operations, compiled to one AVX2 register or two SSE2 ones.
typedef float V8 __attribute__((vector_size(32)));
typedef float V4 __attribute__((vector_size(16)));

// kLowRank's substep on one nu sheet: each of the `blocks` blocks of n rows (len units) does
// m += alpha (f(hb + inj) - m) with the same hb (hb = h + c, forward Euler), tile = the sum of
// the updated blocks in block order, then the fold of each tile row of N units into its n
// columns, f[jy * f_stride + j] = t_jy[j] + t_jy[n + j] + ... (in that order). Returns the sum of
// tile as Eigen sums 16-byte aligned floats with SSE packets (lane l of two 4-float sums takes
// t[8i + l] and t[8i + 4 + l], then res0 + res1, the packet t[8(len/8)..] if len % 8 >= 4,
// (r0 + r2) + (r1 + r3), then the remaining values one by one), while tile is in registers.
// No sum is reordered, so its AVX2 build (simd::Dispatch) gives the same floats as the SSE2 one.
struct StepSheetKernel {
  static inline __attribute__((always_inline)) float Run(const float* __restrict hb,
                                                         const float* __restrict inj, float alpha,
                                                         int len, int blocks, int n, int N,
                                                         float* __restrict m,
                                                         float* __restrict tile,
                                                         float* __restrict f, int f_stride) {
    for (int b = 0; b < blocks; ++b) {
      float* __restrict mb = m + static_cast<std::size_t>(b) * len;
      if (inj == nullptr) {
        for (int i = 0; i < len; ++i) mb[i] += alpha * (Relu(hb[i]) - mb[i]);
      } else {
        const float* __restrict ib = inj + static_cast<std::size_t>(b) * len;
        for (int i = 0; i < len; ++i) mb[i] += alpha * (Relu(hb[i] + ib[i]) - mb[i]);
      }
      if (b == 0) {
        for (int i = 0; i < len; ++i) tile[i] = mb[i];
      } else {
        for (int i = 0; i < len; ++i) tile[i] += mb[i];
      }
    }
    V8 acc = V8{};
    const int n8 = len / 8 * 8, n4 = len / 4 * 4;
    for (int i = 0; i < n8; i += 8) {
      V8 t;
      __builtin_memcpy(&t, tile + i, sizeof(V8));
      acc = i == 0 ? t : acc + t;
    }
    V4 r = {acc[0] + acc[4], acc[1] + acc[5], acc[2] + acc[6], acc[3] + acc[7]};
    if (n4 > n8)
      r = V4{r[0] + tile[n8], r[1] + tile[n8 + 1], r[2] + tile[n8 + 2], r[3] + tile[n8 + 3]};
    float sum = (r[0] + r[2]) + (r[1] + r[3]);
    for (int i = n4; i < len; ++i) sum += tile[i];
    for (int jy = 0; jy < len / N; ++jy) {
      const float* __restrict t = tile + static_cast<std::size_t>(jy) * N;
      float* __restrict frow = f + static_cast<std::size_t>(jy) * f_stride;
      int j = 0;
      for (; j + 8 <= n; j += 8) {
        V8 s, x;
        __builtin_memcpy(&s, t + j, sizeof(V8));
        for (int a = n; a < N; a += n) {
          __builtin_memcpy(&x, t + a + j, sizeof(V8));
          s += x;
        }
        __builtin_memcpy(frow + j, &s, sizeof(V8));
      }
      for (; j < n; ++j) {
        float s = t[j];
        for (int a = n; a < N; a += n) s += t[a + j];
        frow[j] = s;
      }
    }
    return sum;
  }
};

// The sum orders of Eigen 3.4's product kernel with SSE packets (GeneralBlockPanelKernel.h) for
// dst = lhs * rhs, row-major: Eigen computes dst^T, so its kernel's rows are dst's columns j
// (blocks of 8, then one of 4, then single ones) and its columns dst's rows i (blocks of 4, then
// single ones); its row and column blocking keeps those boundaries (multiples of 8 and 4), and the
// depth here is never split (at most 49 < its L1 depth block). Per element, from acc = 0:
//  * j in a block of 8, or any j of a single row i: acc += l_ik r_kj, k ascending;
//  * j in the block of 4 and i in a block of 4: k < depth & ~7 alternately into two sums (even,
//    odd k), added, then the remaining k;
//  * single j and i in a block of 4: k < depth & ~3 into four sums by k mod 4, added as
//    (s0 + s1) + (s2 + s3), then the remaining k.
// The product is rounded before the sum (no FMA), and dst = 0 + acc = acc.
// Rows x (8 Chunks) elements of dst in the first order (acc += l_ik r_kj, k ascending), as
// independent sums so that the additions overlap.
template <int Rows, int Chunks>
inline __attribute__((always_inline)) void ProductTile(const float* __restrict lhs, int lhs_stride,
                                                       const float* __restrict rhs, int rhs_stride,
                                                       int depth, float* __restrict dst,
                                                       int dst_stride) {
  V8 acc[Rows][Chunks];
  for (int r = 0; r < Rows; ++r) {
    for (int c = 0; c < Chunks; ++c) acc[r][c] = V8{};
  }
  for (int k = 0; k < depth; ++k) {
    V8 b[Chunks];
    for (int c = 0; c < Chunks; ++c) {
      __builtin_memcpy(&b[c], rhs + static_cast<std::size_t>(k) * rhs_stride + 8 * c, sizeof(V8));
    }
    for (int r = 0; r < Rows; ++r) {
      const float x = lhs[static_cast<std::size_t>(r) * lhs_stride + k];
      for (int c = 0; c < Chunks; ++c) acc[r][c] += x * b[c];
    }
  }
  for (int r = 0; r < Rows; ++r) {
    for (int c = 0; c < Chunks; ++c) {
      __builtin_memcpy(dst + static_cast<std::size_t>(r) * dst_stride + 8 * c, &acc[r][c],
                       sizeof(V8));
    }
  }
}

// The blocks of 8 columns j < j8 of `Rows` rows.
template <int Rows>
inline __attribute__((always_inline)) void ProductRows(const float* __restrict lhs, int lhs_stride,
                                                       const float* __restrict rhs, int rhs_stride,
                                                       int j8, int depth, float* __restrict dst,
                                                       int dst_stride) {
  int j = 0;
  for (; j + 16 <= j8; j += 16) {
    ProductTile<Rows, 2>(lhs, lhs_stride, rhs + j, rhs_stride, depth, dst + j, dst_stride);
  }
  if (j < j8)
    ProductTile<Rows, 1>(lhs, lhs_stride, rhs + j, rhs_stride, depth, dst + j, dst_stride);
}

struct ProductKernel {
  static inline __attribute__((always_inline)) void Run(const float* __restrict lhs, int lhs_stride,
                                                        const float* __restrict rhs, int rhs_stride,
                                                        int rows, int cols, int depth,
                                                        float* __restrict dst, int dst_stride) {
    const int j8 = cols / 8 * 8, j4 = j8 + (cols - j8) / 4 * 4, i4 = rows / 4 * 4;
    const int k8 = depth & ~7, k4 = depth & ~3;
    int i = 0;
    for (; i + 4 <= rows; i += 4) {
      ProductRows<4>(lhs + static_cast<std::size_t>(i) * lhs_stride, lhs_stride, rhs, rhs_stride,
                     j8, depth, dst + static_cast<std::size_t>(i) * dst_stride, dst_stride);
    }
    for (; i < rows; ++i) {
      ProductRows<1>(lhs + static_cast<std::size_t>(i) * lhs_stride, lhs_stride, rhs, rhs_stride,
                     j8, depth, dst + static_cast<std::size_t>(i) * dst_stride, dst_stride);
    }
    if (j4 > j8) {
      for (i = 0; i < rows; ++i) {
        const float* __restrict li = lhs + static_cast<std::size_t>(i) * lhs_stride;
        V4 even = V4{}, odd = V4{}, b;
        const int split = i < i4 ? k8 : 0;
        for (int k = 0; k < split; k += 2) {
          __builtin_memcpy(&b, rhs + static_cast<std::size_t>(k) * rhs_stride + j8, sizeof(V4));
          even += li[k] * b;
          __builtin_memcpy(&b, rhs + static_cast<std::size_t>(k + 1) * rhs_stride + j8, sizeof(V4));
          odd += li[k + 1] * b;
        }
        if (split > 0) even += odd;
        for (int k = split; k < depth; ++k) {
          __builtin_memcpy(&b, rhs + static_cast<std::size_t>(k) * rhs_stride + j8, sizeof(V4));
          even += li[k] * b;
        }
        __builtin_memcpy(dst + static_cast<std::size_t>(i) * dst_stride + j8, &even, sizeof(V4));
      }
    }
    // Single columns: the sums by k mod 4 are the lanes of s, against the column copied once.
    float column[64];
    for (int j = j4; j < cols; ++j) {
      const bool copied = depth <= 64;
      for (int k = 0; copied && k < depth; ++k) {
        column[k] = rhs[static_cast<std::size_t>(k) * rhs_stride + j];
      }
      for (i = 0; i < rows; ++i) {
        const float* __restrict li = lhs + static_cast<std::size_t>(i) * lhs_stride;
        auto rhs_at = [&](int k) {
          return copied ? column[k] : rhs[static_cast<std::size_t>(k) * rhs_stride + j];
        };
        float acc = 0.f;
        int k = 0;
        if (i < i4) {
          V4 s = V4{};
          for (; k < k4; k += 4) {
            const V4 a = {li[k], li[k + 1], li[k + 2], li[k + 3]};
            const V4 c = {rhs_at(k), rhs_at(k + 1), rhs_at(k + 2), rhs_at(k + 3)};
            s += a * c;
          }
          acc = (s[0] + s[1]) + (s[2] + s[3]);
        }
        for (; k < depth; ++k) acc += li[k] * rhs_at(k);
        dst[static_cast<std::size_t>(i) * dst_stride + j] = acc;
      }
    }
  }
};
// frow[j] += sum of the row's tiles of length n, in the order of the units.
void FoldRow(const float* __restrict mrow, int len, int n, float* __restrict frow) {
  for (int a = 0; a < len; a += n) {
    for (int j = 0; j < n; ++j) frow[j] += mrow[a + j];
  }
}

}  // namespace

void ProductInEigenOrder(const float* lhs, int lhs_stride, const float* rhs, int rhs_stride,
                         int rows, int cols, int depth, float* dst, int dst_stride) {
  simd::Dispatch<ProductKernel>::Best()(lhs, lhs_stride, rhs, rhs_stride, rows, cols, depth, dst,
                                        dst_stride);
}

void ProductInEigenOrder(const MatF& lhs, const MatF& rhs, MatF* dst) {
  if (lhs.cols() != rhs.rows()) throw std::invalid_argument("grid: product of mismatched sizes");
  dst->resize(lhs.rows(), rhs.cols());
  ProductInEigenOrder(lhs.data(), static_cast<int>(lhs.cols()), rhs.data(),
                      static_cast<int>(rhs.cols()), static_cast<int>(lhs.rows()),
                      static_cast<int>(rhs.cols()), static_cast<int>(lhs.cols()), dst->data(),
                      static_cast<int>(rhs.cols()));
}

GridDynamics::GridDynamics(const GridOptions& o, GridOperator op) : o_(o), op_(op) {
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
  const int w2 = 2 * hx_;
  f_.setZero(n_ * V_, n_);
  p_.setZero(rank_, 2 * nbs_);
  if (op_ == GridOperator::kLowRank) {
    const int wx = hx_ + qmax;  // cos bins 0..qmax, sin bins 1..qmax
    g_.resize(n_ * V_, wx);
    y_.resize(wx, V_ * wx);
    a_.setZero(V_, 2 * nbs_);
    hy_.resize(ny_, rank_ * w2);
    z_.resize(2 * n_, rank_ * w2);
    g2_.resize(rank_ * n_, w2);
    r_.resize(rank_ * n_, n_);
    hfold_.resize(V_, n_ * n_);
  } else {
    g_.resize(n_ * V_, w2);
    y_.resize(2 * ny_, V_ * w2);
    m_re_.assign(static_cast<std::size_t>(V_) * nbs_, 0.f);
    m_im_.assign(static_cast<std::size_t>(V_) * nbs_, 0.f);
    hc_.resize(V_, 2 * nbs_);
    hy_.resize(ny_, V_ * w2);
    z_.resize(2 * n_, V_ * w2);
    g2_.resize(n_ * V_, w2);
    hfold_.resize(n_ * V_, N_);
  }
  hsheet_.assign(static_cast<std::size_t>(N_) * N_, 0.f);
  tile_.assign(static_cast<std::size_t>(n_) * N_, 0.f);
  zero_view_.assign(static_cast<std::size_t>(N_) * N_, 0.f);
  SetVelocity(0.0, 0.0);
}

// Inverse along y (both operators): einv_ = [cos; sin] (2n x ny), qy = -qmax..qmax.
// kLowRank: forward along x (real input, half spectrum qx = 0..qmax) ex_ = [cos | sin(qx >= 1)]
// (n x (2 hx - 1)); along y ey_ = [cos(qy = 0..qmax); sin(qy = 1..qmax)] ((2 hx - 1) x n), the
// bins -qy follow from the symmetry of cos and sin; inverse along x (Hermitian weights c_qx)
// rx_ = [c cos; -c sin] (2hx x n).
// kPerNuInverse: ex_ = [cos | -sin] (n x 2hx), ey_ = [cos; -sin] (2ny x n) over qy = -qmax..qmax,
// rx_ as above tiled k times (2hx x N): the last GEMM writes whole rows.
void GridDynamics::BuildTransforms() {
  const int qmax = hx_ - 1;
  const bool low_rank = op_ == GridOperator::kLowRank;
  const int wx = low_rank ? hx_ + qmax : 2 * hx_;
  ex_.setZero(n_, wx);
  rx_.resize(2 * hx_, low_rank ? n_ : N_);
  for (int j = 0; j < n_; ++j) {
    for (int q = 0; q < hx_; ++q) {
      const double a = kTwoPi * q * j / n_;
      const double c = q == 0 ? 1.0 : 2.0;
      ex_(j, q) = static_cast<float>(std::cos(a));
      if (!low_rank) {
        ex_(j, hx_ + q) = static_cast<float>(-std::sin(a));
      } else if (q > 0) {
        ex_(j, hx_ + q - 1) = static_cast<float>(std::sin(a));
      }
      for (int t = j; t < rx_.cols(); t += n_) {
        rx_(q, t) = static_cast<float>(c * std::cos(a));
        rx_(hx_ + q, t) = static_cast<float>(-c * std::sin(a));
      }
    }
  }
  ey_.resize(low_rank ? wx : 2 * ny_, n_);
  einv_.resize(2 * n_, ny_);
  for (int iy = 0; iy < ny_; ++iy) {
    const int q = iy - qmax;
    for (int j = 0; j < n_; ++j) {
      const double a = kTwoPi * q * j / n_;
      if (!low_rank) {
        ey_(iy, j) = static_cast<float>(std::cos(a));
        ey_(ny_ + iy, j) = static_cast<float>(-std::sin(a));
      } else if (q >= 0) {
        ey_(q, j) = static_cast<float>(std::cos(a));
        if (q > 0) ey_(hx_ + q - 1, j) = static_cast<float>(std::sin(a));
      }
      einv_(j, iy) = static_cast<float>(std::cos(a));
      einv_(n_ + j, iy) = static_cast<float>(std::sin(a));
    }
  }
}

// U[v][r] = u_r(v), where C = cos(lambda |nu - nu'|) ~ sum_r lambda_r u_r u_r^T, and with
// s_b = K^(b) / (n^2 N^2 V): kLowRank keeps the factors apart, ut_ = lambda_r u_r(v) and
// ph_ = s_b exp(-i w_b . nu_v); kPerNuInverse joins them, W[r][v][b] = s_b lambda_r u_r(v)
// exp(-i w_b . nu_v).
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
  const bool low_rank = op_ == GridOperator::kLowRank;
  if (low_rank) {
    ut_.resize(rank_, V_);
    ph_.setZero(V_, 2 * nbs_);
  } else {
    w_re_.assign(static_cast<std::size_t>(rank_) * V_ * nbs_, 0.f);
    w_im_.assign(w_re_.size(), 0.f);
  }
  for (int r = 0; r < rank_; ++r) {
    const double lam = ev(order[r]);
    for (int v = 0; v < V_; ++v) {
      const double uv = eig.eigenvectors()(v, order[r]);
      u_(v, r) = static_cast<float>(uv);
      if (low_rank) ut_(r, v) = static_cast<float>(lam * uv);
      const double nux = nu_[v % nn_];
      const double nuy = nu_[v / nn_];
      for (int iy = 0; iy < ny_; ++iy) {
        for (int qx = 0; qx < hx_; ++qx) {
          const int b = iy * hx_ + qx;
          const double phase = -(k * qx * nux + k * (iy - qmax) * nuy);
          if (low_rank) {
            ph_(v, b) = static_cast<float>(khat[b] * std::cos(phase));
            ph_(v, nbs_ + b) = static_cast<float>(khat[b] * std::sin(phase));
            continue;
          }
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
    for (int ty = 0; ty < N_; ++ty) FoldRow(mv + ty * N_, N_, n_, &f_((ty % n_) * V_ + v, 0));
  }
  bias_ = static_cast<float>(o_.J0 * f_.cast<double>().sum() / (double(N_) * N_ * V_));
}

void GridDynamics::ApplyOperator() {
  if (op_ == GridOperator::kLowRank) {
    ApplyLowRank();
  } else {
    ApplyPerNuInverse();
  }
}

void GridDynamics::BinsToColumns(const MatF& spectra) {
  const int w2 = 2 * hx_;
  for (int iy = 0; iy < ny_; ++iy) {
    float* dst = &hy_(iy, 0);
    for (int r = 0; r < spectra.rows(); ++r) {
      const float* src = &spectra(r, 0);
      for (int qx = 0; qx < hx_; ++qx) {
        dst[r * w2 + qx] = src[iy * hx_ + qx];
        dst[r * w2 + hx_ + qx] = src[nbs_ + iy * hx_ + qx];
      }
    }
  }
}

void GridDynamics::ApplyLowRank() {
  const int qmax = hx_ - 1, wx = hx_ + qmax, w2 = 2 * hx_;
  // DFT of the folded sheets: x, then y (one GEMM each over all nu).
  ProductInEigenOrder(f_, ex_, &g_);
  ProductInEigenOrder(ey_.data(), n_, g_.data(), V_ * wx, wx, V_ * wx, n_, y_.data(), V_ * wx);
  // Spectrum M = sum_jy G e^{-i qy jy} with G = Gc - i Gs: from the cos (a, b) and sin (c, d)
  // sums over jy of Gc and Gs, M(+qy) = (a - d) - i (b + c), M(-qy) = (a + d) + i (c - b);
  // then the shift by nu_v and the kernel: A_v = ph_v M_v.
  for (int v = 0; v < V_; ++v) {
    const float* __restrict ph_re = &ph_(v, 0);
    const float* __restrict ph_im = ph_re + nbs_;
    float* __restrict a_re = &a_(v, 0);
    float* __restrict a_im = a_re + nbs_;
    const int o = v * wx;
    for (int qy = 0; qy <= qmax; ++qy) {
      const float* cy = &y_(qy, o);
      const float* sy = qy > 0 ? &y_(hx_ + qy - 1, o) : nullptr;
      for (int qx = 0; qx < hx_; ++qx) {
        const float a = cy[qx];
        const float b = qx > 0 ? cy[hx_ + qx - 1] : 0.f;
        const float c = sy ? sy[qx] : 0.f;
        const float d = sy && qx > 0 ? sy[hx_ + qx - 1] : 0.f;
        for (int sign = 1; sign >= (qy > 0 ? -1 : 1); sign -= 2) {
          const int bin = (qmax + sign * qy) * hx_ + qx;
          const float mr = sign > 0 ? a - d : a + d;
          const float mi = sign > 0 ? -(b + c) : c - b;
          a_re[bin] = ph_re[bin] * mr - ph_im[bin] * mi;
          a_im[bin] = ph_re[bin] * mi + ph_im[bin] * mr;
        }
      }
    }
  }
  // Projections P_r = lambda_r sum_v u_r(v) A_v, through the inverse DFT (y, then x with the
  // Hermitian weights), and back onto the nu units in space.
  ProductInEigenOrder(ut_, a_, &p_);
  BinsToColumns(p_);
  ProductInEigenOrder(einv_, hy_, &z_);
  for (int r = 0; r < rank_; ++r) {
    const int o = r * w2;
    for (int j = 0; j < n_; ++j) {
      const float* c = &z_(j, o);
      const float* s = &z_(n_ + j, o);
      float* g = &g2_(r * n_ + j, 0);
      for (int qx = 0; qx < hx_; ++qx) {
        g[qx] = c[qx] - s[hx_ + qx];
        g[hx_ + qx] = c[hx_ + qx] + s[qx];
      }
    }
  }
  ProductInEigenOrder(g2_, rx_, &r_);
  ProductInEigenOrder(u_.data(), rank_, r_.data(), n_ * n_, V_, n_ * n_, rank_, hfold_.data(),
                      n_ * n_);
}

void GridDynamics::ApplyPerNuInverse() {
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
  BinsToColumns(hc_);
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

void GridDynamics::TiledSheet(int v, float c) {
  const std::size_t cells = static_cast<std::size_t>(N_) * N_;
  if (op_ == GridOperator::kPerNuInverse) {
    for (int ty = 0; ty < N_; ++ty) {
      const float* h = &hfold_((ty % n_) * V_ + v, 0);
      for (int tx = 0; tx < N_; ++tx) hsheet_[ty * N_ + tx] = h[tx] + c;
    }
    return;
  }
  // The first lattice row of tiles, then its copies.
  TiledBlock(v, c);
  const std::size_t block = static_cast<std::size_t>(n_) * N_;
  for (std::size_t b = block; b < cells; b += block) {
    std::copy(hsheet_.begin(), hsheet_.begin() + block, hsheet_.begin() + b);
  }
}

void GridDynamics::TiledBlock(int v, float c) {
  for (int jy = 0; jy < n_; ++jy) {
    const float* h = &hfold_(v, jy * n_);
    for (int a = 0; a < N_; a += n_) {
      for (int j = 0; j < n_; ++j) hsheet_[jy * N_ + a + j] = h[j] + c;
    }
  }
}

void GridDynamics::StepLowRank(float alpha, const float* i_view) {
  const std::size_t cells = static_cast<std::size_t>(N_) * N_;
  const std::size_t block = static_cast<std::size_t>(n_) * N_;
  double total = 0.0;  // of the new activity, per nu sheet in float (vectorised)
  const auto step_sheet = simd::Dispatch<StepSheetKernel>::Best();
  // The kernel's sum is Eigen's only from a 16-byte aligned start (vectors are, in practice).
  const bool aligned = reinterpret_cast<std::uintptr_t>(tile_.data()) % 16 == 0;
  for (int v = 0; v < V_; ++v) {
    // Update, fold the k blocks of n rows into tile_ and the k tiles of each row into f_.
    TiledBlock(v, bias_ + i_nu_[v]);
    const float sum = step_sheet(hsheet_.data(), i_view, alpha, static_cast<int>(block),
                                 static_cast<int>(cells / block), n_, N_, &m_[v * cells],
                                 tile_.data(), &f_(v, 0), V_ * n_);
    total += aligned ? sum : Eigen::Map<const Eigen::VectorXf>(tile_.data(), block).sum();
  }
  bias_ = static_cast<float>(o_.J0 * total / (double(N_) * N_ * V_));
}

void GridDynamics::StepPerNuInverse(float alpha, const float* i_view) {
  const float* inj = i_view ? i_view : zero_view_.data();
  f_.setZero();
  for (int v = 0; v < V_; ++v) {
    const float cv = bias_ + i_nu_[v];
    float* mv = &m_[static_cast<std::size_t>(v) * N_ * N_];
    for (int ty = 0; ty < N_; ++ty) {
      const int row = (ty % n_) * V_ + v;
      UpdateRowPlusC(&hfold_(row, 0), inj + ty * N_, cv, alpha, N_, mv + ty * N_);
      FoldRow(mv + ty * N_, N_, n_, &f_(row, 0));
    }
  }
  bias_ = static_cast<float>(o_.J0 * f_.cast<double>().sum() / (double(N_) * N_ * V_));
}

void GridDynamics::Run(int n, double h, const float* i_view) {
  if (n <= 0) return;
  const float alpha = static_cast<float>(h / o_.tau);
  Fold();
  for (int step = 0; step < n; ++step) {
    ApplyOperator();
    if (op_ == GridOperator::kLowRank) {
      StepLowRank(alpha, i_view);
    } else {
      StepPerNuInverse(alpha, i_view);
    }
  }
}

std::vector<float> GridDynamics::RecurrentInput() {
  Fold();
  ApplyOperator();
  std::vector<float> h(m_.size());
  for (int v = 0; v < V_; ++v) {
    TiledSheet(v, bias_);
    std::copy(hsheet_.begin(), hsheet_.end(), h.begin() + static_cast<std::size_t>(v) * N_ * N_);
  }
  return h;
}

}  // namespace cogmap::grid
