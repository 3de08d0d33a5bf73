// cogmap bench: the performance numbers of the README from one command (bench.h).
#include <CLI/CLI.hpp>

#include "bench.h"

int main(int argc, char** argv) {
  cogmap::cli::BenchArgs a;
  CLI::App app{
      "cogmap bench: the pipeline on a short dataset at W = 1 and at the default W in one "
      "invocation (outputs must be byte-identical), per-region step time p50/p99 and CPU per "
      "frame, hop latency of a 1241x376 stereo pair, and the cost per frame of the experience "
      "map and the local view cells at 10k/50k/100k stored places against the naive baselines. "
      "Prints a table; writes OUT/bench.json, OUT/scaling_*.png and the runs' folders. Exit 1 "
      "when a step fails or the outputs differ."};
  app.add_option("--dataset", a.dataset, "KITTI odometry folder")->required();
  app.add_option("--out", a.out, "output folder")->required();
  app.add_option("--frames", a.frames, "frames of each pipeline run")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--window", a.window, "the pipelined run's W (compared with W = 1)")
      ->check(CLI::Range(1, 8));
  app.add_option("--domain", a.domain, "DDS domain id (the runs and the hop latency)")
      ->check(CLI::Range(0, 232));
  app.add_option("--places", a.places, "stored places of the scaling curves, comma-separated")
      ->check([](const std::string& s) {
        for (char c : s)
          if (!(std::isdigit(static_cast<unsigned char>(c)) || c == ','))
            return std::string("a comma-separated list of counts");
        return std::string();
      });
  app.add_option("--transport-frames", a.transport_frames, "stereo pairs for the hop latency")
      ->check(CLI::Range(1, 100000));
  app.add_option("--transport-rate", a.transport_rate, "their rate, Hz")
      ->check(CLI::Range(1, 1000));
  app.add_flag("--no-scaling", a.no_scaling, "skip the scaling curves");
  app.add_flag("--no-transport", a.no_transport, "skip the hop latency");
  CLI11_PARSE(app, argc, argv);
  return cogmap::cli::Bench(a);
}
