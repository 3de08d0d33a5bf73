#include "cogmap/expmap/outputs.h"

#include <cogmap/io/kitti.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cogmap/expmap/synthetic_route.h"

namespace cogmap::expmap {
namespace {

namespace fs = std::filesystem;

class OutputsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cogmap_outputs_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const char* n) const { return (dir_ / n).string(); }
  fs::path dir_;
};

TEST_F(OutputsTest, RunFilesRoundTrip) {
  SyntheticRouteOptions ro;
  ro.waypoints = {{80, 0}, {80, 40}, {0, 40}, {0, 0}, {80, 0}};
  const auto route = MakeSyntheticRoute(ro);
  ExperienceMap map;
  std::vector<TraceRow> trace;
  std::vector<CodeRow> codes;
  CsvStream stream(P("trace_stream.csv"), kTraceHeader);
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    const auto r = map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
    GridState g;
    g.module = 1;
    g.phase_x = 0.25 * static_cast<double>(i);
    trace.push_back(MakeTraceRow(r, route.hd[i], route.views[i], route.codes[i], {g}));
    stream.WriteLine(FormatTraceRow(trace.back()));
    codes.push_back({route.codes[i].frame_seq, route.codes[i].ids});
  }
  stream.Flush();
  map.Finish();
  WriteMapPoses(P("map_poses.txt"), map);
  WriteLoopsCsv(P("loops.csv"), map.loops());
  WriteTraceCsv(P("trace.csv"), trace);
  WriteCodesCsv(P("codes.csv"), codes);

  const auto poses = io::ReadKittiPoses(P("map_poses.txt"));
  ASSERT_EQ(poses.size(), route.gt.size());
  EXPECT_LT((poses[0].matrix() - map.vertices()[0].pose.x * 0 * Eigen::Matrix4d::Identity() -
             CameraFromPlanar(map.FramePoses()[0]).matrix())
                .norm(),
            1e-6);
  const auto loops = ReadLoopsCsv(P("loops.csv"));
  ASSERT_EQ(loops.size(), map.loops().size());
  ASSERT_FALSE(loops.empty());
  EXPECT_EQ(loops[0].matched_vertex, map.loops()[0].matched_vertex);
  const auto trace_back = ReadTraceCsv(P("trace.csv"));
  ASSERT_EQ(trace_back.size(), trace.size());
  EXPECT_EQ(trace_back[10].vertex, trace[10].vertex);
  EXPECT_NEAR(trace_back[10].grid_px[1], 2.5, 1e-9);
  EXPECT_EQ(ReadTraceCsv(P("trace_stream.csv")).size(), trace.size());
  const auto codes_back = ReadCodesCsv(P("codes.csv"));
  ASSERT_EQ(codes_back.size(), codes.size());
  EXPECT_EQ(codes_back[7].ids, codes[7].ids);
  std::ifstream t(P("trace.csv"));
  std::string header;
  std::getline(t, header);
  EXPECT_EQ(header,
            "frame,hd_heading,hd_omega,view_id,view_novel,grid0_px,grid0_py,grid1_px,grid1_py,"
            "grid2_px,grid2_py,dg_active,vertex");
}

TEST_F(OutputsTest, BadCsvNamesFileAndLine) {
  std::ofstream(P("loops.csv")) << "frame,matched_frame,vertex,matched_vertex\n1,2,3\n";
  try {
    ReadLoopsCsv(P("loops.csv"));
    FAIL();
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("loops.csv:2"), std::string::npos) << e.what();
  }
  std::ofstream(P("codes.csv")) << "frame,code\n";
  EXPECT_THROW(ReadCodesCsv(P("codes.csv")), OutputError);
}

}  // namespace
}  // namespace cogmap::expmap
