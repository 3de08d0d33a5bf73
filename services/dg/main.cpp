// cogmap-dg: dentate gyrus granule cells. Joins the three GridStates of a frame and publishes
// the sparse PlaceCode. --impl learned (paper: threshold + competitive Hebbian) or flyhash.
#include <cogmap/dg/dentate_gyrus.h>
#include <cogmap/services/convert.h>
#include <cogmap/services/service.h>

#include <array>

using namespace cogmap;

namespace {
struct Inputs {
  std::array<std::optional<GridState>, 3> grid;
  bool Complete() const { return grid[0] && grid[1] && grid[2]; }
};
}  // namespace

int main(int argc, char** argv) {
  services::ServiceArgs args;
  args.name = "dg";
  std::string impl;
  CLI::App app{"cogmap-dg: dentate gyrus place code (learned or fly hash)"};
  services::AddServiceOptions(app, &args);
  app.add_option("--impl", impl, "learned or flyhash (overrides dg.impl)")
      ->check(CLI::IsMember({"learned", "flyhash"}));
  CLI11_PARSE(app, argc, argv);
  auto options = services::LoadOptions<dg::DgOptions>(args.config, "dg");
  if (!options) return 2;
  if (!impl.empty()) options->impl = impl;
  if (args.localise) options->learning = false;
  try {
    dg::DentateGyrus dentate(*options);
    if (args.check_config) return 0;
    services::RegionHost<Inputs> host(args);
    auto writer = host.node.CreateWriter<msg::PlaceCode>();
    host.region.Input<msg::GridState>([](const msg::GridState& m, Inputs* in) -> std::string {
      if (m.grid_module() > 2) return "GridState: module index " + std::to_string(m.grid_module());
      return services::FillSlot(m, &in->grid[m.grid_module()]);
    });
    services::StateHooks hooks{"dg", [&] { return dentate.SerializeState(); },
                               [&](const std::string& b, bool) { dentate.DeserializeState(b); }};
    return host.Run(hooks, [&](std::uint64_t, Inputs& in) {
      const PlaceCode code = dentate.Step({&*in.grid[0], &*in.grid[1], &*in.grid[2]});
      writer.Write(services::ToMsg(code, options->impl, args.name));
    });
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
