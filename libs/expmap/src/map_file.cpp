#include "cogmap/expmap/map_file.h"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cogmap/expmap/experience_map.h"
#include "proto/expmap.pb.h"

namespace cogmap::expmap {
namespace {

constexpr char kMagic[8] = {'C', 'O', 'G', 'M', 'A', 'P', 'P', 'B'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderSize = 8 + 4 + 8 + 4;

std::array<std::uint32_t, 256> CrcTable() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

template <typename T>
void PutLe(std::string* out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out->push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

template <typename T>
T GetLe(const std::string& s, std::size_t pos) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    v |= static_cast<T>(static_cast<unsigned char>(s[pos + i])) << (8 * i);
  }
  return v;
}

}  // namespace

std::uint32_t Crc32(const std::string& bytes) {
  static const auto table = CrcTable();
  std::uint32_t c = 0xffffffffu;
  for (const char ch : bytes) c = table[(c ^ static_cast<unsigned char>(ch)) & 0xffu] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

std::string EncodeMapFile(const MapFileContents& contents) {
  pb::MapFile file;
  if (!file.mutable_map()->ParseFromString(contents.map_state)) {
    throw MapFileError("map.pb: the experience map state to save is not valid");
  }
  file.set_hd_state(contents.hd_state);
  for (const auto& g : contents.grid_state) file.add_grid_state(g);
  file.set_dg_state(contents.dg_state);
  file.set_localview_state(contents.localview_state);
  file.set_info(contents.info);
  std::string payload;
  file.SerializeToString(&payload);
  std::string out(kMagic, sizeof(kMagic));
  PutLe<std::uint32_t>(&out, kVersion);
  PutLe<std::uint64_t>(&out, payload.size());
  PutLe<std::uint32_t>(&out, Crc32(payload));
  return out + payload;
}

MapFileContents DecodeMapFile(const std::string& bytes, const std::string& name) {
  if (bytes.size() < kHeaderSize || bytes.compare(0, sizeof(kMagic), kMagic, sizeof(kMagic)) != 0) {
    throw MapFileError(name + ": not a cogmap map file (bad magic header or too short: " +
                       std::to_string(bytes.size()) + " bytes)");
  }
  const auto version = GetLe<std::uint32_t>(bytes, 8);
  if (version != kVersion) {
    throw MapFileError(name + ": map file version " + std::to_string(version) +
                       " is not supported (expected " + std::to_string(kVersion) + ")");
  }
  const auto size = GetLe<std::uint64_t>(bytes, 12);
  const auto crc = GetLe<std::uint32_t>(bytes, 20);
  if (size != bytes.size() - kHeaderSize) {
    throw MapFileError(name + ": truncated or padded map file: header announces " +
                       std::to_string(size) + " payload bytes, file holds " +
                       std::to_string(bytes.size() - kHeaderSize));
  }
  const std::string payload = bytes.substr(kHeaderSize);
  if (Crc32(payload) != crc) throw MapFileError(name + ": corrupt map file (CRC-32 mismatch)");
  pb::MapFile file;
  if (!file.ParseFromString(payload)) throw MapFileError(name + ": corrupt map file (protobuf)");
  MapFileContents c;
  file.map().SerializeToString(&c.map_state);
  // The map must also be internally consistent before anyone gets it.
  try {
    ExperienceMap check;
    check.DeserializeState(c.map_state);
  } catch (const std::exception& e) {
    throw MapFileError(name + ": " + e.what());
  }
  c.hd_state = file.hd_state();
  c.grid_state.assign(file.grid_state().begin(), file.grid_state().end());
  c.dg_state = file.dg_state();
  c.localview_state = file.localview_state();
  c.info = file.info();
  return c;
}

void SaveMapFile(const std::string& path, const MapFileContents& contents) {
  const std::string bytes = EncodeMapFile(contents);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw MapFileError(path + ": cannot write map file");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw MapFileError(path + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw MapFileError(path + ": cannot move map file into place: " + ec.message());
}

MapFileContents LoadMapFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MapFileError(path + ": cannot open map file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return DecodeMapFile(ss.str(), path);
}

}  // namespace cogmap::expmap
