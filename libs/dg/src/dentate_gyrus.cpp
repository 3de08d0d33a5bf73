#include "cogmap/dg/dentate_gyrus.h"

#include "proto/dg_state.pb.h"  // generated (build tree)

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <stdexcept>

namespace cogmap::dg {

namespace {

constexpr std::uint32_t kStateVersion = 1;

std::uint64_t Fnv1a(const std::string& bytes, std::uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

bool LittleEndianHost() {
  const std::uint32_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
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
    Project(m, &h_);
    code = Threshold(h_);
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

PlaceCode DentateGyrus::Threshold(const Eigen::VectorXf& h) {
  const ThresholdSolution sol =
      solver_.Solve(h.data(), options_.n_cells, options_.sparsity, &order_);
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
  s.set_checksum(Fnv1a(s.connections(), Fnv1a(s.weights())));
  std::string out;
  if (!s.SerializeToString(&out)) throw std::runtime_error("dg: cannot serialise state");
  return out;
}

void DentateGyrus::DeserializeState(const std::string& bytes) {
  if (!LittleEndianHost()) throw std::runtime_error("dg: checkpoints need a little-endian host");
  proto::DgState s;
  if (!s.ParseFromString(bytes)) throw std::runtime_error("dg: checkpoint is not a DgState");
  if (s.version() != kStateVersion) {
    throw std::runtime_error("dg: checkpoint version " + std::to_string(s.version()) +
                             ", expected " + std::to_string(kStateVersion));
  }
  if (s.fingerprint() != Fingerprint()) {
    throw std::runtime_error("dg: checkpoint made with options '" + s.fingerprint() +
                             "', this DG has '" + Fingerprint() + "'");
  }
  if (s.checksum() != Fnv1a(s.connections(), Fnv1a(s.weights()))) {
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
