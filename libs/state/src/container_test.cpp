#include "cogmap/state/container.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>

namespace cogmap::state {
namespace {

namespace fs = std::filesystem;

Container Sample() {
  Container c;
  c.Put("hd", std::string("hd\0state", 8));
  c.Put("grid0", "g0");
  c.Put("empty", "");
  c.PutU64("last_frame", 0x0102030405060708ull);
  return c;
}

void Write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The message of the StateError that `f` throws ("" and a test failure if it throws none).
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const StateError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no StateError";
  return "";
}

void SetLe32(std::string* bytes, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*bytes)[at + i] = static_cast<char>((v >> (8 * i)) & 0xffu);
}

// Re-seals the payload's CRC after a test edited the payload on purpose.
void Reseal(std::string* bytes) {
  const auto* p = reinterpret_cast<const Bytef*>(bytes->data() + 24);
  SetLe32(bytes, 20, static_cast<std::uint32_t>(crc32_z(0, p, bytes->size() - 24)));
}

class ContainerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (fs::temp_directory_path() / ("cogmap_state_" + std::to_string(::getpid()) + ".bin"))
                .string();
  }
  void TearDown() override { fs::remove(path_); }
  std::string path_;
};

TEST_F(ContainerTest, RoundTripKeepsEveryPartExactly) {
  const Container c = Sample();
  Save(path_, c);
  const Container back = Load(path_);
  EXPECT_TRUE(back == c);
  EXPECT_EQ(back.Get("hd"), std::string("hd\0state", 8));
  EXPECT_EQ(back.Get("empty"), "");
  EXPECT_EQ(back.GetU64("last_frame"), 0x0102030405060708ull);
  EXPECT_EQ(back.origin(), path_);
  EXPECT_FALSE(fs::exists(path_ + ".tmp"));
}

TEST_F(ContainerTest, LayoutIsLittleEndianAndIndependentOfInsertionOrder) {
  Container a, b;
  a.Put("x", "1");
  a.Put("a", "22");
  b.Put("a", "22");
  b.Put("x", "1");
  const std::string bytes = Encode(a);
  EXPECT_EQ(bytes, Encode(b));
  EXPECT_EQ(bytes.substr(0, 8), "COGMAPST");
  EXPECT_EQ(bytes.substr(8, 4), std::string("\x01\0\0\0", 4));  // version 1
  // count 2, then "a" (name length 1, size 2) first.
  EXPECT_EQ(bytes.substr(24, 4 + 4 + 1 + 8 + 2),
            std::string("\x02\0\0\0\x01\0\0\0a\x02\0\0\0\0\0\0\0"
                        "22",
                        19));
}

TEST_F(ContainerTest, BigPartsRoundTrip) {
  Container c;
  std::string big(48u << 20, '\0');
  for (std::size_t i = 0; i < big.size(); i += 4093) big[i] = static_cast<char>(i * 31);
  c.Put("big", big);
  c.Put("big2", std::string(20u << 20, 'z'));
  c.Put("small", "s");
  Save(path_, c);
  const Container back = Load(path_);
  EXPECT_EQ(back.Get("big"), big);
  EXPECT_EQ(back.Get("big2").size(), 20u << 20);
  EXPECT_EQ(back.Get("small"), "s");
}

TEST_F(ContainerTest, EveryTruncationIsRejectedNamingTheFile) {
  const std::string bytes = Encode(Sample());
  for (std::size_t keep = 0; keep < bytes.size(); ++keep) {
    Write(path_, bytes.substr(0, keep));
    const std::string e = ErrorOf([&] { Load(path_); });
    EXPECT_NE(e.find(path_), std::string::npos) << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << keep << " bytes: " << e;
  }
  Write(path_, bytes + "x");
  EXPECT_NE(ErrorOf([&] { Load(path_); }).find("padded"), std::string::npos);
  const std::string missing = ErrorOf([&] { Load(path_ + ".missing"); });
  EXPECT_NE(missing.find(path_ + ".missing: cannot open"), std::string::npos) << missing;
}

TEST_F(ContainerTest, FlippedPayloadBytesFailTheCrc) {
  const std::string bytes = Encode(Sample());
  for (std::size_t pos = 24; pos < bytes.size(); ++pos) {
    std::string bad = bytes;
    bad[pos] = static_cast<char>(bad[pos] ^ 0x5a);
    const std::string e = ErrorOf([&] { Decode(bad, "x.ckpt"); });
    EXPECT_EQ(e, "x.ckpt: corrupt state file (CRC-32 mismatch)") << "byte " << pos;
  }
  std::string bad_crc = bytes;
  bad_crc[20] = static_cast<char>(bad_crc[20] ^ 1);
  EXPECT_NE(ErrorOf([&] { Decode(bad_crc, "x"); }).find("CRC-32 mismatch"), std::string::npos);
}

TEST_F(ContainerTest, UnknownVersionAndForeignFilesAreNamed) {
  std::string v2 = Encode(Sample());
  SetLe32(&v2, 8, 2);
  EXPECT_EQ(ErrorOf([&] { Decode(v2, "m.pb"); }),
            "m.pb: unknown state file format version 2 (this build reads version 1)");
  EXPECT_NE(ErrorOf([&] { Decode("PNG and some more bytes here", "m.pb"); }).find("bad magic"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              Decode(std::string("COGMAPCK") + std::string(40, '\0'), "d.ckpt");
            }).find("COGMAPCK"),
            std::string::npos);
}

TEST_F(ContainerTest, APartTableThatDisagreesWithItsSizeIsCorrupt) {
  std::string bytes = Encode(Sample());
  SetLe32(&bytes, 24, 5);  // claims five parts, holds four
  Reseal(&bytes);
  EXPECT_NE(ErrorOf([&] { Decode(bytes, "x"); }).find("runs past the end"), std::string::npos);
  bytes = Encode(Sample());
  SetLe32(&bytes, 24, 3);  // claims three parts, holds four
  Reseal(&bytes);
  EXPECT_NE(ErrorOf([&] { Decode(bytes, "x"); }).find("bytes after the last part"),
            std::string::npos);
}

TEST_F(ContainerTest, AMissingPartIsNamedWithWhatTheFileHolds) {
  Container c("run/map.pb");
  c.Put("hd", "h");
  c.Put("dg", "d");
  EXPECT_EQ(ErrorOf([&] { c.Get("grid3"); }), "run/map.pb: holds no part 'grid3' (parts: dg, hd)");
  EXPECT_NE(ErrorOf([&] { c.GetU64("hd"); }).find("expected an 8-byte number"), std::string::npos);
  EXPECT_THROW(c.Put("", "x"), StateError);
}

// A map.pb written by cogmap-mapfile before the container (COGMAPPB version 1, one protobuf
// field per region) still loads, as parts named like today's checkpoints.
TEST(LegacyMapFile, MapFromBeforeTheContainerLoads) {
  const char* src = std::getenv("COGMAP_SOURCE_DIR");
  const std::string path = std::string(src ? src : ".") + "/libs/state/testdata/map_pb_v1.pb";
  const Container c = Load(path);
  EXPECT_EQ(c.Get("expmap"), std::string("\x08\x02", 2));
  EXPECT_EQ(c.Get("hd"), std::string("hd\0state", 8));
  EXPECT_EQ(c.Get("grid0"), "g0");
  EXPECT_EQ(c.Get("grid2"), "g2");
  EXPECT_FALSE(c.Has("grid3"));
  EXPECT_EQ(c.Get("dg"), "dg");
  EXPECT_EQ(c.Get("localview"), "views");
  EXPECT_EQ(c.Get("info"), "written by cogmap-mapfile before the state container");

  const std::string bytes = ReadAll(path);
  std::string bad = bytes;
  bad[bytes.size() - 3] = static_cast<char>(bad[bytes.size() - 3] ^ 0x20);
  EXPECT_NE(ErrorOf([&] { Decode(bad, "old.pb"); }).find("old.pb: corrupt map file"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { Decode(bytes.substr(0, bytes.size() - 1), "old.pb"); }).find("truncated"),
            std::string::npos);
  std::string v9 = bytes;
  SetLe32(&v9, 8, 9);
  EXPECT_NE(
      ErrorOf([&] { Decode(v9, "old.pb"); }).find("unknown map file (COGMAPPB) format version 9"),
      std::string::npos);
}

}  // namespace
}  // namespace cogmap::state
