#pragma once
// Region checkpoints (--resume, `cogmap swap`, map.pb assembly): a state container
// (cogmap/state/container.h) holding the region's part, named like the region (hd, grid0, dg,
// ...), and the frame the state was taken after. Written atomically.
#include <cogmap/state/container.h>

#include <cstdint>
#include <optional>
#include <string>

namespace cogmap::services {

struct Checkpoint {
  std::uint64_t last_frame = 0;  ///< last frame stepped before the state was taken
  std::string state;
};

using CheckpointError = state::StateError;

// Part of a checkpoint that is not region state; cogmap-mapfile leaves it out of map.pb.
inline constexpr char kLastFramePart[] = "last_frame";

std::string CheckpointPath(const std::string& dir, const std::string& part);
void WriteCheckpoint(const std::string& dir, const std::string& part, const Checkpoint& c);
// nullopt if there is no checkpoint of `part` in `dir`; throws CheckpointError on a corrupt,
// truncated or foreign file.
std::optional<Checkpoint> ReadCheckpoint(const std::string& dir, const std::string& part);

}  // namespace cogmap::services
