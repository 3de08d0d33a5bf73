// cogmap-example: the adapter of the example region, all a new region needs besides its library:
// the inputs it joins per frame, how to build its model from its config section, and what it
// publishes. Everything else (CLI, --check-config, DDS node, Health, lockstep, checkpoint, exit
// codes) is services::RunRegionService.
#include <cogmap/services/recipe.h>

#include "heading.h"

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<Odometry> odo;
  bool Complete() const { return odo.has_value(); }
};
}  // namespace

int main(int argc, char** argv) {
  std::optional<example::HeadingIntegrator> model;
  services::RegionRecipe<example::HeadingOptions, Inputs> r{
      "example", "cogmap-example: integrates the yaw rate into a heading"};
  r.build = [&](services::ServiceArgs&, example::HeadingOptions& o) { model.emplace(o); };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    services::AddSlot<msg::Odometry>(host.region, &Inputs::odo);
    auto writer = host.node.CreateWriter<msg::HdState>();
    const std::string name = host.args.name;
    return services::RegionLoop<Inputs>{[&model, writer, name](std::uint64_t, Inputs& in) mutable {
                                          writer.Write(services::ToMsg(model->Step(*in.odo), name));
                                        },
                                        services::ModelState("example", &*model)};
  };
  return services::RunRegionService(argc, argv, r);
}
