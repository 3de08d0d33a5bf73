// cogmap-vo: direct sparse stereo visual odometry. One Odometry per StereoFrame; the VO is
// created on the first frame, from the calibration the frame carries (so --check-config can
// only check the options section).
#include <cogmap/services/recipe.h>
#include <cogmap/vo/vo.h>

#include <memory>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<io::StereoPair> frame;
  std::optional<io::StereoCalib> calib;
  bool Complete() const { return frame.has_value(); }
};
}  // namespace

int main(int argc, char** argv) {
  vo::VoOptions options;
  std::unique_ptr<vo::StereoVo> odometry;
  services::RegionRecipe<vo::VoOptions, Inputs> r{
      "vo", "cogmap-vo: direct sparse stereo visual odometry"};
  r.build = [&](services::ServiceArgs&, vo::VoOptions& o) { options = o; };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    host.region.Input<msg::StereoFrame>([](const msg::StereoFrame& m, Inputs* in) {
      return services::FillStereo(m, &in->frame, &in->calib);
    });
    auto writer = host.node.CreateWriter<msg::Odometry>();
    const std::string name = host.args.name;
    return services::RegionLoop<Inputs>{
        [&options, &odometry, writer, name](std::uint64_t, Inputs& in) mutable {
          if (!odometry) odometry = std::make_unique<vo::StereoVo>(options, *in.calib);
          writer.Write(services::ToMsg(odometry->Step(*in.frame), name));
        },
        services::StateHooks{"vo", nullptr, nullptr}};  // VO re-initialises from stereo
  };
  return services::RunRegionService(argc, argv, r);
}
