#pragma once
// Grid-by-velocity network of the paper ("Grid-by-Velocity Cell Model"): units on the 4-D
// manifold (theta_x, theta_y, nu_x, nu_y), 20x20 spatial x 7x7 velocity units per module, k = 2
// bumps per axis (a 2x2 lattice on the neural torus), threshold-linear rate dynamics
//   tau dm/dt = -m + [ int J m + I_nu + I_view ]_+ ,
//   J = J0 + Jk cos(k |theta - theta' - nu'|) cos(lambda |nu - nu'|),
// with one documented change (docs/architecture.md §9): the spatial distance is measured
// on the lattice cell, ||d|| = mod(d + pi/k, 2pi/k) - pi/k per axis, instead of the 2pi torus;
// with the paper's distance a 20x20 torus forms a staggered four-bump pattern, not the 2x2
// lattice. The kernel's Nyquist bins are zeroed (they cannot be shifted by a fraction of a
// sample).
//
// Velocity input: V = odo.v * (cos heading, sin heading) in the planar world frame of
// cogmap/core/planar.h (X forward at frame 0, Y left), u(V) = (1/k) arctan(2 pi tau beta V / S)
// per axis, Gaussian tuning I_t [1 - eps + eps exp(-|nu - u|^2 / 2 sigma_t^2)].
// beta is the module's time compression (low-speed fix, see ModuleOptions::time_compression):
// the network is fed beta V and integrates dt / beta of network time per frame, which leaves the
// spacing S unchanged (phase advance per frame = 2 pi V dt / S) but lifts the neural velocity
// above the speed at which the 20x20 sampling pins the lattice.
//
// Numerics: never the dense 19,600^2 product. Because the lattice-cell kernel is (2pi/k)-
// periodic, the recurrent input is exactly a circular convolution on the folded 10x10 torus:
// fold each nu sheet (sum of its k x k tiles), DFT the 45 non-Nyquist half-spectrum bins,
// apply per bin the fixed operator K^(w) C diag(exp(-i w.nu')) with C = cos(lambda|nu-nu'|)
// replaced by its low-rank eigen-expansion, inverse DFT, tile. All in float.
#include <cogmap/calib/injection.h>
#include <cogmap/calib/snapshot_table.h>
#include <cogmap/config/reader.h>
#include <cogmap/core/types.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cogmap::grid {

struct ModuleOptions {
  double S = 20.0;                ///< velocity scale S of u(V), m: the module's lattice spacing
  double time_compression = 1.4;  ///< beta >= 1: feed beta*V, integrate dt/beta per frame
};
void ReadOptions(config::Reader& r, ModuleOptions* o);

struct GridOptions {
  int n_theta = 20;                ///< spatial units per axis (theta in [0, 2pi))
  int n_nu = 7;                    ///< velocity units per axis (nu = linspace(-L_t, L_t))
  int k = 2;                       ///< bumps per spatial axis
  double L_t = 0.5;                ///< half range of the velocity axes
  double lambda = 1.7;             ///< velocity-tuning spread of J (cos(lambda |nu - nu'|))
  double J0 = -2.0;                ///< uniform inhibition
  double Jk = 30.0;                ///< interaction strength
  double I_t = 1.0;                ///< amplitude of the translational velocity input
  double epsilon = 0.8;            ///< strength of velocity tuning
  double sigma_t = 0.3;            ///< sharpness of velocity tuning
  double tau = 0.010;              ///< time constant, s
  double max_substep = 0.004;      ///< largest forward-Euler step, s (network time)
  double max_frame_dt = 1.0;       ///< longer gaps between frames are clamped to this, s
  double mixing_tolerance = 1e-4;  ///< relative Frobenius error allowed in low-rank C
  double init_amplitude = 0.1;     ///< initial activity is uniform random in [0, this)
  double warmup = 0.5;             ///< s of network time without input run by the constructor
  std::uint64_t seed = 1;          ///< seed of the initial activity (module index is added)
  /// I_view = strength * I_t * m_stored / max, m_stored moved by the measured displacement
  calib::InjectionOptions injection{1.0, 1};
  std::vector<ModuleOptions> modules{{20.0, 1.4}, {28.0, 1.96}, {39.2, 2.744}};  ///< per module
};
void ReadOptions(config::Reader& r, GridOptions* o);

class GridDynamics;  // the numerical core (src/grid_dynamics.h)

class GridModule {
 public:
  // Throws std::invalid_argument when module_index is not in options.modules or the sizes are
  // inconsistent (n_theta must be a multiple of k).
  GridModule(const GridOptions& options, int module_index);
  ~GridModule();
  GridModule(GridModule&&) noexcept;
  GridModule& operator=(GridModule&&) noexcept;

  // One frame: integrates odo.v along `heading` (rad, planar world frame; the HD network's
  // HdState.heading) over odo.dt. `view` may be null (no local-view input this frame).
  // A valid novel view stores the sheet after this frame's motion, with `heading` (snapshot
  // layout: n_theta^2 sheet values [ty][tx], then the heading). A known view that passes
  // calib::GatedMeasurement starts an injection, during this and the next injection.frames - 1
  // frames, of its stored sheet moved by the measured displacement: (x, y) of the current frame
  // in the stored frame, rotated by the stored heading into the world frame, n_theta / (k S)
  // samples per metre. A gated recurrence of a view this module does not know (a restarted
  // module) stores the sheet moved back to the view's frame.
  //
  // GridState.phase_x / phase_y: lattice phase, rad in (-pi, pi]:
  //   phase_x = arg( sum_theta sheet(theta) exp(i k theta_x) ),  theta_x = 2 pi tx / n_theta,
  // (phase_y likewise with theta_y). It advances by +2 pi per S metres travelled along +X (+Y).
  GridState Step(const Odometry& odo, double heading, const ViewActivation* view);

  // Everything that evolves: activity, calibration table, pending injection, frame count.
  std::string SerializeState() const;
  // Throws std::runtime_error (and keeps the current state) on corrupt or mismatching input.
  void DeserializeState(const std::string& bytes);

  // Current readouts and arrays (same definitions as in GridState).
  double phase_x() const;
  double phase_y() const;
  std::vector<float> Sheet() const;            ///< [ty][tx], sum over nu
  const std::vector<float>& Activity() const;  ///< [nuy][nux][ty][tx]
  const calib::SnapshotTable& table() const { return table_; }
  /// The recurrence accepted by the last Step (for the service's log), or nullopt.
  const std::optional<calib::Calibration>& last_calibration() const { return last_calibration_; }
  /// Sheet samples the lattice moves per metre of travel along world X or Y: n_theta / (k S).
  double SamplesPerMetre() const;
  int module_index() const { return module_index_; }
  const GridOptions& options() const { return options_; }
  double spacing() const { return module_.S; }  ///< design spacing, m

  // u(V) for this module, including the time compression: (1/k) atan(2 pi tau beta V / S).
  double NeuralVelocity(double V) const;

 private:
  friend struct GridModuleAccess;  // src/grid_module_internal.h: hooks for tools and tests

  // Runs the network for `seconds` of network time with neural velocity input u (rad, not
  // compressed) and optional per-theta injection (size n_theta^2, or empty).
  void Integrate(double seconds, double ux, double uy, const std::vector<float>& i_view = {});
  void SetActivity(const std::vector<float>& m);  // size checked
  GridState MakeState(const Odometry& odo, bool calibrated) const;
  // Starts an injection (or stores a moved-back sheet) for a gated recurrence.
  void OnRecurrence(const ViewActivation& view);
  // Stores the sheet (after this frame's motion) of a novel view, or of a gated recurrence of
  // a view this module does not know, moved back to the view's frame.
  void StoreSnapshot(const ViewActivation& view, double heading);
  // The stored sheet of view_id moved by (shift_x, shift_y) samples, as I_view; or empty.
  std::vector<float> InjectionFor(std::uint32_t view_id, double shift_x, double shift_y) const;

  GridOptions options_;
  ModuleOptions module_;
  int module_index_ = 0;
  std::unique_ptr<GridDynamics> dynamics_;
  calib::SnapshotTable table_;
  std::uint32_t inject_view_id_ = 0;
  int inject_frames_left_ = 0;
  double inject_shift_x_ = 0.0, inject_shift_y_ = 0.0;  // samples, of the pending injection
  std::optional<calib::Calibration> last_calibration_;
  std::uint64_t frames_ = 0;
};

// Lattice phase of a sheet [ty][tx] (see GridModule::Step): {phase_x, phase_y}.
std::pair<double, double> LatticePhase(const std::vector<float>& sheet, int n_theta, int k);

}  // namespace cogmap::grid
