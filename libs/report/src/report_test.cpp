#include "cogmap/report/report.h"

#include <cogmap/eval/metrics.h>
#include <cogmap/expmap/synthetic_route.h>
#include <cogmap/io/kitti.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdlib>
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
      trace.push_back(
          expmap::MakeTraceRow(r, route.hd[i], route.views[i], route.codes[i], {g}, {}));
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

// A small hand-made run folder with the metric columns: 10 frames, two loop links (one within
// 0.5 m & 1 deg), HD injections from 1.1 m and 6.7 m away, a heading with a constant offset.
class MetricReportTest : public ReportTest {
 protected:
  static Pose2 Gt(int i) { return {1.0 * i, 0.5 * i, 0.05 * i}; }
  static constexpr double kDeg = M_PI / 180.0;

  void MakeMetricRun() {
    io::Poses gt, vo, map;
    for (int i = 0; i < 10; ++i) {
      gt.push_back(CameraFromPlanar(Gt(i)));
      vo.push_back(CameraFromPlanar({Gt(i).x, Gt(i).y + 0.2 * i, Gt(i).yaw}));
      map.push_back(CameraFromPlanar({Gt(i).x, Gt(i).y + 0.05 * i, Gt(i).yaw}));
    }
    io::WriteKittiPoses((dir_ / "gt.txt").string(), gt);
    io::WriteKittiPoses((dir_ / "vo_poses.txt").string(), vo);
    io::WriteKittiPoses((dir_ / "map_poses.txt").string(), map);
    loops_.resize(2);
    loops_[0].frame = 8;
    loops_[0].vertex_frame = 8;
    loops_[0].matched_frame = 2;
    loops_[0].link = expmap::Between(Gt(8), Gt(2));
    loops_[0].link.x += 0.1;
    loops_[0].link.y += 0.2;
    loops_[0].link.yaw += 0.5 * kDeg;
    loops_[1].frame = 9;
    loops_[1].vertex_frame = 7;  // the link leaves an older vertex than the frame's
    loops_[1].matched_frame = 1;
    loops_[1].link = expmap::Between(Gt(7), Gt(1));
    loops_[1].link.x -= 1.0;
    loops_[1].link.yaw -= 2.0 * kDeg;
    expmap::WriteLoopsCsv((dir_ / "loops.csv").string(), loops_);
    for (int i = 0; i < 10; ++i) {
      expmap::TraceRow t;
      t.frame = static_cast<std::uint64_t>(i);
      t.hd_heading = Gt(i).yaw + 0.1 + (i % 2 ? 0.02 : -0.02);
      trace_.push_back(t);
    }
    trace_[5].hd_calibrated = true;
    trace_[5].view_frame = 4;  // 1.118 m
    trace_[5].grid_calibrated = 3;
    trace_[9].hd_calibrated = true;
    trace_[9].view_frame = 3;  // 6.708 m
    expmap::WriteTraceCsv((dir_ / "trace.csv").string(), trace_);
  }
  std::vector<Pose2> PlanarGt() const {
    std::vector<Pose2> gt;
    for (int i = 0; i < 10; ++i) gt.push_back(Gt(i));
    return gt;
  }
  std::vector<expmap::LoopEvent> loops_;
  std::vector<expmap::TraceRow> trace_;
};

TEST_F(MetricReportTest, ScoresLoopLinksAgainstGroundTruth) {
  MakeMetricRun();
  const LinkScore s = ScoreLoopLinks(expmap::ReadLoopsCsv((dir_ / "loops.csv").string()),
                                     PlanarGt(), ReportOptions{});
  ASSERT_EQ(s.links.size(), 2u);
  EXPECT_NEAR(s.links[0].trans_m, std::hypot(0.1, 0.2), 1e-6);
  EXPECT_NEAR(s.links[0].yaw_deg, 0.5, 1e-6);
  EXPECT_NEAR(s.links[1].trans_m, 1.0, 1e-6);
  EXPECT_NEAR(s.links[1].yaw_deg, 2.0, 1e-6);
  EXPECT_EQ(s.links[1].vertex_frame, 7u);
  EXPECT_EQ(s.within, 1);
  EXPECT_NEAR(s.trans_median_m, 0.5 * (std::hypot(0.1, 0.2) + 1.0), 1e-6);
  EXPECT_NEAR(s.trans_max_m, 1.0, 1e-6);
  EXPECT_NEAR(s.yaw_median_deg, 1.25, 1e-6);
  EXPECT_NEAR(s.yaw_max_deg, 2.0, 1e-6);
}

TEST_F(MetricReportTest, ScoresInjectionDistancesAndHeading) {
  MakeMetricRun();
  const auto trace = expmap::ReadTraceCsv((dir_ / "trace.csv").string());
  const ReportOptions o;
  const InjectionScore hd = ScoreInjections(trace, PlanarGt(), Network::kHd, o);
  EXPECT_EQ(hd.injections, 2);
  ASSERT_EQ(hd.distance_m.size(), 2u);
  EXPECT_NEAR(hd.distance_m[0], std::hypot(1.0, 0.5), 1e-9);
  EXPECT_NEAR(hd.max_m, std::hypot(6.0, 3.0), 1e-9);
  EXPECT_NEAR(hd.median_m, 0.5 * (std::hypot(1.0, 0.5) + std::hypot(6.0, 3.0)), 1e-9);
  EXPECT_EQ(hd.far, 1);
  const InjectionScore grid = ScoreInjections(trace, PlanarGt(), Network::kGrid, o);
  EXPECT_EQ(grid.injections, 1);
  EXPECT_EQ(grid.far, 0);
  const HeadingScore h = ScoreHeading(trace, PlanarGt());
  EXPECT_EQ(h.frames, 10);
  EXPECT_NEAR(h.rms_deg, std::sqrt(0.1 * 0.1 + 0.02 * 0.02) / kDeg, 1e-6);
  EXPECT_NEAR(h.offset_deg, 0.1 / kDeg, 1e-6);
  EXPECT_NEAR(h.rms_offset_removed_deg, 0.02 / kDeg, 1e-6);
  EXPECT_NEAR(h.max_deg, 0.12 / kDeg, 1e-6);
}

// The number after "key": in a JSON dump (the writer has no reader).
double NumberAfter(const std::string& s, const std::string& key) {
  const std::size_t at = s.find("\"" + key + "\": ");
  if (at == std::string::npos) return std::nan("");
  return std::strtod(s.c_str() + at + key.size() + 4, nullptr);
}

TEST_F(MetricReportTest, SummaryComesFirstWithTheMetricScores) {
  MakeMetricRun();
  ReportOptions o;
  o.figures = false;
  const std::string s =
      eval::DumpJson(WriteRunReport(dir_.string(), (dir_ / "gt.txt").string(), o));
  EXPECT_EQ(s.find("\"summary\""), s.find('"')) << s;  // the first key
  EXPECT_LT(s.find("\"summary\""), s.find("\"run\""));
  const io::Poses gt = io::ReadKittiPoses((dir_ / "gt.txt").string());
  const double vo =
      eval::AbsoluteTrajectoryError(gt, io::ReadKittiPoses((dir_ / "vo_poses.txt").string()),
                                    eval::AlignMode::kSe3)
          .rmse;
  const double map =
      eval::AbsoluteTrajectoryError(gt, io::ReadKittiPoses((dir_ / "map_poses.txt").string()),
                                    eval::AlignMode::kSe3)
          .rmse;
  ASSERT_GT(vo, 0.0);
  EXPECT_NEAR(NumberAfter(s, "map_ate_over_vo_ate"), map / vo, 1e-6);
  EXPECT_EQ(NumberAfter(s, "loop_links"), 2);
  EXPECT_EQ(NumberAfter(s, "loop_links_within"), 1);
  EXPECT_NEAR(NumberAfter(s, "loop_link_trans_max_m"), 1.0, 1e-6);
  EXPECT_EQ(NumberAfter(s, "hd_injections"), 2);
  EXPECT_EQ(NumberAfter(s, "hd_injections_far"), 1);
  EXPECT_EQ(NumberAfter(s, "grid_injections"), 1);
  EXPECT_NEAR(NumberAfter(s, "hd_heading_rms_offset_removed_deg"), 0.02 / kDeg, 1e-6);
  for (const char* key : {"\"loop_links\": {", "\"calibration\"", "\"hd_heading\": {"}) {
    EXPECT_NE(s.find(key), std::string::npos) << key;
  }
}

// Older run folders (4-column loops.csv, 13-column trace.csv) are reported without the
// metric parts rather than with zeros.
TEST_F(MetricReportTest, OldFilesLeaveTheMetricPartsOut) {
  MakeMetricRun();
  std::ofstream((dir_ / "loops.csv").string()) << "frame,matched_frame,vertex,matched_vertex\n"
                                                  "8,2,5,1\n";
  ReportOptions o;
  o.figures = false;
  const std::string s =
      eval::DumpJson(WriteRunReport(dir_.string(), (dir_ / "gt.txt").string(), o));
  EXPECT_EQ(s.find("\"loop_links\""), std::string::npos);
  EXPECT_NE(s.find("\"hd_injections\""), std::string::npos);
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
