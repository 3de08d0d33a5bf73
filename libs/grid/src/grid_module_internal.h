#pragma once
// Hooks into GridModule for unit tests and benchmarks only: not the region's contract (the service
// and the other regions use Step and the readouts of grid_module.h).
#include <cogmap/grid/grid_module.h>

#include "grid_dynamics.h"

#include <memory>
#include <vector>

namespace cogmap::grid {

struct GridModuleAccess {
  // Runs the network for `seconds` of network time with neural velocity input (ux, uy) (rad,
  // not compressed) and no view input.
  static void Integrate(GridModule* g, double seconds, double ux, double uy) {
    g->Integrate(seconds, ux, uy);
  }
  // Replaces the activity ([nuy][nux][ty][tx]); throws std::invalid_argument on a wrong size.
  static void SetActivity(GridModule* g, const std::vector<float>& m) { g->SetActivity(m); }
  // Evaluates the recurrent input with `op` from now on (benchmarks: the previous operator as
  // the baseline), keeping the activity.
  static void UseOperator(GridModule* g, GridOperator op) {
    auto dynamics = std::make_unique<GridDynamics>(g->options_, op);
    dynamics->m() = g->dynamics_->m();
    g->dynamics_ = std::move(dynamics);
  }
};

}  // namespace cogmap::grid
