#include "cogmap/expmap/outputs.h"

#include <cogmap/io/kitti.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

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
  ExperienceMap map(SingleMechanismOptions());
  std::vector<TraceRow> trace;
  std::vector<CodeRow> codes;
  CsvStream stream(P("trace_stream.csv"), kTraceHeader);
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    const auto r = map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
    GridState g;
    g.module = 1;
    g.phase_x = 0.25 * static_cast<double>(i);
    BoundaryMatch b;
    if (i % 10 == 3) b = {i, true, i / 2, 1.0 / 3.0, -0.1 * static_cast<double>(i), 3.0, 0.25};
    trace.push_back(MakeTraceRow(r, route.hd[i], route.views[i], route.codes[i], {g}, b));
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
  const BoundaryMatch b13 = BoundaryFromTraceRow(trace_back[13]);
  EXPECT_TRUE(b13.matched);
  EXPECT_EQ(b13.match_frame_seq, 6u);
  EXPECT_EQ(b13.x, 1.0 / 3.0);  // all digits
  EXPECT_EQ(b13.y, -1.3);
  EXPECT_EQ(b13.yaw, 3.0);
  EXPECT_EQ(b13.dz, 0.25);
  EXPECT_FALSE(BoundaryFromTraceRow(trace_back[14]).matched);
  EXPECT_EQ(ReadTraceCsv(P("trace_stream.csv")).size(), trace.size());
  const auto codes_back = ReadCodesCsv(P("codes.csv"));
  ASSERT_EQ(codes_back.size(), codes.size());
  EXPECT_EQ(codes_back[7].ids, codes[7].ids);
  std::ifstream t(P("trace.csv"));
  std::string header;
  std::getline(t, header);
  EXPECT_EQ(header,
            "frame,hd_heading,hd_omega,view_id,view_novel,grid0_px,grid0_py,grid1_px,grid1_py,"
            "grid2_px,grid2_py,dg_active,vertex,view_verified,view_frame,view_inliers,view_x,"
            "view_y,view_yaw,view_dz,view_sigma_xy,view_sigma_yaw,hd_calibrated,grid_calibrated,"
            "bvc_matched,bvc_frame,bvc_x,bvc_y,bvc_yaw,bvc_dz");
  std::ifstream l(P("loops.csv"));
  std::getline(l, header);
  EXPECT_EQ(header,
            "frame,matched_frame,vertex,matched_vertex,vertex_frame,view_frame,link_dx,link_dy,"
            "link_dyaw,link_dz,inliers,source");
  for (std::size_t i = 0; i < loops.size(); ++i) {
    const LoopEvent& a = map.loops()[i];
    const LoopEvent& b = loops[i];
    EXPECT_EQ(b.vertex_frame, a.vertex_frame);
    EXPECT_EQ(b.view_frame, a.view_frame);
    EXPECT_EQ(b.inliers, a.inliers);
    EXPECT_EQ(b.link.x, a.link.x);  // all digits
    EXPECT_EQ(b.link.yaw, a.link.yaw);
    EXPECT_EQ(b.link_dz, a.link_dz);
    EXPECT_EQ(b.source, a.source);
  }
}

// cogmap-expmap-replay rebuilds the map's view input from trace.csv: the replayed map is the
// live one, bit for bit (same odometry here; the replay reads it from vo_poses.txt).
TEST_F(OutputsTest, ReplayFromTraceReproducesTheMap) {
  SyntheticRouteOptions ro;
  ro.waypoints = {{80, 0}, {80, 40}, {0, 40}, {0, 0}, {80, 0}, {80, 40}};
  ro.view_sigma_xy = 0.123456789;
  const auto route = MakeSyntheticRoute(ro);
  ExpMapOptions o = SingleMechanismOptions();
  o.loop_confirm_frames = 3;
  o.follow_hops = 2;
  ExperienceMap live(o);
  std::vector<TraceRow> trace;
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    const auto r = live.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
    trace.push_back(MakeTraceRow(r, route.hd[i], route.views[i], route.codes[i], {}, {}));
  }
  live.Finish();
  ASSERT_FALSE(live.loops().empty());
  WriteTraceCsv(P("trace.csv"), trace);
  const auto rows = ReadTraceCsv(P("trace.csv"));
  ExperienceMap replay(o);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ViewActivation v = ViewFromTraceRow(rows[i]);
    EXPECT_EQ(v.verified, route.views[i].verified);
    replay.Step(route.odometry[i], route.codes[i], v, MeasurementFromTraceRow(rows[i]),
                route.hd[i]);
  }
  replay.Finish();
  EXPECT_EQ(replay.SerializeState(), live.SerializeState());
  // The rebuilt ViewActivation itself gives the same measurement to ~1 ulp.
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const PlanarViewMeasurement a = PlanarFromView(ViewFromTraceRow(rows[i]));
    const PlanarViewMeasurement b = PlanarFromView(route.views[i]);
    EXPECT_NEAR(a.x, b.x, 1e-12);
    EXPECT_NEAR(a.yaw, b.yaw, 1e-12);
    EXPECT_NEAR(a.sigma_xy, b.sigma_xy, 1e-12);
  }
}

TEST_F(OutputsTest, OlderRunFilesStillRead) {
  std::ofstream(P("loops.csv")) << "frame,matched_frame,vertex,matched_vertex\n700,99,5,2\n";
  const auto loops = ReadLoopsCsv(P("loops.csv"));
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_EQ(loops[0].matched_vertex, 2u);
  EXPECT_EQ(loops[0].inliers, 0u);
  std::ofstream(P("trace.csv"))
      << "frame,hd_heading,hd_omega,view_id,view_novel,grid0_px,grid0_py,grid1_px,grid1_py,"
         "grid2_px,grid2_py,dg_active,vertex\n3,0.5,0,7,1,0,0,0,0,0,0,20,4\n";
  const auto rows = ReadTraceCsv(P("trace.csv"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].vertex, 4);
  EXPECT_FALSE(rows[0].view_verified);
  // The files before BVC closures: no source column (view), no BVC match columns.
  std::ofstream(P("loops.csv"))
      << "frame,matched_frame,vertex,matched_vertex,vertex_frame,view_frame,link_dx,link_dy,"
         "link_dyaw,link_dz,inliers\n700,99,5,2,690,98,1,2,0.5,0,40\n";
  const auto view_loops = ReadLoopsCsv(P("loops.csv"));
  ASSERT_EQ(view_loops.size(), 1u);
  EXPECT_EQ(view_loops[0].inliers, 40u);
  EXPECT_EQ(view_loops[0].source, LoopSource::kView);
  std::ofstream(P("trace.csv"))
      << "frame,hd_heading,hd_omega,view_id,view_novel,grid0_px,grid0_py,grid1_px,grid1_py,"
         "grid2_px,grid2_py,dg_active,vertex,view_verified,view_frame,view_inliers,view_x,view_y,"
         "view_yaw,view_dz,view_sigma_xy,view_sigma_yaw,hd_calibrated,grid_calibrated\n"
         "3,0.5,0,7,0,0,0,0,0,0,0,20,4,1,1,30,0.5,0,0,0,0.1,0.01,1,3\n";
  const auto view_rows = ReadTraceCsv(P("trace.csv"));
  ASSERT_EQ(view_rows.size(), 1u);
  EXPECT_TRUE(view_rows[0].view_verified);
  EXPECT_EQ(view_rows[0].grid_calibrated, 3);
  EXPECT_FALSE(view_rows[0].bvc.matched);
}

TEST_F(OutputsTest, ALoopOfAnUnknownSourceIsAnError) {
  std::ofstream(P("loops.csv")) << kLoopsHeader << "\n700,99,5,2,690,98,1,2,0.5,0,40,sonar\n";
  EXPECT_THROW(ReadLoopsCsv(P("loops.csv")), OutputError);
}

TEST_F(OutputsTest, AResumedStreamContinuesAfterTheCheckpoint) {
  const std::string path = P("trace.csv");
  {
    CsvStream first(path, "frame,x");
    first.WriteLine("0,a");
    first.WriteLine("1,b");  // written after the checkpoint (at 12 bytes), then the process died
  }
  const auto read = [&] {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  {
    CsvStream resumed(path, 12);          // "frame,x\n0,a\n"
    EXPECT_EQ(read(), "frame,x\n0,a\n");  // cut at once, before anything is written
    resumed.WriteLine("1,c");
  }
  EXPECT_EQ(read(), "frame,x\n0,a\n1,c\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  try {
    CsvStream too_far(path, 1000);
    FAIL() << "a checkpoint beyond the file was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(path + " holds 16 bytes, its checkpoint 1000"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(read(), "frame,x\n0,a\n1,c\n");  // left as it was
}

TEST_F(OutputsTest, BadCsvNamesFileAndLine) {
  std::ofstream(P("loops.csv")) << kLoopsHeader << "\n1,2,3\n";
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
