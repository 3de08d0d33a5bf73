// cogmap-bvc: boundary vector cells. Joins StereoFrame, Odometry and HdState of each frame:
// the stereo points above the ground join the boundary map (placed with the integrated VO,
// turned into world directions by the HD heading); every few metres a BvcActivation carries
// the stored code and, on a recognised place, the registration to it. With --out, every
// stored frame's registrations go to OUT/bvc.csv and its code to OUT/bvc_codes.csv.
#include <cogmap/bvc/outputs.h>
#include <cogmap/expmap/outputs.h>
#include <cogmap/services/recipe.h>

#include <opencv2/core.hpp>

#include <cstring>
#include <filesystem>

using namespace cogmap;

namespace {
struct Inputs {
  std::optional<io::StereoPair> frame;
  std::optional<io::StereoCalib> calib;
  std::optional<Odometry> odo;
  std::optional<HdState> hd;
  bool Complete() const { return frame && odo && hd; }
};

// bvc.csv and bvc_codes.csv, continued after a checkpoint as the map's trace.csv is.
class RunFiles {
 public:
  // Resuming, the files stay as they are until Restore cuts them at the checkpoint.
  RunFiles(std::string out, bool resuming) : out_(std::move(out)) {
    if (!out_.empty() && !resuming) Start();
  }
  void Write(const bvc::BvcActivation& a) {
    if (out_.empty() || (!a.stored && a.attempts.empty())) return;
    if (!rows_) Start();
    for (const bvc::BvcRow& r : bvc::RowsOf(a)) rows_->WriteLine(bvc::FormatBvcRow(r));
    if (a.stored) codes_->WriteLine(bvc::FormatBvcCodeRow(a));
  }
  std::string Save() {
    if (out_.empty()) return {};
    if (!rows_) Start();
    rows_->Flush();
    codes_->Flush();
    const std::uint64_t n[2] = {std::filesystem::file_size(Path("bvc.csv")),
                                std::filesystem::file_size(Path("bvc_codes.csv"))};
    return std::string(reinterpret_cast<const char*>(n), sizeof n);
  }
  void Restore(const std::string& b) {
    if (out_.empty() || b.empty()) return;  // no run position: the files start anew
    std::uint64_t n[2] = {0, 0};
    if (b.size() != sizeof n) {
      throw std::runtime_error("bvc checkpoint: run position of " + std::to_string(b.size()) +
                               " bytes");
    }
    std::memcpy(n, b.data(), sizeof n);
    rows_.emplace(Path("bvc.csv"), n[0]);
    codes_.emplace(Path("bvc_codes.csv"), n[1]);
  }

 private:
  std::string Path(const char* name) const { return out_ + "/" + name; }
  void Start() {
    std::filesystem::create_directories(out_);
    rows_.emplace(Path("bvc.csv"), bvc::kBvcHeader);
    codes_.emplace(Path("bvc_codes.csv"), bvc::kBvcCodesHeader);
  }
  std::string out_;
  std::optional<expmap::CsvStream> rows_, codes_;
};
}  // namespace

int main(int argc, char** argv) {
  std::optional<bvc::BvcCells> cells;
  bvc::DepthOptions depth;
  std::string out;
  std::optional<RunFiles> files;
  services::RegionRecipe<bvc::BvcOptions, Inputs> r{"bvc", "cogmap-bvc: boundary vector cells"};
  r.add_options = [&](CLI::App& app) {
    app.add_option("--out", out, "run output folder for bvc.csv and bvc_codes.csv (optional)");
  };
  r.build = [&](services::ServiceArgs& args, bvc::BvcOptions& o) {
    cells.emplace(o);
    depth = o.depth;
    files.emplace(args.check_config ? "" : out, args.Resuming());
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
    state.save_run = [&files] { return files->Save(); };
    state.restore_run = [&files](const std::string& b, std::uint64_t) { files->Restore(b); };
    return services::RegionLoop<Inputs>{
        [&cells, &depth, &files, writer, name](std::uint64_t seq, Inputs& in) mutable {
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
          files->Write(a);
          writer.Write(services::ToMsg(a, name));
        },
        state};
  };
  return services::RunRegionService(argc, argv, r);
}
