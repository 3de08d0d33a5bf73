// The shipped configuration spells out every option of every region: config/<region>.yaml sets
// each key its options parser reads (none is left to an in-code default that could drift from
// what the file documents) to its in-code default (a tool or library user without the file does
// what `cogmap run` does), and config/default.yaml's section is that file
// (scripts/make_default_config.sh). One test per region.
#include <cogmap/bvc/boundary.h>
#include <cogmap/config/reader.h>
#include <cogmap/dg/options.h>
#include <cogmap/expmap/experience_map.h>
#include <cogmap/grid/grid_module.h>
#include <cogmap/hd/hd_network.h>
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/oracle/oracle_odometry.h>
#include <cogmap/services/run_options.h>
#include <cogmap/synth/options.h>
#include <cogmap/vo/vo.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <string>
#include <vector>

namespace cogmap {
namespace {

std::string ConfigDir() {
  const char* src = std::getenv("COGMAP_SOURCE_DIR");
  return std::string(src ? src : ".") + "/config/";
}

// An empty file and an empty map are the same section.
std::string Canonical(const YAML::Node& n) {
  return n.IsNull() ? YAML::Dump(YAML::Node(YAML::NodeType::Map)) : YAML::Dump(n);
}

template <typename Options>
void ExpectEveryOptionSet(const std::string& region, bool in_default = true) {
  const std::string path = ConfigDir() + region + ".yaml";
  config::Reader r = config::Reader::FromFile(path);
  Options o;
  ReadOptions(r, &o);
  r.Check();  // unknown keys, wrong types, out-of-range values
  EXPECT_EQ(r.Unset(), std::vector<std::string>{})
      << path << " leaves these options to the in-code defaults";
  // A tool run without a config (or a library user) gets the in-code defaults: they must be
  // what the file ships.
  EXPECT_EQ(r.Differing(), std::vector<std::string>{})
      << path << " sets these options to other values than their in-code defaults";
  if (!in_default) return;
  const YAML::Node whole = YAML::LoadFile(ConfigDir() + "default.yaml");
  ASSERT_TRUE(whole[region]) << "config/default.yaml has no section " << region;
  EXPECT_EQ(Canonical(whole[region]), Canonical(YAML::LoadFile(path)))
      << "config/default.yaml is not " << path << ": run scripts/make_default_config.sh";
}

TEST(ConfigFiles, Vo) { ExpectEveryOptionSet<vo::VoOptions>("vo"); }
TEST(ConfigFiles, Oracle) { ExpectEveryOptionSet<oracle::OracleOptions>("oracle"); }
TEST(ConfigFiles, LocalView) { ExpectEveryOptionSet<localview::LocalViewOptions>("localview"); }
TEST(ConfigFiles, Hd) { ExpectEveryOptionSet<hd::HdOptions>("hd"); }
TEST(ConfigFiles, Grid) { ExpectEveryOptionSet<grid::GridOptions>("grid"); }
TEST(ConfigFiles, Dg) { ExpectEveryOptionSet<dg::DgOptions>("dg"); }
TEST(ConfigFiles, ExpMap) { ExpectEveryOptionSet<expmap::ExpMapOptions>("expmap"); }
TEST(ConfigFiles, Bvc) { ExpectEveryOptionSet<bvc::BvcOptions>("bvc"); }
TEST(ConfigFiles, Run) { ExpectEveryOptionSet<services::RunOptions>("run"); }
// synth is the dataset renderer's, not a region of the running system: not in default.yaml.
TEST(ConfigFiles, Synth) { ExpectEveryOptionSet<synth::SynthOptions>("synth", false); }

}  // namespace
}  // namespace cogmap
