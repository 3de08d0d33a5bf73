// Evidence for the HD-by-velocity network (issue 4), run by hand; prints a report and writes
// PNG figures. Sections:
//   formation  bump formation time from random starts (seeds 1..N)
//   drift      heading drift with no input over a long simulated time
//   speed      measured bump speed vs V (speed law)
//   substep    heading vs max_substep on the KITTI trajectory (convergence)
//   kitti      oracle odometry along poses/00.txt: heading RMS error vs integrated yaw
//   calib      displacement / injection strength / frames sweep (the paper's Fig. 6)
//   figures    docs/hd_activity.png (like Fig. 4 A1/A2), docs/hd_formation.png
#include <cogmap/core/planar.h>
#include <cogmap/evidence/evidence.h>
#include <cogmap/hd/hd_network.h>
#include <cogmap/io/kitti.h>
#include <cogmap/oracle/oracle_odometry.h>
#include <cogmap/plot/figure.h>
#include <hd_network_internal.h>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

namespace {

using cogmap::WrapAngle;
using cogmap::hd::HdNetwork;
using cogmap::hd::HdNetworkAccess;
using cogmap::hd::HdOptions;
constexpr double kDeg = M_PI / 180.0;

struct Args {
  std::string config;
  std::string poses;
  std::string times;
  std::string out_dir = "docs";
  int frames = 1000;
  double drift_seconds = 600.0;
  int formation_seeds = 100;
  std::set<std::string> sections;
};

HdOptions RandomStart(HdOptions o, std::uint64_t seed) {
  o.init_bump_at_zero = false;
  o.settle_time = 0.0;
  o.seed = seed;
  return o;
}

int CountBumps(const std::vector<float>& p) {
  const float peak = *std::max_element(p.begin(), p.end());
  const int n = static_cast<int>(p.size());
  int ups = 0;
  for (int j = 0; j < n; ++j) ups += p[j] > 0.5f * peak && !(p[(j + n - 1) % n] > 0.5f * peak);
  return ups;
}

double Contrast(const std::vector<float>& p) {
  double c = 0, s = 0, sum = 0;
  for (std::size_t j = 0; j < p.size(); ++j) {
    c += p[j] * std::cos(2 * M_PI * j / p.size());
    s += p[j] * std::sin(2 * M_PI * j / p.size());
    sum += p[j];
  }
  return std::hypot(c, s) / sum;
}

// The bump counts as formed when single, with contrast within 1 % of its final value (0.75).
bool Formed(const HdNetwork& net) {
  const auto p = net.ThetaProfile();
  return CountBumps(p) == 1 && Contrast(p) > 0.74;
}

void Formation(const HdOptions& base, int seeds) {
  std::vector<double> times;
  int failed = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    HdNetwork net(RandomStart(base, seed));
    double t = 0.0;
    while (!Formed(net) && t < 2.0) {
      HdNetworkAccess::Integrate(&net, 0.01, 0.0);
      t += 0.01;
    }
    if (Formed(net)) {
      times.push_back(t);
    } else {
      ++failed;
    }
  }
  std::sort(times.begin(), times.end());
  std::printf(
      "[formation] %d random starts: %zu formed one bump (contrast > 0.74), %d failed "
      "within 2 s; time median %.2f s, max %.2f s\n",
      seeds, times.size(), failed, times.empty() ? NAN : times[times.size() / 2],
      times.empty() ? NAN : times.back());
}

void Drift(const HdOptions& base, double seconds) {
  std::printf("[drift] %.0f s simulated, V = 0, no view input (1 theta unit = %.4f rad)\n", seconds,
              2 * M_PI / base.n_theta);
  for (int seed = 0; seed <= 4; ++seed) {
    // seed 0: the default start (bump at 0); others: random starts, bump formed in 1 s.
    HdNetwork net(seed == 0 ? base : RandomStart(base, seed));
    HdNetworkAccess::Integrate(&net, 1.0, 0.0);
    const double start = net.Heading();
    double prev = start, total = 0.0, at10 = 0, at100 = 0, max_abs = 0;
    for (int s = 1; s <= static_cast<int>(seconds); ++s) {
      HdNetworkAccess::Integrate(&net, 1.0, 0.0);
      total += WrapAngle(net.Heading() - prev);
      prev = net.Heading();
      max_abs = std::max(max_abs, std::abs(total));
      if (s == 10) at10 = total;
      if (s == 100) at100 = total;
    }
    std::printf(
        "  %s: drift after 10 s %+.2e, 100 s %+.2e, %.0f s %+.2e rad (%.3f units), "
        "max |drift| %.2e rad, bumps at end %d\n",
        seed == 0 ? "bump-at-0 start " : ("random seed " + std::to_string(seed) + "  ").c_str(),
        at10, at100, seconds, total, total / (2 * M_PI / base.n_theta), max_abs,
        CountBumps(net.ThetaProfile()));
  }
}

void SpeedLaw(const HdOptions& base) {
  std::printf("[speed] measured bump speed over >= 2 s (after 0.5 s settling) vs V\n");
  double worst = 0;
  for (double V : {0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 1.5, -0.01, -0.1, -1.0}) {
    HdNetwork net(base);
    HdNetworkAccess::Integrate(&net, 0.5, V);
    const double seconds = std::max(2.0, 1.0 / std::abs(V));
    double total = 0, prev = net.Heading();
    for (int i = 0; i < static_cast<int>(seconds * 10); ++i) {
      HdNetworkAccess::Integrate(&net, 0.1, V);
      total += WrapAngle(net.Heading() - prev);
      prev = net.Heading();
    }
    const double ratio = total / seconds / V;
    worst = std::max(worst, std::abs(ratio - 1));
    std::printf("  V %+7.3f rad/s: speed/V = %.5f, readout tan(phi)/tau = %+.5f\n", V, ratio,
                net.VelocityReadout());
  }
  std::printf("  worst |speed/V - 1| = %.3f %%\n", 100 * worst);
}

// Checks of the constants taken from the study in docs/architecture.md §9.
void Sensitivity(const HdOptions& base) {
  std::printf("[sensitivity] bump formation (20 random starts, 1 s at V = 0) vs step h/tau\n");
  for (double ratio : {0.5, 0.6, 0.7, 0.72, 0.75, 0.83, 1.0}) {
    int formed = 0;
    for (int seed = 1; seed <= 20; ++seed) {
      HdNetwork net(RandomStart(base, seed));
      const double h = ratio * base.tau;
      HdNetworkAccess::IntegrateFixedSteps(&net, std::round(1.0 / h) * h, 0.0,
                                           static_cast<int>(std::round(1.0 / h)));
      const auto m = net.activity();
      const bool finite = std::all_of(m.begin(), m.end(), [](float x) { return std::isfinite(x); });
      formed += finite && Formed(net);
    }
    std::printf("  h = %.2f tau: %2d / 20 formed one bump\n", ratio, formed);
  }
  std::printf("[sensitivity] low-rate speed law vs n_theta (bump pinned by the theta samples)\n");
  for (int nt : {128, 192, 256}) {
    HdOptions o = base;
    o.n_theta = nt;
    std::printf("  n_theta %3d: speed/V", nt);
    for (double V : {0.005, 0.01, 0.02}) {
      HdNetwork net(o);
      HdNetworkAccess::Integrate(&net, 0.5, V);
      double total = 0, prev = net.Heading();
      for (int i = 0; i < 100; ++i) {
        HdNetworkAccess::Integrate(&net, 0.1, V);
        total += WrapAngle(net.Heading() - prev);
        prev = net.Heading();
      }
      std::printf("  V=%.3f: %.4f", V, total / 10.0 / V);
    }
    std::printf("\n");
  }
  std::printf("[sensitivity] bumps along nu vs lambda * L_r (V = 0, 2 s from random start 1)\n");
  for (double lL : {0.5 * M_PI, 0.75 * M_PI, M_PI, 1.25 * M_PI}) {
    HdOptions o = RandomStart(base, 1);
    o.lambda = lL / o.L_r;
    HdNetwork net(o);
    HdNetworkAccess::Integrate(&net, 2.0, 0.0);
    // Count runs above half max along nu of the row sums.
    std::vector<float> rows(o.n_nu, 0.f);
    for (int k = 0; k < o.n_nu; ++k) {
      for (int j = 0; j < o.n_theta; ++j) rows[k] += net.activity()[k * o.n_theta + j];
    }
    const float peak = *std::max_element(rows.begin(), rows.end());
    int runs = 0;
    for (int k = 0; k < o.n_nu; ++k)
      runs += rows[k] > 0.5f * peak && (k == 0 || rows[k - 1] <= 0.5f * peak);
    std::printf("  lambda L_r = %.2f pi: %d bump(s) along nu, theta bumps %d\n", lL / M_PI, runs,
                CountBumps(net.ThetaProfile()));
  }
}

struct Kitti {
  std::vector<cogmap::Odometry> odo;
  std::vector<double> yaw;  // unwrapped integrated yaw of the ground truth
};

Kitti LoadKitti(const Args& a) {
  cogmap::io::Poses poses = cogmap::io::ReadKittiPoses(a.poses);
  std::vector<double> times = cogmap::io::ReadTimes(a.times);
  const std::size_t n =
      std::min<std::size_t>({poses.size(), times.size(), static_cast<std::size_t>(a.frames)});
  poses.resize(n);
  times.resize(n);
  Kitti k;
  k.odo = cogmap::oracle::OracleSequence(poses, times, cogmap::oracle::OracleOptions{});
  double yaw = 0;
  for (std::size_t i = 0; i < n; ++i) {
    yaw += k.odo[i].omega * k.odo[i].dt;  // = the wrapped ground-truth yaw increments
    k.yaw.push_back(yaw);
  }
  return k;
}

struct Trace {
  std::vector<double> psi;  // unwrapped readout
  std::vector<float> moving_activity;
  double moving_psi = 0, moving_V = 0;
};

Trace RunKitti(const HdOptions& o, const Kitti& k) {
  HdNetwork net(o);
  Trace tr;
  double unwrapped = 0, prev = net.Heading(), best_rate = -1;
  for (const cogmap::Odometry& odo : k.odo) {
    const cogmap::HdState s = net.Step(odo, nullptr);
    unwrapped += WrapAngle(s.heading - prev);
    prev = s.heading;
    tr.psi.push_back(unwrapped);
    if (std::abs(odo.omega) > best_rate) {  // the moving-robot panel: the sharpest turn
      best_rate = std::abs(odo.omega);
      tr.moving_activity = s.activity;
      tr.moving_psi = s.heading;
      tr.moving_V = s.omega;
    }
  }
  return tr;
}

void KittiError(const HdOptions& o, const Kitti& k, const Args& a) {
  const Trace tr = RunKitti(o, k);
  double sum2 = 0, max_err = 0, sum2_comp = 0, max_rate = 0;
  for (std::size_t i = 0; i < tr.psi.size(); ++i) {
    const double err = WrapAngle(tr.psi[i] - k.yaw[i]);
    // Lag compensation, for reference only: the bump trails by about 12 ms x V.
    const double comp = WrapAngle(tr.psi[i] + 0.012 * k.odo[i].omega - k.yaw[i]);
    sum2 += err * err;
    sum2_comp += comp * comp;
    max_err = std::max(max_err, std::abs(err));
    max_rate = std::max(max_rate, std::abs(k.odo[i].omega));
  }
  const double n = static_cast<double>(tr.psi.size());
  std::printf(
      "[kitti] %s, %zu frames, oracle odometry (ground truth, no noise), no calibration: "
      "max |omega| %.3f rad/s, total yaw change %.2f rad\n",
      a.poses.c_str(), tr.psi.size(), max_rate, k.yaw.back());
  std::printf(
      "  heading error vs integrated yaw: RMS %.3f deg, max %.3f deg "
      "(with 12 ms lag compensated: RMS %.3f deg)\n",
      std::sqrt(sum2 / n) / kDeg, max_err / kDeg, std::sqrt(sum2_comp / n) / kDeg);
}

void SubstepConvergence(const HdOptions& base, const Kitti& k) {
  std::printf(
      "[substep] heading on the KITTI trajectory (%zu frames) vs max_substep; reference "
      "0.3125 ms\n",
      k.odo.size());
  HdOptions ref_o = base;
  ref_o.max_substep = 0.0003125;
  const Trace ref = RunKitti(ref_o, k);
  for (double h : {0.007, 0.005, 0.0025, 0.00125, 0.000625}) {
    HdOptions o = base;
    o.max_substep = h;
    const Trace tr = RunKitti(o, k);
    double sum2 = 0, mx = 0;
    for (std::size_t i = 0; i < tr.psi.size(); ++i) {
      const double d = tr.psi[i] - ref.psi[i];
      sum2 += d * d;
      mx = std::max(mx, std::abs(d));
    }
    std::printf("  max_substep %.4f s (%.2f tau): RMS diff %.2e deg, max %.2e deg\n", h,
                h / base.tau, std::sqrt(sum2 / tr.psi.size()) / kDeg, mx / kDeg);
  }
}

std::vector<float> Rotated(const std::vector<float>& m, int nt, int shift) {
  std::vector<float> out(m.size());
  for (std::size_t k = 0; k < m.size() / nt; ++k) {
    for (int j = 0; j < nt; ++j) out[k * nt + (j + shift) % nt] = m[k * nt + j];
  }
  return out;
}

void Calibration(const HdOptions& base) {
  std::printf(
      "[calib] store at heading 0, displace by d, then a recurring view every frame "
      "(I_view = c * m_stored(theta), m_stored = sum over nu); error after each frame\n");
  {
    HdNetwork net(base);
    const auto p = net.ThetaProfile();
    std::printf("  peak of m_stored %.3f, peak unit activity %.3f\n",
                *std::max_element(p.begin(), p.end()),
                *std::max_element(net.activity().begin(), net.activity().end()));
  }
  for (double d : {45.0, 90.0, 179.0}) {
    for (double c : {0.02, 0.05, 0.1, 0.2}) {
      HdOptions o = base;
      o.injection.strength = c;
      o.injection.frames = 1;
      HdNetwork net(o);
      cogmap::Odometry odo;
      odo.dt = 0.1;
      cogmap::ViewActivation view;
      view.view_id = 1;
      view.novel = true;
      net.Step(odo, &view);
      const double stored = net.Heading();
      HdNetworkAccess::SetActivity(
          &net, Rotated(net.activity(), o.n_theta, static_cast<int>(d / 360 * o.n_theta)));
      view.novel = false;
      view.verified = true;  // seen again from the stored pose: identity measurement
      std::printf("  d %5.1f deg, c %.2f: errors", d, c);
      int frames_to_1deg = -1;
      for (int f = 1; f <= 5; ++f) {
        net.Step(odo, &view);
        const double err = std::abs(WrapAngle(net.Heading() - stored)) / kDeg;
        std::printf(" %6.2f", err);
        if (frames_to_1deg < 0 && err < 1.0) frames_to_1deg = f;
      }
      std::printf("  -> < 1 deg after %d frame(s), bumps %d\n", frames_to_1deg,
                  CountBumps(net.ThetaProfile()));
    }
  }
}

// theta horizontal, nu vertical (increasing upwards), jet colour map from 0 to the maximum.
cv::Mat Panel(const std::vector<float>& m, int nt, int nn, const std::string& title) {
  cogmap::plot::HeatMapOptions heat;
  heat.range = cogmap::plot::HeatMapOptions::Range::kZeroMax;
  heat.flip_vertical = true;
  heat.cell_width = 2;
  heat.cell_height = 8;
  const cv::Mat colour = cogmap::plot::HeatMap(m.data(), nn, nt, heat);
  cv::Mat framed(colour.rows + 60, colour.cols + 50, CV_8UC3, cv::Scalar(255, 255, 255));
  colour.copyTo(framed(cv::Rect(40, 30, colour.cols, colour.rows)));
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar black(0, 0, 0);
  cv::putText(framed, title, {40, 20}, font, 0.5, black, 1, cv::LINE_AA);
  cv::putText(framed, "0", {36, colour.rows + 48}, font, 0.4, black, 1, cv::LINE_AA);
  cv::putText(framed, "theta  2pi", {colour.cols - 40, colour.rows + 48}, font, 0.4, black, 1,
              cv::LINE_AA);
  cv::putText(framed, "+L", {8, 40}, font, 0.4, black, 1, cv::LINE_AA);
  cv::putText(framed, "nu", {8, 30 + colour.rows / 2}, font, 0.4, black, 1, cv::LINE_AA);
  cv::putText(framed, "-L", {8, colour.rows + 30}, font, 0.4, black, 1, cv::LINE_AA);
  return framed;
}

void Figures(const HdOptions& o, const Kitti* k, const Args& a) {
  char buf[200];
  HdNetwork still(o);
  std::snprintf(buf, sizeof buf, "A1: static, psi %.3f rad, V %.3f rad/s", still.Heading(),
                still.VelocityReadout());
  std::vector<cv::Mat> panels{Panel(still.activity(), o.n_theta, o.n_nu, buf)};
  if (k != nullptr) {
    const Trace tr = RunKitti(o, *k);
    std::snprintf(buf, sizeof buf, "A2: KITTI 00 sharpest turn, psi %.3f rad, V %.3f rad/s",
                  tr.moving_psi, tr.moving_V);
    panels.push_back(Panel(tr.moving_activity, o.n_theta, o.n_nu, buf));
  } else {
    HdNetwork turning(o);
    HdNetworkAccess::Integrate(&turning, 1.0, 1.0);
    std::snprintf(buf, sizeof buf, "A2: turning at 1 rad/s, psi %.3f rad, V %.3f rad/s",
                  turning.Heading(), turning.VelocityReadout());
    panels.push_back(Panel(turning.activity(), o.n_theta, o.n_nu, buf));
  }
  cv::Mat out;
  cv::vconcat(panels, out);
  const std::string path = a.out_dir + "/hd_activity.png";
  cv::imwrite(path, out);
  std::printf("[figures] wrote %s\n", path.c_str());

  HdNetwork net(RandomStart(o, 6));
  std::vector<cv::Mat> steps;
  double t = 0;
  for (double until : {0.0, 0.05, 0.1, 0.2, 0.4}) {
    HdNetworkAccess::Integrate(&net, until - t, 0.0);
    t = until;
    std::snprintf(buf, sizeof buf, "random start (seed 6), t = %.2f s", t);
    steps.push_back(Panel(net.activity(), o.n_theta, o.n_nu, buf));
  }
  cv::vconcat(steps, out);
  const std::string path2 = a.out_dir + "/hd_formation.png";
  cv::imwrite(path2, out);
  std::printf("[figures] wrote %s\n", path2.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"Evidence for the HD-by-velocity network"};
  const cogmap::evidence::KittiPaths shared = cogmap::evidence::SharedKitti00();
  a.poses = shared.poses;
  a.times = shared.times;
  std::vector<std::string> sections;
  app.add_option("--config", a.config, "HD options YAML (default: built-in defaults)");
  app.add_option("--poses", a.poses, "KITTI poses file");
  app.add_option("--times", a.times, "KITTI times file");
  app.add_option("--frames", a.frames, "KITTI frames to use");
  app.add_option("--out-dir", a.out_dir, "where the PNGs go");
  app.add_option("--drift-seconds", a.drift_seconds, "simulated time of the drift run");
  app.add_option("--formation-seeds", a.formation_seeds, "random starts to try");
  app.add_option("--sections", sections,
                 "formation sensitivity drift speed substep kitti calib figures (default: all)");
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (sections.empty()) {
    sections = {"formation", "sensitivity", "drift", "speed",
                "substep",   "kitti",       "calib", "figures"};
  }
  a.sections.insert(sections.begin(), sections.end());
  const HdOptions o =
      a.config.empty() ? HdOptions{} : cogmap::config::ParseFile<HdOptions>(a.config);
  std::printf("HD network %d x %d (theta x nu), tau %.3f s, max_substep %.4f s\n", o.n_theta,
              o.n_nu, o.tau, o.max_substep);

  auto has = [&](const char* s) { return a.sections.count(s) != 0; };
  Kitti kitti;
  const bool have_kitti = !a.poses.empty() && !a.times.empty();
  if (have_kitti && (has("kitti") || has("substep") || has("figures"))) kitti = LoadKitti(a);
  if (has("formation")) Formation(o, a.formation_seeds);
  if (has("sensitivity")) Sensitivity(o);
  if (has("drift")) Drift(o, a.drift_seconds);
  if (has("speed")) SpeedLaw(o);
  if (has("substep") && have_kitti) SubstepConvergence(o, kitti);
  if (has("kitti") && have_kitti) KittiError(o, kitti, a);
  if (has("calib")) Calibration(o);
  if (has("figures")) Figures(o, have_kitti ? &kitti : nullptr, a);
  if (!have_kitti) std::printf("(no shared KITTI data: kitti/substep sections skipped)\n");
  return 0;
}
