// cogmap-localview: local view cells. One ViewActivation per StereoFrame (left image).
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/services/recipe.h>

#include <opencv2/core.hpp>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<io::StereoPair> frame;
  std::optional<io::StereoCalib> calib;
  bool Complete() const { return frame.has_value(); }
};

void LogRegistration(std::uint64_t seq, const ViewActivation& a,
                     const localview::Registration& reg) {
  if (a.verified) {
    spdlog::info(
        "frame {}: view {} verified against frame {} ({} inliers from {} descriptor matches, "
        "{:.2f} px)",
        seq, a.view_id, a.view_frame_seq, reg.inliers, reg.matches, reg.rms_px);
  } else if (reg.reason != "not tried") {
    spdlog::info("frame {}: template match refused: {} ({} inliers, {} descriptor matches)", seq,
                 reg.reason, reg.inliers, reg.matches);
  }
}
}  // namespace

int main(int argc, char** argv) {
  std::optional<localview::LocalViewCells> cells;
  services::RegionRecipe<localview::LocalViewOptions, Inputs> r{
      "localview", "cogmap-localview: local view cells (visual templates)"};
  r.build = [&](services::ServiceArgs&, localview::LocalViewOptions& o) { cells.emplace(o); };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    host.region.Input<msg::StereoFrame>([](const msg::StereoFrame& m, Inputs* in) {
      return services::FillStereo(m, &in->frame, &in->calib);
    });
    // OpenCV's thread pool would spin (sched_yield) on the core another region is using: a
    // region is one thread, and its step times are then its own.
    cv::setNumThreads(1);
    auto writer = host.node.CreateWriter<msg::ViewActivation>();
    const std::string name = host.args.name;
    services::StateHooks state{
        "localview", [&cells] { return cells->SerializeState(); },
        [&cells](const std::string& b, bool from_map) { cells->DeserializeState(b, from_map); }};
    return services::RegionLoop<Inputs>{
        [&cells, writer, name](std::uint64_t seq, Inputs& in) mutable {
          const localview::StereoView view{seq, in.frame->t_ns, in.frame->left, in.frame->right,
                                           *in.calib};
          const ViewActivation a = cells->Step(view);
          LogRegistration(seq, a, cells->last_registration());
          writer.Write(services::ToMsg(a, name));
        },
        state};
  };
  return services::RunRegionService(argc, argv, r);
}
