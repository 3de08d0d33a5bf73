#include "cogmap/grid/grid_module.h"

#include "grid_dynamics.h"
#include "grid_module_internal.h"

#include <cogmap/core/planar.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>

namespace cogmap::grid {
namespace {

constexpr double kPi = M_PI;

GridOptions FastOptions() {
  GridOptions o;
  o.warmup = 1.0;
  return o;
}

double Wrap(double a) { return std::remainder(a, 2.0 * kPi); }

// Decoded displacement (m) of `module` over `frames` frames of speed v along heading h.
std::pair<double, double> Displacement(GridModule* module, double v, double h, int frames,
                                       double dt = 0.1) {
  Odometry odo;
  odo.dt = dt;
  odo.v = v;
  double px = module->phase_x(), py = module->phase_y();
  double sx = 0, sy = 0;
  for (int f = 0; f < frames; ++f) {
    const GridState s = module->Step(odo, h, nullptr);
    sx += Wrap(s.phase_x - px);
    sy += Wrap(s.phase_y - py);
    px = s.phase_x;
    py = s.phase_y;
  }
  const double scale = module->spacing() / (2.0 * kPi);
  return {sx * scale, sy * scale};
}

// Local maxima (8-neighbourhood, periodic) above half the sheet's maximum.
std::vector<std::pair<int, int>> Peaks(const std::vector<float>& sheet, int n) {
  const float top = *std::max_element(sheet.begin(), sheet.end());
  std::vector<std::pair<int, int>> peaks;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const float c = sheet[y * n + x];
      if (c < 0.5f * top) continue;
      bool is_max = true;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if ((dx || dy) && sheet[((y + dy + n) % n) * n + (x + dx + n) % n] > c) is_max = false;
        }
      }
      if (is_max) peaks.emplace_back(x, y);
    }
  }
  return peaks;
}

// The baseline operator (kept for the benchmarks) and the one in use evaluate the same input:
// they differ only in float rounding, also after many substeps of the dynamics.
// ProductInEigenOrder reproduces Eigen's product bit for bit on the shapes of the kLowRank
// operator (ranks 8-10) and on shapes that reach every one of its sum orders.
TEST(GridDynamics, ProductInEigenOrderIsEigensProduct) {
  std::mt19937 rng(7);
  std::normal_distribution<float> normal(0.f, 1.f);
  auto random = [&](int rows, int cols) {
    MatF m(rows, cols);
    for (int i = 0; i < m.size(); ++i) m.data()[i] = i % 7 == 3 ? 0.f : normal(rng);
    return m;
  };
  std::vector<std::array<int, 3>> shapes;  // rows, depth, cols
  for (int r = 8; r <= 10; ++r) {
    for (auto s : {std::array<int, 3>{490, 10, 9},
                   {9, 10, 441},
                   {r, 49, 96},
                   {20, 9, 10 * r},
                   {10 * r, 10, 10},
                   {49, r, 100}}) {
      shapes.push_back(s);
    }
  }
  for (int rows : {5, 8, 13}) {
    for (int depth : {3, 8, 12, 17}) {
      for (int cols : {4, 7, 12, 15, 21}) shapes.push_back({rows, depth, cols});
    }
  }
  for (const auto& [rows, depth, cols] : shapes) {
    if (rows + depth + cols < 20) continue;  // Eigen's coefficient-wise product, not its kernel
    const MatF a = random(rows, depth), b = random(depth, cols);
    MatF eigen(rows, cols), ours;
    eigen.noalias() = a * b;
    ProductInEigenOrder(a, b, &ours);
    ASSERT_EQ(0, std::memcmp(eigen.data(), ours.data(), sizeof(float) * eigen.size()))
        << rows << " x " << depth << " x " << cols;
  }
}

TEST(GridDynamics, OperatorsAgree) {
  GridOptions o;
  GridDynamics low_rank(o, GridOperator::kLowRank);
  GridDynamics per_nu(o, GridOperator::kPerNuInverse);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u01(0.f, 1.f);
  for (float& x : low_rank.m()) x = u01(rng);
  per_nu.m() = low_rank.m();
  ASSERT_EQ(low_rank.rank(), per_nu.rank());
  auto max_abs_diff = [](const std::vector<float>& a, const std::vector<float>& b) {
    double d = 0.0, top = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      d = std::max(d, static_cast<double>(std::abs(a[i] - b[i])));
      top = std::max(top, static_cast<double>(std::abs(b[i])));
    }
    return d / top;
  };
  EXPECT_LT(max_abs_diff(low_rank.RecurrentInput(), per_nu.RecurrentInput()), 1e-5);
  for (GridDynamics* d : {&low_rank, &per_nu}) {
    d->SetVelocity(0.1, -0.05);
    d->Run(250, 0.004, nullptr);  // a lattice forms and moves
  }
  EXPECT_LT(max_abs_diff(low_rank.m(), per_nu.m()), 1e-4);
}

TEST(GridDynamics, FastOperatorMatchesDirectSum) {
  GridOptions o;
  GridDynamics d(o);
  const int N = o.n_theta, nn = o.n_nu, V = nn * nn;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u01(0.f, 1.f);
  for (float& x : d.m()) x = u01(rng);
  const std::vector<float> fast = d.RecurrentInput();
  // Independent reference: band-limited kernel on the full 20x20 torus (Nyquist zeroed),
  // shifted by nu' through its Fourier series, the exact 49x49 C, and a direct sum.
  std::vector<double> kern(N * N);
  for (int y = 0; y < N; ++y) {
    for (int x = 0; x < N; ++x) {
      auto lat = [&](int j) {
        const double p = kPi;  // 2 pi / k with k = 2
        double r = std::fmod(2 * kPi * j / N + p / 2, p);
        return r - p / 2;
      };
      kern[y * N + x] = o.Jk * std::cos(2.0 * std::hypot(lat(x), lat(y)));
    }
  }
  std::vector<std::complex<double>> khat(N * N);
  for (int qy = 0; qy < N; ++qy) {
    for (int qx = 0; qx < N; ++qx) {
      std::complex<double> s = 0;
      for (int y = 0; y < N; ++y) {
        for (int x = 0; x < N; ++x)
          s += kern[y * N + x] * std::polar(1.0, -2 * kPi * (qx * x + qy * y) / N);
      }
      khat[qy * N + qx] = (qx == N / 2 || qy == N / 2) ? 0.0 : s;
    }
  }
  const std::vector<float>& nu = d.nu();
  std::vector<double> shifted(static_cast<std::size_t>(V) * N * N);
  for (int v = 0; v < V; ++v) {
    for (int y = 0; y < N; ++y) {
      for (int x = 0; x < N; ++x) {
        std::complex<double> s = 0;
        for (int qy = 0; qy < N; ++qy) {
          for (int qx = 0; qx < N; ++qx) {
            const int wx = qx <= N / 2 ? qx : qx - N, wy = qy <= N / 2 ? qy : qy - N;
            const double ph = 2 * kPi * (qx * x + qy * y) / N - (wx * nu[v % nn] + wy * nu[v / nn]);
            s += khat[qy * N + qx] * std::polar(1.0, ph);
          }
        }
        shifted[(v * N + y) * N + x] = s.real() / (N * N);
      }
    }
  }
  double mean = 0;
  for (float x : d.m()) mean += x;
  mean /= d.m().size();
  double max_err = 0, max_h = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int v = trial * 7 % V, ty = trial * 3 % N, tx = trial * 11 % N;
    double h = o.J0 * mean;
    for (int w = 0; w < V; ++w) {
      const double c =
          std::cos(o.lambda * std::hypot(nu[v % nn] - nu[w % nn], nu[v / nn] - nu[w / nn]));
      double conv = 0;
      for (int y = 0; y < N; ++y) {
        for (int x = 0; x < N; ++x) {
          conv += shifted[(w * N + (ty - y + N) % N) * N + (tx - x + N) % N] *
                  d.m()[(w * N + y) * N + x];
        }
      }
      h += c * conv / (static_cast<double>(N) * N * V);
    }
    max_err = std::max(max_err, std::abs(h - fast[(v * N + ty) * N + tx]));
    max_h = std::max(max_h, std::abs(h));
  }
  EXPECT_LT(max_err, 1e-3 * max_h) << "rank " << d.rank();
}

TEST(GridModule, SquareLatticeFormsFromRandomStarts) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    GridOptions o;
    o.warmup = 0.0;
    o.seed = seed;
    GridModule g(o, 0);
    GridModuleAccess::Integrate(&g, 1.0, 0.0, 0.0);
    const auto peaks = Peaks(g.Sheet(), o.n_theta);
    ASSERT_EQ(peaks.size(), 4u) << "seed " << seed;
    for (const auto& p : peaks) {  // the four sit on one square lattice of period n_theta / k
      EXPECT_EQ((p.first - peaks[0].first + 20) % 10, 0) << "seed " << seed;
      EXPECT_EQ((p.second - peaks[0].second + 20) % 10, 0) << "seed " << seed;
    }
    const auto sheet = g.Sheet();
    const float top = *std::max_element(sheet.begin(), sheet.end());
    const float low = *std::min_element(sheet.begin(), sheet.end());
    EXPECT_LT(low, 0.05f * top) << "a bump lattice, not a uniform state";
  }
}

TEST(GridModule, StableWithoutInput) {
  GridModule g(FastOptions(), 2);
  GridModuleAccess::Integrate(&g, 2.0, 0.0, 0.0);  // settle onto the samples
  const double px = g.phase_x(), py = g.phase_y();
  GridModuleAccess::Integrate(&g, 30.0, 0.0, 0.0);
  // One spatial unit is 2 pi k / n_theta = 0.63 rad of lattice phase; allow 1/20 of it.
  EXPECT_LT(std::abs(Wrap(g.phase_x() - px)), 0.03);
  EXPECT_LT(std::abs(Wrap(g.phase_y() - py)), 0.03);
  EXPECT_EQ(Peaks(g.Sheet(), 20).size(), 4u);
}

TEST(GridModule, SpeedIsLinearInVelocityInAllDirections) {
  // Gain = decoded displacement / true displacement, along the heading. The network's spacing
  // is S / 0.988 (the gain is a constant ~0.988); linearity means one gain for all speeds.
  for (int module : {0, 2}) {
    GridModule g(FastOptions(), module);
    std::vector<double> gains;
    for (double heading : {0.0, 0.5, 2.2, -2.7}) {
      for (double v : {2.0, 5.0, 12.0, 25.0}) {
        Displacement(&g, v, heading, 3);  // let the velocity bump settle
        // At least 40 m (>= 1 lattice period of every module): the sampled lattice modulates
        // the speed within one unit, so shorter runs measure that ripple, not the mean speed.
        const int frames = std::max(20, static_cast<int>(std::ceil(40.0 / (v * 0.1))));
        const auto [dx, dy] = Displacement(&g, v, heading, frames);
        const double travelled = v * frames * 0.1;
        const double along = dx * std::cos(heading) + dy * std::sin(heading);
        const double across = -dx * std::sin(heading) + dy * std::cos(heading);
        gains.push_back(along / travelled);
        EXPECT_LT(std::abs(across) / travelled, 0.02) << "module " << module << " v " << v;
        EXPECT_NEAR(gains.back(), 1.0, 0.035)
            << "module " << module << " heading " << heading << " v " << v;
      }
    }
    const double mean = std::accumulate(gains.begin(), gains.end(), 0.0) / gains.size();
    for (double gain : gains) EXPECT_NEAR(gain / mean, 1.0, 0.015) << "module " << module;
  }
}

TEST(GridModule, SpacingRatioBetweenModules) {
  std::vector<double> spacing;
  for (int module = 0; module < 3; ++module) {
    GridModule g(FastOptions(), module);
    Displacement(&g, 10.0, 0.3, 3);
    const int frames = 30;
    const auto [dx, dy] = Displacement(&g, 10.0, 0.3, frames);
    // Measured spacing: metres travelled per 2 pi of lattice phase.
    spacing.push_back(g.spacing() * 10.0 * frames * 0.1 / std::hypot(dx, dy));
  }
  EXPECT_NEAR(spacing[1] / spacing[0], 1.4, 0.07);
  EXPECT_NEAR(spacing[2] / spacing[1], 1.4, 0.07);
}

TEST(GridModule, SubstepConverges) {
  // The same 2 s of motion with 4, 2, 1 and 0.5 ms forward-Euler steps from one state.
  std::vector<double> advance;
  GridModule ref(FastOptions(), 0);
  const std::vector<float> start = ref.Activity();
  for (double h : {0.004, 0.002, 0.001, 0.0005}) {
    GridOptions o = FastOptions();
    o.max_substep = h;
    o.warmup = 0.0;
    GridModule g(o, 0);
    GridModuleAccess::SetActivity(&g, start);
    const auto [dx, dy] = Displacement(&g, 10.0, 0.7, 20);
    advance.push_back(std::hypot(dx, dy));
  }
  const double finest = advance.back();
  EXPECT_LT(std::abs(advance[0] - finest) / finest, 0.01);  // chosen 4 ms: < 1 % off
  EXPECT_LT(std::abs(advance[1] - finest), std::abs(advance[0] - finest) + 1e-3);
}

std::vector<float> Roll(const std::vector<float>& m, int n, int shift_x, int shift_y) {
  std::vector<float> out(m.size());
  for (std::size_t s = 0; s < m.size() / (n * n); ++s) {
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        out[(s * n + (y + shift_y) % n) * n + (x + shift_x) % n] = m[(s * n + y) * n + x];
      }
    }
  }
  return out;
}

// Half a lattice period along x, and along the diagonal: the farthest a lattice can be from
// its stored pattern (seen on the synthetic KITTI 00 run, where a module came back to a
// revisit displaced that far and a weak injection could not move it).
class CalibrationTest : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(CalibrationTest, ReturnsDisplacedLatticeToStoredPattern) {
  GridOptions o = FastOptions();
  o.injection = config::ParseFile<GridOptions>("config/grid.yaml").injection;  // as shipped
  for (int module = 0; module < 3; ++module) {
    SCOPED_TRACE("module " + std::to_string(module));
    GridModule g(o, module);
    Odometry still;
    still.dt = 0.1;
    ViewActivation view;
    view.view_id = 7;
    view.novel = true;
    g.Step(still, 0.0, &view);
    ASSERT_NE(g.table().Find(7), nullptr);
    const double px = g.phase_x(), py = g.phase_y();
    const auto [dx, dy] = GetParam();
    GridModuleAccess::SetActivity(&g, Roll(g.Activity(), o.n_theta, dx, dy));
    ASSERT_GT(std::abs(Wrap(g.phase_x() - px)), 3.0);
    view.novel = false;
    view.verified = true;                     // measured at the stored pose
    GridState s = g.Step(still, 0.0, &view);  // one recurrence frame
    EXPECT_TRUE(s.calibrated);
    for (int f = 0; f < 5; ++f) s = g.Step(still, 0.0, nullptr);
    EXPECT_FALSE(s.calibrated);
    EXPECT_LT(std::abs(Wrap(s.phase_x - px)), 0.05);
    EXPECT_LT(std::abs(Wrap(s.phase_y - py)), 0.05);
    EXPECT_EQ(Peaks(s.sheet, o.n_theta).size(), 4u);
  }
}

INSTANTIATE_TEST_SUITE_P(HalfPeriod, CalibrationTest,
                         ::testing::Values(std::make_pair(5, 0), std::make_pair(5, 5)));

// A module's state copied into a second one (GridModule is move-only).
GridModule Clone(const GridModule& g) {
  GridModule c(g.options(), g.module_index());
  c.DeserializeState(g.SerializeState());
  return c;
}

ViewActivation Recurrence(std::uint32_t id, const Pose2& measured) {
  ViewActivation v;
  v.view_id = id;
  v.verified = true;
  v.T_view_cur = CameraFromPlanar(measured);
  return v;
}

// Store at A, drive on to B (two legs at different headings, ~5.6 m), then inject A's snapshot
// moved by the true A -> B displacement (given in A's frame, as localview measures it): the
// lattice stays where integration put it. Unmoved (identity measurement) it is pulled back.
TEST(GridModule, CalibrationMovesSnapshotByMeasuredDisplacement) {
  GridOptions o = FastOptions();
  o.injection = config::ParseFile<GridOptions>("config/grid.yaml").injection;  // as shipped
  o.injection.max_distance_m = 10.0;  // the gate is tested in the HD and calib tests
  o.injection.max_yaw_deg = 90.0;
  Odometry odo;
  odo.dt = 0.1;
  odo.v = 2.0;
  for (int module = 0; module < 3; ++module) {
    SCOPED_TRACE("module " + std::to_string(module));
    GridModule g(o, module);
    for (int f = 0; f < 10; ++f) g.Step(odo, 0.3, nullptr);
    ViewActivation novel;
    novel.view_id = 5;
    novel.novel = true;
    g.Step(odo, 0.3, &novel);  // A: the end of this frame
    double wx = 0, wy = 0;     // world displacement from A
    const auto drive = [&](GridModule* m, double h, int frames) {
      for (int f = 0; f < frames; ++f) {
        m->Step(odo, h, nullptr);
        wx += odo.v * odo.dt * std::cos(h);
        wy += odo.v * odo.dt * std::sin(h);
      }
    };
    drive(&g, 0.3, 15);
    drive(&g, 1.2, 12);
    GridModule moved = Clone(g), unmoved = Clone(g);
    drive(&g, 1.2, 1);  // the recurrence frame: B is its end; g is the control
    const double c = std::cos(0.3), s = std::sin(0.3);
    const ViewActivation at_b = Recurrence(5, {c * wx + s * wy, -s * wx + c * wy, 0.9});
    const ViewActivation at_a = Recurrence(5, {0.0, 0.0, 0.0});
    const GridState sm = moved.Step(odo, 1.2, &at_b);
    const GridState su = unmoved.Step(odo, 1.2, &at_a);
    ASSERT_TRUE(sm.calibrated);
    ASSERT_TRUE(su.calibrated);
    const double kept =
        std::hypot(Wrap(moved.phase_x() - g.phase_x()), Wrap(moved.phase_y() - g.phase_y()));
    const double pulled =
        std::hypot(Wrap(unmoved.phase_x() - g.phase_x()), Wrap(unmoved.phase_y() - g.phase_y()));
    const double travelled = 2 * kPi * std::hypot(wx, wy) / g.spacing();
    std::printf("module %d: A -> B %.2f rad of phase; moved injection %.3f rad off, unmoved %.3f\n",
                module, travelled, kept, pulled);
    EXPECT_LT(kept, 0.1);
    EXPECT_GT(pulled, 0.4 * travelled);
    EXPECT_EQ(Peaks(moved.Sheet(), o.n_theta).size(), 4u);
  }
}

// A restarted module that never stored a view stores, on a gated recurrence, its sheet moved
// back to the view's frame: the same lattice phase the module that saw the novel view stored.
TEST(GridModule, UnknownRecurrenceStoresSheetAtTheViewsFrame) {
  GridOptions o = FastOptions();
  Odometry odo;
  odo.dt = 0.1;
  odo.v = 2.0;
  GridModule seen(o, 0);
  for (int f = 0; f < 10; ++f) seen.Step(odo, 0.5, nullptr);
  GridModule restarted = Clone(seen);
  ViewActivation novel;
  novel.view_id = 9;
  novel.novel = true;
  seen.Step(odo, 0.5, &novel);
  restarted.Step(odo, 0.5, nullptr);
  for (int f = 0; f < 9; ++f) restarted.Step(odo, 0.5, nullptr);
  // 1.8 m on along heading 0.5, plus the recurrence frame: 2.0 m straight ahead of A.
  const ViewActivation again = Recurrence(9, {2.0, 0.0, 0.0});
  EXPECT_FALSE(restarted.Step(odo, 0.5, &again).calibrated);  // nothing stored to inject yet
  ASSERT_NE(restarted.table().Find(9), nullptr);
  const std::size_t cells = static_cast<std::size_t>(o.n_theta) * o.n_theta;
  const auto phase = [&](const GridModule& m) {
    const std::vector<float>& v = *m.table().Find(9);
    EXPECT_EQ(v.size(), cells + 1);
    EXPECT_NEAR(v[cells], 0.5, 1e-6);  // the heading at the view's frame
    return LatticePhase(std::vector<float>(v.begin(), v.begin() + cells), o.n_theta, o.k);
  };
  const auto [ax, ay] = phase(seen);
  const auto [bx, by] = phase(restarted);
  EXPECT_LT(std::hypot(Wrap(ax - bx), Wrap(ay - by)), 0.08);
}

TEST(GridModule, SerializeRoundTripContinuesBitIdentically) {
  GridOptions o = FastOptions();
  o.injection.frames = 3;
  GridModule a(o, 1);
  Odometry odo;
  odo.dt = 0.1036;
  odo.v = 8.0;
  ViewActivation view;
  view.view_id = 3;
  view.novel = true;
  a.Step(odo, 0.4, &view);
  view.novel = false;
  view.verified = true;
  view.T_view_cur = CameraFromPlanar({0.8, -0.3, 0.1});
  a.Step(odo, 0.5, &view);  // an injection is pending for the next frames
  const std::string bytes = a.SerializeState();
  GridOptions o2 = o;
  o2.seed = 99;  // a fresh process starts from other activity
  GridModule b(o2, 1);
  b.DeserializeState(bytes);
  EXPECT_EQ(b.SerializeState(), bytes);
  for (int f = 0; f < 5; ++f) {
    const GridState sa = a.Step(odo, 0.6, nullptr);
    const GridState sb = b.Step(odo, 0.6, nullptr);
    ASSERT_EQ(sa.activity.size(), sb.activity.size());
    ASSERT_EQ(std::memcmp(sa.activity.data(), sb.activity.data(), sa.activity.size() * 4), 0);
    EXPECT_EQ(sa.calibrated, sb.calibrated);
  }
}

TEST(GridModule, CorruptStateThrowsAndKeepsState) {
  GridModule a(FastOptions(), 0);
  const std::string good = a.SerializeState();
  EXPECT_THROW(a.DeserializeState("\x01\x02garbage"), std::runtime_error);
  GridModule other(FastOptions(), 1);
  EXPECT_THROW(a.DeserializeState(other.SerializeState()), std::runtime_error);  // wrong module
  EXPECT_THROW(a.DeserializeState(good.substr(0, good.size() / 2)), std::runtime_error);
  EXPECT_EQ(a.SerializeState(), good);
}

TEST(GridOptions, ConfigFileParses) {
  const GridOptions o = config::ParseFile<GridOptions>("config/grid.yaml");
  ASSERT_EQ(o.modules.size(), 3u);
  EXPECT_NEAR(o.modules[1].S / o.modules[0].S, 1.4, 1e-9);
  EXPECT_NEAR(o.modules[2].S / o.modules[1].S, 1.4, 1e-9);
  EXPECT_THROW(config::ParseString<GridOptions>("n_theta: 21\n"), config::ConfigError);
  EXPECT_THROW(GridModule(o, 3), std::invalid_argument);
}

}  // namespace
}  // namespace cogmap::grid
