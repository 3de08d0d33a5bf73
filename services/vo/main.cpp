// cogmap-vo: direct sparse stereo visual odometry. One Odometry per StereoFrame; the VO is
// created on the first frame, from the calibration the frame carries (so --check-config can
// only check the options section).
//
// Its state (a window of keyframes with pyramids, depths and a joint optimisation) is not
// serialised: the checkpoint holds the first frame it stepped, and a resumed VO rebuilds the
// state by stepping the frames from there to the checkpoint's frame again, read from
// --replay-dataset (the same conversion as the player's), publishing nothing. That takes as long
// as the VO took for those frames; what it gives is the same Odometry as the VO that stopped.
#include <cogmap/io/kitti.h>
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

class VoService {
 public:
  explicit VoService(const vo::VoOptions& options) : options_(options) {}

  Odometry Step(std::uint64_t seq, const Inputs& in) {
    if (!odometry_) {
      odometry_ = std::make_unique<vo::StereoVo>(options_, *in.calib);
      first_ = seq;
    }
    return odometry_->Step(*in.frame);
  }
  std::string SaveRun() const { return first_ ? std::to_string(*first_) : ""; }
  // Steps frames first..last of `dataset` as the player would have sent them.
  void Rebuild(const std::string& dataset, const std::string& run, std::uint64_t last) {
    if (run.empty()) return;  // stopped before its first frame
    if (dataset.empty()) {
      throw std::runtime_error("vo resumes by stepping its frames again: needs --replay-dataset");
    }
    const io::KittiDataset ds(dataset);
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t first = std::stoull(run);
    for (std::uint64_t k = first; k <= last; ++k) {
      Inputs in;
      const services::FillResult r = services::FillStereo(
          services::ToMsg(ds.Load(k), ds.calib(), "player"), &in.frame, &in.calib);
      if (r.kind != services::FillResult::Kind::kStored) {
        throw std::runtime_error("replay of frame " + std::to_string(k) + ": " + r.why);
      }
      Step(k, in);
    }
    spdlog::info("vo state rebuilt from frames {}..{} of {} in {:.1f} s", first, last, dataset,
                 transport::MillisecondsSince(t0) / 1000.0);
  }

 private:
  vo::VoOptions options_;
  std::unique_ptr<vo::StereoVo> odometry_;
  std::optional<std::uint64_t> first_;
};

}  // namespace

int main(int argc, char** argv) {
  std::optional<VoService> service;
  std::string replay_dataset;
  services::RegionRecipe<vo::VoOptions, Inputs> r{
      "vo", "cogmap-vo: direct sparse stereo visual odometry"};
  r.add_options = [&](CLI::App& app) {
    app.add_option("--replay-dataset", replay_dataset,
                   "with --resume: the dataset whose frames rebuild the VO state");
  };
  r.build = [&](services::ServiceArgs&, vo::VoOptions& o) { service.emplace(o); };
  r.wire = [&](services::RegionHost<Inputs>& host) {
    host.region.Input<msg::StereoFrame>([](const msg::StereoFrame& m, Inputs* in) {
      return services::FillStereo(m, &in->frame, &in->calib);
    });
    auto writer = host.node.CreateWriter<msg::Odometry>();
    const std::string name = host.args.name;
    services::StateHooks state{"vo", nullptr, nullptr};
    state.save_run = [&] { return service->SaveRun(); };
    state.restore_run = [&](const std::string& run, std::uint64_t last) {
      service->Rebuild(replay_dataset, run, last);
    };
    return services::RegionLoop<Inputs>{
        [&service, writer, name](std::uint64_t seq, Inputs& in) mutable {
          writer.Write(services::ToMsg(service->Step(seq, in), name));
        },
        state};
  };
  return services::RunRegionService(argc, argv, r);
}
