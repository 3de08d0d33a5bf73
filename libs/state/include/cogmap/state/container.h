#pragma once
// The one file format for saved state: region checkpoints (--resume, `cogmap swap`) and map.pb
// (--load-map) are both a Container of named parts, each part the bytes of one region's
// SerializeState(). The container never looks inside a part: every region owns its own bytes.
//
// Layout, all little endian: 8-byte magic "COGMAPST", uint32 format version, uint64 payload
// size, uint32 CRC-32 (zlib) of the payload, then the payload: uint32 part count, then per part
// (in ascending name order) uint32 name length, the name, uint64 size, the bytes.
// map.pb files of the format before the container ("COGMAPPB" version 1) are still read
// (legacy_map_file.h); nothing writes them.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>

namespace cogmap::state {

// Every failure names the file (or what the bytes are) and what is wrong with it.
class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::uint32_t kFormatVersion = 1;

class Container {
 public:
  // `origin` names the container in error messages (normally its file path).
  explicit Container(std::string origin = "state") : origin_(std::move(origin)) {}

  // Adds or replaces part `name` (not empty).
  void Put(const std::string& name, std::string bytes);
  void PutU64(const std::string& name, std::uint64_t value);  ///< 8 bytes, little endian
  bool Has(const std::string& name) const { return parts_.count(name) != 0; }
  // Throw StateError naming the origin and the parts it holds if `name` is missing.
  const std::string& Get(const std::string& name) const;
  std::uint64_t GetU64(const std::string& name) const;

  const std::map<std::string, std::string>& parts() const { return parts_; }
  const std::string& origin() const { return origin_; }
  bool operator==(const Container& o) const { return parts_ == o.parts_; }

 private:
  std::string origin_;
  std::map<std::string, std::string> parts_;
};

std::string Encode(const Container& c);
// Reads the current format and the legacy map.pb format; `origin` names the bytes in errors.
Container Decode(const std::string& bytes, const std::string& origin);
// Writes atomically (temporary file, then rename).
void Save(const std::string& path, const Container& c);
// Throws StateError on a missing, truncated, corrupt or unknown file.
Container Load(const std::string& path);

}  // namespace cogmap::state
