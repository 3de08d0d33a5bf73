// cogmap-hd: the HD-by-velocity attractor network. Joins Odometry and ViewActivation of each
// frame, publishes HdState with the full (theta x nu) activity.
#include <cogmap/hd/hd_network.h>
#include <cogmap/services/convert.h>
#include <cogmap/services/service.h>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<Odometry> odo;
  std::optional<ViewActivation> view;
  bool Complete() const { return odo && view; }
};

}  // namespace

int main(int argc, char** argv) {
  services::ServiceArgs args;
  args.name = "hd";
  CLI::App app{"cogmap-hd: head-direction-by-velocity attractor network"};
  services::AddServiceOptions(app, &args);
  CLI11_PARSE(app, argc, argv);
  auto options = services::LoadOptions<hd::HdOptions>(args.config, "hd");
  if (!options) return 2;
  if (args.check_config) return 0;
  try {
    services::RegionHost<Inputs> host(args);
    auto writer = host.node.CreateWriter<msg::HdState>();
    host.region.Input<msg::Odometry>(
        [](const msg::Odometry& m, Inputs* in) { return services::FillSlot(m, &in->odo); });
    host.region.Input<msg::ViewActivation>(
        [](const msg::ViewActivation& m, Inputs* in) { return services::FillSlot(m, &in->view); });
    hd::HdNetwork network(*options);
    services::StateHooks hooks{"hd", [&] { return network.SerializeState(); },
                               [&](const std::string& b, bool) { network.DeserializeState(b); }};
    return host.Run(hooks, [&](std::uint64_t frame, Inputs& in) {
      writer.Write(services::ToMsg(network.Step(*in.odo, &*in.view), args.name));
      if (const auto& c = network.last_calibration()) {
        spdlog::info("calibration: frame {} view {} (stored at frame {}), yaw shift {:.2f} deg",
                     frame, c->view_id, c->view_frame, c->measurement.yaw * 180.0 / M_PI);
      }
    });
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
