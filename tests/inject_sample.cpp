// Test writer of out-of-contract samples: joins a run's domain (and its partition, from
// $COGMAP_RUN), waits until the run's FrameDone reaches --at, then writes samples that the
// regions must drop and count as bad without a stall, a crash or a changed output
// (tests/bad_samples.sh).
#include <cogmap/services/convert.h>
#include <cogmap/transport/node.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <thread>

using namespace cogmap;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Frames the pipeline has not produced yet (beyond the lockstep window), so that a bad sample
// reaches the region before the real one of its frame.
std::vector<std::uint64_t> AheadOf(std::uint64_t done) {
  std::vector<std::uint64_t> frames;
  for (std::uint64_t k = done + 12; k < done + 16; ++k) frames.push_back(k);
  return frames;
}

template <typename Msg>
void WriteAll(transport::Node* node, const std::vector<Msg>& samples) {
  auto writer = node->CreateWriter<Msg>();
  writer.WaitForMatched(1, std::chrono::seconds(10));
  for (const auto& s : samples) writer.Write(s);
}

void Inject(transport::Node* node, const std::string& kind, std::uint64_t done) {
  if (kind == "grid-sheet-900") {  // dg used to exit: "grid sheets hold 900 units"
    std::vector<msg::GridState> out;
    for (auto k : AheadOf(done)) {
      GridState g;
      g.frame_seq = k;
      g.module = 1;
      g.n_theta = 30;
      g.n_nu = 1;
      g.sheet.assign(900, 0.5f);
      out.push_back(services::ToMsg(g, "grid1"));
    }
    WriteAll(node, out);
  } else if (kind == "odometry-far-ahead") {  // lockstep used to stall
    Odometry o;
    o.frame_seq = 1000000000000ull;
    o.dt = 0.1;
    WriteAll(node, std::vector<msg::Odometry>{services::ToMsg(o, "vo")});
  } else if (kind == "odometry-nan-pose") {  // NaN used to reach every later pose
    std::vector<msg::Odometry> out;
    for (auto k : AheadOf(done)) {
      Odometry o;
      o.frame_seq = k;
      o.dt = 0.1;
      o.T_prev_cur.translation() << kNan, 0, 1;
      out.push_back(services::ToMsg(o, "vo"));
    }
    WriteAll(node, out);
  } else if (kind == "view-nan-score") {
    std::vector<msg::ViewActivation> out;
    for (auto k : AheadOf(done)) {
      ViewActivation v;
      v.frame_seq = k;
      v.view_id = 4000000000u;
      v.score = kNan;
      out.push_back(services::ToMsg(v, "localview"));
    }
    WriteAll(node, out);
  } else if (kind == "frame-done-flood") {  // the player used to race through the dataset
    std::vector<msg::FrameDone> out(500);
    for (std::size_t i = 0; i < out.size(); ++i) {
      out[i].header(services::MakeHeader(1000000 + i, 0, "expmap"));
    }
    WriteAll(node, out);
  } else {
    throw std::invalid_argument("unknown kind " + kind);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int domain = 0;
  std::string kind;
  std::uint64_t at = 20;
  CLI::App app{"inject_sample: writes out-of-contract samples into a running pipeline"};
  app.add_option("--domain", domain, "DDS domain id");
  app.add_option("--kind", kind,
                 "grid-sheet-900 | odometry-far-ahead | odometry-nan-pose | view-nan-score | "
                 "frame-done-flood")
      ->required();
  app.add_option("--at", at, "write once FrameDone reached this frame");
  double blind_s = -1;
  app.add_option("--blind", blind_s,
                 "do not wait for FrameDone (a writer outside the run's partition sees none): "
                 "write after this many seconds, as if at --at");
  CLI11_PARSE(app, argc, argv);
  try {
    transport::Node node(domain, "inject-sample");
    auto* done = node.CreateReader<msg::FrameDone>();
    msg::FrameDone d;
    d.header().frame_seq(at);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    if (blind_s >= 0) std::this_thread::sleep_for(std::chrono::milliseconds(int(blind_s * 1000)));
    while (blind_s < 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        std::fprintf(stderr, "inject_sample: the run never reached frame %llu\n",
                     static_cast<unsigned long long>(at));
        return 1;
      }
      if (done->Take(&d, std::chrono::milliseconds(100)) && d.header().frame_seq() >= at) break;
    }
    Inject(&node, kind, d.header().frame_seq());
    std::this_thread::sleep_for(std::chrono::seconds(2));  // let reliable delivery finish
    std::fprintf(stderr, "inject_sample: wrote %s after frame %llu\n", kind.c_str(),
                 static_cast<unsigned long long>(d.header().frame_seq()));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "inject_sample: %s\n", e.what());
    return 1;
  }
}
