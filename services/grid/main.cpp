// cogmap-grid --module i: one grid-by-velocity attractor module. Joins Odometry, HdState (the
// heading that turns speed into a 2-D velocity) and ViewActivation; publishes GridState.
#include <cogmap/grid/grid_module.h>
#include <cogmap/services/recipe.h>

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
  int module = 0;
  std::optional<grid::GridModule> network;
  services::RegionRecipe<grid::GridOptions, Inputs> r{
      "grid", "cogmap-grid: one grid-by-velocity attractor module"};
  r.add_options = [&](CLI::App& app) {
    app.add_option("--module", module, "module index into grid.modules")
        ->check(CLI::NonNegativeNumber);
  };
  r.build = [&](services::ServiceArgs& args, grid::GridOptions& o) {
    network.emplace(o, module);  // throws when grid.modules has no such module
    if (args.name.empty()) args.name = "grid" + std::to_string(module);
  };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    services::AddSlot<msg::Odometry>(host.region, &Inputs::odo);
    services::AddSlot<msg::HdState>(host.region, &Inputs::hd);
    services::AddSlot<msg::ViewActivation>(host.region, &Inputs::view);
    auto writer = host.node.CreateWriter<msg::GridState>();
    const std::string name = host.args.name;
    return services::RegionLoop<Inputs>{
        [&network, writer, name](std::uint64_t frame, Inputs& in) mutable {
          writer.Write(services::ToMsg(network->Step(*in.odo, in.hd->heading, &*in.view), name));
          if (const auto& c = network->last_calibration()) {
            spdlog::info(
                "calibration: frame {} view {} (stored at frame {}), shift ({:.2f}, {:.2f}) m, "
                "yaw {:.2f} deg",
                frame, c->view_id, c->view_frame, c->measurement.x, c->measurement.y,
                c->measurement.yaw * 180.0 / M_PI);
          }
        },
        services::ModelState("grid" + std::to_string(module), &*network)};
  };
  return services::RunRegionService(argc, argv, r);
}
