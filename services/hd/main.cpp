// cogmap-hd: the HD-by-velocity attractor network. Joins Odometry and ViewActivation of each
// frame, publishes HdState with the full (theta x nu) activity.
#include <cogmap/hd/hd_network.h>
#include <cogmap/services/recipe.h>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<Odometry> odo;
  std::optional<ViewActivation> view;
  bool Complete() const { return odo && view; }
};
}  // namespace

int main(int argc, char** argv) {
  std::optional<hd::HdNetwork> network;
  services::RegionRecipe<hd::HdOptions, Inputs> r{
      "hd", "cogmap-hd: head-direction-by-velocity attractor network"};
  r.build = [&](services::ServiceArgs&, hd::HdOptions& o) { network.emplace(o); };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    services::AddSlot<msg::Odometry>(host.region, &Inputs::odo);
    services::AddSlot<msg::ViewActivation>(host.region, &Inputs::view);
    auto writer = host.node.CreateWriter<msg::HdState>();
    const std::string name = host.args.name;
    return services::RegionLoop<Inputs>{
        [&network, writer, name](std::uint64_t frame, Inputs& in) mutable {
          writer.Write(services::ToMsg(network->Step(*in.odo, &*in.view), name));
          if (const auto& c = network->last_calibration()) {
            spdlog::info("calibration: frame {} view {} (stored at frame {}), yaw shift {:.2f} deg",
                         frame, c->view_id, c->view_frame, c->measurement.yaw * 180.0 / M_PI);
          }
        },
        services::ModelState("hd", &*network)};
  };
  return services::RunRegionService(argc, argv, r);
}
