#include "cogmap/grid/grid_module.h"

#include "grid_dynamics.h"
#include "proto/grid.pb.h"  // generated (build tree)

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <tuple>

namespace cogmap::grid {

namespace {
// 2: a snapshot is the sheet followed by the heading it was stored at.
constexpr std::uint32_t kFormatVersion = 2;

// (x, y) rotated by `angle`: a displacement in a frame of that heading, in the world frame.
std::pair<double, double> Rotate(double x, double y, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * x - s * y, s * x + c * y};
}
}  // namespace

void ReadOptions(config::Reader& r, ModuleOptions* o) {
  r.Get("S", &o->S, 0.1, 1e5);
  r.Get("time_compression", &o->time_compression, 1.0, 100.0);
}

void ReadOptions(config::Reader& r, GridOptions* o) {
  r.Get("n_theta", &o->n_theta, 2, 200);
  r.Get("n_nu", &o->n_nu, 1, 31);
  r.Get("k", &o->k, 1, 10);
  r.Get("L_t", &o->L_t, 1e-6, 10.0);
  r.Get("lambda", &o->lambda, 0.0, 100.0);
  r.Get("J0", &o->J0, -1e4, 1e4);
  r.Get("Jk", &o->Jk, 0.0, 1e4);
  r.Get("I_t", &o->I_t, 0.0, 1e4);
  r.Get("epsilon", &o->epsilon, 0.0, 1.0);
  r.Get("sigma_t", &o->sigma_t, 1e-6, 10.0);
  r.Get("tau", &o->tau, 1e-5, 10.0);
  r.Get("max_substep", &o->max_substep, 1e-6, 1.0);
  r.Get("max_frame_dt", &o->max_frame_dt, 1e-3, 100.0);
  r.Get("mixing_tolerance", &o->mixing_tolerance, 0.0, 1.0);
  r.Get("init_amplitude", &o->init_amplitude, 0.0, 1e3);
  r.Get("warmup", &o->warmup, 0.0, 100.0);
  r.Get("seed", &o->seed);
  config::Reader inj = r.Child("injection");
  calib::ReadOptions(inj, &o->injection);
  if (r.Has("modules")) {
    // Module i of a file starts from in-code module i, so a file that sets only S keeps that
    // module's own time compression.
    const std::vector<ModuleOptions> defaults = std::move(o->modules);
    o->modules.clear();
    for (auto& m : r.Sequence("modules")) {
      const std::size_t i = o->modules.size();
      ModuleOptions mo = i < defaults.size() ? defaults[i] : ModuleOptions{};
      ReadOptions(m, &mo);
      o->modules.push_back(mo);
    }
    if (o->modules.empty()) r.Fail("modules", "at least one module is needed");
  }
  if (o->n_theta % o->k != 0) r.Fail("n_theta", "must be a multiple of k");
}

std::pair<double, double> LatticePhase(const std::vector<float>& sheet, int n_theta, int k) {
  // cos and sin of 2 pi k t / n_theta once per t (the same values as inside the sums).
  std::vector<double> cos_t(n_theta), sin_t(n_theta);
  for (int t = 0; t < n_theta; ++t) {
    const double a = 2.0 * M_PI * k * t / n_theta;
    cos_t[t] = std::cos(a);
    sin_t[t] = std::sin(a);
  }
  double cx = 0, sx = 0, cy = 0, sy = 0;
  for (int ty = 0; ty < n_theta; ++ty) {
    for (int tx = 0; tx < n_theta; ++tx) {
      const double s = sheet[static_cast<std::size_t>(ty) * n_theta + tx];
      cx += s * cos_t[tx];
      sx += s * sin_t[tx];
      cy += s * cos_t[ty];
      sy += s * sin_t[ty];
    }
  }
  return {std::atan2(sx, cx), std::atan2(sy, cy)};
}

GridModule::GridModule(const GridOptions& options, int module_index)
    : options_(options), module_index_(module_index) {
  if (module_index < 0 || module_index >= static_cast<int>(options.modules.size())) {
    throw std::invalid_argument("grid: module index " + std::to_string(module_index) +
                                " not in options.modules (" +
                                std::to_string(options.modules.size()) + " modules)");
  }
  module_ = options.modules[module_index];
  dynamics_ = std::make_unique<GridDynamics>(options);
  // Platform-independent uniform floats from the raw mt19937_64 bits.
  std::mt19937_64 rng(options.seed + static_cast<std::uint64_t>(module_index));
  for (float& x : dynamics_->m()) {
    x = static_cast<float>(options.init_amplitude * static_cast<double>(rng() >> 40) /
                           static_cast<double>(1ull << 24));
  }
  Integrate(options.warmup, 0.0, 0.0);
}

GridModule::~GridModule() = default;
GridModule::GridModule(GridModule&&) noexcept = default;
GridModule& GridModule::operator=(GridModule&&) noexcept = default;

double GridModule::NeuralVelocity(double V) const {
  return std::atan(2.0 * M_PI * options_.tau * module_.time_compression * V / module_.S) /
         options_.k;
}

void GridModule::Integrate(double seconds, double ux, double uy, const std::vector<float>& i_view) {
  if (!(seconds > 0)) return;
  const int n = static_cast<int>(std::ceil(seconds / options_.max_substep - 1e-9));
  dynamics_->SetVelocity(ux, uy);
  dynamics_->Run(n, seconds / n, i_view.empty() ? nullptr : i_view.data());
}

double GridModule::SamplesPerMetre() const {
  // phase_x = arg(sum sheet e^{i k theta_x}) advances 2 pi per S metres along X (GridModule::Step),
  // and one sample along tx advances it by 2 pi k / n_theta.
  return options_.n_theta / (options_.k * module_.S);
}

std::vector<float> GridModule::InjectionFor(std::uint32_t view_id, double shift_x,
                                            double shift_y) const {
  const std::vector<float>* stored = table_.Find(view_id);
  const std::size_t cells = static_cast<std::size_t>(options_.n_theta) * options_.n_theta;
  if (!stored || stored->size() != cells + 1) return {};
  const std::vector<float> sheet(stored->begin(), stored->begin() + cells);
  const float peak = *std::max_element(sheet.begin(), sheet.end());
  if (!(peak > 0.f)) return {};
  std::vector<float> i_view = calib::ShiftTorus(sheet, options_.n_theta, shift_x, shift_y);
  const float scale = static_cast<float>(options_.injection.strength * options_.I_t) / peak;
  for (float& x : i_view) x *= scale;
  return i_view;
}

void GridModule::OnRecurrence(const ViewActivation& view) {
  const auto m = calib::GatedMeasurement(view, options_.injection);
  if (!m || options_.injection.frames <= 0) return;
  const std::vector<float>* stored = table_.Find(view.view_id);
  const std::size_t cells = static_cast<std::size_t>(options_.n_theta) * options_.n_theta;
  if (stored == nullptr || stored->size() != cells + 1) return;
  // The measurement is in the stored frame; the sheet moves in the world frame of the heading
  // the module integrated along when it stored the snapshot.
  const auto [dx, dy] = Rotate(m->x, m->y, (*stored)[cells]);
  inject_view_id_ = view.view_id;
  inject_frames_left_ = options_.injection.frames;
  inject_shift_x_ = dx * SamplesPerMetre();
  inject_shift_y_ = dy * SamplesPerMetre();
  last_calibration_ = calib::Calibration{view.view_id, view.view_frame_seq, *m};
}

void GridModule::StoreSnapshot(const ViewActivation& view, double heading) {
  if (view.novel) {
    std::vector<float> snapshot = Sheet();
    snapshot.push_back(static_cast<float>(heading));
    table_.Store(view.view_id, std::move(snapshot));
    return;
  }
  if (table_.Find(view.view_id) != nullptr) return;
  // A recurrence of a view this module never stored (it was restarted): store the sheet as it
  // was at the view's frame, the current one moved back by the measurement, so that later
  // recurrences of the view measure from the same place the snapshot stands for.
  const auto m = calib::GatedMeasurement(view, options_.injection);
  if (!m) return;
  const double stored_heading = heading - m->yaw;
  const auto [dx, dy] = Rotate(m->x, m->y, stored_heading);
  std::vector<float> snapshot = calib::ShiftTorus(Sheet(), options_.n_theta,
                                                  -dx * SamplesPerMetre(), -dy * SamplesPerMetre());
  snapshot.push_back(static_cast<float>(stored_heading));
  table_.Store(view.view_id, std::move(snapshot));
}

GridState GridModule::Step(const Odometry& odo, double heading, const ViewActivation* view) {
  const bool view_ok = view != nullptr && view->valid;
  const double h = std::isfinite(heading) ? heading : 0.0;
  last_calibration_.reset();
  if (view_ok) OnRecurrence(*view);
  std::vector<float> i_view;
  if (inject_frames_left_ > 0) {
    i_view = InjectionFor(inject_view_id_, inject_shift_x_, inject_shift_y_);
    --inject_frames_left_;
  }
  double dt = std::isfinite(odo.dt) ? std::clamp(odo.dt, 0.0, options_.max_frame_dt) : 0.0;
  const double v = std::isfinite(odo.v) ? odo.v : 0.0;
  const double ux = NeuralVelocity(v * std::cos(h));
  const double uy = NeuralVelocity(v * std::sin(h));
  Integrate(dt / module_.time_compression, ux, uy, i_view);
  // The view belongs to the pose reached at the end of this frame.
  if (view_ok) StoreSnapshot(*view, h);
  ++frames_;
  return MakeState(odo, !i_view.empty());
}

GridState GridModule::MakeState(const Odometry& odo, bool calibrated) const {
  GridState s;
  s.frame_seq = odo.frame_seq;
  s.t_ns = odo.t_ns;
  s.module = module_index_;
  s.n_theta = options_.n_theta;
  s.n_nu = options_.n_nu;
  s.sheet = Sheet();
  std::tie(s.phase_x, s.phase_y) = LatticePhase(s.sheet, options_.n_theta, options_.k);
  s.activity = dynamics_->m();
  s.calibrated = calibrated;
  return s;
}

std::vector<float> GridModule::Sheet() const {
  const std::size_t cells = static_cast<std::size_t>(options_.n_theta) * options_.n_theta;
  const std::vector<float>& m = dynamics_->m();
  std::vector<float> sheet(cells, 0.f);
  for (std::size_t v = 0; v * cells < m.size(); ++v) {
    for (std::size_t i = 0; i < cells; ++i) sheet[i] += m[v * cells + i];
  }
  return sheet;
}

double GridModule::phase_x() const {
  return LatticePhase(Sheet(), options_.n_theta, options_.k).first;
}
double GridModule::phase_y() const {
  return LatticePhase(Sheet(), options_.n_theta, options_.k).second;
}
const std::vector<float>& GridModule::Activity() const { return dynamics_->m(); }

void GridModule::SetActivity(const std::vector<float>& m) {
  if (m.size() != dynamics_->m().size()) {
    throw std::invalid_argument("grid: SetActivity with " + std::to_string(m.size()) +
                                " values, expected " + std::to_string(dynamics_->m().size()));
  }
  dynamics_->m() = m;
}

std::string GridModule::SerializeState() const {
  pb::GridModuleState msg;
  msg.set_format_version(kFormatVersion);
  msg.set_module_index(static_cast<std::uint32_t>(module_index_));
  msg.set_n_theta(static_cast<std::uint32_t>(options_.n_theta));
  msg.set_n_nu(static_cast<std::uint32_t>(options_.n_nu));
  msg.set_spacing(module_.S);
  msg.set_time_compression(module_.time_compression);
  msg.mutable_activity()->Add(dynamics_->m().begin(), dynamics_->m().end());
  msg.set_calib_table(table_.Serialize());
  msg.set_inject_view_id(inject_view_id_);
  msg.set_inject_frames_left(inject_frames_left_);
  msg.set_inject_shift_x(inject_shift_x_);
  msg.set_inject_shift_y(inject_shift_y_);
  msg.set_frames(frames_);
  std::string bytes;
  if (!msg.SerializeToString(&bytes)) throw std::runtime_error("grid: serialisation failed");
  return bytes;
}

void GridModule::DeserializeState(const std::string& bytes) {
  pb::GridModuleState msg;
  auto fail = [](const std::string& why) {
    throw std::runtime_error("grid: cannot load state: " + why);
  };
  if (!msg.ParseFromString(bytes)) fail("corrupt data (not a cogmap.grid.pb.GridModuleState)");
  if (msg.format_version() != kFormatVersion) {
    fail("format_version " + std::to_string(msg.format_version()) + ", expected " +
         std::to_string(kFormatVersion));
  }
  if (static_cast<int>(msg.module_index()) != module_index_) {
    fail("state of module " + std::to_string(msg.module_index()) + ", this is module " +
         std::to_string(module_index_));
  }
  if (static_cast<int>(msg.n_theta()) != options_.n_theta ||
      static_cast<int>(msg.n_nu()) != options_.n_nu) {
    fail("sizes " + std::to_string(msg.n_theta()) + "/" + std::to_string(msg.n_nu()) +
         " differ from the options");
  }
  if (msg.spacing() != module_.S || msg.time_compression() != module_.time_compression) {
    fail("module S / time_compression differ from the options");
  }
  if (static_cast<std::size_t>(msg.activity_size()) != dynamics_->m().size()) {
    fail(std::to_string(msg.activity_size()) + " activity values, expected " +
         std::to_string(dynamics_->m().size()));
  }
  for (float x : msg.activity()) {
    if (!std::isfinite(x) || x < 0.f) fail("activity is not finite and non-negative");
  }
  if (msg.inject_frames_left() < 0) fail("negative inject_frames_left");
  if (!std::isfinite(msg.inject_shift_x()) || !std::isfinite(msg.inject_shift_y())) {
    fail("inject_shift is not finite");
  }
  calib::SnapshotTable table;
  const std::size_t cells = static_cast<std::size_t>(options_.n_theta) * options_.n_theta;
  table.Deserialize(msg.calib_table(), cells + 1);  // sheet + heading; throws runtime_error
  // Everything checked: commit.
  dynamics_->m().assign(msg.activity().begin(), msg.activity().end());
  table_ = std::move(table);
  inject_view_id_ = msg.inject_view_id();
  inject_frames_left_ = msg.inject_frames_left();
  inject_shift_x_ = msg.inject_shift_x();
  inject_shift_y_ = msg.inject_shift_y();
  frames_ = msg.frames();
}

}  // namespace cogmap::grid
