#pragma once
// Region checkpoints (--resume, `cogmap swap`, map.pb assembly): a state container
// (cogmap/state/container.h) holding the region's part, named like the region (hd, grid0, dg,
// ...), and the frame the state was taken after. Written atomically.
#include <cogmap/state/container.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cogmap::services {

struct Checkpoint {
  std::uint64_t last_frame = 0;  ///< last frame stepped before the state was taken
  std::string state;
  std::string run;  ///< the region's position in the run's outputs (not model state; optional)
};

using CheckpointError = state::StateError;

// Part of a checkpoint that is not region state; cogmap-mapfile leaves it out of map.pb.
inline constexpr char kLastFramePart[] = "last_frame";
// Part of a checkpoint that is not region state either (Checkpoint::run); not in map.pb.
inline constexpr char kRunPart[] = "run_position";

std::string CheckpointPath(const std::string& dir, const std::string& part);
void WriteCheckpoint(const std::string& dir, const std::string& part, const Checkpoint& c);
// nullopt if there is no checkpoint of `part` in `dir`; throws CheckpointError on a corrupt,
// truncated or foreign file.
std::optional<Checkpoint> ReadCheckpoint(const std::string& dir, const std::string& part);

// Recovery checkpoints, taken every N frames while running (crash recovery, see
// docs/architecture.md): DIR/recovery/PART.FRAME.ckpt, the same format. Writing one keeps the
// newest `keep` of the part (regions of a lockstep run are at most a window apart, so two
// always leave a frame that every region still has).
std::string RecoveryPath(const std::string& dir, const std::string& part, std::uint64_t frame);
void WriteRecoveryCheckpoint(const std::string& dir, const std::string& part, const Checkpoint& c,
                             std::size_t keep = 2);
// Frames of the recovery checkpoints of `part` in `dir`, ascending.
std::vector<std::uint64_t> RecoveryFrames(const std::string& dir, const std::string& part);
// The recovery checkpoint of `part` after `frame`; throws CheckpointError if missing or bad.
Checkpoint ReadRecoveryCheckpoint(const std::string& dir, const std::string& part,
                                  std::uint64_t frame);

}  // namespace cogmap::services
