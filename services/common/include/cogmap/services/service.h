#pragma once
// What every region service shares around its own step: command line, config section, DDS
// node, Health, resuming from a checkpoint or a saved map, and writing the checkpoint on exit.
#include <cogmap/config/reader.h>
#include <cogmap/services/checkpoint.h>
#include <cogmap/services/region.h>
#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace cogmap::services {

struct ServiceArgs : transport::CommonArgs {
  std::string load_map;   ///< map.pb to continue from
  bool localise = false;  ///< with load_map: learn nothing new
  bool position_only =
      false;  ///< with --resume: continue after the checkpoint's frame, fresh state
  std::int64_t checkpoint_every = 0;  ///< recovery checkpoint after frames N-1, 2N-1, ... (0: none)
  std::int64_t resume_frame = -1;     ///< >= 0: resume from the recovery checkpoint of this frame
  bool Resuming() const { return resume || resume_frame >= 0; }
};

inline void AddServiceOptions(CLI::App& app, ServiceArgs* a) {
  transport::AddCommonOptions(app, a);
  app.add_option("--load-map", a->load_map, "map.pb of an earlier run to continue from")
      ->check(CLI::ExistingFile);
  app.add_flag("--localise", a->localise, "with --load-map: localise only, learn nothing");
  app.add_flag("--position-only", a->position_only,
               "with --resume: take only the frame position (another implementation swapped in)");
  app.add_option("--checkpoint-every", a->checkpoint_every,
                 "write a recovery checkpoint every N frames (0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--resume-frame", a->resume_frame,
                 "resume from the recovery checkpoint taken after this frame (crash recovery)")
      ->check(CLI::NonNegativeNumber);
}

// State hooks of a region: how to take and restore its state.
struct StateHooks {
  std::string part;  ///< name in map.pb / checkpoint file (hd, grid0, dg, ...)
  std::function<std::string()> save;
  std::function<void(const std::string& bytes, bool from_map)> restore;
  // Optional: where the region stands in the run beyond its model (what it has written to the
  // run's outputs, which frames rebuild it): checkpointed, never in map.pb.
  std::function<std::string()> save_run = nullptr;
  std::function<void(const std::string& bytes, std::uint64_t last_frame)> restore_run = nullptr;
};

// Restores state (checkpoint with --resume, else --load-map); returns the frame to continue after.
std::optional<std::uint64_t> RestoreState(const ServiceArgs& args, const StateHooks& hooks);
// Writes the checkpoint if a state dir is given; `recovery`: the periodic one of frame `last`.
void SaveState(const ServiceArgs& args, const StateHooks& hooks, std::optional<std::uint64_t> last,
               bool recovery = false);

// Runs a region: restore, loop, `on_stop` (final work that the checkpoint must include), save.
// Hooks with an empty part: a stateless region (no checkpoint read or written).
// Returns the process exit code.
template <typename Set>
int RunRegion(const ServiceArgs& args, transport::HealthReporter* health, Region<Set>* region,
              const StateHooks& hooks, const typename Region<Set>::StepFn& step,
              const std::function<void()>& on_stop = nullptr) {
  const bool stateful = !hooks.part.empty();
  const auto resumed = stateful ? RestoreState(args, hooks) : std::nullopt;
  if (resumed && args.Resuming()) region->joiner().SetNext(*resumed + 1);
  std::optional<std::uint64_t> last = resumed;
  const auto every = static_cast<std::uint64_t>(args.checkpoint_every);
  const StopReason why = region->Run([&](std::uint64_t seq, Set& in) {
    step(seq, in);
    last = seq;
    // The same frames in every region, so that a crashed run has a frame all can resume after.
    if (stateful && every > 0 && (seq + 1) % every == 0) SaveState(args, hooks, last, true);
  });
  health->SetState(msg::STOPPING);
  if (on_stop) on_stop();
  if (stateful) SaveState(args, hooks, last);
  spdlog::info("{} stopped ({}), last frame {}", args.name,
               why == StopReason::kSignal ? "signal" : "end of stream",
               last ? std::to_string(*last) : "none");
  return why == StopReason::kSignal ? transport::kExitStopped : transport::kExitOk;
}

// What every region process holds, built in this order: signal handlers, its DDS participant,
// its Health heartbeat and its input joiner.
template <typename Set>
struct RegionHost {
  explicit RegionHost(const ServiceArgs& a)
      : args(a),
        signals_installed((transport::InstallSignalHandlers(), true)),
        node(a.domain, a.name),
        health(&node, a.name),
        region(&node, a, &health) {}
  int Run(const StateHooks& hooks, const typename Region<Set>::StepFn& step,
          const std::function<void()>& on_stop = nullptr) {
    return RunRegion<Set>(args, &health, &region, hooks, step, on_stop);
  }

  ServiceArgs args;
  bool signals_installed;
  transport::Node node;
  transport::HealthReporter health;
  Region<Set> region;
};

// Parses the region's section of the system config; on error prints every problem and returns
// nullopt (the caller exits non-zero).
template <typename Options>
std::optional<Options> LoadOptions(const std::string& path, const std::string& section) {
  try {
    return config::ParseSection<Options>(path, section);
  } catch (const config::ConfigError& e) {
    spdlog::error("invalid configuration:\n{}", e.what());
    return std::nullopt;
  }
}

}  // namespace cogmap::services
