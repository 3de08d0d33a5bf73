#include "cogmap/expmap/map_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cogmap/expmap/experience_map.h"
#include "cogmap/expmap/synthetic_route.h"
#include "proto/expmap.pb.h"

namespace cogmap::expmap {
namespace {

namespace fs = std::filesystem;

MapFileContents Sample() {
  SyntheticRouteOptions ro;
  ro.waypoints = {{80, 0}, {80, 40}, {0, 40}, {0, 0}, {80, 0}};
  const auto route = MakeSyntheticRoute(ro);
  ExperienceMap map;
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  MapFileContents c;
  c.map_state = map.SerializeState();
  c.hd_state = std::string("hd\0state", 8);
  c.grid_state = {"g0", "g1", "g2"};
  c.dg_state = "dg";
  c.localview_state = "views";
  c.info = "test";
  return c;
}

class MapFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ =
        (fs::temp_directory_path() / ("cogmap_map_" + std::to_string(::getpid()) + ".pb")).string();
  }
  void TearDown() override { fs::remove(path_); }
  std::string path_;
};

TEST_F(MapFileTest, RoundTripIsIdentical) {
  const MapFileContents c = Sample();
  SaveMapFile(path_, c);
  const MapFileContents back = LoadMapFile(path_);
  EXPECT_TRUE(back == c);
  ExperienceMap a, b;
  a.DeserializeState(c.map_state);
  b.DeserializeState(back.map_state);
  EXPECT_EQ(a.SerializeState(), b.SerializeState());
  EXPECT_FALSE(a.vertices().empty());
}

TEST_F(MapFileTest, TruncatedFilesAreRejectedWithTheFileName) {
  const std::string bytes = EncodeMapFile(Sample());
  for (std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{23}, std::size_t{24},
                           bytes.size() / 2, bytes.size() - 1}) {
    std::ofstream(path_, std::ios::binary | std::ios::trunc)
        .write(bytes.data(), static_cast<std::streamsize>(keep));
    try {
      LoadMapFile(path_);
      FAIL() << "accepted a file truncated to " << keep << " bytes";
    } catch (const MapFileError& e) {
      EXPECT_NE(std::string(e.what()).find(path_), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(LoadMapFile(path_ + ".missing"), MapFileError);
}

TEST_F(MapFileTest, FlippedBytesAreRejected) {
  const std::string bytes = EncodeMapFile(Sample());
  for (std::size_t pos : {std::size_t{2}, std::size_t{30}, bytes.size() / 2, bytes.size() - 1}) {
    std::string bad = bytes;
    bad[pos] = static_cast<char>(bad[pos] ^ 0x5a);
    EXPECT_THROW(DecodeMapFile(bad, "map.pb"), MapFileError) << "byte " << pos;
  }
}

TEST_F(MapFileTest, InconsistentMapWithValidChecksumIsRejected) {
  MapFileContents c = Sample();
  pb::ExperienceMap m;
  ASSERT_TRUE(m.ParseFromString(c.map_state));
  m.mutable_links(0)->set_to(999999);  // a link to a vertex that does not exist
  c.map_state = m.SerializeAsString();
  try {
    DecodeMapFile(EncodeMapFile(c), "map.pb");
    FAIL() << "accepted a map with a dangling link";
  } catch (const MapFileError& e) {
    EXPECT_NE(std::string(e.what()).find("missing vertex"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cogmap::expmap
