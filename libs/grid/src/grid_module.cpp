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
constexpr std::uint32_t kFormatVersion = 1;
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
    o->modules.clear();
    for (auto& m : r.Sequence("modules")) {
      ModuleOptions mo;
      ReadOptions(m, &mo);
      o->modules.push_back(mo);
    }
    if (o->modules.empty()) r.Fail("modules", "at least one module is needed");
  }
  if (o->n_theta % o->k != 0) r.Fail("n_theta", "must be a multiple of k");
}

std::pair<double, double> LatticePhase(const std::vector<float>& sheet, int n_theta, int k) {
  double cx = 0, sx = 0, cy = 0, sy = 0;
  for (int ty = 0; ty < n_theta; ++ty) {
    const double ay = 2.0 * M_PI * k * ty / n_theta;
    for (int tx = 0; tx < n_theta; ++tx) {
      const double ax = 2.0 * M_PI * k * tx / n_theta;
      const double s = sheet[static_cast<std::size_t>(ty) * n_theta + tx];
      cx += s * std::cos(ax);
      sx += s * std::sin(ax);
      cy += s * std::cos(ay);
      sy += s * std::sin(ay);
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

std::vector<float> GridModule::InjectionFor(std::uint32_t view_id) const {
  const std::vector<float>* stored = table_.Find(view_id);
  if (!stored || stored->empty()) return {};
  const float peak = *std::max_element(stored->begin(), stored->end());
  if (!(peak > 0.f)) return {};
  const float scale = static_cast<float>(options_.injection.strength * options_.I_t) / peak;
  std::vector<float> i_view(stored->size());
  for (std::size_t i = 0; i < i_view.size(); ++i) i_view[i] = scale * (*stored)[i];
  return i_view;
}

GridState GridModule::Step(const Odometry& odo, double heading, const ViewActivation* view) {
  const bool view_ok = view != nullptr && view->valid;
  if (view_ok && !view->novel && table_.Contains(view->view_id)) {
    inject_view_id_ = view->view_id;
    inject_frames_left_ = options_.injection.frames;
  }
  std::vector<float> i_view;
  if (inject_frames_left_ > 0) {
    i_view = InjectionFor(inject_view_id_);
    --inject_frames_left_;
  }
  double dt = std::isfinite(odo.dt) ? std::clamp(odo.dt, 0.0, options_.max_frame_dt) : 0.0;
  const double v = std::isfinite(odo.v) ? odo.v : 0.0;
  const double h = std::isfinite(heading) ? heading : 0.0;
  const double ux = NeuralVelocity(v * std::cos(h));
  const double uy = NeuralVelocity(v * std::sin(h));
  Integrate(dt / module_.time_compression, ux, uy, i_view);
  // The view belongs to the pose reached at the end of this frame.
  if (view_ok && (view->novel || !table_.Contains(view->view_id))) {
    table_.Store(view->view_id, Sheet());
  }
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
    fail("format_version " + std::to_string(msg.format_version()) + ", expected 1");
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
  calib::SnapshotTable table;
  const std::size_t cells = static_cast<std::size_t>(options_.n_theta) * options_.n_theta;
  table.Deserialize(msg.calib_table(), cells);  // throws std::runtime_error
  // Everything checked: commit.
  dynamics_->m().assign(msg.activity().begin(), msg.activity().end());
  table_ = std::move(table);
  inject_view_id_ = msg.inject_view_id();
  inject_frames_left_ = msg.inject_frames_left();
  frames_ = msg.frames();
}

}  // namespace cogmap::grid
