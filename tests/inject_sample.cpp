// Test writer of out-of-contract samples: joins a run's domain (and its partition, from
// $COGMAP_RUN), waits until the run's FrameDone reaches --at, then writes samples that the
// regions must drop and count as bad without a stall, a crash or a changed output
// (tests/bad_samples.sh).
#include <cogmap/services/convert.h>
#include <cogmap/transport/node.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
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

// The writer is made and matched before the run reaches --at: made only then, its discovery
// raced the rest of a short run (a 51-frame clip at 30 frames/s ends ~1 s after frame 20), and
// the regions could stop before the sample arrived (bad_samples_test failed 1 in 3).
using Injection = std::function<void(std::uint64_t done)>;

template <typename Msg>
Injection Prepare(transport::Node* node, std::function<std::vector<Msg>(std::uint64_t done)> make) {
  auto writer = std::make_shared<transport::Writer<Msg>>(node->CreateWriter<Msg>());
  writer->WaitForMatched(1, std::chrono::seconds(10));
  return [writer, make](std::uint64_t done) {
    for (const auto& s : make(done)) writer->Write(s);
  };
}

// One sample of type T for each frame AheadOf(done), filled by `fill`, sent as `source`.
template <typename Msg, typename T>
Injection PrepareAhead(transport::Node* node, const char* source, std::function<void(T*)> fill) {
  return Prepare<Msg>(node, [source, fill](std::uint64_t done) {
    std::vector<Msg> out;
    for (auto k : AheadOf(done)) {
      T sample;
      sample.frame_seq = k;
      fill(&sample);
      out.push_back(services::ToMsg(sample, source));
    }
    return out;
  });
}

Injection Prepare(transport::Node* node, const std::string& kind) {
  if (kind == "grid-sheet-900") {  // dg used to exit: "grid sheets hold 900 units"
    return PrepareAhead<msg::GridState, GridState>(node, "grid1", [](GridState* g) {
      g->module = 1;
      g->n_theta = 30;
      g->n_nu = 1;
      g->sheet.assign(900, 0.5f);
    });
  }
  if (kind == "odometry-far-ahead") {  // lockstep used to stall
    return Prepare<msg::Odometry>(node, [](std::uint64_t) {
      Odometry o;
      o.frame_seq = 1000000000000ull;
      o.dt = 0.1;
      return std::vector<msg::Odometry>{services::ToMsg(o, "vo")};
    });
  }
  if (kind == "odometry-nan-pose") {  // NaN used to reach every later pose
    return PrepareAhead<msg::Odometry, Odometry>(node, "vo", [](Odometry* o) {
      o->dt = 0.1;
      o->T_prev_cur.translation() << kNan, 0, 1;
    });
  }
  if (kind == "view-nan-score") {
    return PrepareAhead<msg::ViewActivation, ViewActivation>(node, "localview",
                                                             [](ViewActivation* v) {
                                                               v->view_id = 4000000000u;
                                                               v->score = kNan;
                                                             });
  }
  if (kind == "frame-done-flood") {  // the player used to race through the dataset
    return Prepare<msg::FrameDone>(node, [](std::uint64_t) {
      std::vector<msg::FrameDone> out(500);
      for (std::size_t i = 0; i < out.size(); ++i) {
        out[i].header(services::MakeHeader(1000000 + i, 0, "expmap"));
      }
      return out;
    });
  }
  throw std::invalid_argument("unknown kind " + kind);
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
    const Injection inject = Prepare(&node, kind);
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
    inject(d.header().frame_seq());
    std::this_thread::sleep_for(std::chrono::seconds(2));  // let reliable delivery finish
    std::fprintf(stderr, "inject_sample: wrote %s after frame %llu\n", kind.c_str(),
                 static_cast<unsigned long long>(d.header().frame_seq()));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "inject_sample: %s\n", e.what());
    return 1;
  }
}
