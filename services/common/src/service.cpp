#include "cogmap/services/service.h"

#include <filesystem>

namespace cogmap::services {

std::optional<std::uint64_t> RestoreState(const ServiceArgs& args, const StateHooks& hooks) {
  if (!hooks.restore && !args.resume) return std::nullopt;
  if (args.resume) {
    if (args.state_dir.empty()) throw CheckpointError("--resume needs --state-dir");
    const std::string path = CheckpointPath(args.state_dir, hooks.part);
    auto c = ReadCheckpoint(args.state_dir, hooks.part);
    if (!c) throw CheckpointError(path + ": no checkpoint to resume from");
    if (args.position_only || !hooks.restore) {
      spdlog::info("{}: fresh state, continuing after frame {} of {}", hooks.part, c->last_frame,
                   path);
    } else {
      hooks.restore(c->state, false);
      spdlog::info("resumed {} from {} after frame {}", hooks.part, path, c->last_frame);
    }
    return c->last_frame;
  }
  if (!args.load_map.empty()) {
    hooks.restore(state::Load(args.load_map).Get(hooks.part), true);
    spdlog::info("loaded {} state from {}", hooks.part, args.load_map);
  }
  return std::nullopt;
}

void SaveState(const ServiceArgs& args, const StateHooks& hooks,
               std::optional<std::uint64_t> last) {
  if (args.state_dir.empty() || !hooks.save) return;
  std::filesystem::create_directories(args.state_dir);
  Checkpoint c;
  c.last_frame = last.value_or(0);
  c.state = hooks.save();
  WriteCheckpoint(args.state_dir, hooks.part, c);
}

}  // namespace cogmap::services
