#pragma once
// Oracle odometry: the Odometry a perfect VO would publish, derived from ground-truth poses,
// optionally with Gaussian noise on v and omega (seeded), so the neural regions can be studied
// apart from VO. Every sample is marked oracle = true.
#include <cogmap/config/reader.h>
#include <cogmap/core/types.h>

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Geometry>

namespace cogmap::oracle {

struct OracleOptions {
  double v_noise = 0.0;      ///< std-dev of additive noise on v, m/s
  double omega_noise = 0.0;  ///< std-dev of additive noise on omega, rad/s
  std::uint64_t seed = 1;    ///< noise seed
};
void ReadOptions(config::Reader& r, OracleOptions* o);

class OracleOdometry {
 public:
  explicit OracleOdometry(const OracleOptions& options);
  // Odometry of frame k from the poses of frames k-1 and k (frame 0: zero motion, kInitialising).
  Odometry Step(std::uint64_t frame_seq, std::int64_t t_ns, const Eigen::Isometry3d& T_w_c);

 private:
  OracleOptions options_;
  std::mt19937_64 rng_;
  bool has_prev_ = false;
  std::int64_t prev_t_ns_ = 0;
  Eigen::Isometry3d T_w_prev_ = Eigen::Isometry3d::Identity();
};

// Convenience: the whole sequence at once (times in seconds).
std::vector<Odometry> OracleSequence(const std::vector<Eigen::Isometry3d>& T_w_c,
                                     const std::vector<double>& times, const OracleOptions& o);

}  // namespace cogmap::oracle
