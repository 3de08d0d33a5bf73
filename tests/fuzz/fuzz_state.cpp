// libFuzzer: a saved-state file as --resume, `cogmap swap` and --load-map read it (map.pb and
// every region checkpoint are a state::Container; map.pb files of the older COGMAPPB format are
// read too). The first byte picks how the rest is used:
//   even: the rest is the whole file, as read from disk;
//   odd:  the rest is a payload, framed here with a correct header and CRC-32 (state container
//         or, when the byte is 3 mod 4, the legacy map file), so that the fuzzer reaches the
//         part table and the legacy protobuf behind the checksum.
// Refusing the bytes (state::StateError naming the origin) is fine; crashing is not.
#include <cogmap/state/container.h>
#include <zlib.h>

#include <cstdint>
#include <exception>
#include <string>

namespace {

void PutLe(std::string* out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

std::string Framed(const std::string& magic, const std::string& payload) {
  std::string out = magic;
  PutLe(&out, 1, 4);  // both formats are at version 1
  PutLe(&out, payload.size(), 8);
  const auto crc = crc32_z(crc32_z(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(payload.data()),
                           payload.size());
  PutLe(&out, crc, 4);
  return out + payload;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] % 2 == 1) bytes = Framed(data[0] % 4 == 3 ? "COGMAPPB" : "COGMAPST", bytes);
  try {
    const cogmap::state::Container c = cogmap::state::Decode(bytes, "fuzz");
    // What a loader does next: named parts and the 8-byte counters.
    for (const auto& [name, part] : c.parts()) {
      if (c.Get(name).size() != part.size()) __builtin_trap();
      if (part.size() == 8) c.GetU64(name);
    }
    // A decoded container encodes to bytes that decode to the same parts.
    if (!(cogmap::state::Decode(cogmap::state::Encode(c), "re-encoded") == c)) __builtin_trap();
  } catch (const std::exception&) {
  }
  return 0;
}
