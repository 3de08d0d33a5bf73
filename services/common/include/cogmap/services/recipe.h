#pragma once
// The one recipe every region service follows, so that a region's main.cpp is a short adapter
// of its library:
//   command line -> options section -> build the model (validation) -> [--check-config: exit]
//   -> DDS node, inputs, writers -> step in frame order -> on_stop -> state (checkpoint).
// Exit codes are the same for every cogmap process (transport::ExitCode).
#include <cogmap/core/heap.h>
#include <cogmap/services/convert.h>
#include <cogmap/services/service.h>

#include <algorithm>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cogmap::services {

using transport::kExitOk;
using transport::kExitRuntime;
using transport::kExitUsage;
using transport::ParseCommandLine;

// How a region steps, stops and keeps its state, once its node exists.
template <typename Set>
struct RegionLoop {
  RegionLoop(typename Region<Set>::StepFn s, StateHooks h, std::function<void()> stop = nullptr)
      : step(std::move(s)), state(std::move(h)), on_stop(std::move(stop)) {}
  typename Region<Set>::StepFn step;
  StateHooks state;               ///< part empty: the region has no state (no checkpoint)
  std::function<void()> on_stop;  ///< final work the checkpoint must include (optional)
};

// What a region adapter supplies. Options is the typed options struct of its config section.
template <typename Options, typename Set>
struct RegionRecipe {
  RegionRecipe(std::string config_section, std::string help)
      : section(std::move(config_section)), about(std::move(help)) {}
  std::string section;                         ///< config section; also the default process name
  std::string about;                           ///< one line for --help
  std::function<void(CLI::App&)> add_options;  ///< region-specific flags (optional)
  // Applies region flags to the options and builds the model. Throws on a value the model
  // rejects (exit 2). Runs for --check-config as well; there is no DDS node yet.
  std::function<void(ServiceArgs&, Options&)> build;
  // With the node up: registers inputs and creates writers; returns the loop.
  std::function<RegionLoop<Set>(RegionHost<Set>&)> wire;
};

// The whole life of a region process; returns its exit code.
template <typename Options, typename Set>
int RunRegionService(int argc, char** argv, const RegionRecipe<Options, Set>& recipe) {
  ServiceArgs args;
  CLI::App app{recipe.about};
  AddServiceOptions(app, &args);
  if (recipe.add_options) recipe.add_options(app);
  if (auto rc = ParseCommandLine(app, argc, argv)) return *rc;
  auto options = LoadOptions<Options>(args.config, recipe.section);
  if (!options) return kExitUsage;
  try {
    recipe.build(args, *options);
  } catch (const std::exception& e) {
    spdlog::error("invalid configuration ({}): {}", recipe.section, e.what());
    return kExitUsage;
  }
  if (args.name.empty()) args.name = recipe.section;
  if (args.check_config) return kExitOk;
  core::KeepLargeBlocksInHeap();
  try {
    RegionHost<Set> host(args);
    const RegionLoop<Set> loop = recipe.wire(host);
    return host.Run(loop.state, loop.step, loop.on_stop);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitRuntime;
  }
}

// State hooks of a model with `std::string SerializeState()` and `DeserializeState(bytes)`.
template <typename Model>
StateHooks ModelState(const std::string& part, Model* model) {
  return {part, [model] { return model->SerializeState(); },
          [model](const std::string& bytes, bool) { model->DeserializeState(bytes); }};
}

// An input topic converted into one optional member of the region's input set.
template <typename Msg, typename Set, typename T>
void AddSlot(Region<Set>& region, std::optional<T> Set::*member) {
  region.template Input<Msg>(
      [member](const Msg& m, Set* set) { return FillSlot(m, &(set->*member)); });
}

// One input slot per module of a region whose module count is configured (grid modules): the
// slots are sized on the first sample of a frame.
template <typename T>
struct ModuleSlots {
  std::vector<std::optional<T>> slot;
  bool Complete() const {
    return !slot.empty() && std::all_of(slot.begin(), slot.end(), [](auto& s) { return s; });
  }
  std::vector<T> Values() const {
    std::vector<T> v;
    for (const auto& s : slot) v.push_back(*s);
    return v;
  }
  std::vector<const T*> Pointers() const {
    std::vector<const T*> v;
    for (const auto& s : slot) v.push_back(&*s);
    return v;
  }
};

// A GridState into the slot of its module, one of `count`.
FillResult FillModule(const msg::GridState& m, std::size_t count, ModuleSlots<GridState>* s);

}  // namespace cogmap::services
