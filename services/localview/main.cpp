// cogmap-localview: local view cells. One ViewActivation per StereoFrame (left image).
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/services/convert.h>
#include <cogmap/services/service.h>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<io::StereoPair> frame;
  bool Complete() const { return frame.has_value(); }
};
}  // namespace

int main(int argc, char** argv) {
  services::ServiceArgs args;
  args.name = "localview";
  CLI::App app{"cogmap-localview: local view cells (visual templates)"};
  services::AddServiceOptions(app, &args);
  CLI11_PARSE(app, argc, argv);
  auto options = services::LoadOptions<localview::LocalViewOptions>(args.config, "localview");
  if (!options) return 2;
  if (args.check_config) return 0;
  try {
    services::RegionHost<Inputs> host(args);
    auto writer = host.node.CreateWriter<msg::ViewActivation>();
    host.region.Input<msg::StereoFrame>(
        [](const msg::StereoFrame& m, Inputs* in) { return services::FillStereo(m, &in->frame); });
    localview::LocalViewCells cells(*options);
    services::StateHooks hooks{
        "localview", [&] { return cells.SerializeState(); },
        [&](const std::string& b, bool from_map) { cells.DeserializeState(b, from_map); }};
    return host.Run(hooks, [&](std::uint64_t seq, Inputs& in) {
      writer.Write(services::ToMsg(cells.Step(seq, in.frame->t_ns, in.frame->left), args.name));
    });
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
