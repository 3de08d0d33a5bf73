#include "legacy_map_file.h"

#include <string_view>

#include "codec.h"
#include "proto/legacy_map_file.pb.h"

namespace cogmap::state {
namespace {
constexpr std::uint32_t kLegacyVersion = 1;
}  // namespace

Container DecodeLegacyMapFile(const std::string& bytes, const std::string& origin) {
  const std::string_view payload =
      codec::VerifiedPayload(bytes, origin, kLegacyVersion, "map file (COGMAPPB)");
  pb::LegacyMapFile file;
  if (!file.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
    throw StateError(origin + ": corrupt map file (protobuf)");
  }
  Container c(origin);
  c.Put("expmap", file.map());
  c.Put("hd", file.hd_state());
  for (int i = 0; i < file.grid_state_size(); ++i) {
    c.Put("grid" + std::to_string(i), file.grid_state(i));
  }
  c.Put("dg", file.dg_state());
  c.Put("localview", file.localview_state());
  c.Put("info", file.info());
  return c;
}

}  // namespace cogmap::state
