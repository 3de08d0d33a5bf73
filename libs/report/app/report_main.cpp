// cogmap-report: metrics.json and report/*.png for a run folder with ground truth.
#include <cogmap/report/report.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <exception>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"Write metrics.json and report/*.png for a cogmap run folder"};
  std::string run, gt, config;
  bool no_figures = false;
  double hd_pref_deg = 0.0;
  cogmap::report::ReportOptions o;
  app.add_option("--run", run, "run output folder (vo_poses.txt, map_poses.txt, loops.csv, ...)")
      ->required();
  app.add_option("--gt", gt, "ground-truth poses, KITTI format")->required();
  app.add_option("--config", config, "YAML with a 'report' section (ReportOptions)");
  app.add_flag("--no-figures", no_figures, "metrics.json only");
  app.add_option("--hd-preferred-deg", hd_pref_deg, "preferred direction of the plotted HD unit");
  app.add_option("--grid-module", o.grid_module, "module of the plotted grid unit")
      ->check(CLI::Range(0, 2));
  app.add_option("--place-unit", o.place_unit, "plotted place unit (-1: most often active)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (!config.empty())
      o = cogmap::config::ParseSection<cogmap::report::ReportOptions>(config, "report");
    if (app.count("--hd-preferred-deg")) o.hd_preferred_rad = hd_pref_deg * M_PI / 180.0;
    if (no_figures) o.figures = false;
    const auto j = cogmap::report::WriteRunReport(run, gt, o);
    std::cout << cogmap::eval::DumpJson(j) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
