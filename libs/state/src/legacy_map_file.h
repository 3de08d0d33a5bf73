#pragma once
// map.pb as written before the state container: "COGMAPPB", uint32 version 1, uint64 payload
// size, uint32 CRC-32, then a protobuf message with one field per region. Read only, so that
// maps of earlier runs still load; the parts get the region names of today's checkpoints
// (expmap, hd, grid0.., dg, localview) plus "info".
#include <string>

#include "cogmap/state/container.h"

namespace cogmap::state {

inline constexpr char kLegacyMapMagic[8] = {'C', 'O', 'G', 'M', 'A', 'P', 'P', 'B'};

// `bytes` starts with kLegacyMapMagic. Throws StateError naming `origin`.
Container DecodeLegacyMapFile(const std::string& bytes, const std::string& origin);

}  // namespace cogmap::state
