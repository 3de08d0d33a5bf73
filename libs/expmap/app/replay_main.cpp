// cogmap-expmap-replay: re-runs the experience map offline on the recorded inputs of a run
// folder (vo_poses.txt for odometry, codes.csv for the place codes, trace.csv for the views and
// their verified measurements),
// with other options: tuning and optimiser comparisons in seconds instead of a whole run.
// --out writes a run folder (map_poses.txt, loops.csv, trace.csv with the replayed vertices,
// the recorded vo_poses.txt and codes.csv) that `cogmap report --run` scores.
#include <cogmap/config/reader.h>
#include <cogmap/config/shipped.h>
#include <cogmap/eval/metrics.h>
#include <cogmap/expmap/experience_map.h>
#include <cogmap/expmap/outputs.h>
#include <cogmap/io/kitti.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>

using namespace cogmap;

int main(int argc, char** argv) {
  std::string run, config, out, gt;
  std::vector<std::string> sets;
  CLI::App app{"cogmap-expmap-replay: the experience map on a run's recorded inputs"};
  app.add_option("--run", run, "run folder (vo_poses.txt, codes.csv, trace.csv)")->required();
  app.add_option("--config", config,
                 "system config (expmap section; default: the shipped config/default.yaml, as "
                 "cogmap run uses)");
  app.add_option("--set", sets, "override: KEY=VALUE of the expmap section");
  app.add_option("--out", out, "write map_poses.txt and loops.csv here");
  app.add_option("--gt", gt, "ground truth: print map ATE and wrong closures");
  CLI11_PARSE(app, argc, argv);
  try {
    std::string yaml;
    for (const auto& s : sets) {
      const auto eq = s.find('=');
      if (eq == std::string::npos) throw std::runtime_error("--set expects KEY=VALUE: " + s);
      yaml += s.substr(0, eq) + ": " + s.substr(eq + 1) + "\n";
    }
    if (config.empty()) config = config::ShippedSystemConfigFor("cogmap-expmap-replay", "expmap");
    expmap::ExpMapOptions o = config::ParseSection<expmap::ExpMapOptions>(config, "expmap");
    if (!yaml.empty()) {
      config::Reader r = config::Reader::FromString(yaml, "--set");
      ReadOptions(r, &o);
      r.Check();
    }
    const auto vo = io::ReadKittiPoses(run + "/vo_poses.txt");
    const auto codes = expmap::ReadCodesCsv(run + "/codes.csv");
    const auto trace = expmap::ReadTraceCsv(run + "/trace.csv");
    if (codes.size() != vo.size() || trace.size() != vo.size()) {
      throw std::runtime_error(run + ": vo_poses, codes and trace differ in length");
    }
    expmap::ExperienceMap map(o);
    std::vector<expmap::TraceRow> replayed = trace;
    for (std::size_t i = 0; i < vo.size(); ++i) {
      Odometry odo;
      odo.frame_seq = i;
      odo.dt = 0.1;
      odo.T_prev_cur = i ? vo[i - 1].inverse() * vo[i] : Eigen::Isometry3d::Identity();
      PlaceCode code;
      code.frame_seq = i;
      code.ids = codes[i].ids;
      // The view as the live map saw it: its measurement exactly as recorded (%.17g).
      const ViewActivation view = expmap::ViewFromTraceRow(trace[i]);
      HdState hd;
      replayed[i].vertex = map.Step(odo, code, view, expmap::MeasurementFromTraceRow(trace[i]),
                                    expmap::BoundaryFromTraceRow(trace[i]), hd)
                               .vertex;
    }
    map.Finish();
    if (!out.empty()) {
      std::filesystem::create_directories(out);
      expmap::WriteMapPoses(out + "/map_poses.txt", map);
      expmap::WriteLoopsCsv(out + "/loops.csv", map.loops());
      expmap::WriteBoundaryGateCsv(out + "/bvc_gate.csv", map.boundary_gate_checks());
      // With the recorded inputs and the replayed vertices the folder is a run that
      // cogmap-report can score (revisits need each frame's vertex).
      expmap::WriteTraceCsv(out + "/trace.csv", replayed);
      for (const char* f : {"vo_poses.txt", "codes.csv"}) {
        std::filesystem::copy_file(run + "/" + f, out + "/" + f,
                                   std::filesystem::copy_options::overwrite_existing);
      }
    }
    std::size_t wrong = 0;
    double ate = 0;
    if (!gt.empty()) {
      const auto truth = io::ReadKittiPoses(gt);
      for (const auto& l : map.loops()) {
        if ((truth[l.frame].translation() - truth[l.matched_frame].translation()).norm() > 10.0)
          ++wrong;
      }
      ate = eval::AbsoluteTrajectoryError(truth, expmap::MapPosesCamera(map), eval::AlignMode::kSe3)
                .rmse;
    }
    std::printf(
        "vertices %zu  loops %zu  wrong %zu  map ATE SE(3) %.3f m  BVC gate refused %zu of %zu\n",
        map.vertices().size(), map.loops().size(), wrong, ate, map.boundary_gate_refusals(),
        map.boundary_gate_checks().size());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cogmap-expmap-replay: %s\n", e.what());
    return 1;
  }
}
