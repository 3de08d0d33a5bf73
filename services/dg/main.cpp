// cogmap-dg: dentate gyrus granule cells. Joins the GridStates of every grid module of a frame
// and publishes the sparse PlaceCode. --impl learned (paper: threshold + competitive Hebbian)
// or flyhash.
#include <cogmap/dg/dentate_gyrus.h>
#include <cogmap/services/grid_modules.h>
#include <cogmap/services/recipe.h>

using namespace cogmap;

namespace {
struct Inputs {
  services::ModuleSlots<GridState> grid;
  bool Complete() const { return grid.Complete(); }
};
}  // namespace

int main(int argc, char** argv) {
  std::string impl;
  std::optional<dg::DentateGyrus> dentate;
  services::RegionRecipe<dg::DgOptions, Inputs> r{
      "dg", "cogmap-dg: dentate gyrus place code (learned or fly hash)"};
  r.add_options = [&](CLI::App& app) {
    app.add_option("--impl", impl, "learned or flyhash (overrides dg.impl)")
        ->check(CLI::IsMember(config::Spellings(dg::DgImplNames())));
  };
  r.build = [&](services::ServiceArgs& args, dg::DgOptions& o) {
    if (!impl.empty()) o.impl = *config::ValueOf(impl, dg::DgImplNames());
    if (args.localise) o.learning = false;
    const std::size_t grids = services::GridModuleCount(args.config);
    if (static_cast<std::size_t>(o.n_modules) != grids) {
      throw std::invalid_argument("dg.n_modules is " + std::to_string(o.n_modules) +
                                  " but grid.modules sets up " + std::to_string(grids));
    }
    dentate.emplace(o);
  };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    const std::size_t modules = dentate->options().n_modules;
    // Every module's sheet has n_inputs / n_modules units (grid.n_theta^2): one of another size
    // is dropped here, or Step would end the run on it.
    const std::size_t units = dentate->options().n_inputs / modules;
    host.region.Input<msg::GridState>(
        [modules, units](const msg::GridState& m, Inputs* in) {
          if (m.sheet().size() != units) {
            return services::FillResult::Malformed("GridState: sheet of " +
                                                   std::to_string(m.sheet().size()) +
                                                   " units, dg expects " + std::to_string(units));
          }
          return services::FillModule(m, modules, &in->grid);
        },
        static_cast<int>(modules));  // ready once every module's writer is matched
    auto writer = host.node.CreateWriter<msg::PlaceCode>();
    const std::string name = host.args.name;
    return services::RegionLoop<Inputs>{
        [&dentate, writer, name](std::uint64_t, Inputs& in) mutable {
          const PlaceCode code = dentate->Step(in.grid.Pointers());
          writer.Write(services::ToMsg(code, dg::ImplName(dentate->options().impl), name));
        },
        services::ModelState("dg", &*dentate)};
  };
  return services::RunRegionService(argc, argv, r);
}
