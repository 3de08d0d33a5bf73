#pragma once
// HD-by-velocity attractor network (the paper's "HD-by-Velocity Cell Model"): units on
// (theta, nu), theta in [0, 2pi) the heading, nu in [-L_r, L_r] the angular velocity, with
//   J(theta,nu|theta',nu') = J0 + J1 cos(theta - theta' - nu') cos(lambda (nu - nu')),
//   tau dm/dt = -m + [ integral J m + I_nu(nu|V) + I_view ]_+ ,
//   u(V) = arctan(tau V),  I_nu = I_r [1 - eps_r + eps_r exp(-(nu - u)^2 / 2 sigma_r^2)],
// read out as psi = arg(sum m e^{i theta}), phi = arg(sum m e^{i lambda nu}) / lambda,
// V = tan(phi) / tau. Heading psi follows the integrated yaw (Odometry.omega, CCW positive).
//
// Because the theta part of J has only the Fourier modes 0 and +-1 and cos(lambda (nu - nu'))
// splits into cos*cos + sin*sin, the recurrent input is exact with three sums per nu row
// (sum m, sum m cos theta, sum m sin theta), a rotation by nu' and a rank-2 nu mixing:
// O(N_theta N_nu) per substep instead of O((N_theta N_nu)^2).
#include <cogmap/calib/injection.h>
#include <cogmap/calib/snapshot_table.h>
#include <cogmap/config/reader.h>
#include <cogmap/core/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cogmap::hd {

struct HdOptions {
  double tau = 0.010;             ///< s, unit time constant (paper: 10 ms)
  int n_theta = 768;              ///< heading units N_theta (config/hd.yaml: why 768)
  int n_nu = 41;                  ///< velocity units N_nu, nu = linspace(-L_r, L_r, N_nu)
  double L_r = 0.04;              ///< half-range of the nu axis
  double lambda = 39.27;          ///< velocity-tuning spread lambda of J (pi / (2 L_r))
  double J0 = -8.0;               ///< uniform inhibition (< 0)
  double J1 = 12.0;               ///< interaction strength (> 0)
  double I_r = 1.0;               ///< amplitude of the velocity input
  double eps_r = 0.8;             ///< strength of the velocity tuning
  double sigma_r = 0.007;         ///< sharpness of the velocity tuning
  double max_substep = 0.005;     ///< s, largest forward-Euler step (must be <= 0.71 tau)
  double fallback_dt = 0.1;       ///< s, relaxation (at V = 0) for a frame whose dt is <= 0
  bool init_bump_at_zero = true;  ///< start from a bump at psi = 0, else from random activity
  double settle_time = 0.5;       ///< s, relaxation at V = 0 in the constructor
  std::uint64_t seed = 1;         ///< seed of the random initial activity
  /// I_view = strength * stored m(theta) rotated by the measured yaw; frames; gate
  calib::InjectionOptions injection{0.1, 1};
};
void ReadOptions(config::Reader& r, HdOptions* o);
// Throws std::invalid_argument naming the first inconsistent field.
void ValidateOptions(const HdOptions& o);

class HdNetwork {
 public:
  explicit HdNetwork(const HdOptions& options);

  // One frame: integrates odo.omega over odo.dt (no velocity input, V = 0, when the status is
  // not kOk/kDegraded; relaxes for fallback_dt when dt <= 0). `view` may be null. A valid novel
  // view stores the current m(theta) under its id (after integrating). A known view that passes
  // calib::GatedMeasurement (verified, near, small yaw) starts `injection.frames` frames of
  // I_view = strength * m_stored(theta - yaw) on every nu row, this frame included: the heading
  // now is the heading when stored plus the measured yaw.
  HdState Step(const Odometry& odo, const ViewActivation* view);

  double Heading() const;                   ///< psi in [0, 2 pi)
  double Phi() const;                       ///< phi, bump position on the nu axis
  double VelocityReadout() const;           ///< tan(phi) / tau, rad/s
  std::vector<float> ThetaProfile() const;  ///< m(theta) = sum over nu (the stored snapshot)
  const std::vector<float>& activity() const { return m_; }  ///< [nu][theta]
  const calib::SnapshotTable& snapshots() const { return snapshots_; }
  int injection_frames_left() const { return injection_frames_left_; }
  /// The recurrence accepted by the last Step (for the service's log), or nullopt.
  const std::optional<calib::Calibration>& last_calibration() const { return last_calibration_; }
  const HdOptions& options() const { return options_; }

  // Checkpoint: activity, snapshot table, injection countdown. DeserializeState throws
  // std::runtime_error on corrupt or mismatching input and then leaves the network unchanged.
  std::string SerializeState() const;
  void DeserializeState(const std::string& bytes);

  // u(V) = arctan(tau V), the nu position the velocity input asks for.
  static double NuOfVelocity(double V, double tau);

 private:
  friend struct HdNetworkAccess;  // src/hd_network_internal.h: hooks for tools and tests

  // Integrates `duration` s at angular velocity V, adding `injection` (n_theta values, or null)
  // to the input of every nu row, in `substeps` equal substeps (0: as few as keep each one
  // within max_substep).
  void Integrate(double duration, double V, const std::vector<float>* injection, int substeps = 0);
  void SetActivity(const std::vector<float>& activity);  // [nu][theta]; throws on size
  void InitialiseActivity();
  // Per nu row: sum of m, sum of m cos(theta), sum of m sin(theta).
  struct RowModes {
    std::vector<float> sum, cos, sin;
  };
  RowModes ComputeRowModes() const;
  void UpdateRowModes(int k, RowModes* modes) const;  // row k's three sums from m_
  // One Euler substep; `modes` are those of m_ on entry and are updated to the new m_ row by
  // row while each row is in cache (one pass over the sheet per substep instead of two).
  void Substep(float rate, const std::vector<float>& input_nu, const std::vector<float>* inject,
               RowModes* modes);
  void VelocityInput(double V, std::vector<float>* input_nu) const;
  // Starts an injection when `view` is an accepted recurrence of a stored view.
  void StartInjection(const ViewActivation* view);
  // I_view of the pending injection (n_theta values), or empty.
  std::vector<float> PendingInjection() const;

  HdOptions options_;
  int nt_ = 0, nn_ = 0;
  std::vector<float> m_;  // [nu][theta]
  std::vector<float> cos_theta_, sin_theta_;
  std::vector<float> nu_, cos_nu_, sin_nu_, cos_lnu_, sin_lnu_;
  std::vector<float> c_rot_, s_rot_;  // scratch: rotated mode-1 sums per nu row
  calib::SnapshotTable snapshots_;
  int injection_frames_left_ = 0;
  std::uint32_t injection_view_id_ = 0;
  double injection_yaw_ = 0.0;  // rad, measured yaw of the pending injection
  std::optional<calib::Calibration> last_calibration_;
};

}  // namespace cogmap::hd
