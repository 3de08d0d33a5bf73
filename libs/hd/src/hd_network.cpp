#include "cogmap/hd/hd_network.h"

#include "proto/hd.pb.h"  // generated (build tree)

#include <cogmap/core/simd_dispatch.h>

#if COGMAP_SIMD_X86
#include <immintrin.h>
#endif

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>

namespace cogmap::hd {

namespace {

constexpr std::uint32_t kFormatVersion = 1;
// Above about 0.71 tau forward Euler no longer forms a bump from a random start
// (docs/architecture.md §9; re-measured by hd_test SubstepLimit).
constexpr double kMaxSubstepOverTau = 0.71;

bool VelocityUsable(const Odometry& odo) {
  return (odo.status == OdometryStatus::kOk || odo.status == OdometryStatus::kDegraded) &&
         std::isfinite(odo.omega);
}

float Dot(const float* a, const float* b, int n) {
  return Eigen::Map<const Eigen::VectorXf>(a, n).dot(Eigen::Map<const Eigen::VectorXf>(b, n));
}

// One ring row's forward Euler, m += rate (max(base + p cos + q sin [+ in], 0) - m), element
// by element in the order of the Eigen expression it replaced, and max as Eigen's pmax
// (std::max(x, 0)): the same floats in its SSE2 and AVX2 builds (simd::Dispatch).
struct RingRowKernel {
  static inline __attribute__((always_inline)) void Run(const float* __restrict ct,
                                                        const float* __restrict st,
                                                        const float* __restrict in, float base,
                                                        float p, float q, float rate, int n,
                                                        float* __restrict m) {
    if (in == nullptr) {
      for (int i = 0; i < n; ++i) {
        m[i] += rate * (std::max(base + p * ct[i] + q * st[i], 0.f) - m[i]);
      }
      return;
    }
    for (int i = 0; i < n; ++i) {
      m[i] += rate * (std::max(base + p * ct[i] + q * st[i] + in[i], 0.f) - m[i]);
    }
  }
};

#if COGMAP_SIMD_X86 && !defined(__AVX__)
#define COGMAP_HD_FUSED_ROW 1
// Eigen's sum of n >= 8 floats with SSE packets (Redux.h, linear vectorised traversal, from a
// 16-byte aligned start): lane l of two 4-float accumulators adds x[8i + l] and x[8i + 4 + l];
// then res0 + res1, the packet x[8(n/8)..] if n % 8 >= 4, predux (a0 + a2) + (a1 + a3), and the
// remaining values one by one. acc holds [res0 | res1]; tail(i) gives x[i] for i >= 8(n/8).
template <typename Tail>
COGMAP_TARGET_AVX2 inline float EigenSseSum(__m256 acc, int n, Tail tail) {
  __m128 r = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps(acc, 1));
  const int n8 = n / 8 * 8, n4 = n / 4 * 4;
  if (n4 > n8) r = _mm_add_ps(r, _mm_setr_ps(tail(n8), tail(n8 + 1), tail(n8 + 2), tail(n8 + 3)));
  const __m128 t = _mm_add_ps(r, _mm_movehl_ps(r, r));
  float res = _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
  for (int i = n4; i < n; ++i) res += tail(i);
  return res;
}

// RingRowKernel on one row, then the row's three sums exactly as UpdateRowModes computes them
// with Eigen (sum m, sum m cos, sum m sin), in one pass while the new values are in registers.
// The caller checks n >= 8 and a 16-byte aligned row (Eigen's sums start there).
COGMAP_TARGET_AVX2 void RingRowModesAvx2(const float* __restrict ct, const float* __restrict st,
                                         const float* __restrict in, float base, float p, float q,
                                         float rate, int n, float* __restrict m, float* sum,
                                         float* sum_cos, float* sum_sin) {
  const __m256 vbase = _mm256_set1_ps(base), vp = _mm256_set1_ps(p), vq = _mm256_set1_ps(q);
  const __m256 vrate = _mm256_set1_ps(rate), zero = _mm256_setzero_ps();
  __m256 acc = zero, acc_c = zero, acc_s = zero;
  const int n8 = n / 8 * 8;
  for (int i = 0; i < n8; i += 8) {
    const __m256 c = _mm256_loadu_ps(ct + i), s = _mm256_loadu_ps(st + i);
    const __m256 x = _mm256_loadu_ps(m + i);
    __m256 h = _mm256_add_ps(_mm256_add_ps(vbase, _mm256_mul_ps(vp, c)), _mm256_mul_ps(vq, s));
    if (in != nullptr) h = _mm256_add_ps(h, _mm256_loadu_ps(in + i));
    // max(0, h) returns h when it is not above 0 either way, as std::max(h, 0.f).
    const __m256 y =
        _mm256_add_ps(x, _mm256_mul_ps(vrate, _mm256_sub_ps(_mm256_max_ps(zero, h), x)));
    _mm256_storeu_ps(m + i, y);
    if (i == 0) {
      acc = y;
      acc_c = _mm256_mul_ps(y, c);
      acc_s = _mm256_mul_ps(y, s);
    } else {
      acc = _mm256_add_ps(acc, y);
      acc_c = _mm256_add_ps(acc_c, _mm256_mul_ps(y, c));
      acc_s = _mm256_add_ps(acc_s, _mm256_mul_ps(y, s));
    }
  }
  RingRowKernel::Run(ct + n8, st + n8, in ? in + n8 : nullptr, base, p, q, rate, n - n8, m + n8);
  *sum = EigenSseSum(acc, n, [m](int i) { return m[i]; });
  *sum_cos = EigenSseSum(acc_c, n, [m, ct](int i) { return m[i] * ct[i]; });
  *sum_sin = EigenSseSum(acc_s, n, [m, st](int i) { return m[i] * st[i]; });
}
#else
#define COGMAP_HD_FUSED_ROW 0
#endif

}  // namespace

void ReadOptions(config::Reader& r, HdOptions* o) {
  r.Get("tau", &o->tau, 1e-4, 1.0);
  r.Get("n_theta", &o->n_theta, 8, 4096);
  r.Get("n_nu", &o->n_nu, 3, 1001);
  r.Get("L_r", &o->L_r, 1e-4, 1.5);
  r.Get("lambda", &o->lambda, 0.0, 1e4);
  r.Get("J0", &o->J0, -1e3, 0.0);
  r.Get("J1", &o->J1, 0.0, 1e3);
  r.Get("I_r", &o->I_r, 0.0, 1e3);
  r.Get("eps_r", &o->eps_r, 0.0, 1.0);
  r.Get("sigma_r", &o->sigma_r, 1e-6, 10.0);
  r.Get("max_substep", &o->max_substep, 1e-6, 1.0);
  r.Get("fallback_dt", &o->fallback_dt, 0.0, 10.0);
  r.Get("init_bump_at_zero", &o->init_bump_at_zero);
  r.Get("settle_time", &o->settle_time, 0.0, 60.0);
  r.Get("seed", &o->seed);
  config::Reader inj = r.Child("injection");
  calib::ReadOptions(inj, &o->injection);
  if (o->max_substep > kMaxSubstepOverTau * o->tau) {
    r.Fail("max_substep", "must be <= 0.71 * tau (forward Euler does not form a bump above)");
  }
}

void ValidateOptions(const HdOptions& o) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("HdOptions: ") + what);
  };
  require(o.tau > 0, "tau must be > 0");
  require(o.n_theta >= 8, "n_theta must be >= 8");
  require(o.n_nu >= 3, "n_nu must be >= 3");
  require(o.L_r > 0, "L_r must be > 0");
  require(o.sigma_r > 0, "sigma_r must be > 0");
  require(o.max_substep > 0 && o.max_substep <= kMaxSubstepOverTau * o.tau,
          "max_substep must be in (0, 0.71 tau]");
  require(o.fallback_dt >= 0, "fallback_dt must be >= 0");
  require(o.settle_time >= 0, "settle_time must be >= 0");
  require(o.injection.frames >= 0, "injection.frames must be >= 0");
}

double HdNetwork::NuOfVelocity(double V, double tau) { return std::atan(tau * V); }

HdNetwork::HdNetwork(const HdOptions& options)
    : options_(options), nt_(options.n_theta), nn_(options.n_nu) {
  ValidateOptions(options_);
  m_.assign(static_cast<std::size_t>(nt_) * nn_, 0.f);
  cos_theta_.resize(nt_);
  sin_theta_.resize(nt_);
  for (int j = 0; j < nt_; ++j) {
    const double theta = 2.0 * M_PI * j / nt_;
    cos_theta_[j] = static_cast<float>(std::cos(theta));
    sin_theta_[j] = static_cast<float>(std::sin(theta));
  }
  nu_.resize(nn_);
  cos_nu_.resize(nn_);
  sin_nu_.resize(nn_);
  cos_lnu_.resize(nn_);
  sin_lnu_.resize(nn_);
  for (int k = 0; k < nn_; ++k) {
    const double nu = -options_.L_r + 2.0 * options_.L_r * k / (nn_ - 1);
    nu_[k] = static_cast<float>(nu);
    cos_nu_[k] = static_cast<float>(std::cos(nu));
    sin_nu_[k] = static_cast<float>(std::sin(nu));
    cos_lnu_[k] = static_cast<float>(std::cos(options_.lambda * nu));
    sin_lnu_[k] = static_cast<float>(std::sin(options_.lambda * nu));
  }
  c_rot_.resize(nn_);
  s_rot_.resize(nn_);
  InitialiseActivity();
  Integrate(options_.settle_time, 0.0, nullptr);
}

void HdNetwork::InitialiseActivity() {
  if (options_.init_bump_at_zero) {
    // A rough bump at (theta, nu) = (0, 0); the settling relaxes it to the attractor's shape.
    // The dynamics are symmetric under (theta, nu) -> (-theta, -nu), so it stays centred at 0.
    for (int k = 0; k < nn_; ++k) {
      const double g = std::exp(-0.5 * std::pow(nu_[k] / options_.sigma_r, 2));
      for (int j = 0; j < nt_; ++j) {
        m_[k * nt_ + j] = static_cast<float>(options_.I_r * g * std::max(0.f, cos_theta_[j]));
      }
    }
    return;
  }
  // Uniform in [0, I_r), from the 53 top bits (portable, unlike std::uniform_real_distribution).
  std::mt19937_64 rng(options_.seed);
  for (float& x : m_) {
    x = static_cast<float>(options_.I_r * static_cast<double>(rng() >> 11) * 0x1.0p-53);
  }
}

void HdNetwork::VelocityInput(double V, std::vector<float>* input_nu) const {
  const double u = NuOfVelocity(V, options_.tau);
  input_nu->resize(nn_);
  for (int k = 0; k < nn_; ++k) {
    const double d = (nu_[k] - u) / options_.sigma_r;
    (*input_nu)[k] = static_cast<float>(
        options_.I_r * (1.0 - options_.eps_r + options_.eps_r * std::exp(-0.5 * d * d)));
  }
}

void HdNetwork::Integrate(double duration, double V, const std::vector<float>* injection,
                          int substeps) {
  if (!(duration > 0)) return;
  if (injection != nullptr && static_cast<int>(injection->size()) != nt_) {
    throw std::invalid_argument("HdNetwork::Integrate: injection must have n_theta values");
  }
  const int n =
      substeps > 0
          ? substeps
          : std::max(1, static_cast<int>(std::ceil(duration / options_.max_substep - 1e-9)));
  const float rate = static_cast<float>(duration / n / options_.tau);
  std::vector<float> input_nu;
  VelocityInput(V, &input_nu);
  RowModes modes = ComputeRowModes();
  for (int i = 0; i < n; ++i) Substep(rate, input_nu, injection, &modes);
}

HdNetwork::RowModes HdNetwork::ComputeRowModes() const {
  RowModes modes{std::vector<float>(nn_), std::vector<float>(nn_), std::vector<float>(nn_)};
  for (int k = 0; k < nn_; ++k) UpdateRowModes(k, &modes);
  return modes;
}

void HdNetwork::UpdateRowModes(int k, RowModes* modes) const {
  const Eigen::Map<const Eigen::ArrayXf> row(&m_[k * nt_], nt_);
  const Eigen::Map<const Eigen::ArrayXf> ct(cos_theta_.data(), nt_), st(sin_theta_.data(), nt_);
  modes->sum[k] = row.sum();
  modes->cos[k] = (row * ct).sum();
  modes->sin[k] = (row * st).sum();
}

void HdNetwork::Substep(float rate, const std::vector<float>& input_nu,
                        const std::vector<float>* inject, RowModes* modes) {
  // Recurrent input, exactly: sum_{theta',nu'} J m / (N_theta N_nu) =
  //   J0 <m> + J1 [cos(theta) P(nu) + sin(theta) Q(nu)], with per-row mode-1 sums rotated by
  //   nu' and mixed over nu by cos(lambda (nu - nu')) = cos(l nu) cos(l nu') + sin sin.
  double total = 0.0, pc = 0.0, ps = 0.0, qc = 0.0, qs = 0.0;
  for (int k = 0; k < nn_; ++k) {
    total += modes->sum[k];
    const double a = static_cast<double>(modes->cos[k]) / nt_;
    const double b = static_cast<double>(modes->sin[k]) / nt_;
    const double c = a * cos_nu_[k] - b * sin_nu_[k];  // sum m cos(theta' + nu')
    const double s = a * sin_nu_[k] + b * cos_nu_[k];  // sum m sin(theta' + nu')
    pc += cos_lnu_[k] * c;
    ps += sin_lnu_[k] * c;
    qc += cos_lnu_[k] * s;
    qs += sin_lnu_[k] * s;
  }
  const double j1 = options_.J1 / nn_;
  const double inhibition = options_.J0 * total / (static_cast<double>(nt_) * nn_);
  const auto ring_row = simd::Dispatch<RingRowKernel>::Best();
  const float* in = inject ? inject->data() : nullptr;
  for (int k = 0; k < nn_; ++k) {
    const float p = static_cast<float>(j1 * (cos_lnu_[k] * pc + sin_lnu_[k] * ps));
    const float q = static_cast<float>(j1 * (cos_lnu_[k] * qc + sin_lnu_[k] * qs));
    const float base = static_cast<float>(inhibition) + input_nu[k];
    float* row = &m_[k * nt_];
#if COGMAP_HD_FUSED_ROW
    if (simd::CpuHasAvx2() && nt_ >= 8 && reinterpret_cast<std::uintptr_t>(row) % 16 == 0) {
      RingRowModesAvx2(cos_theta_.data(), sin_theta_.data(), in, base, p, q, rate, nt_, row,
                       &modes->sum[k], &modes->cos[k], &modes->sin[k]);
      continue;
    }
#endif
    ring_row(cos_theta_.data(), sin_theta_.data(), in, base, p, q, rate, nt_, row);
    UpdateRowModes(k, modes);  // while the row is in cache
  }
}

void HdNetwork::StartInjection(const ViewActivation* view) {
  last_calibration_.reset();
  if (view == nullptr || options_.injection.frames <= 0 || !snapshots_.Contains(view->view_id)) {
    return;
  }
  const auto m = calib::GatedMeasurement(*view, options_.injection);
  if (!m) return;  // unverified or too far: a recognition, not a measurement to calibrate on
  injection_frames_left_ = options_.injection.frames;  // a recurrence restarts the injection
  injection_view_id_ = view->view_id;
  injection_yaw_ = m->yaw;
  last_calibration_ = calib::Calibration{view->view_id, view->view_frame_seq, *m};
}

std::vector<float> HdNetwork::PendingInjection() const {
  if (injection_frames_left_ <= 0) return {};
  // m_stored(theta - yaw): the bump where the stored heading plus the measured turn puts it.
  const double shift = injection_yaw_ * nt_ / (2.0 * M_PI);
  std::vector<float> injection = calib::ShiftRing(*snapshots_.Find(injection_view_id_), shift);
  for (float& x : injection) x = static_cast<float>(options_.injection.strength * x);
  return injection;
}

HdState HdNetwork::Step(const Odometry& odo, const ViewActivation* view) {
  const double V = VelocityUsable(odo) ? odo.omega : 0.0;
  const double duration = (std::isfinite(odo.dt) && odo.dt > 0) ? odo.dt : options_.fallback_dt;
  const bool view_valid = view != nullptr && view->valid;
  StartInjection(view);
  const std::vector<float> injection = PendingInjection();
  Integrate(duration, V, injection.empty() ? nullptr : &injection);
  if (injection_frames_left_ > 0) --injection_frames_left_;
  if (view_valid && view->novel) snapshots_.Store(view->view_id, ThetaProfile());

  HdState state;
  state.frame_seq = odo.frame_seq;
  state.t_ns = odo.t_ns;
  state.heading = Heading();
  state.omega = VelocityReadout();
  state.n_theta = nt_;
  state.n_nu = nn_;
  state.activity = m_;
  state.calibrated = !injection.empty();
  return state;
}

double HdNetwork::Heading() const {
  double c = 0.0, s = 0.0;
  for (int k = 0; k < nn_; ++k) {
    c += Dot(&m_[k * nt_], cos_theta_.data(), nt_);
    s += Dot(&m_[k * nt_], sin_theta_.data(), nt_);
  }
  double psi = std::atan2(s, c);
  if (psi < 0) psi += 2.0 * M_PI;
  return psi >= 2.0 * M_PI ? 0.0 : psi;
}

double HdNetwork::Phi() const {
  double c = 0.0, s = 0.0;
  for (int k = 0; k < nn_; ++k) {
    const double row_sum = Eigen::Map<const Eigen::VectorXf>(&m_[k * nt_], nt_).sum();
    c += row_sum * cos_lnu_[k];
    s += row_sum * sin_lnu_[k];
  }
  return options_.lambda > 0 ? std::atan2(s, c) / options_.lambda : 0.0;
}

double HdNetwork::VelocityReadout() const { return std::tan(Phi()) / options_.tau; }

std::vector<float> HdNetwork::ThetaProfile() const {
  std::vector<float> profile(nt_, 0.f);
  for (int k = 0; k < nn_; ++k) {
    for (int j = 0; j < nt_; ++j) profile[j] += m_[k * nt_ + j];
  }
  return profile;
}

void HdNetwork::SetActivity(const std::vector<float>& activity) {
  if (activity.size() != m_.size()) {
    throw std::invalid_argument("HdNetwork::SetActivity: expected n_nu * n_theta values");
  }
  m_ = activity;
}

std::string HdNetwork::SerializeState() const {
  pb::HdNetworkState msg;
  msg.set_format_version(kFormatVersion);
  msg.set_n_theta(nt_);
  msg.set_n_nu(nn_);
  msg.mutable_activity()->Add(m_.begin(), m_.end());
  msg.set_snapshot_table(snapshots_.Serialize());
  msg.set_injection_frames_left(injection_frames_left_);
  msg.set_injection_view_id(injection_view_id_);
  msg.set_injection_yaw(injection_yaw_);
  std::string bytes;
  if (!msg.SerializeToString(&bytes)) {
    throw std::runtime_error("HdNetwork: protobuf serialisation failed");
  }
  return bytes;
}

void HdNetwork::DeserializeState(const std::string& bytes) {
  auto fail = [](const std::string& why) {
    throw std::runtime_error("HdNetwork::DeserializeState: " + why);
  };
  pb::HdNetworkState msg;
  if (!msg.ParseFromString(bytes)) fail("corrupt input (not a cogmap.hd.pb.HdNetworkState)");
  if (msg.format_version() != kFormatVersion) {
    fail("unsupported format_version " + std::to_string(msg.format_version()));
  }
  if (static_cast<int>(msg.n_theta()) != nt_ || static_cast<int>(msg.n_nu()) != nn_) {
    fail("state is " + std::to_string(msg.n_nu()) + "x" + std::to_string(msg.n_theta()) +
         " (nu x theta), the network is " + std::to_string(nn_) + "x" + std::to_string(nt_));
  }
  if (static_cast<std::size_t>(msg.activity_size()) != m_.size()) {
    fail("activity has " + std::to_string(msg.activity_size()) + " values, expected " +
         std::to_string(m_.size()));
  }
  for (float x : msg.activity()) {
    if (!std::isfinite(x) || x < 0) fail("activity is negative or not finite");
  }
  calib::SnapshotTable table;
  try {
    table.Deserialize(msg.snapshot_table(), static_cast<std::size_t>(nt_));
  } catch (const std::runtime_error& e) {
    fail(e.what());
  }
  if (msg.injection_frames_left() < 0) fail("negative injection_frames_left");
  if (!std::isfinite(msg.injection_yaw())) fail("injection_yaw is not finite");
  if (msg.injection_frames_left() > 0 && !table.Contains(msg.injection_view_id())) {
    fail("injection of view " + std::to_string(msg.injection_view_id()) +
         " has no stored snapshot");
  }
  // Everything checked: commit.
  m_.assign(msg.activity().begin(), msg.activity().end());
  snapshots_ = std::move(table);
  injection_frames_left_ = msg.injection_frames_left();
  injection_view_id_ = msg.injection_view_id();
  injection_yaw_ = msg.injection_yaw();
}

}  // namespace cogmap::hd
