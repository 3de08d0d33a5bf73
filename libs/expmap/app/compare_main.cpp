// cogmap-expmap-compare: the experience map on the synthetic route with known revisits,
// graph relaxation (OpenRatSLAM) against Ceres pose-graph optimisation, same input.
#include <cogmap/eval/metrics.h>
#include <cogmap/expmap/experience_map.h>
#include <cogmap/expmap/outputs.h>
#include <cogmap/expmap/synthetic_route.h>
#include <cogmap/io/kitti.h>

#include <CLI/CLI.hpp>
#include <filesystem>

#include <chrono>
#include <cstdio>

namespace {

using cogmap::expmap::ExperienceMap;
using cogmap::expmap::ExpMapOptions;

std::vector<Eigen::Isometry3d> ToCamera(const std::vector<cogmap::Pose2>& p) {
  std::vector<Eigen::Isometry3d> out;
  for (const auto& x : p) out.push_back(cogmap::CameraFromPlanar(x));
  return out;
}

// A run folder as `cogmap run` would write it (grid phases: a 7 m-period lattice of the GT).
void WriteRun(const std::string& dir, const ExperienceMap& map,
              const cogmap::expmap::SyntheticRoute& route) {
  namespace ex = cogmap::expmap;
  std::filesystem::create_directories(dir);
  std::vector<ex::TraceRow> trace;
  std::vector<ex::CodeRow> codes;
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    ex::FrameResult r;
    r.frame_seq = i;
    r.vertex = map.frames()[i].vertex;
    std::vector<cogmap::GridState> grids(3);
    for (int m = 0; m < 3; ++m) {
      const double period = 7.0 * std::pow(1.4, m);
      grids[m].module = m;
      grids[m].phase_x = std::fmod(2 * M_PI * route.gt[i].x / period, 2 * M_PI);
      grids[m].phase_y = std::fmod(2 * M_PI * route.gt[i].y / period, 2 * M_PI);
    }
    trace.push_back(ex::MakeTraceRow(r, route.hd[i], route.views[i], route.codes[i], grids, {}));
    codes.push_back({i, route.codes[i].ids});
  }
  ex::WriteMapPoses(dir + "/map_poses.txt", map);
  ex::WriteLoopsCsv(dir + "/loops.csv", map.loops());
  ex::WriteTraceCsv(dir + "/trace.csv", trace);
  ex::WriteCodesCsv(dir + "/codes.csv", codes);
  cogmap::io::WriteKittiPoses(dir + "/vo_poses.txt", ToCamera(route.dead_reckoning));
  cogmap::io::WriteKittiPoses(dir + "/gt.txt", ToCamera(route.gt));
}

void RunOne(const char* name, const ExpMapOptions& o, const cogmap::expmap::SyntheticRoute& route,
            const std::string& out_dir) {
  const auto t0 = std::chrono::steady_clock::now();
  ExperienceMap map(o);
  for (std::size_t i = 0; i < route.gt.size(); ++i) {
    map.Step(route.odometry[i], route.codes[i], route.views[i], route.hd[i]);
  }
  map.Finish();
  if (!out_dir.empty()) WriteRun(out_dir + "/" + name, map, route);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int correct = 0;
  for (const auto& e : map.loops()) {
    const auto& a = route.gt[e.frame];
    const auto& b = route.gt[e.matched_frame];
    const double d = std::hypot(a.x - b.x, a.y - b.y);
    correct += d <= 10.0;
    if (d > 10.0 && getenv("VERBOSE")) {
      std::printf("  wrong loop frame %llu (%.1f %.1f) -> frame %llu (%.1f %.1f) overlap %.2f\n",
                  (unsigned long long)e.frame, a.x, a.y, (unsigned long long)e.matched_frame, b.x,
                  b.y, e.overlap);
    }
  }
  const auto gt = ToCamera(route.gt);
  const auto ate = cogmap::eval::AbsoluteTrajectoryError(gt, ToCamera(map.FramePoses()),
                                                         cogmap::eval::AlignMode::kSe3);
  std::printf(
      "%-11s vertices %5zu links %5zu loops %4zu (correct %d)  map ATE %.3f m  max %.3f m  %.2f "
      "s\n",
      name, map.vertices().size(), map.links().size(), map.loops().size(), correct, ate.rmse,
      ate.max, secs);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Experience map on a synthetic route: relaxation vs Ceres"};
  cogmap::expmap::SyntheticRouteOptions ro;
  ExpMapOptions o;
  app.add_option("--yaw-bias", ro.yaw_bias_per_m, "rad/m odometry heading drift")
      ->capture_default_str();
  app.add_option("--yaw-noise", ro.yaw_noise, "rad per frame")->capture_default_str();
  app.add_option("--scale-error", ro.scale_error)->capture_default_str();
  app.add_option("--dropout", ro.code_dropout, "share of code units replaced")
      ->capture_default_str();
  app.add_option("--seed", ro.seed)->capture_default_str();
  app.add_option("--cell", ro.cell_m, "place-code cell size, m")->capture_default_str();
  app.add_option("--loop-overlap", o.loop_overlap)->capture_default_str();
  app.add_option("--relax-per-frame", o.relax_iterations_per_frame)->capture_default_str();
  app.add_option("--relax-final", o.relax_iterations_final)->capture_default_str();
  app.add_option("--loop-confirm", o.loop_confirm_frames)->capture_default_str();
  app.add_option("--loop-sigma-yaw-min", o.loop_sigma_yaw_min)->capture_default_str();
  app.add_option("--loop-sigma-xy-min", o.loop_sigma_xy_min)->capture_default_str();
  app.add_option("--odom-sigma-xy-per-m", o.odom_sigma_xy_per_m)->capture_default_str();
  app.add_option("--odom-sigma-yaw-per-m", o.odom_sigma_yaw_per_m)->capture_default_str();
  const auto& losses = cogmap::expmap::LoopLossNames();
  std::string loop_loss = cogmap::config::NameOf(o.loop_loss, losses);
  app.add_option("--loop-loss", loop_loss)
      ->capture_default_str()
      ->check(CLI::IsMember(cogmap::config::Spellings(losses)));
  app.add_option("--loop-loss-scale", o.loop_loss_scale)->capture_default_str();
  app.add_option("--view-sigma-xy", ro.view_sigma_xy, "stated std-dev of the view measurements")
      ->capture_default_str();
  std::string out_dir;
  app.add_option("--write-runs", out_dir, "write run folders DIR/relaxation and DIR/ceres");
  CLI11_PARSE(app, argc, argv);
  o.loop_loss = *cogmap::config::ValueOf(loop_loss, losses);

  const auto route = cogmap::expmap::MakeSyntheticRoute(ro);
  const auto gt = ToCamera(route.gt);
  const auto odo = cogmap::eval::AbsoluteTrajectoryError(gt, ToCamera(route.dead_reckoning),
                                                         cogmap::eval::AlignMode::kSe3);
  std::printf("synthetic route: %zu frames, %.0f m; odometry ATE %.3f m (max %.3f m)\n",
              route.gt.size(), cogmap::eval::PathLength(gt), odo.rmse, odo.max);
  o.optimizer = cogmap::expmap::Optimizer::kRelaxation;
  RunOne("relaxation", o, route, out_dir);
  o.optimizer = cogmap::expmap::Optimizer::kCeres;
  RunOne("ceres", o, route, out_dir);
  return 0;
}
