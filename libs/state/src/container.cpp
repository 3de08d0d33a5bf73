#include "cogmap/state/container.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

#include "codec.h"
#include "legacy_map_file.h"

namespace cogmap::state {
namespace {

constexpr char kMagic[8] = {'C', 'O', 'G', 'M', 'A', 'P', 'S', 'T'};
// Checkpoints before the container: host-endian, unversioned, one unnamed state.
constexpr char kOldCheckpointMagic[8] = {'C', 'O', 'G', 'M', 'A', 'P', 'C', 'K'};

bool StartsWith(const std::string& bytes, const char (&magic)[8]) {
  return bytes.size() >= sizeof(magic) && std::memcmp(bytes.data(), magic, sizeof(magic)) == 0;
}

// Reads the part table of a payload whose CRC matched.
class PayloadReader {
 public:
  PayloadReader(std::string_view payload, const std::string& origin)
      : payload_(payload), origin_(origin) {}

  template <typename T>
  T Number(const char* what) {
    Need(sizeof(T), what);
    const T v = codec::GetLe<T>(payload_, at_);
    at_ += sizeof(T);
    return v;
  }
  std::string Bytes(std::uint64_t size, const char* what) {
    Need(size, what);
    std::string out(payload_.substr(at_, size));
    at_ += size;
    return out;
  }
  bool AtEnd() const { return at_ == payload_.size(); }

 private:
  void Need(std::uint64_t n, const char* what) const {
    if (n > payload_.size() - at_) {
      throw StateError(origin_ + ": corrupt state file: " + what + " runs past the end");
    }
  }
  std::string_view payload_;
  const std::string& origin_;
  std::size_t at_ = 0;
};

}  // namespace

void Container::Put(const std::string& name, std::string bytes) {
  if (name.empty()) throw StateError(origin_ + ": a part needs a name");
  parts_[name] = std::move(bytes);
}

void Container::PutU64(const std::string& name, std::uint64_t value) {
  std::string bytes;
  codec::PutLe<std::uint64_t>(&bytes, value);
  Put(name, std::move(bytes));
}

const std::string& Container::Get(const std::string& name) const {
  const auto it = parts_.find(name);
  if (it != parts_.end()) return it->second;
  std::string held;
  for (const auto& [n, bytes] : parts_) held += (held.empty() ? "" : ", ") + n;
  throw StateError(origin_ + ": holds no part '" + name +
                   "' (parts: " + (held.empty() ? "none" : held) + ")");
}

std::uint64_t Container::GetU64(const std::string& name) const {
  const std::string& bytes = Get(name);
  if (bytes.size() != 8) {
    throw StateError(origin_ + ": part '" + name + "' has " + std::to_string(bytes.size()) +
                     " bytes, expected an 8-byte number");
  }
  return codec::GetLe<std::uint64_t>(bytes, 0);
}

std::string Encode(const Container& c) {
  // The payload is written in place after the header, whose size and CRC are filled in last:
  // a dentate gyrus part is 30 MB, and a separate payload string would copy it once more.
  std::size_t payload_size = 4;
  for (const auto& [name, bytes] : c.parts()) payload_size += 4 + name.size() + 8 + bytes.size();
  std::string out(kMagic, sizeof(kMagic));
  out.reserve(codec::kHeaderSize + payload_size);
  codec::PutLe<std::uint32_t>(&out, kFormatVersion);
  codec::PutLe<std::uint64_t>(&out, payload_size);
  codec::PutLe<std::uint32_t>(&out, 0);  // CRC-32, below
  codec::PutLe<std::uint32_t>(&out, static_cast<std::uint32_t>(c.parts().size()));
  for (const auto& [name, bytes] : c.parts()) {
    codec::PutLe<std::uint32_t>(&out, static_cast<std::uint32_t>(name.size()));
    out += name;
    codec::PutLe<std::uint64_t>(&out, bytes.size());
    out += bytes;
  }
  const std::string_view payload(out.data() + codec::kHeaderSize, payload_size);
  std::string crc;
  codec::PutLe<std::uint32_t>(&crc, codec::Crc32(payload));
  out.replace(codec::kHeaderSize - 4, 4, crc);
  return out;
}

Container Decode(const std::string& bytes, const std::string& origin) {
  if (StartsWith(bytes, kLegacyMapMagic)) return DecodeLegacyMapFile(bytes, origin);
  if (StartsWith(bytes, kOldCheckpointMagic)) {
    throw StateError(origin +
                     ": a checkpoint of the format before the state container (COGMAPCK); "
                     "it is not read, start the run again");
  }
  if (bytes.size() < sizeof(kMagic)) {
    throw StateError(origin + ": truncated or empty state file (" + std::to_string(bytes.size()) +
                     " bytes)");
  }
  if (!StartsWith(bytes, kMagic)) {
    throw StateError(origin + ": not a cogmap state file (bad magic; " +
                     std::to_string(bytes.size()) + " bytes)");
  }
  PayloadReader in(codec::VerifiedPayload(bytes, origin, kFormatVersion, "state file"), origin);
  Container c(origin);
  const auto count = in.Number<std::uint32_t>("the part count");
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string name = in.Bytes(in.Number<std::uint32_t>("a part name"), "a part name");
    if (name.empty() || c.Has(name)) {
      throw StateError(origin + ": corrupt state file: empty or repeated part name '" + name + "'");
    }
    c.Put(name, in.Bytes(in.Number<std::uint64_t>("a part size"), "a part"));
  }
  if (!in.AtEnd()) throw StateError(origin + ": corrupt state file: bytes after the last part");
  return c;
}

void Save(const std::string& path, const Container& c) {
  const std::string bytes = Encode(c);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw StateError(tmp + ": cannot write state file");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw StateError(path + ": cannot move state file into place: " + ec.message());
}

Container Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StateError(path + ": cannot open state file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return Decode(ss.str(), path);
}

}  // namespace cogmap::state
