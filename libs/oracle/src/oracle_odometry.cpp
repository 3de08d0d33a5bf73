#include "cogmap/oracle/oracle_odometry.h"

#include <cogmap/core/planar.h>

#include <cmath>

namespace cogmap::oracle {

void ReadOptions(config::Reader& r, OracleOptions* o) {
  r.Get("v_noise", &o->v_noise, 0.0, 10.0);
  r.Get("omega_noise", &o->omega_noise, 0.0, 10.0);
  r.Get("seed", &o->seed);
}

OracleOdometry::OracleOdometry(const OracleOptions& options)
    : options_(options), rng_(options.seed) {}

Odometry OracleOdometry::Step(std::uint64_t frame_seq, std::int64_t t_ns,
                              const Eigen::Isometry3d& T_w_c) {
  Odometry odo;
  odo.frame_seq = frame_seq;
  odo.t_ns = t_ns;
  odo.oracle = true;
  if (!has_prev_ || t_ns <= prev_t_ns_) {
    odo.status = OdometryStatus::kInitialising;
  } else {
    odo.dt = 1e-9 * static_cast<double>(t_ns - prev_t_ns_);
    odo.T_prev_cur = T_w_prev_.inverse() * T_w_c;
    const Pose2 a = PlanarFromCamera(T_w_prev_);
    const Pose2 b = PlanarFromCamera(T_w_c);
    // Signed speed along the previous heading, as a car's odometer would give it.
    const double forward = (b.x - a.x) * std::cos(a.yaw) + (b.y - a.y) * std::sin(a.yaw);
    const double dist = std::hypot(b.x - a.x, b.y - a.y);
    odo.v = (forward >= 0 ? dist : -dist) / odo.dt;
    odo.omega = WrapAngle(b.yaw - a.yaw) / odo.dt;
    std::normal_distribution<double> n01(0.0, 1.0);
    if (options_.v_noise > 0) odo.v += options_.v_noise * n01(rng_);
    if (options_.omega_noise > 0) odo.omega += options_.omega_noise * n01(rng_);
  }
  has_prev_ = true;
  prev_t_ns_ = t_ns;
  T_w_prev_ = T_w_c;
  return odo;
}

std::vector<Odometry> OracleSequence(const std::vector<Eigen::Isometry3d>& T_w_c,
                                     const std::vector<double>& times, const OracleOptions& o) {
  OracleOdometry oracle(o);
  std::vector<Odometry> out;
  for (std::size_t i = 0; i < T_w_c.size(); ++i) {
    const double t = i < times.size() ? times[i] : 0.1 * static_cast<double>(i);
    out.push_back(oracle.Step(i, static_cast<std::int64_t>(std::llround(t * 1e9)), T_w_c[i]));
  }
  return out;
}

}  // namespace cogmap::oracle
