#pragma once
// Region checkpoints (module swap, map.pb assembly): "COGMAPCK", uint64 last frame, uint64 size,
// uint32 CRC-32, then the region's SerializeState() bytes. Written atomically.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace cogmap::services {

struct Checkpoint {
  std::uint64_t last_frame = 0;  ///< last frame stepped before the state was taken
  std::string state;
};

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string CheckpointPath(const std::string& dir, const std::string& name);
void WriteCheckpoint(const std::string& path, const Checkpoint& c);
// nullopt if the file does not exist; throws CheckpointError on a corrupt or truncated file.
std::optional<Checkpoint> ReadCheckpoint(const std::string& path);

// The part of a map.pb that belongs to region `name` (hd, grid0..2, dg, localview, expmap).
// Throws on a corrupt map or an unknown name.
std::string MapPart(const std::string& map_path, const std::string& name);

}  // namespace cogmap::services
