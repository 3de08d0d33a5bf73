// The viewer without DDS: panels drawn from hand-made samples, the latest-sample store, the
// panel cache and the HTTP routes on a free port.
#include <gtest/gtest.h>
#include <httplib.h>

#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "cogmap/viz/live_state.h"
#include "cogmap/viz/page.h"
#include "cogmap/viz/panels.h"
#include "cogmap/viz/server.h"

namespace cogmap::viz {
namespace {

msg::PlaceCode Code(std::vector<std::uint32_t> ids, std::vector<float> rates) {
  msg::PlaceCode c;
  c.ids(std::move(ids));
  c.rates(std::move(rates));
  c.n_cells(6400);  // an 80 x 80 sheet
  c.impl("learned");
  return c;
}

msg::GridState Grid(std::uint32_t module, std::uint64_t frame, int hot_nuy, int hot_nux) {
  constexpr int n = 20, v = 7;
  msg::GridState g;
  g.header().frame_seq(frame);
  g.grid_module(module);
  g.n_theta(n);
  g.n_nu(v);
  g.sheet(std::vector<float>(n * n, 0.0f));
  g.sheet()[3 * n + 4] = 1.0f;
  std::vector<float> a(v * v * n * n, 0.01f);
  a[(hot_nuy * v + hot_nux) * n * n + 5] = 2.0f;
  g.activity(std::move(a));
  return g;
}

TEST(Panels, TopUnitsAreTheHighestRatesWithTiesById) {
  const auto top = TopUnits(Code({5, 9, 12, 40}, {0.5f, 0.9f, 0.5f, 0.1f}), 3);
  ASSERT_EQ(top.size(), 3u);
  EXPECT_EQ(top[0].first, 9u);
  EXPECT_EQ(top[1].first, 5u);
  EXPECT_EQ(top[2].first, 12u);
  EXPECT_EQ(TopUnits(Code({1}, {1.0f}), 5).size(), 1u);
}

TEST(Panels, PlaceCodeShowsActiveCellsAndCirclesTopUnits) {
  // Unit 81 = row 1, column 1; on a 320 px panel each cell is 4 px.
  const cv::Mat img = PlacePanel(Code({81, 6399}, {1.0f, 0.5f}), 1);
  ASSERT_EQ(img.size(), cv::Size(320, 320));
  const cv::Vec3b hot = img.at<cv::Vec3b>(6, 6), cold = img.at<cv::Vec3b>(200, 200);
  EXPECT_GT(hot[2], 100) << "jet red at the most active cell";
  EXPECT_GT(cold[0], 100) << "jet blue where nothing fires";
  // The circle (radius 7) around (6, 6) passes through (13, 6): white.
  const cv::Vec3b ring = img.at<cv::Vec3b>(6, 13);
  EXPECT_GT(ring[0] + ring[1] + ring[2], 600);
  // The second unit is not among the top 1: no ring around (318, 318) at radius 7.
  const cv::Vec3b no_ring = img.at<cv::Vec3b>(318, 311);
  EXPECT_LT(no_ring[0] + no_ring[1] + no_ring[2], 600);
}

TEST(Panels, ConjunctivePeakIsTheMostActiveVelocitySlice) {
  EXPECT_EQ(PeakVelocitySlice(Grid(0, 1, 4, 2)), std::make_pair(4, 2));
  const cv::Mat img = GridConjunctivePanel(Grid(0, 1, 4, 2));
  EXPECT_EQ(img.size(), cv::Size(7 * 20 + 6, 7 * 20 + 6)) << "7 x 7 slices, 1 px apart";
  // The outline runs through the gap left of slice (4, 2): x = 2 * 21 - 1, y inside row 4.
  EXPECT_EQ(img.at<cv::Vec3b>(4 * 21 + 5, 2 * 21 - 1), cv::Vec3b(255, 255, 255));
  EXPECT_NE(img.at<cv::Vec3b>(1 * 21 + 5, 2 * 21 - 1), cv::Vec3b(255, 255, 255));
}

TEST(Panels, BvcCodeIsDrawnAroundTheAgentInWorldDirections) {
  // 4 directions (east, north, west, south) x 2 distances: a boundary near to the north and
  // far to the east.
  msg::BvcActivation a;
  a.n_directions(4);
  a.n_distances(2);
  a.code({0.0f, 0.5f, 1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f});
  const cv::Mat img = BvcPanel(a);
  ASSERT_EQ(img.size(), cv::Size(320, 320));
  // Rings: 12 px inside, then 2 of 72 px: near 12-84, far 84-156 px from the centre (160, 160).
  const cv::Vec3b north = img.at<cv::Vec3b>(160 - 50, 160),
                  east = img.at<cv::Vec3b>(160, 160 + 120);
  EXPECT_GT(north[2], 100) << "jet red: the strongest cell";
  EXPECT_LT(north[0], 100);
  EXPECT_NE(east, cv::Vec3b(40, 40, 40)) << "the weaker far east cell is drawn";
  EXPECT_EQ(img.at<cv::Vec3b>(160 + 50, 160), cv::Vec3b(40, 40, 40)) << "nothing to the south";
  EXPECT_EQ(img.at<cv::Vec3b>(160 - 120, 160), cv::Vec3b(40, 40, 40)) << "nor far north";
  a.code().pop_back();
  EXPECT_EQ(BvcPanel(a).at<cv::Vec3b>(5, 5), cv::Vec3b(90, 90, 90)) << "malformed: placeholder";
}

TEST(Panels, MalformedSamplesGivePlaceholdersNotCrashes) {
  msg::GridState g = Grid(1, 1, 0, 0);
  g.activity().resize(10);
  EXPECT_EQ(PeakVelocitySlice(g).first, -1);
  EXPECT_FALSE(GridConjunctivePanel(g).empty());
  msg::HdState hd;
  hd.n_theta(100);
  hd.n_nu(3);
  EXPECT_FALSE(HdPanel(hd).empty());
  msg::StereoFrame f;
  f.width(1u << 31);
  f.height(1u << 31);
  EXPECT_FALSE(CameraPanel(f).empty());
  EXPECT_FALSE(PlacePanel(Code({1, 2}, {1.0f}), 5).empty());
}

TEST(Panels, MapPanelDrawsAnEmptyAndAFullMap) {
  msg::MapUpdate m;
  EXPECT_FALSE(MapPanel(m).empty());
  for (std::uint32_t i = 0; i < 3; ++i) {
    msg::MapVertex v;
    v.id(i);
    v.x(i * 10.0);
    v.y(i * 5.0);
    m.vertices().push_back(v);
  }
  msg::MapLink l;
  l.from_vertex(0);
  l.to_vertex(2);
  l.loop_closure(true);
  m.links().push_back(l);
  l.to_vertex(99);  // unknown vertex: skipped
  m.links().push_back(l);
  const cv::Mat img = MapPanel(m);
  EXPECT_EQ(img.size(), cv::Size(640, 560));
}

TEST(LiveState, KeepsTheLatestAndCountsSkippedFrames) {
  LiveState s;
  for (std::uint64_t f : {1, 2, 5}) s.Put(std::make_shared<const msg::GridState>(Grid(2, f, 0, 0)));
  s.Put(std::make_shared<const msg::GridState>(Grid(7, 6, 0, 0)));  // no such module
  const Snapshot snap = s.Get();
  EXPECT_EQ(snap.grid[2].updates, 3u);
  EXPECT_EQ(snap.grid[2].gaps, 2u);  // frames 3 and 4
  EXPECT_EQ(snap.grid[2].sample->header().frame_seq(), 5u);
  EXPECT_EQ(snap.grid[0].updates, 0u);
  EXPECT_EQ(snap.bad_messages, 1u);
}

TEST(VizServer, StateJsonAndPanelCache) {
  LiveState s;
  VizServer server(&s, {});
  const eval::Json empty = eval::Json::parse(server.StateJson());
  EXPECT_EQ(empty["topics"]["hd"]["frame"], -1);
  EXPECT_EQ(empty["topics"]["hd"]["updates"], 0);
  EXPECT_TRUE(empty["hd"].is_null());
  EXPECT_FALSE(server.Panel("hd").has_value()) << "no data yet";
  EXPECT_FALSE(server.Panel("nonsense").has_value());

  auto hd = std::make_shared<msg::HdState>();
  hd->header().frame_seq(42);
  hd->n_theta(36);
  hd->n_nu(5);
  hd->activity(std::vector<float>(36 * 5, 0.0f));
  hd->activity()[7] = 1.0f;
  s.Put(std::shared_ptr<const msg::HdState>(hd));
  const eval::Json json = eval::Json::parse(server.StateJson());
  EXPECT_EQ(json["topics"]["hd"]["frame"], 42) << json;
  EXPECT_EQ(json["topics"]["hd"]["updates"], 1) << json;

  const auto a = server.Panel("hd"), b = server.Panel("hd");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->get(), b->get()) << "same sample: drawn once";
  const cv::Mat png = cv::imdecode(**a, cv::IMREAD_COLOR);
  ASSERT_EQ(png.size(), cv::Size(36, 6)) << "theta across, nu down, plus the heading row";
  EXPECT_EQ(png.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255)) << "heading 0 marked";
  EXPECT_GT(png.at<cv::Vec3b>(1, 7)[2], 100) << "the active cell (nu 0, theta 7) is red";
  s.Put(std::shared_ptr<const msg::HdState>(std::make_shared<msg::HdState>(*hd)));
  EXPECT_NE(server.Panel("hd")->get(), a->get()) << "new sample: redrawn";
  EXPECT_EQ(eval::Json::parse(server.StatsJson())["renders"], 2) << server.StatsJson();
}

TEST(VizServer, HealthStatesAreLowerCaseNames) {
  LiveState s;
  VizServer server(&s, {});
  for (const auto state : {msg::WAITING, msg::STOPPING}) {
    auto h = std::make_shared<msg::Health>();
    h->header().source("hd");
    h->state(state);
    s.Put(std::shared_ptr<const msg::Health>(h));
    const eval::Json json = eval::Json::parse(server.StateJson());
    EXPECT_EQ(json["health"]["hd"]["state"], state == msg::WAITING ? "waiting" : "stopping");
  }
}

TEST(VizServer, ServesPageStateAndPanelsOverHttp) {
  LiveState s;
  s.Put(std::make_shared<const msg::GridState>(Grid(1, 3, 1, 1)));
  VizServer server(&s, {"127.0.0.1", 0, 5});
  const int port = server.Bind();
  ASSERT_GT(port, 0);
  std::thread serve([&] { server.Serve(); });
  httplib::Client client("127.0.0.1", port);
  const auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  for (const auto& name : PanelNames()) {
    EXPECT_NE(page->body.find("data-panel=\"" + name + "\""), std::string::npos) << name;
  }
  const auto state = client.Get("/api/state");
  ASSERT_TRUE(state);
  const eval::Json state_json = eval::Json::parse(state->body);
  EXPECT_EQ(state_json["topics"]["grid1"]["frame"], 3) << state->body;
  EXPECT_EQ(state_json["topics"]["grid1"]["updates"], 1) << state->body;
  const auto png = client.Get("/panel/grid1_conj?v=1");
  ASSERT_TRUE(png);
  EXPECT_EQ(png->status, 200);
  EXPECT_EQ(png->get_header_value("Content-Type"), "image/png");
  EXPECT_EQ(client.Get("/panel/grid0")->status, 404);
  const auto bad = client.Post("/api/report", "not json", "application/json");
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(client.Post("/api/report", "{\"broken\": ", "application/json")->status, 400);
  EXPECT_TRUE(eval::Json::parse(client.Get("/api/stats")->body)["client"].is_null());
  ASSERT_TRUE(client.Post("/api/report", "{\"polls_per_s\": 9, \"name\": \"a \\\"b\\\"\"}",
                          "application/json"));
  const eval::Json stats = eval::Json::parse(client.Get("/api/stats")->body);
  EXPECT_EQ(stats["client"]["polls_per_s"], 9);
  EXPECT_EQ(stats["client"]["name"], "a \"b\"");
  server.Stop();
  serve.join();
}

}  // namespace
}  // namespace cogmap::viz
