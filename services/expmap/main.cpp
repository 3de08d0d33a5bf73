// cogmap-expmap: the experience map. Joins Odometry, PlaceCode, ViewActivation, HdState,
// BvcActivation and the GridStates (one per grid module) of a frame, steps the map, streams
// trace.csv / codes.csv, publishes MapUpdate (transient-local) and FrameDone (lockstep); at the end
// writes vo_poses.txt, map_poses.txt and loops.csv.
#include <cogmap/expmap/experience_map.h>
#include <cogmap/expmap/outputs.h>
#include <cogmap/io/kitti.h>
#include <cogmap/services/grid_modules.h>
#include <cogmap/services/recipe.h>

#include <cstring>
#include <filesystem>
#include <optional>

#include "snapshot.h"

using namespace cogmap;

namespace {

struct Inputs {
  std::optional<Odometry> odo;
  std::optional<PlaceCode> code;
  std::optional<ViewActivation> view;
  std::optional<HdState> hd;
  std::optional<bvc::BvcActivation> bvc;
  services::ModuleSlots<GridState> grid;
  bool Complete() const { return odo && code && view && hd && bvc && grid.Complete(); }
};

msg::MapUpdate ToMapUpdate(const expmap::ExperienceMap& map, const expmap::FrameResult& r,
                           std::uint64_t seq, std::int64_t t_ns, const std::string& source) {
  msg::MapUpdate m;
  m.header(services::MakeHeader(seq, t_ns, source));
  for (const auto& v : map.vertices()) {
    msg::MapVertex mv;
    mv.id(v.id);
    mv.frame_seq(v.frame_seq);
    mv.x(v.pose.x);
    mv.y(v.pose.y);
    mv.theta(v.pose.yaw);
    mv.view_id(v.view_id);
    m.vertices().push_back(mv);
  }
  for (const auto& l : map.links()) {
    msg::MapLink ml;
    ml.from_vertex(l.from);
    ml.to_vertex(l.to);
    ml.dx(l.delta.x);
    ml.dy(l.delta.y);
    ml.dtheta(l.delta.yaw);
    ml.loop_closure(l.loop);
    m.links().push_back(ml);
  }
  for (const auto& e : map.loops()) {
    msg::LoopEvent le;
    le.frame(e.frame);
    le.matched_frame(e.matched_frame);
    le.vertex(e.vertex);
    le.matched_vertex(e.matched_vertex);
    m.loops().push_back(le);
  }
  m.current_vertex(r.vertex);
  m.x(r.pose.x);
  m.y(r.pose.y);
  m.theta(r.pose.yaw);
  return m;
}

BoundaryMatch ToBoundaryMatch(const bvc::BvcActivation& a) {
  BoundaryMatch b;
  b.frame_seq = a.frame_seq;
  b.matched = a.matched;
  if (!a.matched) return b;
  b.match_frame_seq = a.match_frame_seq;
  b.x = a.pose.x;
  b.y = a.pose.y;
  b.yaw = a.pose.yaw;
  b.dz = a.dz;
  b.along_yaw = a.along_yaw;
  b.sigma_along_m = a.sigma_along_m;
  b.sigma_across_m = a.sigma_across_m;
  return b;
}

class MapService {
 public:
  // Resuming, the files stay as they are until RestoreRun cuts them at the checkpoint.
  MapService(const expmap::ExpMapOptions& options, const std::string& out, bool resuming)
      : map_(options), out_(out) {
    if (!resuming) StartFiles();
  }

  expmap::FrameResult Step(std::uint64_t seq, Inputs& in) {
    if (!trace_) StartFiles();  // resumed from a checkpoint without a run position
    const BoundaryMatch boundary = ToBoundaryMatch(*in.bvc);
    const auto r =
        map_.Step(*in.odo, *in.code, *in.view, PlanarFromView(*in.view), boundary, *in.hd);
    trace_->WriteLine(expmap::FormatTraceRow(
        expmap::MakeTraceRow(r, *in.hd, *in.view, *in.code, in.grid.Values(), boundary)));
    codes_->WriteLine(expmap::FormatCodeRow({seq, in.code->ids}));
    T_w_c_ = T_w_c_ * in.odo->T_prev_cur;
    vo_poses_.push_back(T_w_c_);
    return r;
  }

  void Finish() {
    if (!trace_) StartFiles();
    trace_->Flush();
    codes_->Flush();
    map_.Finish();
    io::WriteKittiPoses(out_ + "/vo_poses.txt", vo_poses_);
    expmap::WriteMapPoses(out_ + "/map_poses.txt", map_);
    expmap::WriteLoopsCsv(out_ + "/loops.csv", map_.loops());
    expmap::WriteBoundaryGateCsv(out_ + "/bvc_gate.csv", map_.boundary_gate_checks());
  }
  expmap::ExperienceMap& map() { return map_; }

  // The run outputs so far: how much of trace.csv and codes.csv is written (flushed here) and
  // the VO poses, so that a resumed map continues the files instead of starting them anew.
  std::string SaveRun() {
    if (!trace_) StartFiles();
    trace_->Flush();
    codes_->Flush();
    std::string b;
    Append(&b, std::filesystem::file_size(out_ + "/trace.csv"));
    Append(&b, std::filesystem::file_size(out_ + "/codes.csv"));
    for (const auto& T : vo_poses_) b.append(reinterpret_cast<const char*>(T.data()), kPoseBytes);
    return b;
  }
  void RestoreRun(const std::string& b) {
    if (b.size() < 16 || (b.size() - 16) % kPoseBytes != 0) {
      throw std::runtime_error("expmap checkpoint: run position of " + std::to_string(b.size()) +
                               " bytes");
    }
    trace_.emplace(out_ + "/trace.csv", Read(b, 0));
    codes_.emplace(out_ + "/codes.csv", Read(b, 8));
    vo_poses_.assign((b.size() - 16) / kPoseBytes, Eigen::Isometry3d::Identity());
    for (std::size_t i = 0; i < vo_poses_.size(); ++i) {
      std::memcpy(vo_poses_[i].data(), b.data() + 16 + i * kPoseBytes, kPoseBytes);
    }
    if (!vo_poses_.empty()) T_w_c_ = vo_poses_.back();
  }

 private:
  static constexpr std::size_t kPoseBytes = 16 * sizeof(double);
  static void Append(std::string* b, std::uint64_t v) {
    b->append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  static std::uint64_t Read(const std::string& b, std::size_t at) {
    std::uint64_t v = 0;
    std::memcpy(&v, b.data() + at, sizeof v);
    return v;
  }
  void StartFiles() {
    trace_.emplace(out_ + "/trace.csv", expmap::kTraceHeader);
    codes_.emplace(out_ + "/codes.csv", "frame,ids");
  }

  expmap::ExperienceMap map_;
  std::string out_;
  std::optional<expmap::CsvStream> trace_, codes_;
  Eigen::Isometry3d T_w_c_ = Eigen::Isometry3d::Identity();
  io::Poses vo_poses_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string out, odometry_source = "vo";
  int map_every = 10;
  int snapshot_every = 500;
  std::size_t grid_modules = 0;
  std::size_t grid_units = 0;
  std::optional<MapService> service;
  expmap::FrameResult last;
  std::int64_t last_t = 0;
  services::RegionRecipe<expmap::ExpMapOptions, Inputs> r{
      "expmap", "cogmap-expmap: experience map, run outputs and lockstep FrameDone"};
  r.add_options = [&](CLI::App& app) {
    app.add_option("--out", out, "run output folder")->required();
    app.add_option("--odometry-source", odometry_source, "recorded in the outputs (vo or oracle)");
    app.add_option("--map-every", map_every, "publish MapUpdate every N frames")
        ->check(CLI::PositiveNumber);
    app.add_option("--snapshot-every", snapshot_every,
                   "write OUT/report/neural_FRAME.png every N frames (0: never)")
        ->check(CLI::NonNegativeNumber);
  };
  r.build = [&](services::ServiceArgs& args, expmap::ExpMapOptions& o) {
    grid_modules = services::GridModuleCount(args.config);
    grid_units = services::GridSheetUnits(args.config);
    if (args.check_config) {
      const expmap::ExperienceMap validate(o);
      return;
    }
    std::filesystem::create_directories(out);
    service.emplace(o, out, args.Resuming());
  };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    services::AddSlot<msg::Odometry>(host.region, &Inputs::odo);
    services::AddSlot<msg::PlaceCode>(host.region, &Inputs::code);
    services::AddSlot<msg::ViewActivation>(host.region, &Inputs::view);
    services::AddSlot<msg::HdState>(host.region, &Inputs::hd);
    services::AddSlot<msg::BvcActivation>(host.region, &Inputs::bvc);
    host.region.Input<msg::GridState>([&](const msg::GridState& m, Inputs* in) {
      if (m.sheet().size() != grid_units) {
        return services::FillResult::Malformed(
            "GridState: sheet of " + std::to_string(m.sheet().size()) +
            " units, grid.n_theta^2 is " + std::to_string(grid_units));
      }
      return services::FillModule(m, grid_modules, &in->grid);
    });
    auto done = host.node.CreateWriter<msg::FrameDone>();
    auto updates = host.node.CreateWriter<msg::MapUpdate>();
    const std::string name = host.args.name;
    services::StateHooks state{"expmap", [&] { return service->map().SerializeState(); },
                               [&](const std::string& b, bool from_map) {
                                 service->map().DeserializeState(b);
                                 if (from_map) service->map().BeginSession();
                               }};
    state.save_run = [&] { return service->SaveRun(); };
    state.restore_run = [&](const std::string& b, std::uint64_t) { service->RestoreRun(b); };
    const auto step = [&, done, updates, name](std::uint64_t seq, Inputs& in) mutable {
      last = service->Step(seq, in);
      if (snapshot_every > 0 && seq % snapshot_every == 0) {
        std::filesystem::create_directories(out + "/report");
        services::WriteNeuralSnapshot(out + "/report/neural_" + std::to_string(seq) + ".png",
                                      *in.hd, in.grid.Values(), *in.code);
      }
      last_t = in.odo->t_ns;
      if (seq % map_every == 0 || last.loop) {
        updates.Write(ToMapUpdate(service->map(), last, seq, last_t, name));
      }
      msg::FrameDone d;
      d.header(services::MakeHeader(seq, last_t, name));
      done.Write(d);
    };
    // The final relaxation comes before the checkpoint, so map.pb holds the relaxed map.
    const auto finish = [&, updates, name]() mutable {
      service->Finish();
      updates.Write(ToMapUpdate(service->map(), last, last.frame_seq, last_t, name));
      spdlog::info(
          "map: {} vertices, {} links, {} loop closures ({} odometry); BVC drift gate: {} of {} "
          "checked matches refused",
          service->map().vertices().size(), service->map().links().size(),
          service->map().loops().size(), odometry_source, service->map().boundary_gate_refusals(),
          service->map().boundary_gate_checks().size());
    };
    return services::RegionLoop<Inputs>{step, state, finish};
  };
  return services::RunRegionService(argc, argv, r);
}
