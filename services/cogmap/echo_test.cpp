// `cogmap echo` covers every message type of idl/cogmap.idl, in human and JSON form, and its
// JSON parses back to the sample's values (parsed with yaml-cpp: JSON is YAML 1.2 flow style).
#include "echo.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

namespace cogmap::cli {
namespace {

std::string SourceDir() {
  const char* s = std::getenv("COGMAP_SOURCE_DIR");
  return s ? s : ".";
}

msg::Header MakeHeader(std::uint64_t frame) {
  msg::Header h;
  h.frame_seq(frame);
  h.stamp_ns(static_cast<std::int64_t>(frame) * 100000000);
  h.source("unit \"test\"");  // a quote: JSON must escape it
  return h;
}

// Formats in both forms; checks the JSON is one line that parses, with topic and header.
template <typename T>
YAML::Node RoundTrip(const T& m, const std::string& topic, std::string* human, bool full = false) {
  const std::string json = FormatSample(m, Format::kJson, full);
  EXPECT_EQ(json.find('\n'), std::string::npos) << json;
  *human = FormatSample(m, Format::kHuman, full);
  EXPECT_EQ(human->rfind(topic + "  frame " + std::to_string(m.header().frame_seq()), 0), 0u)
      << *human;
  YAML::Node n = YAML::Load(json);
  EXPECT_EQ(n["topic"].as<std::string>(), topic);
  EXPECT_EQ(n["header"]["frame_seq"].as<std::uint64_t>(), m.header().frame_seq());
  EXPECT_EQ(n["header"]["stamp_ns"].as<std::int64_t>(), m.header().stamp_ns());
  EXPECT_EQ(n["header"]["source"].as<std::string>(), m.header().source());
  return n;
}

// `line` is one of the indented field lines of a human-form sample.
bool Has(const std::string& text, const std::string& line) {
  return (text + "\n").find("\n  " + line + "\n") != std::string::npos;
}

TEST(Echo, EveryIdlMessageTypeHasATopic) {
  // Top-level messages are the structs that start with a Header.
  std::ifstream in(SourceDir() + "/idl/cogmap.idl");
  ASSERT_TRUE(in) << "idl/cogmap.idl not found (COGMAP_SOURCE_DIR)";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string idl = ss.str();
  const std::regex msg_re(R"(struct\s+(\w+)\s*\{\s*Header\s+header\s*;)");
  std::set<std::string> idl_types, echo_types, names;
  for (std::sregex_iterator it(idl.begin(), idl.end(), msg_re), end; it != end; ++it) {
    idl_types.insert("cogmap::msg::" + (*it)[1].str());
  }
  for (const auto& t : KnownTopics()) {
    EXPECT_TRUE(echo_types.insert(t.type).second) << t.type << " twice";
    EXPECT_TRUE(names.insert(t.name).second) << t.name << " twice";
    EXPECT_EQ(t.name.rfind("cogmap/", 0), 0u) << t.name;
  }
  EXPECT_EQ(idl_types.size(), 11u);
  EXPECT_EQ(idl_types, echo_types);
}

TEST(Echo, StereoFrame) {
  msg::StereoFrame m;
  m.header(MakeHeader(3));
  m.width(4);
  m.height(2);
  m.fx(707.0912);
  m.baseline(0.537);
  m.left(std::vector<std::uint8_t>{0, 1, 2, 3, 4, 5, 6, 255});
  m.right(std::vector<std::uint8_t>(8, 9));
  std::string human;
  YAML::Node n = RoundTrip(m, "cogmap/frames/stereo", &human);
  EXPECT_EQ(n["left"]["shape"][0].as<int>(), 2);
  EXPECT_EQ(n["left"]["shape"][1].as<int>(), 4);
  EXPECT_EQ(n["left"]["max"].as<int>(), 255);
  EXPECT_EQ(n["right"]["sum"].as<int>(), 72);
  EXPECT_FALSE(n["left"]["data"]);
  EXPECT_DOUBLE_EQ(n["fx"].as<double>(), 707.0912);
  EXPECT_TRUE(Has(human, "left: [2 x 4] min 0 max 255 sum 276")) << human;
  n = YAML::Load(FormatSample(m, Format::kJson, true));
  ASSERT_EQ(n["left"]["data"].size(), 8u);
  EXPECT_EQ(n["left"]["data"][7].as<int>(), 255);
}

TEST(Echo, Odometry) {
  msg::Odometry m;
  m.header(MakeHeader(4));
  m.v(8.25);
  m.omega(-0.125);
  m.status(2);
  m.T_prev_cur()[11] = 0.8;
  m.oracle(true);
  std::string human;
  YAML::Node n = RoundTrip(m, "cogmap/vo/odometry", &human);
  EXPECT_DOUBLE_EQ(n["v"].as<double>(), 8.25);
  EXPECT_EQ(n["status"].as<int>(), 2);
  ASSERT_EQ(n["T_prev_cur"].size(), 12u);
  EXPECT_DOUBLE_EQ(n["T_prev_cur"][11].as<double>(), 0.8);
  EXPECT_TRUE(n["oracle"].as<bool>());
  EXPECT_TRUE(Has(human, "omega: -0.125")) << human;
  EXPECT_TRUE(Has(human, "oracle: true")) << human;
}

TEST(Echo, ViewActivation) {
  msg::ViewActivation m;
  m.header(MakeHeader(5));
  m.view_id(17);
  m.novel(true);
  m.score(std::nan(""));  // not JSON: null
  std::string human;
  YAML::Node n = RoundTrip(m, "cogmap/localview/activation", &human);
  EXPECT_EQ(n["view_id"].as<int>(), 17);
  EXPECT_TRUE(n["score"].IsNull());
  EXPECT_TRUE(Has(human, "view_id: 17")) << human;
  EXPECT_TRUE(Has(human, "score: nan")) << human;
}

TEST(Echo, HdState) {
  msg::HdState m;
  m.header(MakeHeader(6));
  m.heading(1.5);
  m.n_theta(3);
  m.n_nu(2);
  m.activity(std::vector<float>{0, 1, 2, 3, 4, 5});
  std::string human;
  YAML::Node n = RoundTrip(m, "cogmap/hd/state", &human);
  EXPECT_EQ(n["activity"]["shape"][0].as<int>(), 2);
  EXPECT_EQ(n["activity"]["shape"][1].as<int>(), 3);
  EXPECT_DOUBLE_EQ(n["activity"]["sum"].as<double>(), 15.0);
  EXPECT_TRUE(Has(human, "activity: [2 x 3] min 0 max 5 sum 15")) << human;
  EXPECT_TRUE(Has(human, "calibrated: false")) << human;
  const std::string full = FormatSample(m, Format::kHuman, true);
  EXPECT_TRUE(Has(full, "activity: [2 x 3] data [0, 1, 2, 3, 4, 5]")) << full;
}

TEST(Echo, GridState) {
  msg::GridState m;
  m.header(MakeHeader(7));
  m.grid_module(2);
  m.n_theta(2);
  m.n_nu(1);
  m.sheet(std::vector<float>{0.5f, 0, 0, 0});
  m.activity(std::vector<float>{0.25f, 0.25f, 0, 0});
  std::string human;
  YAML::Node n = RoundTrip(m, "cogmap/grid/state", &human);
  EXPECT_EQ(n["grid_module"].as<int>(), 2);
  EXPECT_EQ(n["activity"]["shape"].size(), 4u);
  EXPECT_DOUBLE_EQ(n["sheet"]["max"].as<double>(), 0.5);
  EXPECT_TRUE(Has(human, "activity: [1 x 1 x 2 x 2] min 0 max 0.25 sum 0.5")) << human;
}

TEST(Echo, PlaceCode) {
  msg::PlaceCode m;
  m.header(MakeHeader(8));
  m.ids(std::vector<std::uint32_t>{3, 70, 6399});
  m.rates(std::vector<float>{0.5f, 1.0f, 0.25f});
  m.n_cells(6400);
  m.sparsity(0.005);
  m.impl("learned");
  std::string human;
  YAML::Node n = RoundTrip(m, "cogmap/dg/code", &human);
  ASSERT_EQ(n["ids"].size(), 3u);
  EXPECT_EQ(n["ids"][2].as<int>(), 6399);
  EXPECT_DOUBLE_EQ(n["rates"][1].as<double>(), 1.0);
  EXPECT_EQ(n["impl"].as<std::string>(), "learned");
  EXPECT_TRUE(Has(human, "ids: [3, 70, 6399]")) << human;
  EXPECT_TRUE(Has(human, "impl: learned")) << human;
}

TEST(Echo, MapUpdate) {
  msg::MapUpdate m;
  m.header(MakeHeader(9));
  m.vertices().resize(2);
  m.vertices()[1].id(1);
  m.vertices()[1].x(4.5);
  m.links().resize(1);
  m.links()[0].to_vertex(1);
  m.loops().resize(1);
  m.loops()[0].frame(9);
  m.loops()[0].matched_frame(2);
  m.current_vertex(1);
  std::string human;
  YAML::Node n = RoundTrip(m, "cogmap/map/update", &human);
  EXPECT_EQ(n["n_vertices"].as<int>(), 2);
  EXPECT_EQ(n["loops"][0]["matched_frame"].as<int>(), 2);
  EXPECT_FALSE(n["vertices"]);
  EXPECT_TRUE(Has(human, "  - frame 9  matched_frame 2  vertex 0  matched_vertex 0")) << human;
  n = YAML::Load(FormatSample(m, Format::kJson, true));
  EXPECT_DOUBLE_EQ(n["vertices"][1]["x"].as<double>(), 4.5);
  EXPECT_EQ(n["links"][0]["to"].as<int>(), 1);
}

TEST(Echo, FrameDoneControlHealth) {
  msg::FrameDone d;
  d.header(MakeHeader(10));
  std::string human;
  RoundTrip(d, "cogmap/control/frame_done", &human);
  EXPECT_EQ(human.find('\n'), std::string::npos) << human;  // the header line only

  msg::Control c;
  c.header(MakeHeader(11));
  c.command(msg::END_OF_STREAM);
  c.last_frame(10);
  YAML::Node n = RoundTrip(c, "cogmap/control/command", &human);
  EXPECT_EQ(n["command"].as<std::string>(), "END_OF_STREAM");
  EXPECT_TRUE(Has(human, "last_frame: 10")) << human;

  msg::Health h;
  h.header(MakeHeader(12));
  h.state(msg::RUNNING);
  h.frames_processed(12);
  h.step_ms_p99(3.5);
  n = RoundTrip(h, "cogmap/health", &human);
  EXPECT_EQ(n["state"].as<std::string>(), "RUNNING");
  EXPECT_DOUBLE_EQ(n["step_ms_p99"].as<double>(), 3.5);
  EXPECT_TRUE(Has(human, "frames_processed: 12")) << human;
}

}  // namespace
}  // namespace cogmap::cli
