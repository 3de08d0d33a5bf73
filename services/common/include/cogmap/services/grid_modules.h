#pragma once
// How many grid modules (cogmap-grid processes, GridState inputs of dg and expmap) a system
// config sets up: the length of grid.modules, the one place the count is configured.
// Users link cogmap_grid.
#include <cogmap/config/reader.h>
#include <cogmap/grid/grid_module.h>

#include <cstddef>
#include <string>

namespace cogmap::services {

inline std::size_t GridModuleCount(const std::string& config_path) {
  return config::ParseSection<grid::GridOptions>(config_path, "grid").modules.size();
}

// Units in every module's sheet (grid.n_theta^2): a GridState of another size is not from this
// configuration's grid modules, and a reader drops it (counted as bad).
inline std::size_t GridSheetUnits(const std::string& config_path) {
  const auto n = static_cast<std::size_t>(
      config::ParseSection<grid::GridOptions>(config_path, "grid").n_theta);
  return n * n;
}

}  // namespace cogmap::services
