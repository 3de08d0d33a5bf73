#include "cogmap/report/report.h"

#include <cogmap/expmap/synthetic_route.h>
#include <cogmap/io/kitti.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace cogmap::report {
namespace {

namespace fs = std::filesystem;

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cogmap_report_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A small fabricated run: the synthetic block route through the real experience map.
  void MakeRun() {
    expmap::SyntheticRouteOptions ro;
    ro.waypoints = {{100, 0}, {100, 60}, {0, 60}, {0, 0}, {100, 0}, {100, 60}};
    const auto route = expmap::MakeSyntheticRoute(ro);
    expmap::ExperienceMap map;
    std::vector<expmap::TraceRow> trace;
    std::vector<expmap::CodeRow> codes;
    io::Poses gt, vo;
    for (std::size_t i = 0; i < route.gt.size(); ++i) {
      const auto r = map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
      GridState g;
      g.module = 0;
      g.phase_x = std::fmod(route.gt[i].x / 7.0, 2 * M_PI);
      g.phase_y = std::fmod(route.gt[i].y / 7.0, 2 * M_PI);
      trace.push_back(expmap::MakeTraceRow(r, route.hd[i], route.views[i], route.codes[i], {g}));
      codes.push_back({i, route.codes[i].ids});
      gt.push_back(CameraFromPlanar(route.gt[i]));
      vo.push_back(CameraFromPlanar(route.dead_reckoning[i]));
    }
    map.Finish();
    io::WriteKittiPoses((dir_ / "gt.txt").string(), gt);
    io::WriteKittiPoses((dir_ / "vo_poses.txt").string(), vo);
    expmap::WriteMapPoses((dir_ / "map_poses.txt").string(), map);
    expmap::WriteLoopsCsv((dir_ / "loops.csv").string(), map.loops());
    expmap::WriteTraceCsv((dir_ / "trace.csv").string(), trace);
    expmap::WriteCodesCsv((dir_ / "codes.csv").string(), codes);
    n_loops_ = map.loops().size();
  }
  fs::path dir_;
  std::size_t n_loops_ = 0;
};

TEST_F(ReportTest, WritesMetricsAndFigures) {
  MakeRun();
  ASSERT_GT(n_loops_, 0u);
  const eval::Json j = WriteRunReport(dir_.string(), (dir_ / "gt.txt").string(), {});
  std::ifstream in(dir_ / "metrics.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  for (const char* key :
       {"\"vo\"", "\"map\"", "\"loops\"", "\"revisits\"", "\"place_codes\"",
        "\"stretches_closed_fraction\"", "\"overlap_far_mean\"", "\"ate_se3\"",
        "\"overlap_by_distance\"", "\"distance_min_m\"", "\"code_overlap_mean\""}) {
    EXPECT_NE(s.find(key), std::string::npos) << key;
  }
  EXPECT_NE(s.find("\"total\": " + std::to_string(n_loops_)), std::string::npos) << s;
  EXPECT_NE(s.find("\"incorrect\": 0"), std::string::npos);
  for (const char* png :
       {"map_vs_gt.png", "experience_graph.png", "rate_hd_unit.png", "rate_grid_unit.png",
        "rate_place_unit.png", "place_code_tuning.png", "revisits.png"}) {
    const cv::Mat img = cv::imread((dir_ / "report" / png).string());
    EXPECT_FALSE(img.empty()) << png;
  }
}

TEST_F(ReportTest, RevisitScoring) {
  // Out along a line and back: frames on the way back revisit the way out.
  std::vector<Pose2> gt;
  for (int i = 0; i < 400; ++i) gt.push_back({static_cast<double>(i), 0.0, 0.0});
  for (int i = 399; i >= 0; --i) gt.push_back({static_cast<double>(i), 0.5, M_PI});
  ReportOptions o;
  std::vector<expmap::LoopEvent> loops{{700, 99, 0, 0, 1.0}};
  const auto s = ScoreRevisits(gt, {}, loops, o);
  EXPECT_EQ(s.stretches(), 1);
  EXPECT_EQ(s.closed_stretches(), 1);
  EXPECT_GT(s.revisit_frames, 200);
  EXPECT_EQ(s.closed_frames, 0);  // no trace: frame-level closure is not scored
  ASSERT_EQ(s.stretch_list.size(), 1u);
  EXPECT_FALSE(s.stretch_list[0].same_direction);  // the way back faces the other way
  EXPECT_EQ(s.stretch_list[0].loops, 1);
  EXPECT_TRUE(s.stretch_list[0].closed);
  EXPECT_LT(s.stretch_list[0].first_revisited, s.stretch_list[0].last_revisited);
  const auto none = ScoreRevisits(gt, {}, {}, o);
  EXPECT_EQ(none.closed_stretches(), 0);
  const auto score = ScoreLoops({{700, 99, 0, 0, 1.0}, {700, 300, 0, 0, 1.0}}, gt, 10.0);
  EXPECT_EQ(score.total, 2);
  EXPECT_EQ(score.correct, 1);
}

TEST(CodeTuning, OverlapFallsWithDistanceAsTheCodesShiftApart) {
  // 1 m per frame along a line; frame i's code is units i..i+9, so frames d metres apart share
  // 10 - d of 10 units: bin d must hold (10 - d) / 10, and only pairs within the window count.
  std::vector<Pose2> gt;
  std::vector<expmap::CodeRow> codes;
  for (std::uint32_t i = 0; i < 200; ++i) {
    gt.push_back({static_cast<double>(i), 0.0, 0.0});
    expmap::CodeRow c;
    c.frame = i;
    for (std::uint32_t u = i; u < i + 10; ++u) c.ids.push_back(u);
    codes.push_back(c);
  }
  ReportOptions o;
  o.code_far_m = 12.0;
  o.code_pair_stride = 1;
  o.code_tuning_max_frames = 8;
  const std::vector<TuningBin> bins = CodeTuning(codes, gt, o);
  ASSERT_EQ(bins.size(), 12u);
  EXPECT_EQ(bins[0].pairs, 0);  // no pair of distinct frames is < 1 m apart
  for (int d = 1; d <= 8; ++d) {
    EXPECT_GT(bins[static_cast<std::size_t>(d)].pairs, 150) << d;
    EXPECT_NEAR(bins[static_cast<std::size_t>(d)].mean_overlap, (10.0 - d) / 10.0, 1e-9) << d;
  }
  EXPECT_EQ(bins[9].pairs, 0);  // 9 frames apart: outside the window
}

TEST_F(ReportTest, MissingGroundTruthIsAClearError) {
  try {
    WriteRunReport(dir_.string(), (dir_ / "nope.txt").string(), {});
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("nope.txt"), std::string::npos);
  }
}

}  // namespace
}  // namespace cogmap::report
