#include "cogmap/services/checkpoint.h"

#include <algorithm>
#include <filesystem>

namespace cogmap::services {

namespace fs = std::filesystem;

std::string CheckpointPath(const std::string& dir, const std::string& part) {
  return dir + "/" + part + ".ckpt";
}

namespace {

void Write(const std::string& path, const std::string& part, const Checkpoint& c) {
  state::Container file(path);
  // A region whose only state is its run position (vo) leaves no part for map.pb.
  if (!c.state.empty() || c.run.empty()) file.Put(part, c.state);
  file.PutU64(kLastFramePart, c.last_frame);
  if (!c.run.empty()) file.Put(kRunPart, c.run);
  state::Save(path, file);
}

Checkpoint Read(const std::string& path, const std::string& part) {
  const state::Container file = state::Load(path);
  const bool run_only = file.Has(kRunPart) && !file.Has(part);
  return Checkpoint{file.GetU64(kLastFramePart), run_only ? "" : file.Get(part),
                    file.Has(kRunPart) ? file.Get(kRunPart) : ""};
}

}  // namespace

void WriteCheckpoint(const std::string& dir, const std::string& part, const Checkpoint& c) {
  Write(CheckpointPath(dir, part), part, c);
}

std::optional<Checkpoint> ReadCheckpoint(const std::string& dir, const std::string& part) {
  const std::string path = CheckpointPath(dir, part);
  if (!fs::exists(path)) return std::nullopt;
  return Read(path, part);
}

std::string RecoveryPath(const std::string& dir, const std::string& part, std::uint64_t frame) {
  return dir + "/recovery/" + part + "." + std::to_string(frame) + ".ckpt";
}

void WriteRecoveryCheckpoint(const std::string& dir, const std::string& part, const Checkpoint& c,
                             std::size_t keep) {
  fs::create_directories(dir + "/recovery");
  Write(RecoveryPath(dir, part, c.last_frame), part, c);
  const auto frames = RecoveryFrames(dir, part);
  for (std::size_t i = 0; i + keep < frames.size(); ++i) {
    fs::remove(RecoveryPath(dir, part, frames[i]));
  }
}

std::vector<std::uint64_t> RecoveryFrames(const std::string& dir, const std::string& part) {
  std::vector<std::uint64_t> frames;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir + "/recovery", ec)) {
    const std::string name = e.path().filename().string();
    const std::string prefix = part + ".";
    if (name.rfind(prefix, 0) != 0 || e.path().extension() != ".ckpt") continue;
    const std::string number = name.substr(prefix.size(), name.size() - prefix.size() - 5);
    if (number.empty() || number.find_first_not_of("0123456789") != std::string::npos) continue;
    frames.push_back(std::stoull(number));
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

Checkpoint ReadRecoveryCheckpoint(const std::string& dir, const std::string& part,
                                  std::uint64_t frame) {
  const std::string path = RecoveryPath(dir, part, frame);
  if (!fs::exists(path)) throw CheckpointError(path + ": no recovery checkpoint");
  return Read(path, part);
}

}  // namespace cogmap::services
