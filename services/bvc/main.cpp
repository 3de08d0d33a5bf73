// cogmap-bvc: boundary vector cells. Joins StereoFrame, Odometry and HdState of each frame:
// the stereo points above the ground join the boundary map (placed with the integrated VO,
// turned into world directions by the HD heading); every few metres a BvcActivation carries
// the stored code and, on a recognised place, the registration to it.
#include <cogmap/bvc/bvc_cells.h>
#include <cogmap/services/recipe.h>

#include <opencv2/core.hpp>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<io::StereoPair> frame;
  std::optional<io::StereoCalib> calib;
  std::optional<Odometry> odo;
  std::optional<HdState> hd;
  bool Complete() const { return frame && odo && hd; }
};
}  // namespace

int main(int argc, char** argv) {
  std::optional<bvc::BvcCells> cells;
  bvc::DepthOptions depth;
  services::RegionRecipe<bvc::BvcOptions, Inputs> r{"bvc", "cogmap-bvc: boundary vector cells"};
  r.build = [&](services::ServiceArgs&, bvc::BvcOptions& o) {
    cells.emplace(o);
    depth = o.depth;
  };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    host.region.Input<msg::StereoFrame>([](const msg::StereoFrame& m, Inputs* in) {
      return services::FillStereo(m, &in->frame, &in->calib);
    });
    services::AddSlot<msg::Odometry>(host.region, &Inputs::odo);
    services::AddSlot<msg::HdState>(host.region, &Inputs::hd);
    cv::setNumThreads(1);  // one thread per region (see services/localview)
    auto writer = host.node.CreateWriter<msg::BvcActivation>();
    const std::string name = host.args.name;
    services::StateHooks state{"bvc", [&cells] { return cells->SerializeState(); },
                               [&cells](const std::string& b, bool from_map) {
                                 cells->DeserializeState(b);
                                 if (from_map) cells->BeginSession();
                               }};
    return services::RegionLoop<Inputs>{
        [&cells, &depth, writer, name](std::uint64_t seq, Inputs& in) mutable {
          const auto points =
              bvc::BoundaryPoints(in.frame->left, in.frame->right, *in.calib, depth);
          const bvc::BvcActivation a = cells->Step(points, *in.odo, in.hd->heading);
          if (a.matched) {
            spdlog::info(
                "frame {}: boundary map registered to frame {} ({:.2f}, {:.2f}, {:.1f} deg;"
                " fitness {:.2f}, margin {:.3f})",
                seq, a.match_frame_seq, a.pose.x, a.pose.y, a.pose.yaw * 180.0 / M_PI, a.fitness,
                a.margin);
          }
          writer.Write(services::ToMsg(a, name));
        },
        state};
  };
  return services::RunRegionService(argc, argv, r);
}
