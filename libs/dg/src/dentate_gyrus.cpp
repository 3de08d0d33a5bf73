#include "cogmap/dg/dentate_gyrus.h"

#include "proto/dg_state.pb.h"  // generated (build tree)

#include <libdeflate.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace cogmap::dg {

namespace {

// 2: the checksum is a CRC-32 (libdeflate, PCLMUL) of the weights then the connections. Version
// 1 had an FNV-1a 64, byte by byte: ~10x slower on the 30 MB of a paper-sized checkpoint
// (bench_state). Version 1 is still read, its checksum verified.
constexpr std::uint32_t kStateVersion = 2;
constexpr std::uint32_t kFnvChecksumVersion = 1;

std::uint64_t Fnv1a(const std::string& bytes, std::uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::uint32_t Crc32(const std::string& bytes, std::uint32_t crc = 0) {
  return libdeflate_crc32(crc, bytes.data(), bytes.size());
}

std::uint64_t Checksum(const proto::DgState& s) {
  if (s.version() == kFnvChecksumVersion) return Fnv1a(s.connections(), Fnv1a(s.weights()));
  return Crc32(s.connections(), Crc32(s.weights()));
}

bool LittleEndianHost() {
  const std::uint32_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// sum_j q_j p_j of 8-bit weights and 16-bit inputs (exact: the caller keeps every 32-bit lane
// below 2^31, see ProjectScreened).
std::int64_t DotQuantized(const std::uint8_t* q, const std::int16_t* p, int n) {
  std::int64_t sum = 0;
  int j = 0;
#if defined(__SSE2__)
  __m128i acc = _mm_setzero_si128();
  const __m128i zero = _mm_setzero_si128();
  for (; j + 16 <= n; j += 16) {
    const __m128i x = _mm_loadu_si128(reinterpret_cast<const __m128i*>(q + j));
    const __m128i p0 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + j));
    const __m128i p1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + j + 8));
    acc = _mm_add_epi32(acc, _mm_madd_epi16(_mm_unpacklo_epi8(x, zero), p0));
    acc = _mm_add_epi32(acc, _mm_madd_epi16(_mm_unpackhi_epi8(x, zero), p1));
  }
  alignas(16) std::int32_t lanes[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes), acc);
  sum = static_cast<std::int64_t>(lanes[0]) + lanes[1] + lanes[2] + lanes[3];
#endif
  for (; j < n; ++j) sum += static_cast<std::int64_t>(q[j]) * p[j];
  return sum;
}

// Threshold-linear rates of the selected cells, ids ascending, and the achieved statistics.
PlaceCode CodeFromSelection(const float* h, const std::vector<std::uint32_t>& order, double delta,
                            double gain, int M) {
  PlaceCode code;
  code.n_cells = static_cast<std::uint32_t>(M);
  code.ids = order;
  std::sort(code.ids.begin(), code.ids.end());
  code.rates.resize(code.ids.size());
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t i = 0; i < code.ids.size(); ++i) {
    const float p = static_cast<float>(gain * (static_cast<double>(h[code.ids[i]]) - delta));
    code.rates[i] = p;
    sum += p;
    sum2 += static_cast<double>(p) * p;
  }
  code.mean = sum / M;
  code.sparsity = sum2 > 0.0 ? (sum / M) * (sum / M) / (sum2 / M) : 0.0;
  return code;
}

}  // namespace

DentateGyrus::DentateGyrus(const DgOptions& options) : options_(options) {
  if (options_.n_cells <= 0 || options_.n_inputs <= 0 || options_.n_modules <= 0) {
    throw std::invalid_argument("dg: n_cells, n_inputs and n_modules must be positive");
  }
  if (!(options_.sparsity > 0.0) || options_.sparsity > 1.0) {
    throw std::invalid_argument("dg: sparsity must be in (0, 1]");
  }
  if (learned()) {
    InitWeights();
  } else {
    if (options_.flyhash.connections <= 0 || options_.flyhash.connections > options_.n_inputs) {
      throw std::invalid_argument("dg: flyhash.connections must be in [1, n_inputs]");
    }
    winners_ = FlyHashWinners(options_);
    InitConnections();
  }
  m_.resize(options_.n_inputs);
  h_.resize(options_.n_cells);
}

void DentateGyrus::InitWeights() {
  // U[0, 1] from the seed, element by element in row-major order, then unit rows.
  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  weights_.resize(options_.n_cells, options_.n_inputs);
  for (int i = 0; i < options_.n_cells; ++i) {
    for (int j = 0; j < options_.n_inputs; ++j) weights_(i, j) = uniform(rng);
    weights_.row(i) /= weights_.row(i).norm();
  }
  RefreshApproxRows(0, options_.n_cells);
}

void DentateGyrus::RefreshApproxRows(int first, int count) {
  const std::size_t N = options_.n_inputs, M = options_.n_cells;
  weights_q_.resize(M * N);
  row_scale_.resize(M);
  row_qsum_.resize(M);
  for (std::size_t i = first; i < static_cast<std::size_t>(first + count); ++i) {
    // w_ij = s_i (q_ij + e_ij), |e_ij| <= 1/2, q in 0..255.
    const double top = weights_.row(i).maxCoeff();
    const double scale = top > 0.0 ? top / 255.0 : 0.0;
    const float inv = scale > 0.0 ? static_cast<float>(1.0 / scale) : 0.f;
    const float* w = &weights_(i, 0);
    std::uint8_t* q = &weights_q_[i * N];
    std::uint32_t qsum = 0;
    for (std::size_t j = 0; j < N; ++j) {
      // w >= 0: truncating w / s + 1/2 rounds to nearest; in float |e_ij| <= 1/2 + 5e-5.
      q[j] = static_cast<std::uint8_t>(std::min(255, static_cast<int>(w[j] * inv + 0.5f)));
      qsum += q[j];
    }
    row_scale_[i] = scale;
    row_qsum_[i] = qsum;
  }
}

void DentateGyrus::InitConnections() {
  // Each cell samples `connections` distinct inputs (partial Fisher-Yates), stored ascending
  // so that the gather walks memory forward.
  const int c = options_.flyhash.connections, N = options_.n_inputs;
  std::mt19937_64 rng(options_.seed);
  std::vector<std::uint32_t> pool(N);
  connections_.resize(static_cast<std::size_t>(options_.n_cells) * c);
  for (int i = 0; i < options_.n_cells; ++i) {
    std::iota(pool.begin(), pool.end(), 0u);
    for (int t = 0; t < c; ++t) {
      std::uniform_int_distribution<int> pick(t, N - 1);
      std::swap(pool[t], pool[pick(rng)]);
    }
    std::sort(pool.begin(), pool.begin() + c);
    std::copy(pool.begin(), pool.begin() + c, connections_.begin() + std::size_t(i) * c);
  }
}

void DentateGyrus::Concatenate(const std::vector<const GridState*>& modules,
                               Eigen::VectorXf* m) const {
  if (static_cast<int>(modules.size()) != options_.n_modules) {
    throw std::invalid_argument("dg: expected " + std::to_string(options_.n_modules) +
                                " GridStates, got " + std::to_string(modules.size()));
  }
  std::vector<const GridState*> by_module(options_.n_modules, nullptr);
  for (const GridState* g : modules) {
    if (g == nullptr) throw std::invalid_argument("dg: null GridState");
    if (g->module < 0 || g->module >= options_.n_modules || by_module[g->module] != nullptr) {
      throw std::invalid_argument("dg: missing or duplicate grid module " +
                                  std::to_string(g->module));
    }
    if (g->frame_seq != modules.front()->frame_seq) {
      throw std::invalid_argument("dg: GridStates of different frames joined");
    }
    by_module[g->module] = g;
  }
  std::size_t total = 0;
  for (const GridState* g : by_module) total += g->sheet.size();
  if (total != static_cast<std::size_t>(options_.n_inputs)) {
    throw std::invalid_argument("dg: grid sheets hold " + std::to_string(total) +
                                " units, n_inputs is " + std::to_string(options_.n_inputs));
  }
  int offset = 0;
  for (const GridState* g : by_module) {
    for (std::size_t j = 0; j < g->sheet.size(); ++j) (*m)[offset + j] = g->sheet[j];
    offset += static_cast<int>(g->sheet.size());
  }
}

PlaceCode DentateGyrus::Step(const std::vector<const GridState*>& modules) {
  Concatenate(modules, &m_);
  return StepInput(m_, modules.front()->frame_seq, modules.front()->t_ns);
}

PlaceCode DentateGyrus::StepInput(const Eigen::VectorXf& m, std::uint64_t frame_seq,
                                  std::int64_t t_ns) {
  if (m.size() != options_.n_inputs) {
    throw std::invalid_argument("dg: input has " + std::to_string(m.size()) + " values, expected " +
                                std::to_string(options_.n_inputs));
  }
  if (!m.allFinite()) throw std::invalid_argument("dg: non-finite grid activity");
  PlaceCode code;
  if (learned()) {
    bool coded = false;
    if (screening_ && ProjectScreened(m, &h_)) {
      // Without a full sort the solver read only inputs ProjectScreened computed exactly.
      const ThresholdSolution sol =
          solver_.Solve(h_.data(), options_.n_cells, options_.sparsity, &order_);
      if (!sol.full_sort) {
        code = CodeOf(h_, sol);
        coded = true;
      }
    }
    if (!coded) {
      Project(m, &h_);
      code = Threshold(h_);
    }
    if (options_.learning && options_.learning_rate > 0.0) Learn(m, code);
  } else {
    code = FlyHash(m);
  }
  code.frame_seq = frame_seq;
  code.t_ns = t_ns;
  ++frames_;
  return code;
}

void DentateGyrus::Project(const Eigen::VectorXf& m, Eigen::VectorXf* h) const {
  h->noalias() = weights_ * m;
}

bool DentateGyrus::ProjectScreened(const Eigen::VectorXf& m, Eigen::VectorXf* h) {
  const int M = options_.n_cells, N = options_.n_inputs;
  const int need = ThresholdCandidates(M, options_.sparsity) + 1;  // inputs Solve reads
  if (!learned() || need >= M || m.size() != N || !(m.minCoeff() >= 0.f)) return false;
  const double m_top = m.maxCoeff();
  if (!(m_top > 0.0)) return false;
  // m_j = t (p_j + d_j), |d_j| <= 1/2, p_j <= p_max: each 32-bit lane of DotQuantized sums
  // ceil(N / 4) products of at most 255 p_max.
  const double lane_terms = (N + 3) / 4;
  const double p_max = std::min(16384.0, std::floor(2147483647.0 / (255.0 * lane_terms)));
  if (p_max < 64.0) return false;
  const double t = m_top / p_max, inv_t = p_max / m_top;
  quantized_input_.resize(N);
  double p_sum = 0.0;
  for (int j = 0; j < N; ++j) {
    const int p = std::min(static_cast<int>(p_max), static_cast<int>(m[j] * inv_t + 0.5));
    quantized_input_[j] = static_cast<std::int16_t>(p);
    p_sum += p;
  }
  // h_i = s_i t (sum q p + sum q d + sum e p + sum e d), so |h_i - s_i t sum q p| <=
  // s_i t (Q_i / 2 + P / 2 + N / 4); plus 2e-4 relative for the float sums of h and the float
  // rounding of q and p (|e|, |d| <= 1/2 + 5e-5).
  lower_.resize(M);
  upper_.resize(M);
  for (int i = 0; i < M; ++i) {
    const double st = row_scale_[i] * t;
    const double dot = static_cast<double>(
        DotQuantized(&weights_q_[static_cast<std::size_t>(i) * N], quantized_input_.data(), N));
    const double approx = st * dot;
    const double err = st * (0.5 * row_qsum_[i] + 0.5 * p_sum + 0.25 * N);
    const double bound = err + 2e-4 * (std::abs(approx) + err);
    lower_[i] = static_cast<float>(approx - bound);
    upper_[i] = static_cast<float>(approx + bound);
  }
  // At least `need` cells have h >= cut; a cell whose upper bound is below it cannot be read.
  std::nth_element(lower_.begin(), lower_.begin() + (need - 1), lower_.end(),
                   std::greater<float>());
  const float cut = lower_[need - 1];
  exact_rows_.clear();
  for (int i = 0; i < M; ++i) {
    if (upper_[i] >= cut) exact_rows_.push_back(static_cast<std::uint32_t>(i));
  }
  if (2 * exact_rows_.size() > static_cast<std::size_t>(M)) return false;
  h->setConstant(M, -std::numeric_limits<float>::infinity());
  // Two rows at a time through the dense kernel (one row would go to a dot product, which sums
  // in another order): each row's sum is the same as in Project.
  Eigen::VectorXf pair(2);
  for (std::size_t c = 0; c < exact_rows_.size(); c += 2) {
    const std::size_t other = c + 1 < exact_rows_.size() ? c + 1 : c - 1;
    const std::uint32_t i1 = exact_rows_[std::min(c, other)];
    const std::uint32_t i2 = exact_rows_[std::max(c, other)];
    const Eigen::Map<const WeightMatrix, 0, Eigen::OuterStride<>> rows(
        weights_.data() + static_cast<std::size_t>(i1) * N, 2, N,
        Eigen::OuterStride<>(static_cast<Eigen::Index>(i2 - i1) * N));
    pair.noalias() = rows * m;
    (*h)[i1] = pair[0];
    (*h)[i2] = pair[1];
  }
  return true;
}

PlaceCode DentateGyrus::Threshold(const Eigen::VectorXf& h) {
  return CodeOf(h, solver_.Solve(h.data(), options_.n_cells, options_.sparsity, &order_));
}

PlaceCode DentateGyrus::CodeOf(const Eigen::VectorXf& h, const ThresholdSolution& sol) const {
  if (!sol.ok) {
    // Uniform input (e.g. an all-zero sheet before the grid networks settle): no place code.
    PlaceCode empty;
    empty.n_cells = static_cast<std::uint32_t>(options_.n_cells);
    return empty;
  }
  return CodeFromSelection(h.data(), order_, sol.delta, sol.gain, options_.n_cells);
}

void DentateGyrus::Learn(const Eigen::VectorXf& m, const PlaceCode& code) {
  // Only rows with p_i > 0 change, so only they need renormalising.
  delta_row_ = (m.array() - m.mean()).matrix().transpose();
  const float eps = static_cast<float>(options_.learning_rate);
  for (std::size_t k = 0; k < code.ids.size(); ++k) {
    auto row = weights_.row(code.ids[k]);
    const auto updated = (row + (eps * code.rates[k]) * delta_row_).cwiseMax(0.0f).eval();
    const float norm = updated.norm();
    // A row whose every weight would be clipped keeps its old weights (cannot normalise 0).
    if (norm > 0.0f) row = updated / norm;
    RefreshApproxRows(static_cast<int>(code.ids[k]), 1);
  }
}

PlaceCode DentateGyrus::FlyHash(const Eigen::VectorXf& m) {
  const int M = options_.n_cells, c = options_.flyhash.connections;
  for (int i = 0; i < M; ++i) {
    const std::uint32_t* idx = connections_.data() + std::size_t(i) * c;
    float sum = 0.0f;
    for (int t = 0; t < c; ++t) sum += m[idx[t]];
    h_[i] = sum;
  }
  order_.resize(M);
  std::iota(order_.begin(), order_.end(), 0u);
  const float* h = h_.data();
  std::nth_element(
      order_.begin(), order_.begin() + (winners_ - 1), order_.end(),
      [h](std::uint32_t i, std::uint32_t j) { return h[i] > h[j] || (h[i] == h[j] && i < j); });
  PlaceCode code;
  code.n_cells = static_cast<std::uint32_t>(M);
  code.ids.assign(order_.begin(), order_.begin() + winners_);
  std::sort(code.ids.begin(), code.ids.end());
  code.rates.assign(code.ids.size(), 1.0f);  // the fly's tag is binary
  code.mean = static_cast<double>(winners_) / M;
  code.sparsity = code.mean;  // <p>^2/<p^2> of a binary code = its active fraction
  return code;
}

std::string DentateGyrus::Fingerprint() const {
  std::string f = "impl=" + ImplName(options_.impl) + ";M=" + std::to_string(options_.n_cells) +
                  ";N=" + std::to_string(options_.n_inputs) +
                  ";seed=" + std::to_string(options_.seed);
  if (!learned()) {
    f += ";connections=" + std::to_string(options_.flyhash.connections) +
         ";winners=" + std::to_string(winners_);
  }
  return f;
}

std::string DentateGyrus::SerializeState() const {
  if (!LittleEndianHost()) throw std::runtime_error("dg: checkpoints need a little-endian host");
  proto::DgState s;
  s.set_version(kStateVersion);
  s.set_fingerprint(Fingerprint());
  s.set_n_cells(options_.n_cells);
  s.set_n_inputs(options_.n_inputs);
  s.set_frames(frames_);
  s.set_winners(winners_);
  if (learned()) {
    s.set_weights(reinterpret_cast<const char*>(weights_.data()),
                  sizeof(float) * static_cast<std::size_t>(weights_.size()));
  } else {
    s.set_connections(reinterpret_cast<const char*>(connections_.data()),
                      sizeof(std::uint32_t) * connections_.size());
  }
  s.set_checksum(Checksum(s));
  std::string out;
  if (!s.SerializeToString(&out)) throw std::runtime_error("dg: cannot serialise state");
  return out;
}

void DentateGyrus::DeserializeState(const std::string& bytes) {
  if (!LittleEndianHost()) throw std::runtime_error("dg: checkpoints need a little-endian host");
  proto::DgState s;
  if (!s.ParseFromString(bytes)) throw std::runtime_error("dg: checkpoint is not a DgState");
  if (s.version() != kStateVersion && s.version() != kFnvChecksumVersion) {
    throw std::runtime_error("dg: checkpoint version " + std::to_string(s.version()) +
                             ", expected " + std::to_string(kFnvChecksumVersion) + " or " +
                             std::to_string(kStateVersion));
  }
  if (s.fingerprint() != Fingerprint()) {
    throw std::runtime_error("dg: checkpoint made with options '" + s.fingerprint() +
                             "', this DG has '" + Fingerprint() + "'");
  }
  if (s.checksum() != Checksum(s)) {
    throw std::runtime_error("dg: checkpoint checksum mismatch (corrupt data)");
  }
  const std::size_t M = options_.n_cells, N = options_.n_inputs;
  if (learned()) {
    if (s.weights().size() != sizeof(float) * M * N) {
      throw std::runtime_error("dg: checkpoint weights have " + std::to_string(s.weights().size()) +
                               " bytes, expected " + std::to_string(sizeof(float) * M * N));
    }
    WeightMatrix w(M, N);
    std::memcpy(w.data(), s.weights().data(), s.weights().size());
    if (!w.allFinite() || (w.array() < 0.0f).any()) {
      throw std::runtime_error("dg: checkpoint weights are negative or not finite");
    }
    weights_.swap(w);
    RefreshApproxRows(0, options_.n_cells);
  } else {
    const std::size_t c = options_.flyhash.connections;
    if (s.connections().size() != sizeof(std::uint32_t) * M * c) {
      throw std::runtime_error("dg: checkpoint connections have wrong size");
    }
    std::vector<std::uint32_t> conn(M * c);
    std::memcpy(conn.data(), s.connections().data(), s.connections().size());
    if (std::any_of(conn.begin(), conn.end(), [N](std::uint32_t j) { return j >= N; })) {
      throw std::runtime_error("dg: checkpoint connection index out of range");
    }
    connections_.swap(conn);
  }
  frames_ = s.frames();
}

double RateCosine(const PlaceCode& a, const PlaceCode& b) {
  double dot = 0.0, na = 0.0, nb = 0.0;
  for (float r : a.rates) na += double(r) * r;
  for (float r : b.rates) nb += double(r) * r;
  std::size_t i = 0, j = 0;
  while (i < a.ids.size() && j < b.ids.size()) {
    if (a.ids[i] < b.ids[j]) {
      ++i;
    } else if (b.ids[j] < a.ids[i]) {
      ++j;
    } else {
      dot += double(a.rates[i++]) * b.rates[j++];
    }
  }
  return na > 0.0 && nb > 0.0 ? dot / std::sqrt(na * nb) : 0.0;
}

}  // namespace cogmap::dg
