// cogmap-viz: a live view of the neural state. Subscribes (best effort, never back-pressuring
// the pipeline) to every region's topic and serves one web page on 127.0.0.1 by default:
// camera, HD activity, grid sheets and conjunctive slices, the place code on its sheet, the
// experience map and every region's health.
#include <cogmap/transport/process.h>
#include <spdlog/spdlog.h>

#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <thread>

#include "cogmap/viz/live_state.h"
#include "cogmap/viz/server.h"

using namespace cogmap;

int main(int argc, char** argv) {
  transport::CommonArgs args;
  args.name = "viz";
  viz::ServerOptions server;
  CLI::App app{"cogmap-viz: live neural-state viewer (a web page on --bind:--port)"};
  transport::AddCommonOptions(app, &args);
  app.add_option("--port", server.port, "HTTP port (0: any free port, printed at start)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--bind", server.bind, "address to listen on (127.0.0.1: this machine only)");
  app.add_option("--top-units", server.top_units, "place-code units to mark")
      ->check(CLI::Range(0, 100));
  int nice = 10;
  app.add_option("--nice", nice, "lower the viewer's CPU priority by this much (0: unchanged)")
      ->check(CLI::Range(0, 19));
  if (auto rc = transport::ParseCommandLine(app, argc, argv)) return *rc;
  if (args.check_config) return 0;  // nothing to validate: the viewer has no config section
  // Drawing competes with the regions for CPU on a small machine: the viewer yields to them.
  if (nice > 0 && setpriority(PRIO_PROCESS, 0, getpriority(PRIO_PROCESS, 0) + nice) != 0)
    spdlog::warn("cannot lower the viewer's priority");
  try {
    transport::InstallSignalHandlers();
    transport::Node node(args.domain, args.name, nullptr, transport::Scope::kEveryRun);
    viz::LiveState state;
    viz::Subscription subscription(&node, &state);
    viz::VizServer http(&state, server);
    const int port = http.Bind();
    if (port < 0) {
      spdlog::error("cannot listen on {}:{}", server.bind, server.port);
      return 1;
    }
    // One line a script can read the port from.
    spdlog::info("cogmap-viz: serving http://{}:{}/ (DDS domain {})", server.bind, port,
                 args.domain);
    std::thread serve([&] { http.Serve(); });
    while (!transport::ShutdownRequested())
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    http.Stop();
    serve.join();
    spdlog::info("cogmap-viz stopped");
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
