#pragma once
// Model dentate gyrus: three grid sheets (N = 1200 units) -> sparse place code of M = 6400
// granule cells. Two implementations behind one contract (PlaceCode):
//  * learned (the paper): p_i = g [sum_j w_ij m_j - delta]+ with delta and g solved exactly per
//    frame so that mean(p) = a and <p>^2/<p^2> = a; competitive Hebbian learning
//    w_ij <- [w_ij + eps p_i (m_j - <m>)]+ with unit-L2 rows, on the rows with p_i > 0.
//  * flyhash (Dasgupta et al. 2017): each cell sums `connections` randomly chosen inputs
//    (binary sparse projection), the `winners` largest sums fire with rate 1.
#include <cogmap/core/types.h>
#include <cogmap/dg/options.h>
#include <cogmap/dg/threshold.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace cogmap::dg {

using WeightMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class DentateGyrus {
 public:
  // Throws std::invalid_argument on inconsistent options.
  explicit DentateGyrus(const DgOptions& options);

  // One frame: the n_modules GridStates of the same frame_seq (any order; ordered by `module`).
  // Input m is the concatenation of their sheets. Throws std::invalid_argument on a bad join
  // (missing/duplicate module, mixed frame_seq, wrong sheet size, non-finite values).
  PlaceCode Step(const std::vector<const GridState*>& modules);
  // The same on an already concatenated input (n_inputs values).
  PlaceCode StepInput(const Eigen::VectorXf& m, std::uint64_t frame_seq = 0, std::int64_t t_ns = 0);

  // Stages of the learned step, public for benchmarks and tests. Project is the dense h = W m.
  // ProjectScreened gives the same values (bit for bit) for the inputs the threshold reads and
  // -infinity for the rest, or returns false when it cannot (then h is unspecified): it
  // streams an 8-bit copy of W (a quarter of the bytes; the projection is bound by memory)
  // against m in 16 bits, bounds each h_i from the exact integer sum and the rounding, and
  // computes exactly, with the dense kernel, only the rows that can be among the
  // ThresholdCandidates + 1 largest.
  void Project(const Eigen::VectorXf& m, Eigen::VectorXf* h) const;
  bool ProjectScreened(const Eigen::VectorXf& m, Eigen::VectorXf* h);
  PlaceCode Threshold(const Eigen::VectorXf& h);
  void Learn(const Eigen::VectorXf& m, const PlaceCode& code);

  // Weights (learned) or connections (flyhash), with a fingerprint of the structural options
  // (impl, M, N, seed, fly-hash sizes). DeserializeState throws std::runtime_error on corrupt
  // input or a fingerprint mismatch and then leaves the current state untouched.
  std::string SerializeState() const;
  void DeserializeState(const std::string& bytes);
  std::string Fingerprint() const;

  void set_learning(bool on) { options_.learning = on; }
  /// false: the dense projection every frame (the benchmarks' baseline); same codes.
  void set_screening(bool on) { screening_ = on; }
  const DgOptions& options() const { return options_; }
  const WeightMatrix& weights() const { return weights_; }
  int winners() const { return winners_; }
  std::uint64_t frames() const { return frames_; }

 private:
  bool learned() const { return options_.impl == DgImpl::kLearned; }
  void InitWeights();
  void InitConnections();
  void RefreshApproxRows(int first, int count);  // weights_q_, row_scale_, row_qsum_
  PlaceCode CodeOf(const Eigen::VectorXf& h, const ThresholdSolution& sol) const;
  void Concatenate(const std::vector<const GridState*>& modules, Eigen::VectorXf* m) const;
  PlaceCode FlyHash(const Eigen::VectorXf& m);

  DgOptions options_;
  int winners_ = 0;
  WeightMatrix weights_;  // learned: M x N, rows unit L2, entries >= 0
  // learned: weights_ in 8 bits per row scale, w_ij ~ row_scale_[i] weights_q_[ij], and the
  // row sums of weights_q_ (ProjectScreened's bounds).
  std::vector<std::uint8_t> weights_q_;
  std::vector<double> row_scale_;
  std::vector<std::uint32_t> row_qsum_;
  bool screening_ = true;
  std::vector<std::uint32_t> connections_;  // flyhash: M x connections input ids
  std::uint64_t frames_ = 0;
  // Scratch, reused every frame.
  ThresholdSolver solver_;
  Eigen::VectorXf m_, h_;
  std::vector<std::uint32_t> order_;
  std::vector<std::int16_t> quantized_input_;  // ProjectScreened: m in 16 bits
  std::vector<float> lower_, upper_;       // ProjectScreened: bounds of h (lower_ partly ordered)
  std::vector<std::uint32_t> exact_rows_;  // ProjectScreened: rows computed exactly
  Eigen::RowVectorXf delta_row_;
};

// The overlap of the active sets is cogmap::CosineOverlap(a.ids, b.ids) (core/code_overlap.h).
// Rate-weighted cosine sum_i p_i q_i / (|p| |q|).
double RateCosine(const PlaceCode& a, const PlaceCode& b);

}  // namespace cogmap::dg
