#pragma once
// Little-endian fields, the CRC-32 and the frame shared by the container and the legacy map.pb
// reader. Both frames are: 8-byte magic, uint32 version, uint64 payload size, uint32 CRC-32.
#include <libdeflate.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace cogmap::state::codec {

// The standard CRC-32 (zlib's values); libdeflate's runs with PCLMUL, several times zlib's speed
// on a 30 MB dentate gyrus checkpoint.
inline std::uint32_t Crc32(std::string_view bytes) {
  return libdeflate_crc32(0, bytes.data(), bytes.size());
}

template <typename T>
void PutLe(std::string* out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    out->push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
  }
}

// The caller checks that `at + sizeof(T)` is inside `s`.
template <typename T>
T GetLe(std::string_view s, std::size_t at) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    v |= static_cast<T>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  }
  return v;
}

inline constexpr std::size_t kHeaderSize = 8 + 4 + 8 + 4;

// The payload of a frame whose magic matched, after checking its length, version, size and CRC.
// `kind` ("state file", "map file") goes into the errors.
std::string_view VerifiedPayload(const std::string& bytes, const std::string& origin,
                                 std::uint32_t version, const std::string& kind);

}  // namespace cogmap::state::codec
