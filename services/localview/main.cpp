// cogmap-localview: local view cells. One ViewActivation per StereoFrame (left image).
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/services/convert.h>
#include <cogmap/services/service.h>

#include <opencv2/core.hpp>

using namespace cogmap;
using cogmap::localview::Registration;

namespace {
struct Inputs {
  std::optional<io::StereoPair> frame;
  std::optional<io::StereoCalib> calib;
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
    host.region.Input<msg::StereoFrame>([](const msg::StereoFrame& m, Inputs* in) {
      return services::FillStereo(m, &in->frame, &in->calib);
    });
    // OpenCV's thread pool would spin (sched_yield) on the core another region is using: a
    // region is one thread, and its step times are then its own.
    cv::setNumThreads(1);
    localview::LocalViewCells cells(*options);
    services::StateHooks hooks{
        "localview", [&] { return cells.SerializeState(); },
        [&](const std::string& b, bool from_map) { cells.DeserializeState(b, from_map); }};
    return host.Run(hooks, [&](std::uint64_t seq, Inputs& in) {
      const localview::StereoView view{seq, in.frame->t_ns, in.frame->left, in.frame->right,
                                       *in.calib};
      const ViewActivation a = cells.Step(view);
      const Registration& reg = cells.last_registration();
      if (a.verified) {
        spdlog::info(
            "frame {}: view {} verified against frame {} ({} inliers from {} descriptor "
            "matches, {:.2f} px)",
            seq, a.view_id, a.view_frame_seq, reg.inliers, reg.matches, reg.rms_px);
      } else if (reg.reason != "not tried") {
        spdlog::info("frame {}: template match refused: {} ({} inliers, {} descriptor matches)",
                     seq, reg.reason, reg.inliers, reg.matches);
      }
      writer.Write(services::ToMsg(a, args.name));
    });
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
