// The experience map's part of map.pb: the container (libs/state) carries it opaquely, so the
// map itself must refuse a part that is intact but inconsistent.
#include <cogmap/state/container.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "cogmap/expmap/experience_map.h"
#include "cogmap/expmap/synthetic_route.h"
#include "proto/expmap.pb.h"

namespace cogmap::expmap {
namespace {

namespace fs = std::filesystem;

std::string SampleMapState() {
  SyntheticRouteOptions ro;
  ro.waypoints = {{80, 0}, {80, 40}, {0, 40}, {0, 0}, {80, 0}};
  const auto route = MakeSyntheticRoute(ro);
  ExperienceMap map;
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  return map.SerializeState();
}

TEST(MapPart, RoundTripThroughTheContainerIsIdentical) {
  const std::string path =
      (fs::temp_directory_path() / ("cogmap_map_" + std::to_string(::getpid()) + ".pb")).string();
  const std::string state = SampleMapState();
  state::Container c;
  c.Put("expmap", state);
  c.Put("hd", "other region");
  state::Save(path, c);
  const state::Container back = state::Load(path);
  fs::remove(path);
  ExperienceMap a, b;
  a.DeserializeState(state);
  b.DeserializeState(back.Get("expmap"));
  EXPECT_EQ(a.SerializeState(), b.SerializeState());
  EXPECT_EQ(b.SerializeState(), state);
  EXPECT_FALSE(b.vertices().empty());
}

TEST(MapPart, InconsistentMapInAnIntactContainerIsRejected) {
  pb::ExperienceMap m;
  ASSERT_TRUE(m.ParseFromString(SampleMapState()));
  m.mutable_links(0)->set_to(999999);  // a link to a vertex that does not exist
  state::Container c;
  c.Put("expmap", m.SerializeAsString());
  const state::Container back = state::Decode(state::Encode(c), "map.pb");
  ExperienceMap map;
  try {
    map.DeserializeState(back.Get("expmap"));
    FAIL() << "accepted a map with a dangling link";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing vertex"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(map.vertices().empty());
}

}  // namespace
}  // namespace cogmap::expmap
