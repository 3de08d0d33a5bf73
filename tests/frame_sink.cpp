// Test consumer: receives StereoFrames in lockstep, verifies their checksums, acknowledges with
// FrameDone and logs "frame_seq crc" lines. --die-after N exits abruptly (a killed region).
#include <cogmap/services/convert.h>
#include <cogmap/services/region.h>
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <fstream>

using namespace cogmap;

int Sink(const transport::CommonArgs& args, const std::string& out_file, int die_after,
         int delay_ms);

struct Inputs {
  std::optional<io::StereoPair> frame;
  bool Complete() const { return frame.has_value(); }
};

int main(int argc, char** argv) {
  transport::CommonArgs args;
  args.name = "sink";
  std::string out_file;
  int die_after = -1;
  int delay_ms = 0;
  CLI::App app{"frame_sink: lockstep test consumer"};
  transport::AddCommonOptions(app, &args);
  app.add_option("--out", out_file, "where to log received frames")->required();
  app.add_option("--die-after", die_after, "abort after N frames");
  app.add_option("--delay-ms", delay_ms, "processing time per frame");
  CLI11_PARSE(app, argc, argv);
  transport::InstallSignalHandlers();
  try {
    return Sink(args, out_file, die_after, delay_ms);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "frame_sink: %s\n", e.what());
    return 1;
  }
}

int Sink(const transport::CommonArgs& args, const std::string& out_file, int die_after,
         int delay_ms) {
  transport::Node node(args.domain, args.name);
  transport::HealthReporter health(&node, args.name);
  auto done = node.CreateWriter<msg::FrameDone>();
  services::Region<Inputs> region(&node, args, &health);
  region.Input<msg::StereoFrame>(
      [](const msg::StereoFrame& m, Inputs* in) { return services::FillStereo(m, &in->frame); });
  std::ofstream log(out_file);
  int count = 0;
  region.Run([&](std::uint64_t seq, Inputs& in) {
    if (die_after >= 0 && count >= die_after) std::_Exit(3);
    if (delay_ms) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    log << seq << " " << services::Crc32(in.frame->left, in.frame->right) << " "
        << in.frame->left.cols << "x" << in.frame->left.rows << std::endl;
    msg::FrameDone d;
    d.header(services::MakeHeader(seq, in.frame->t_ns, args.name));
    done.Write(d);
    ++count;
  });
  health.SetState(msg::STOPPING);
  return 0;
}
