// Evidence for the grid-by-velocity modules (run by hand; numbers go into config/grid.yaml):
//   cogmap-evidence-grid sweep   speed gain vs V (several headings) per module and time
//                                compression
//   cogmap-evidence-grid drift   lattice drift with no input
//   cogmap-evidence-grid kitti   oracle odometry along a KITTI pose file: phase advance vs
//                                distance, decoded displacement error, measured spacings; PNGs.
#include <cogmap/core/planar.h>
#include <cogmap/evidence/evidence.h>
#include <cogmap/grid/grid_module.h>
#include <cogmap/io/kitti.h>
#include <cogmap/oracle/oracle_odometry.h>
#include <cogmap/plot/figure.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace cogmap::grid {
namespace {

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

GridOptions LoadOptions(const std::string& path) {
  return path.empty() ? GridOptions{} : config::ParseFile<GridOptions>(path);
}

// Tracks unwrapped lattice phases of one module.
struct PhaseTrack {
  double px = 0, py = 0, ux = 0, uy = 0;
  void Reset(double x, double y) { px = x, py = y, ux = uy = 0; }
  void Add(double x, double y) {
    ux += Wrap(x - px);
    uy += Wrap(y - py);
    px = x;
    py = y;
  }
};

int Sweep(const GridOptions& base, const std::vector<double>& betas) {
  const std::vector<double> speeds{0.5, 1, 2, 3, 5, 8, 12, 16, 20, 25};
  const std::vector<double> headings{0.0, 0.6, 1.9, -2.5};
  std::printf("module beta V  gain_min gain_max dir_err_max_deg\n");
  for (int mi = 0; mi < static_cast<int>(base.modules.size()); ++mi) {
    for (double beta : betas) {
      GridOptions o = base;
      if (beta > 0) o.modules[mi].time_compression = beta;
      GridModule g(o, mi);
      for (double v : speeds) {
        double gmin = 1e9, gmax = -1e9, dmax = 0;
        for (double h : headings) {
          Odometry odo;
          odo.dt = 0.1;
          odo.v = v;
          for (int f = 0; f < 3; ++f) g.Step(odo, h, nullptr);
          PhaseTrack t;
          t.Reset(g.phase_x(), g.phase_y());
          // At least 40 m: averages the ripple of the sampled lattice within one unit.
          const int frames = std::max(20, static_cast<int>(std::ceil(40.0 / (v * 0.1))));
          for (int f = 0; f < frames; ++f) {
            const GridState s = g.Step(odo, h, nullptr);
            t.Add(s.phase_x, s.phase_y);
          }
          const double dx = t.ux * g.spacing() / (2 * M_PI), dy = t.uy * g.spacing() / (2 * M_PI);
          const double along = dx * std::cos(h) + dy * std::sin(h);
          const double gain = along / (v * frames * 0.1);
          gmin = std::min(gmin, gain);
          gmax = std::max(gmax, gain);
          dmax = std::max(dmax, std::abs(Wrap(std::atan2(dy, dx) - h)) * 180 / M_PI);
        }
        std::printf("%d %.2f %5.2f %.4f %.4f %.2f\n", mi, o.modules[mi].time_compression, v, gmin,
                    gmax, dmax);
      }
    }
  }
  return 0;
}

int Drift(const GridOptions& o, double seconds) {
  for (int mi = 0; mi < static_cast<int>(o.modules.size()); ++mi) {
    GridModule g(o, mi);
    Odometry odo;
    odo.dt = 0.1;
    PhaseTrack t;
    t.Reset(g.phase_x(), g.phase_y());
    double at10 = 0;
    const int frames = static_cast<int>(seconds / 0.1);
    for (int f = 0; f < frames; ++f) {
      const GridState s = g.Step(odo, 0.0, nullptr);
      t.Add(s.phase_x, s.phase_y);
      if (f == 99) at10 = std::hypot(t.ux, t.uy);
    }
    // One spatial unit = 2 pi / n_theta of theta = 2 pi k / n_theta of lattice phase.
    const double unit = 2 * M_PI * o.k / o.n_theta;
    std::printf(
        "module %d: drift after 10 s %.5f rad (%.4f units), after %.0f s %.5f rad "
        "(%.4f units)\n",
        mi, at10, at10 / unit, seconds, std::hypot(t.ux, t.uy), std::hypot(t.ux, t.uy) / unit);
  }
  return 0;
}

// One sheet, theta_y up: colour-mapped over its own min..max (or a given range), cell x cell px.
cv::Mat Heat(const float* a, int n, int cell, plot::HeatMapOptions::Range range, double hi = 1.0) {
  plot::HeatMapOptions o;
  o.range = range;
  o.hi = hi;
  o.flip_vertical = true;
  o.cell_width = o.cell_height = cell;
  return plot::HeatMap(a, n, n, o);
}

void Label(cv::Mat* img, const std::string& text, cv::Point at) {
  cv::putText(*img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

// Conjunctive slices: a 7x7 mosaic of the 20x20 sheets m(theta | nu), nu_y up, one colour scale.
void WriteConjunctive(const GridModule& g, const std::string& path) {
  const int N = g.options().n_theta, nn = g.options().n_nu, cell = 6, gap = 4;
  const auto& m = g.Activity();
  const float hi = *std::max_element(m.begin(), m.end());
  const int side = N * cell;
  cv::Mat img(nn * (side + gap) + 30, nn * (side + gap), CV_8UC3, cv::Scalar(255, 255, 255));
  for (int vy = 0; vy < nn; ++vy) {
    for (int vx = 0; vx < nn; ++vx) {
      // One colour scale for all slices: 0 .. the global maximum.
      Heat(m.data() + (vy * nn + vx) * N * N, N, cell, plot::HeatMapOptions::Range::kFixed, hi)
          .copyTo(img(cv::Rect(vx * (side + gap), 30 + (nn - 1 - vy) * (side + gap), side, side)));
    }
  }
  Label(&img, "module " + std::to_string(g.module_index()) + ": m(theta | nu), nu_x right, nu_y up",
        cv::Point(5, 20));
  cv::imwrite(path, img);
}

void WriteSheets(const std::vector<GridModule>& mods, const std::string& path) {
  const int N = mods[0].options().n_theta, cell = 12, side = N * cell, gap = 10;
  cv::Mat img(side + 30, static_cast<int>(mods.size()) * (side + gap), CV_8UC3,
              cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < mods.size(); ++i) {
    const std::vector<float> sheet = mods[i].Sheet();
    Heat(sheet.data(), N, cell, plot::HeatMapOptions::Range::kMinMax)
        .copyTo(img(cv::Rect(i * (side + gap), 30, side, side)));
    std::ostringstream label;
    label << "grid " << i << " (S=" << mods[i].spacing() << " m)";
    Label(&img, label.str(), cv::Point(i * (side + gap) + 5, 20));
  }
  cv::imwrite(path, img);
}

// Decoded displacement of each module vs the true path.
void WritePaths(const std::vector<std::vector<Eigen::Vector2d>>& paths,
                const std::vector<Eigen::Vector2d>& truth, const std::string& path) {
  double lo_x = 1e9, hi_x = -1e9, lo_y = 1e9, hi_y = -1e9;
  for (const auto& p : truth) {
    lo_x = std::min(lo_x, p.x()), hi_x = std::max(hi_x, p.x());
    lo_y = std::min(lo_y, p.y()), hi_y = std::max(hi_y, p.y());
  }
  const double pad = 20, span = std::max(hi_x - lo_x, hi_y - lo_y) + 2 * pad;
  const int size = 700;
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>((p.x() - lo_x + pad) / span * size),
                     size - static_cast<int>((p.y() - lo_y + pad) / span * size));
  };
  const cv::Scalar colors[] = {{0, 0, 255}, {0, 160, 0}, {255, 0, 0}};
  for (std::size_t i = 1; i < truth.size(); ++i) {
    cv::line(img, px(truth[i - 1]), px(truth[i]), cv::Scalar(0, 0, 0), 3);
  }
  for (std::size_t m = 0; m < paths.size(); ++m) {
    for (std::size_t i = 1; i < paths[m].size(); ++i) {
      cv::line(img, px(paths[m][i - 1]), px(paths[m][i]), colors[m % 3], 1, cv::LINE_AA);
    }
    Label(&img, "grid " + std::to_string(m) + " decoded", cv::Point(10, 40 + 20 * m));
  }
  Label(&img, "truth (black): KITTI 00 oracle, planar X right, Y up", cv::Point(10, 20));
  cv::imwrite(path, img);
}

int Kitti(const GridOptions& o, const std::string& poses_path, const std::string& times_path,
          int frames, const std::string& png_dir, const std::string& csv) {
  io::Poses poses = io::ReadKittiPoses(poses_path);
  std::vector<double> times = io::ReadTimes(times_path);
  const std::size_t n = std::min<std::size_t>(frames, poses.size());
  poses.resize(n);
  times.resize(std::min(times.size(), n));
  const std::vector<Odometry> odo = oracle::OracleSequence(poses, times, oracle::OracleOptions{});
  std::vector<GridModule> mods;
  for (int i = 0; i < static_cast<int>(o.modules.size()); ++i) mods.emplace_back(o, i);
  std::vector<PhaseTrack> track(mods.size());
  for (std::size_t i = 0; i < mods.size(); ++i)
    track[i].Reset(mods[i].phase_x(), mods[i].phase_y());
  const Pose2 start = PlanarFromCamera(poses[0]);
  double heading = start.yaw, distance = 0;
  std::vector<Eigen::Vector2d> truth;
  std::vector<std::vector<Eigen::Vector2d>> phases(mods.size());
  std::vector<double> dist;
  std::ofstream out(csv);
  out << "frame,distance,true_dx,true_dy";
  for (std::size_t i = 0; i < mods.size(); ++i) out << ",g" << i << "_ux,g" << i << "_uy";
  out << "\n";
  std::size_t snapshot_frame = 0;
  for (std::size_t f = 0; f < n; ++f) {
    heading += odo[f].omega * odo[f].dt;  // integrated true yaw (stands in for the HD output)
    distance += std::abs(odo[f].v) * odo[f].dt;
    const Pose2 p = PlanarFromCamera(poses[f]);
    truth.emplace_back(p.x - start.x, p.y - start.y);
    dist.push_back(distance);
    out << f << "," << distance << "," << truth.back().x() << "," << truth.back().y();
    for (std::size_t i = 0; i < mods.size(); ++i) {
      const GridState s = mods[i].Step(odo[f], heading, nullptr);
      track[i].Add(s.phase_x, s.phase_y);
      phases[i].emplace_back(track[i].ux, track[i].uy);
      out << "," << track[i].ux << "," << track[i].uy;
    }
    out << "\n";
    // Figures at a frame where the car drives fast (the velocity bump is off centre).
    if (snapshot_frame == 0 && odo[f].v > 10.0 && f > 50) {
      snapshot_frame = f;
      for (std::size_t i = 0; i < mods.size(); ++i) {
        WriteConjunctive(mods[i], png_dir + "/grid_conjunctive_" + std::to_string(i) + ".png");
      }
      WriteSheets(mods, png_dir + "/grid_sheets.png");
    }
  }
  std::printf("KITTI %s, %zu frames, %.1f m, oracle odometry, heading = integrated true yaw\n",
              poses_path.c_str(), n, distance);
  std::printf("figures of frame %zu (v = %.1f m/s) in %s\n", snapshot_frame, odo[snapshot_frame].v,
              png_dir.c_str());
  std::vector<std::vector<Eigen::Vector2d>> decoded(mods.size());
  for (std::size_t i = 0; i < mods.size(); ++i) {
    // Phase path length vs distance; measured spacing = least-squares scale phase -> metres.
    double num = 0, den = 0, plen = 0;
    for (std::size_t f = 0; f < n; ++f) {
      num += phases[i][f].dot(truth[f]);
      den += phases[i][f].squaredNorm();
      if (f) plen += (phases[i][f] - phases[i][f - 1]).norm();
    }
    const double scale_fit = num / den;
    const double spacing_fit = scale_fit * 2 * M_PI;
    const double scale_design = mods[i].spacing() / (2 * M_PI);
    double e_design = 0, e_fit = 0, e_max = 0;
    for (std::size_t f = 0; f < n; ++f) {
      const double ed = (phases[i][f] * scale_design - truth[f]).norm();
      e_design += ed * ed;
      e_fit += (phases[i][f] * scale_fit - truth[f]).squaredNorm();
      e_max = std::max(e_max, ed);
      decoded[i].push_back(phases[i][f] * scale_design);
    }
    std::printf(
        "module %zu: S %.2f m | phase path %.2f rad per %.1f m = %.4f rad/m (design "
        "%.4f) | measured spacing %.2f m | decoded displacement RMS %.2f m (max %.2f) "
        "with S, %.2f m with measured spacing\n",
        i, mods[i].spacing(), plen, distance, plen / distance, 2 * M_PI / mods[i].spacing(),
        spacing_fit, std::sqrt(e_design / n), e_max, std::sqrt(e_fit / n));
    if (i > 0) {
      // printed below as ratios
    }
    phases[i].push_back(Eigen::Vector2d(spacing_fit, 0));  // stash for the ratio print
  }
  for (std::size_t i = 1; i < mods.size(); ++i) {
    std::printf("spacing ratio %zu/%zu: %.4f\n", i, i - 1,
                phases[i].back().x() / phases[i - 1].back().x());
  }
  WritePaths(decoded, truth, png_dir + "/grid_kitti00_decoded.png");
  return 0;
}

}  // namespace
}  // namespace cogmap::grid

int main(int argc, char** argv) {
  using namespace cogmap::grid;
  CLI::App app{"Evidence for the grid-by-velocity modules"};
  std::string config;
  app.add_option("--config", config, "grid options YAML (default: built-in defaults)");
  app.require_subcommand(1);
  auto* sweep = app.add_subcommand("sweep", "speed gain vs V per module");
  std::vector<double> betas{0};
  sweep->add_option("--beta", betas, "time compressions to try (0 = the configured one)");
  auto* drift = app.add_subcommand("drift", "drift with no input");
  double seconds = 600;
  drift->add_option("--seconds", seconds, "simulated seconds");
  auto* kitti = app.add_subcommand("kitti", "oracle odometry along KITTI poses");
  const cogmap::evidence::KittiPaths shared = cogmap::evidence::SharedKitti00();
  std::string poses = shared.poses, times = shared.times;
  std::string png_dir = "docs", csv = "/tmp/grid_kitti.csv";
  int frames = 1000;
  kitti->add_option("--poses", poses);
  kitti->add_option("--times", times);
  kitti->add_option("--frames", frames);
  kitti->add_option("--png-dir", png_dir);
  kitti->add_option("--csv", csv);
  CLI11_PARSE(app, argc, argv);
  return cogmap::evidence::ReportErrors("cogmap-evidence-grid", [&] {
    const GridOptions o = LoadOptions(config);
    if (*sweep) return Sweep(o, betas);
    if (*drift) return Drift(o, seconds);
    if (*kitti) return Kitti(o, poses, times, frames, png_dir, csv);
    return 0;
  });
}
