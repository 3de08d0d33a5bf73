#pragma once
// Hooks into HdNetwork for evidence tools and unit tests only: not the region's contract (the
// service and the other regions use Step and the readouts of hd_network.h).
#include <cogmap/hd/hd_network.h>

#include <vector>

namespace cogmap::hd {

struct HdNetworkAccess {
  // Integrates `duration` s at angular velocity V without view input, in equal substeps of at
  // most max_substep.
  static void Integrate(HdNetwork* net, double duration, double V) {
    net->Integrate(duration, V, nullptr);
  }
  // The same in exactly `substeps` steps (step-size studies: bypasses the max_substep limit).
  static void IntegrateFixedSteps(HdNetwork* net, double duration, double V, int substeps) {
    net->Integrate(duration, V, nullptr, substeps);
  }
  // Replaces the activity ([nu][theta]); throws std::invalid_argument on a wrong size.
  static void SetActivity(HdNetwork* net, const std::vector<float>& activity) {
    net->SetActivity(activity);
  }
};

}  // namespace cogmap::hd
