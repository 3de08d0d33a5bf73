#include "graph.h"

#include <cogmap/services/grid_modules.h>
#include <cogmap/services/run_options.h>

#include <vector>

namespace cogmap::cli {
namespace {

std::vector<std::string> Common(const RunArgs& a, const std::string& config,
                                const std::string& name, int checkpoint_every) {
  std::vector<std::string> v{"--config",
                             config,
                             "--domain",
                             std::to_string(a.domain),
                             "--name",
                             name,
                             "--state-dir",
                             a.out + "/state",
                             "--checkpoint-every",
                             std::to_string(checkpoint_every)};
  if (a.realtime) v.push_back("--realtime");
  if (!a.load_map.empty()) {
    v.push_back("--load-map");
    v.push_back(a.load_map);
  }
  if (a.localise) v.push_back("--localise");
  return v;
}

// A region whose recovery checkpoints are named like it (every region but the oracle).
ProcessSpec Spec(const std::string& name, const std::string& exe, std::vector<std::string> common,
                 std::vector<std::string> extra = {}) {
  ProcessSpec s{name, {exe}, false, name};
  s.argv.insert(s.argv.end(), common.begin(), common.end());
  s.argv.insert(s.argv.end(), extra.begin(), extra.end());
  return s;
}

std::string RegionNames(const Graph& g) {
  std::string names;
  for (const auto& p : g.processes) names += (names.empty() ? "" : ",") + p.name;
  return names;
}

}  // namespace

Graph BuildGraph(const RunArgs& a, const std::string& config) {
  Graph g;
  const auto run = config::ParseSection<services::RunOptions>(config, "run");
  g.max_deaths = run.max_deaths;
  g.stall_timeout_s = run.stall_timeout;
  auto common = [&](const std::string& name) {
    return Common(a, config, name, run.checkpoint_every);
  };
  const std::vector<std::string> frames{"--dataset", a.dataset, "--start", std::to_string(a.start)};
  if (a.odometry == "oracle") {
    auto extra = frames;
    extra.insert(extra.end(), {"--v-noise", std::to_string(a.oracle_v_noise), "--omega-noise",
                               std::to_string(a.oracle_omega_noise)});
    g.processes.push_back(Spec("oracle", "cogmap-oracle", common("oracle"), extra));
    g.processes.back().state_part.clear();  // stateless: frame k's pose is poses.txt line k
  } else {
    // A resumed VO rebuilds its state from the frames it stepped (services/vo/main.cpp).
    g.processes.push_back(Spec("vo", "cogmap-vo", common("vo"), {"--replay-dataset", a.dataset}));
  }
  g.processes.push_back(Spec("localview", "cogmap-localview", common("localview")));
  g.processes.push_back(Spec("hd", "cogmap-hd", common("hd")));
  const std::size_t grid_modules = services::GridModuleCount(config);
  for (std::size_t m = 0; m < grid_modules; ++m) {
    const std::string name = "grid" + std::to_string(m);
    g.processes.push_back(Spec(name, "cogmap-grid", common(name), {"--module", std::to_string(m)}));
  }
  g.processes.push_back(Spec("dg", "cogmap-dg", common("dg"), {"--impl", a.dg_impl}));
  g.processes.push_back(Spec("bvc", "cogmap-bvc", common("bvc"), {"--out", a.out}));
  g.processes.push_back(Spec("expmap", "cogmap-expmap", common("expmap"),
                             {"--out", a.out, "--odometry-source", a.odometry}));
  std::vector<std::string> player{"cogmap-player",
                                  "--dataset",
                                  a.dataset,
                                  "--start",
                                  std::to_string(a.start),
                                  "--domain",
                                  std::to_string(a.domain),
                                  "--name",
                                  "player",
                                  "--wait-subscribers",
                                  "2",
                                  "--wait-regions",
                                  RegionNames(g),
                                  "--timeout",
                                  std::to_string(a.timeout_s)};
  if (a.frames >= 0) player.insert(player.end(), {"--frames", std::to_string(a.frames)});
  if (a.window > 0) player.insert(player.end(), {"--window", std::to_string(a.window)});
  if (a.realtime) player.insert(player.end(), {"--realtime", "--rate", std::to_string(a.rate)});
  g.processes.push_back({"player", player, true, ""});
  return g;
}

}  // namespace cogmap::cli
