#pragma once
// The process graph of `cogmap run`, the one place it is written down: one process per region
// (as many cogmap-grid processes as the config has grid modules) and the player, which ends
// the run. deploy/compose.yaml is checked against it (graph_test).
#include <string>

#include "launcher.h"
#include "run.h"

namespace cogmap::cli {

// Throws config::ConfigError when the grid section of `config` is invalid.
Graph BuildGraph(const RunArgs& a, const std::string& config);

}  // namespace cogmap::cli
