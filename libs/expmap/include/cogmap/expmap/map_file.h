#pragma once
// map.pb: the experience map plus the opaque saved states of the other regions, in a
// verified container: 8-byte magic "COGMAPPB", uint32 version, uint64 payload size,
// uint32 CRC-32 of the payload (all little endian), then the protobuf MapFile message.
// Loading checks all of it (and the map's own consistency) before returning anything.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace cogmap::expmap {

class MapFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MapFileContents {
  std::string map_state;                ///< ExperienceMap::SerializeState()
  std::string hd_state;                 ///< HD network SerializeState()
  std::vector<std::string> grid_state;  ///< one per grid module
  std::string dg_state;
  std::string localview_state;
  std::string info;  ///< free text: producer, dataset, options, oracle odometry or not
  bool operator==(const MapFileContents& o) const {
    return map_state == o.map_state && hd_state == o.hd_state && grid_state == o.grid_state &&
           dg_state == o.dg_state && localview_state == o.localview_state && info == o.info;
  }
};

std::uint32_t Crc32(const std::string& bytes);
std::string EncodeMapFile(const MapFileContents& contents);
// `name` is used in error messages (the file path).
MapFileContents DecodeMapFile(const std::string& bytes, const std::string& name);
// Writes atomically (temporary file + rename). Throws MapFileError.
void SaveMapFile(const std::string& path, const MapFileContents& contents);
// Throws MapFileError naming the file on a missing, truncated or corrupt file.
MapFileContents LoadMapFile(const std::string& path);

}  // namespace cogmap::expmap
