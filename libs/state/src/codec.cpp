#include "codec.h"

#include "cogmap/state/container.h"

namespace cogmap::state {
namespace codec {
std::string_view VerifiedPayload(const std::string& bytes, const std::string& origin,
                                 std::uint32_t version, const std::string& kind) {
  if (bytes.size() < kHeaderSize) {
    throw StateError(origin + ": truncated " + kind + " (" + std::to_string(bytes.size()) +
                     " bytes, the header alone is " + std::to_string(kHeaderSize) + ")");
  }
  const auto found = GetLe<std::uint32_t>(bytes, 8);
  if (found != version) {
    throw StateError(origin + ": unknown " + kind + " format version " + std::to_string(found) +
                     " (this build reads version " + std::to_string(version) + ")");
  }
  const auto size = GetLe<std::uint64_t>(bytes, 12);
  const std::string_view payload = std::string_view(bytes).substr(kHeaderSize);
  if (size != payload.size()) {
    throw StateError(origin + (size > payload.size() ? ": truncated " : ": padded ") + kind +
                     ": the header announces " + std::to_string(size) +
                     " payload bytes, the file holds " + std::to_string(payload.size()));
  }
  if (Crc32(payload) != GetLe<std::uint32_t>(bytes, 20)) {
    throw StateError(origin + ": corrupt " + kind + " (CRC-32 mismatch)");
  }
  return payload;
}
}  // namespace codec

}  // namespace cogmap::state
