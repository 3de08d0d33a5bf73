// cogmap-eval: trajectory metrics of an estimate against ground truth (KITTI pose files).
#include <cogmap/eval/metrics.h>
#include <cogmap/io/kitti.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
  CLI::App app{
      "Trajectory metrics: KITTI devkit t_err/r_err, ATE (SE(3)/Sim(3) Umeyama), RPE (evo)"};
  std::string gt_path, est_path;
  bool json = false;
  bool truncate = false;
  cogmap::eval::RpeOptions rpe;
  app.add_option("--gt", gt_path, "ground-truth poses, KITTI format")->required();
  app.add_option("--est", est_path, "estimated poses, KITTI format")->required();
  app.add_flag("--json", json, "print JSON instead of text");
  app.add_option("--rpe-delta", rpe.delta_m, "RPE path length between pair poses, m")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--pairs-from-reference", rpe.pairs_from_reference,
               "select RPE pairs by the ground-truth path (evo --pairs_from_reference)");
  app.add_flag("--truncate", truncate,
               "evaluate the common prefix when the files have different lengths");
  CLI11_PARSE(app, argc, argv);

  try {
    auto gt = cogmap::io::ReadKittiPoses(gt_path);
    auto est = cogmap::io::ReadKittiPoses(est_path);
    if (gt.size() != est.size()) {
      if (!truncate) {
        std::cerr << "error: " << gt_path << " has " << gt.size() << " poses but " << est_path
                  << " has " << est.size() << " (use --truncate to evaluate the common prefix)\n";
        return 2;
      }
      const std::size_t n = std::min(gt.size(), est.size());
      std::cerr << "warning: evaluating the first " << n << " poses only\n";
      gt.resize(n);
      est.resize(n);
    }
    if (gt.size() < 3) {
      std::cerr << "error: " << gt_path << " / " << est_path << ": need at least 3 poses, got "
                << gt.size() << "\n";
      return 2;
    }
    const auto result = cogmap::eval::Evaluate(gt, est, rpe);
    if (json) {
      auto j = cogmap::eval::ToJson(result);
      j["gt"] = gt_path;
      j["est"] = est_path;
      std::cout << cogmap::eval::DumpJson(j) << "\n";
    } else {
      std::cout << "gt  " << gt_path << "\nest " << est_path << "\n"
                << cogmap::eval::ToText(result);
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
