#include "cogmap/services/checkpoint.h"

#include <filesystem>

namespace cogmap::services {

std::string CheckpointPath(const std::string& dir, const std::string& part) {
  return dir + "/" + part + ".ckpt";
}

void WriteCheckpoint(const std::string& dir, const std::string& part, const Checkpoint& c) {
  const std::string path = CheckpointPath(dir, part);
  state::Container file(path);
  file.Put(part, c.state);
  file.PutU64(kLastFramePart, c.last_frame);
  state::Save(path, file);
}

std::optional<Checkpoint> ReadCheckpoint(const std::string& dir, const std::string& part) {
  const std::string path = CheckpointPath(dir, part);
  if (!std::filesystem::exists(path)) return std::nullopt;
  const state::Container file = state::Load(path);
  return Checkpoint{file.GetU64(kLastFramePart), file.Get(part)};
}

}  // namespace cogmap::services
