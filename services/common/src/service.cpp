#include "cogmap/services/service.h"

#include <filesystem>

namespace cogmap::services {

namespace {

Checkpoint ReadResumeCheckpoint(const ServiceArgs& args, const std::string& part) {
  if (args.state_dir.empty()) throw CheckpointError("--resume needs --state-dir");
  if (args.resume_frame >= 0) {
    return ReadRecoveryCheckpoint(args.state_dir, part,
                                  static_cast<std::uint64_t>(args.resume_frame));
  }
  auto c = ReadCheckpoint(args.state_dir, part);
  if (!c)
    throw CheckpointError(CheckpointPath(args.state_dir, part) + ": no checkpoint to resume from");
  return *c;
}

}  // namespace

std::optional<std::uint64_t> RestoreState(const ServiceArgs& args, const StateHooks& hooks) {
  if (!hooks.restore && !hooks.restore_run && !args.Resuming()) return std::nullopt;
  if (args.Resuming()) {
    const Checkpoint c = ReadResumeCheckpoint(args, hooks.part);
    if (args.position_only || !hooks.restore) {
      spdlog::info("{}: fresh state, continuing after frame {}", hooks.part, c.last_frame);
    } else {
      hooks.restore(c.state, false);
      spdlog::info("resumed {} after frame {}", hooks.part, c.last_frame);
    }
    if (hooks.restore_run) hooks.restore_run(c.run, c.last_frame);
    return c.last_frame;
  }
  if (!args.load_map.empty() && hooks.restore) {
    hooks.restore(state::Load(args.load_map).Get(hooks.part), true);
    spdlog::info("loaded {} state from {}", hooks.part, args.load_map);
  }
  return std::nullopt;
}

void SaveState(const ServiceArgs& args, const StateHooks& hooks, std::optional<std::uint64_t> last,
               bool recovery) {
  if (args.state_dir.empty() || (!hooks.save && !hooks.save_run)) return;
  std::filesystem::create_directories(args.state_dir);
  Checkpoint c;
  c.last_frame = last.value_or(0);
  if (hooks.save) c.state = hooks.save();
  if (hooks.save_run) c.run = hooks.save_run();
  if (recovery) {
    WriteRecoveryCheckpoint(args.state_dir, hooks.part, c);
  } else {
    WriteCheckpoint(args.state_dir, hooks.part, c);
  }
}

}  // namespace cogmap::services
