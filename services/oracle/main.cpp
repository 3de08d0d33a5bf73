// cogmap-oracle: replaces cogmap-vo by Odometry derived from the dataset's poses.txt (optionally
// noisy), so the neural regions can be studied apart from VO. Every sample says oracle = true.
#include <cogmap/io/kitti.h>
#include <cogmap/oracle/oracle_odometry.h>
#include <cogmap/services/recipe.h>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<std::int64_t> t_ns;
  bool Complete() const { return t_ns.has_value(); }
};
}  // namespace

int main(int argc, char** argv) {
  std::string dataset;
  double v_noise = -1, omega_noise = -1;
  long start = 0;
  std::optional<io::KittiDataset> ds;
  std::optional<oracle::OracleOdometry> oracle;
  services::RegionRecipe<oracle::OracleOptions, Inputs> r{
      "oracle", "cogmap-oracle: ground-truth odometry in place of cogmap-vo"};
  r.add_options = [&](CLI::App& app) {  // --load-map/--localise: accepted, no state
    app.add_option("--dataset", dataset, "KITTI folder with poses.txt")->required();
    app.add_option("--v-noise", v_noise, "speed noise std-dev, m/s (overrides the config)");
    app.add_option("--omega-noise", omega_noise, "yaw-rate noise std-dev, rad/s");
    app.add_option("--start", start, "first frame (frame_seq indexes poses.txt)");
  };
  r.build = [&](services::ServiceArgs&, oracle::OracleOptions& o) {
    if (v_noise >= 0) o.v_noise = v_noise;
    if (omega_noise >= 0) o.omega_noise = omega_noise;
    ds.emplace(dataset);
    if (!ds->has_poses()) throw io::IoError(dataset + "/poses.txt: missing (needed by the oracle)");
    oracle.emplace(o);
  };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    host.region.Input<msg::StereoFrame>([](const msg::StereoFrame& m, Inputs* in) {
      return transport::PutOnce(in->t_ns, m.header().stamp_ns())
                 ? services::FillResult::Stored()
                 : services::FillResult::Duplicate();
    });
    auto writer = host.node.CreateWriter<msg::Odometry>();
    return services::RegionLoop<Inputs>{
        [&, writer](std::uint64_t seq, Inputs& in) mutable {
          if (seq >= ds->size()) {
            host.health.AddBad();
            spdlog::warn("frame {} has no ground-truth pose", seq);
            return;
          }
          writer.Write(
              services::ToMsg(oracle->Step(seq, *in.t_ns, ds->poses()[seq]), host.args.name));
        },
        services::StateHooks{}};  // stateless: the pose of frame k is poses.txt line k
  };
  return services::RunRegionService(argc, argv, r);
}
