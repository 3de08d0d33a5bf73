// cogmap-oracle: replaces cogmap-vo by Odometry derived from the dataset's poses.txt (optionally
// noisy), so the neural regions can be studied apart from VO. Every sample says oracle = true.
#include <cogmap/io/kitti.h>
#include <cogmap/oracle/oracle_odometry.h>
#include <cogmap/services/convert.h>
#include <cogmap/services/service.h>
#include <CLI/CLI.hpp>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<std::int64_t> t_ns;
  bool Complete() const { return t_ns.has_value(); }
};
}  // namespace

int main(int argc, char** argv) {
  services::ServiceArgs args;
  args.name = "oracle";
  std::string dataset;
  double v_noise = -1, omega_noise = -1;
  CLI::App app{"cogmap-oracle: ground-truth odometry in place of cogmap-vo"};
  services::AddServiceOptions(app, &args);  // --load-map/--localise: accepted, no state
  app.add_option("--dataset", dataset, "KITTI folder with poses.txt")->required();
  app.add_option("--v-noise", v_noise, "speed noise std-dev, m/s (overrides the config)");
  app.add_option("--omega-noise", omega_noise, "yaw-rate noise std-dev, rad/s");
  long start = 0;
  app.add_option("--start", start, "first frame (frame_seq indexes poses.txt)");
  CLI11_PARSE(app, argc, argv);
  try {
    auto options = config::ParseSection<oracle::OracleOptions>(args.config, "oracle");
    if (v_noise >= 0) options.v_noise = v_noise;
    if (omega_noise >= 0) options.omega_noise = omega_noise;
    io::KittiDataset ds(dataset);
    if (!ds.has_poses()) throw io::IoError(dataset + "/poses.txt: missing (needed by the oracle)");
    if (args.check_config) return 0;
    services::RegionHost<Inputs> host(args);
    auto writer = host.node.CreateWriter<msg::Odometry>();
    host.region.Input<msg::StereoFrame>([](const msg::StereoFrame& m, Inputs* in) -> std::string {
      return transport::PutOnce(in->t_ns, m.header().stamp_ns()) ? "" : "duplicate";
    });
    oracle::OracleOdometry oracle(options);
    host.region.Run([&](std::uint64_t seq, Inputs& in) {
      if (seq >= ds.size()) {
        host.health.AddBad();
        spdlog::warn("frame {} has no ground-truth pose", seq);
        return;
      }
      writer.Write(services::ToMsg(oracle.Step(seq, *in.t_ns, ds.poses()[seq]), args.name));
    });
    host.health.SetState("stopping");
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
