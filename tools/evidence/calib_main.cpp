// Calibration after revisit, end to end (the paper's "Calibration from Local View Cells",
// Fig. 6): the local view cells run on the left images of a KITTI-layout dataset with ground
// truth; the real HD network and the three grid modules (libs/hd, libs/grid, the same Step()
// the services call, which store a snapshot in their calib::SnapshotTable on a novel view and
// inject it when the view recurs) integrate noisy oracle odometry, once with the view
// activations and once without (view = nullptr). Prints HD heading error and grid sheet
// correlation with the first visit, per revisit stretch and per re-activation event, and writes
//   <png-dir>/calib_hd_error.png        HD heading error vs frame, with / without calibration
//   <png-dir>/calib_grid_revisit.png    grid sheets at a first visit and at its revisit
//
// Revisits are place revisits (core/revisits.h): --radius defaults to kPlaceRevisitRadiusM.
//
//   cogmap-evidence-calib --dataset data/synth00 [--frames N] [--localview-config FILE]
//     [--hd-config FILE] [--grid-config FILE] [--v-noise 0.2] [--omega-noise 0.02]
//     [--v-scale 1.03] [--omega-bias 0.002] [--seed 1] [--png-dir docs] [--csv F]
#include <cogmap/core/planar.h>
#include <cogmap/core/revisits.h>
#include <cogmap/evidence/evidence.h>
#include <cogmap/grid/grid_module.h>
#include <cogmap/hd/hd_network.h>
#include <cogmap/io/kitti.h>
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/oracle/oracle_odometry.h>
#include <cogmap/plot/figure.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

namespace cogmap {
namespace {

constexpr int kModules = 3;

struct Args {
  std::string dataset, lv_config = "config/localview.yaml", hd_config = "config/hd.yaml",
                       grid_config = "config/grid.yaml", png_dir = "docs", csv;
  std::size_t frames = 0;
  double v_noise = 0.2, omega_noise = 0.02, v_scale = 1.03, omega_bias = 0.002;
  std::uint64_t seed = 1;
  int gap = kRevisitMinGapFrames;
  double radius = kPlaceRevisitRadiusM;
};

// What one run of the networks leaves behind, per frame.
struct Trace {
  std::vector<double> hd_error;  // rad, HD heading - true yaw (wrapped)
  std::vector<std::array<std::vector<float>, kModules>> sheets;
  std::vector<bool> hd_calibrated;
};

Trace RunNetworks(const hd::HdOptions& ho, const grid::GridOptions& go,
                  const std::vector<Odometry>& odo, const std::vector<ViewActivation>* views,
                  const std::vector<double>& true_yaw) {
  hd::HdNetwork hd(ho);
  std::vector<grid::GridModule> grids;
  for (int m = 0; m < kModules; ++m) grids.emplace_back(go, m);
  Trace t;
  for (std::size_t f = 0; f < odo.size(); ++f) {
    const ViewActivation* v = views ? &(*views)[f] : nullptr;
    const HdState h = hd.Step(odo[f], v);
    t.hd_error.push_back(WrapAngle(h.heading - true_yaw[f]));
    t.hd_calibrated.push_back(h.calibrated);
    std::array<std::vector<float>, kModules> s;
    for (int m = 0; m < kModules; ++m) s[m] = grids[m].Step(odo[f], h.heading, v).sheet;
    t.sheets.push_back(std::move(s));
  }
  return t;
}

double Correlation(const std::vector<float>& a, const std::vector<float>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= n, mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

using evidence::Stretch;
std::vector<Stretch> Stretches(const std::vector<int>& nearest) {
  std::vector<std::size_t> revisits;
  for (std::size_t i = 0; i < nearest.size(); ++i)
    if (nearest[i] >= 0) revisits.push_back(i);
  return evidence::RevisitStretches(revisits, evidence::kStretchGap);
}

cv::Mat SheetImage(const std::vector<float>& sheet, int n, int scale, const std::string& label) {
  plot::HeatMapOptions heat;  // 0 .. the sheet's maximum, theta_y up as in the paper's panels
  heat.range = plot::HeatMapOptions::Range::kZeroMax;
  heat.flip_vertical = true;
  heat.cell_width = heat.cell_height = scale;
  const cv::Mat color = plot::HeatMap(sheet.data(), n, n, heat);
  cv::Mat panel(color.rows + 24, color.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  color.copyTo(panel(cv::Rect(0, 24, color.cols, color.rows)));
  cv::putText(panel, label, cv::Point(4, 17), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0),
              1, cv::LINE_AA);
  return panel;
}

void WriteRevisitFigure(const Trace& with, const Trace& without, std::size_t first,
                        std::size_t revisit, int n, const std::string& path) {
  std::vector<cv::Mat> rows;
  for (int m = 0; m < kModules; ++m) {
    const auto& a = with.sheets[first][m];
    char l1[96], l2[96], l3[96];
    std::snprintf(l1, sizeof(l1), "module %d first visit f%zu", m, first);
    std::snprintf(l2, sizeof(l2), "revisit f%zu calibrated r=%.2f", revisit,
                  Correlation(with.sheets[revisit][m], a));
    std::snprintf(l3, sizeof(l3), "revisit f%zu uncalibrated r=%.2f", revisit,
                  Correlation(without.sheets[revisit][m], without.sheets[first][m]));
    std::vector<cv::Mat> cols{SheetImage(a, n, 12, l1),
                              SheetImage(with.sheets[revisit][m], n, 12, l2),
                              SheetImage(without.sheets[revisit][m], n, 12, l3)};
    // Without calibration the first visit is the same frame of the other run: show that too
    // would be redundant (both runs are identical up to the first re-activation).
    cv::Mat row;
    std::vector<cv::Mat> padded;
    for (const cv::Mat& c : cols) {
      cv::Mat p;
      cv::copyMakeBorder(c, p, 4, 4, 4, 4, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
      padded.push_back(p);
    }
    cv::hconcat(padded, row);
    rows.push_back(row);
  }
  cv::Mat img;
  cv::vconcat(rows, img);
  cv::imwrite(path, img);
}

int Main(const Args& a) {
  const auto lo = config::ParseFile<localview::LocalViewOptions>(a.lv_config);
  const auto ho = config::ParseFile<hd::HdOptions>(a.hd_config);
  const auto go = config::ParseFile<grid::GridOptions>(a.grid_config);
  io::KittiDataset ds(a.dataset);
  if (!ds.has_poses()) throw std::runtime_error(a.dataset + ": no poses.txt");
  const std::size_t n = a.frames ? std::min(a.frames, ds.size()) : ds.size();
  std::vector<Eigen::Isometry3d> poses(ds.poses().begin(), ds.poses().begin() + n);
  std::vector<double> times(ds.times().begin(),
                            ds.times().begin() + std::min(n, ds.times().size()));

  // Local view cells on the images (independent of the networks: computed once).
  localview::LocalViewCells cells(lo);
  std::vector<ViewActivation> views;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t t_ns = std::llround((i < times.size() ? times[i] : 0.1 * i) * 1e9);
    const io::StereoPair pair = ds.Load(i);
    views.push_back(cells.Step(localview::StereoView{i, t_ns, pair.left, pair.right, ds.calib()}));
  }
  // Noisy odometry: the oracle's white noise plus a speed scale error and a yaw-rate bias (the
  // systematic errors a real VO has, which make path integration drift).
  oracle::OracleOptions oo;
  oo.v_noise = a.v_noise;
  oo.omega_noise = a.omega_noise;
  oo.seed = a.seed;
  std::vector<Odometry> odo = oracle::OracleSequence(poses, times, oo);
  for (Odometry& o : odo) {
    if (o.status != OdometryStatus::kOk) continue;
    o.v *= a.v_scale;
    o.omega += a.omega_bias;
  }
  std::vector<Pose2> truth;
  std::vector<double> yaw;
  const Pose2 p0 = PlanarFromCamera(poses[0]);
  double unwrapped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    truth.push_back(PlanarFromCamera(poses[i]));
    if (i) unwrapped += WrapAngle(truth[i].yaw - truth[i - 1].yaw);
    yaw.push_back(p0.yaw + unwrapped);
  }
  const Trace with = RunNetworks(ho, go, odo, &views, yaw);
  const Trace without = RunNetworks(ho, go, odo, nullptr, yaw);

  std::size_t reacts = 0, novel = 0;
  for (const ViewActivation& v : views) reacts += v.valid && !v.novel, novel += v.valid && v.novel;
  std::printf(
      "%s: %zu frames, %zu view cells, %zu re-activations; odometry: oracle + N(0, %.2f m/s) "
      "x %.3f, omega + N(0, %.3f rad/s) + %.4f rad/s, seed %llu\n",
      a.dataset.c_str(), n, novel, reacts, a.v_noise, a.v_scale, a.omega_noise, a.omega_bias,
      static_cast<unsigned long long>(a.seed));
  auto rms = [](const std::vector<double>& e, std::size_t b, std::size_t end) {
    double s = 0;
    for (std::size_t i = b; i < end; ++i) s += e[i] * e[i];
    return std::sqrt(s / std::max<std::size_t>(1, end - b)) * 180 / M_PI;
  };
  std::printf("HD heading error RMS over the run: calibrated %.2f deg, uncalibrated %.2f deg\n",
              rms(with.hd_error, 0, n), rms(without.hd_error, 0, n));

  // Per revisit stretch: HD error and sheet correlation with the nearest earlier frame.
  const std::vector<int> nearest = NearestEarlierWithin(truth, a.gap, a.radius);
  const std::vector<Stretch> st = Stretches(nearest);
  std::printf("%-14s %6s %6s | %9s %9s | %s\n", "stretch", "frames", "react", "HD_cal", "HD_uncal",
              "sheet corr with first visit, module 0/1/2: calibrated | uncalibrated");
  for (const Stretch& s : st) {
    std::size_t count = 0, r = 0;
    std::array<double, kModules> cw{}, cu{};
    for (std::size_t i = s.first; i <= s.last; ++i) {
      if (nearest[i] < 0) continue;
      ++count;
      r += views[i].valid && !views[i].novel;
      for (int m = 0; m < kModules; ++m) {
        cw[m] += Correlation(with.sheets[i][m], with.sheets[nearest[i]][m]);
        cu[m] += Correlation(without.sheets[i][m], without.sheets[nearest[i]][m]);
      }
    }
    std::printf("%5zu-%-8zu %6zu %6zu | %8.2f° %8.2f° | %5.2f %5.2f %5.2f | %5.2f %5.2f %5.2f\n",
                s.first, s.last, count, r, rms(with.hd_error, s.first, s.last + 1),
                rms(without.hd_error, s.first, s.last + 1), cw[0] / count, cw[1] / count,
                cw[2] / count, cu[0] / count, cu[1] / count, cu[2] / count);
  }

  // Re-activation events: the first re-activation after >= 20 frames without one.
  std::printf("re-activation events (|HD error| frame before -> frame of -> 10 frames after):\n");
  std::size_t last_react = 0, events = 0;
  double before_sum = 0, after_sum = 0, later_sum = 0, unc_sum = 0;
  for (std::size_t i = 1; i < n; ++i) {
    if (!views[i].valid || views[i].novel) continue;
    const bool event = events == 0 ? true : i > last_react + 20;
    last_react = i;
    if (!event) continue;
    ++events;
    const std::size_t later = std::min(n - 1, i + 10);
    const double b = std::abs(with.hd_error[i - 1]) * 180 / M_PI;
    const double af = std::abs(with.hd_error[i]) * 180 / M_PI;
    const double lt = std::abs(with.hd_error[later]) * 180 / M_PI;
    const double u = std::abs(without.hd_error[later]) * 180 / M_PI;
    before_sum += b, after_sum += af, later_sum += lt, unc_sum += u;
    std::printf("  frame %4zu (cell of frame %4llu): %6.2f -> %6.2f -> %6.2f deg (uncal %6.2f)\n",
                i,
                static_cast<unsigned long long>(std::find_if(views.begin(), views.end(),
                                                             [&](const ViewActivation& v) {
                                                               return v.valid && v.novel &&
                                                                      v.view_id == views[i].view_id;
                                                             })
                                                    ->frame_seq),
                b, af, lt, u);
  }
  if (events)
    std::printf("  mean over %zu events: %.2f -> %.2f -> %.2f deg (uncalibrated +10: %.2f)\n",
                events, before_sum / events, after_sum / events, later_sum / events,
                unc_sum / events);

  // Figures. HD error vs frame.
  plot::Figure fig(1100, 420, "HD heading error, synthetic KITTI 00, noisy oracle odometry");
  fig.XLabel("frame");
  fig.YLabel("heading error (deg)");
  std::vector<double> x, ew, eu, rx, ry;
  for (std::size_t i = 0; i < n; ++i) {
    x.push_back(static_cast<double>(i));
    ew.push_back(with.hd_error[i] * 180 / M_PI);
    eu.push_back(without.hd_error[i] * 180 / M_PI);
    if (views[i].valid && !views[i].novel) rx.push_back(static_cast<double>(i)), ry.push_back(0);
  }
  fig.Line(x, ew, plot::kBlue, 2, "with local-view calibration");
  fig.Line(x, eu, plot::kRed, 1, "without calibration");
  fig.Scatter(rx, ry, plot::kGreen, 2, "view re-activation");
  fig.Save(a.png_dir + "/calib_hd_error.png");
  // Grid sheets: a revisit frame in the longest stretch after 10 consecutive re-activations.
  std::size_t pick = 0, run = 0;
  std::size_t longest = 0;
  for (std::size_t s = 1; s < st.size(); ++s)
    if (st[s].last - st[s].first > st[longest].last - st[longest].first) longest = s;
  if (!st.empty()) {
    for (std::size_t i = st[longest].first; i <= st[longest].last && !pick; ++i) {
      run = views[i].valid && !views[i].novel ? run + 1 : 0;
      if (run >= 10 && nearest[i] >= 0) pick = i;
    }
  }
  if (pick) {
    WriteRevisitFigure(with, without, static_cast<std::size_t>(nearest[pick]), pick, go.n_theta,
                       a.png_dir + "/calib_grid_revisit.png");
    std::printf(
        "figures: %s/calib_hd_error.png, %s/calib_grid_revisit.png (first visit %d, "
        "revisit %zu)\n",
        a.png_dir.c_str(), a.png_dir.c_str(), nearest[pick], pick);
  }
  if (!a.csv.empty()) {
    std::ofstream csv(a.csv);
    csv << "frame,view_id,novel,valid,nearest_earlier,hd_err_cal_deg,hd_err_uncal_deg";
    for (int m = 0; m < kModules; ++m) csv << ",corr" << m << "_cal,corr" << m << "_uncal";
    csv << "\n";
    for (std::size_t i = 0; i < n; ++i) {
      csv << i << "," << views[i].view_id << "," << views[i].novel << "," << views[i].valid << ","
          << nearest[i] << "," << with.hd_error[i] * 180 / M_PI << ","
          << without.hd_error[i] * 180 / M_PI;
      for (int m = 0; m < kModules; ++m) {
        if (nearest[i] < 0) {
          csv << ",,";
          continue;
        }
        csv << "," << Correlation(with.sheets[i][m], with.sheets[nearest[i]][m]) << ","
            << Correlation(without.sheets[i][m], without.sheets[nearest[i]][m]);
      }
      csv << "\n";
    }
  }
  return 0;
}

}  // namespace
}  // namespace cogmap

int main(int argc, char** argv) {
  cogmap::Args a;
  CLI::App app{"HD and grid calibration by local view cells after revisits (paper Fig. 6)"};
  app.add_option("--dataset", a.dataset, "KITTI-layout folder with poses.txt")->required();
  app.add_option("--frames", a.frames, "first N frames (0 = all)");
  app.add_option("--localview-config", a.lv_config);
  app.add_option("--hd-config", a.hd_config);
  app.add_option("--grid-config", a.grid_config);
  app.add_option("--v-noise", a.v_noise, "white noise on v, m/s (oracle v_noise)");
  app.add_option("--omega-noise", a.omega_noise, "white noise on omega, rad/s (oracle)");
  app.add_option("--v-scale", a.v_scale, "speed scale error (odometer gain)");
  app.add_option("--omega-bias", a.omega_bias, "yaw-rate bias, rad/s");
  app.add_option("--seed", a.seed);
  app.add_option("--png-dir", a.png_dir);
  app.add_option("--csv", a.csv, "per-frame CSV");
  app.add_option("--gap", a.gap, "frames between a revisit and the earlier visit");
  app.add_option("--radius", a.radius, "metres: revisit radius");
  CLI11_PARSE(app, argc, argv);
  return cogmap::evidence::ReportErrors("cogmap-evidence-calib", [&] { return cogmap::Main(a); });
}
