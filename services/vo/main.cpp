// cogmap-vo: direct sparse stereo visual odometry. One Odometry per StereoFrame; the VO is
// created on the first frame, from the calibration the frame carries.
#include <cogmap/services/convert.h>
#include <cogmap/services/service.h>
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
  services::ServiceArgs args;
  args.name = "vo";
  CLI::App app{"cogmap-vo: direct sparse stereo visual odometry"};
  services::AddServiceOptions(app, &args);
  CLI11_PARSE(app, argc, argv);
  auto options = services::LoadOptions<vo::VoOptions>(args.config, "vo");
  if (!options) return 2;
  if (args.check_config) return 0;
  try {
    services::RegionHost<Inputs> host(args);
    auto writer = host.node.CreateWriter<msg::Odometry>();
    host.region.Input<msg::StereoFrame>([](const msg::StereoFrame& m, Inputs* in) {
      return services::FillStereo(m, &in->frame, &in->calib);
    });
    std::unique_ptr<vo::StereoVo> odometry;
    services::StateHooks hooks{"vo", nullptr, nullptr};  // VO re-initialises from stereo
    return host.Run(hooks, [&](std::uint64_t, Inputs& in) {
      if (!odometry) odometry = std::make_unique<vo::StereoVo>(*options, *in.calib);
      writer.Write(services::ToMsg(odometry->Step(*in.frame), args.name));
    });
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
