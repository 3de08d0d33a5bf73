// cogmap-grid --module i: one grid-by-velocity attractor module. Joins Odometry, HdState (the
// heading that turns speed into a 2-D velocity) and ViewActivation; publishes GridState.
#include <cogmap/grid/grid_module.h>
#include <cogmap/services/convert.h>
#include <cogmap/services/service.h>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<Odometry> odo;
  std::optional<HdState> hd;
  std::optional<ViewActivation> view;
  bool Complete() const { return odo && hd && view; }
};

}  // namespace

int main(int argc, char** argv) {
  services::ServiceArgs args;
  int module = 0;
  CLI::App app{"cogmap-grid: one grid-by-velocity attractor module"};
  services::AddServiceOptions(app, &args);
  app.add_option("--module", module, "module index (0, 1, 2: gains x1.4 apart)")
      ->check(CLI::Range(0, 2));
  CLI11_PARSE(app, argc, argv);
  if (args.name.empty()) args.name = "grid" + std::to_string(module);
  auto options = services::LoadOptions<grid::GridOptions>(args.config, "grid");
  if (!options) return 2;
  try {
    grid::GridModule network(*options, module);
    if (args.check_config) return 0;
    services::RegionHost<Inputs> host(args);
    auto writer = host.node.CreateWriter<msg::GridState>();
    host.region.Input<msg::Odometry>(
        [](const msg::Odometry& m, Inputs* in) { return services::FillSlot(m, &in->odo); });
    host.region.Input<msg::HdState>(
        [](const msg::HdState& m, Inputs* in) { return services::FillSlot(m, &in->hd); });
    host.region.Input<msg::ViewActivation>(
        [](const msg::ViewActivation& m, Inputs* in) { return services::FillSlot(m, &in->view); });
    services::StateHooks hooks{"grid" + std::to_string(module),
                               [&] { return network.SerializeState(); },
                               [&](const std::string& b, bool) { network.DeserializeState(b); }};
    return host.Run(hooks, [&](std::uint64_t frame, Inputs& in) {
      writer.Write(services::ToMsg(network.Step(*in.odo, in.hd->heading, &*in.view), args.name));
      if (const auto& c = network.last_calibration()) {
        spdlog::info(
            "calibration: frame {} view {} (stored at frame {}), shift ({:.2f}, {:.2f}) m, "
            "yaw {:.2f} deg",
            frame, c->view_id, c->view_frame, c->measurement.x, c->measurement.y,
            c->measurement.yaw * 180.0 / M_PI);
      }
    });
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
