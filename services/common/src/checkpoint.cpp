#include "cogmap/services/checkpoint.h"

#include <cogmap/expmap/map_file.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace cogmap::services {
namespace {
constexpr char kMagic[8] = {'C', 'O', 'G', 'M', 'A', 'P', 'C', 'K'};
constexpr std::size_t kHeader = 8 + 8 + 8 + 4;

std::uint32_t Crc(const std::string& s) {
  return static_cast<std::uint32_t>(
      crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(s.data()), s.size()));
}
template <typename T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
T Get(const std::string& s, std::size_t at) {
  T v;
  std::memcpy(&v, s.data() + at, sizeof(T));
  return v;
}
}  // namespace

std::string CheckpointPath(const std::string& dir, const std::string& name) {
  return dir + "/" + name + ".ckpt";
}

void WriteCheckpoint(const std::string& path, const Checkpoint& c) {
  std::string bytes(kMagic, 8);
  Put<std::uint64_t>(&bytes, c.last_frame);
  Put<std::uint64_t>(&bytes, c.state.size());
  Put<std::uint32_t>(&bytes, Crc(c.state));
  bytes += c.state;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw CheckpointError(tmp + ": cannot write checkpoint");
  }
  std::filesystem::rename(tmp, path);
}

std::optional<Checkpoint> ReadCheckpoint(const std::string& path) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  if (bytes.size() < kHeader || std::memcmp(bytes.data(), kMagic, 8) != 0) {
    throw CheckpointError(path + ": not a cogmap checkpoint (bad header)");
  }
  Checkpoint c;
  c.last_frame = Get<std::uint64_t>(bytes, 8);
  const auto size = Get<std::uint64_t>(bytes, 16);
  const auto crc = Get<std::uint32_t>(bytes, 24);
  if (bytes.size() - kHeader != size) {
    throw CheckpointError(path + ": truncated checkpoint (" +
                          std::to_string(bytes.size() - kHeader) + " of " + std::to_string(size) +
                          " bytes)");
  }
  c.state = bytes.substr(kHeader);
  if (Crc(c.state) != crc) throw CheckpointError(path + ": checkpoint CRC mismatch (corrupt)");
  return c;
}

std::string MapPart(const std::string& map_path, const std::string& name) {
  const expmap::MapFileContents m = expmap::LoadMapFile(map_path);
  if (name == "hd") return m.hd_state;
  if (name == "dg") return m.dg_state;
  if (name == "localview") return m.localview_state;
  if (name == "expmap") return m.map_state;
  if (name.rfind("grid", 0) == 0 && name.size() == 5) {
    const std::size_t i = static_cast<std::size_t>(name[4] - '0');
    if (i < m.grid_state.size()) return m.grid_state[i];
  }
  throw CheckpointError(map_path + ": holds no state for region '" + name + "'");
}

}  // namespace cogmap::services
