#include <cogmap/bvc/boundary.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "synthetic_street.h"

namespace cogmap::bvc {
namespace {

Points2 Rotate(const Points2& pts, double yaw, double tx = 0.0, double ty = 0.0) {
  Points2 out;
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (const auto& p : pts) {
    out.emplace_back(static_cast<float>(c * p.x() - s * p.y() + tx),
                     static_cast<float>(s * p.x() + c * p.y() + ty));
  }
  return out;
}

// The street around x = 100, relative to an agent standing there.
Points2 LocalStreet(unsigned seed) {
  Points2 local;
  for (const auto& p : testing::SyntheticStreet(200.0, seed)) {
    if (std::hypot(p.x() - 100.0, p.y()) < 28.0) local.emplace_back(p.x() - 100.0f, p.y());
  }
  return local;
}

// Two straight walls 16 m apart along x, 60 m long: a street without anything else.
Points2 Corridor() {
  Points2 corridor;
  for (double x = -30.0; x <= 30.0; x += 0.2) {
    corridor.emplace_back(x, 8.0);
    corridor.emplace_back(x, -8.0);
  }
  return corridor;
}

TEST(BvcEncoder, TurningTheWorldByWholeBinsShiftsTheCodeAndKeepsTheKey) {
  const BvcEncoder enc{CodeOptions{}};
  const Points2 local = LocalStreet(1);
  const auto code = enc.Encode(local);
  for (const int k : {1, 7, 29, 59}) {
    const auto turned = enc.Encode(Rotate(local, k * enc.bin_rad()));
    const int nd = enc.options().n_directions, nr = enc.options().n_distances;
    double max_diff = 0.0;
    for (int i = 0; i < nd; ++i) {
      for (int j = 0; j < nr; ++j) {
        max_diff = std::max<double>(
            max_diff, std::fabs(turned[i * nr + j] - code[((i - k + nd) % nd) * nr + j]));
      }
    }
    EXPECT_LT(max_diff, 1e-4) << k;
    const auto key = enc.Key(code), turned_key = enc.Key(turned);
    for (std::size_t j = 0; j < key.size(); ++j) EXPECT_NEAR(key[j], turned_key[j], 1e-4);
    const auto [shift, sim] = enc.BestShift(turned, code, 60);
    EXPECT_EQ(k <= 30 ? k : k - 60, shift);
    EXPECT_GT(sim, 0.999);
  }
}

TEST(BvcEncoder, ACellPrefersADistanceAndAnAllocentricDirection) {
  CodeOptions o;
  const BvcEncoder enc{o};
  // A single boundary point 5 m away at 90 degrees: the strongest cell is the one at the
  // nearest preferred distance in the direction bin of 90 degrees.
  const auto code = enc.Encode({Eigen::Vector2f(0.0f, 5.0f)});
  const auto best = std::max_element(code.begin(), code.end()) - code.begin();
  EXPECT_EQ(best / o.n_distances, o.n_directions / 4);
  int nearest = 0;
  for (int j = 0; j < o.n_distances; ++j) {
    if (std::fabs(enc.PreferredDistance(j) - 5.0) < std::fabs(enc.PreferredDistance(nearest) - 5.0))
      nearest = j;
  }
  EXPECT_EQ(best % o.n_distances, nearest);
}

TEST(Register, RecoversAKnownTransformOfAStreet) {
  const Points2 stored = LocalStreet(2);
  MatchOptions o;
  o.search_xy_m = 10.0;
  for (const auto& [x, y, yaw] :
       {std::array<double, 3>{1.3, -0.7, 0.05}, std::array<double, 3>{-7.6, 3.1, -0.08},
        std::array<double, 3>{0.2, 8.4, 3.1}}) {
    // current = T^-1 stored, so that stored = R(yaw) current + t.
    const Points2 current = Rotate(Rotate(stored, 0.0, -x, -y), -yaw);
    // The initial yaw is off by 4 degrees (a code shift is only good to a bin).
    const Registration r = Register(current, stored, yaw + 0.07, o, 28.0);
    EXPECT_TRUE(r.ok) << x << " " << y;
    EXPECT_NEAR(r.x, x, 0.05);
    EXPECT_NEAR(r.y, y, 0.05);
    EXPECT_NEAR(WrapAngle(r.yaw - yaw), 0.0, 0.005);
    EXPECT_GT(r.fitness, 0.9);
  }
}

TEST(Register, RefusesACorridorThatFitsAnywhereAlongIt) {
  const Points2 corridor = Corridor();
  const Registration r =
      Register(Rotate(corridor, 0.0, 2.0, 0.0), corridor, 0.0, MatchOptions{}, 30.0);
  EXPECT_GT(r.fitness, 0.6);  // it fits well ...
  EXPECT_FALSE(r.ok);         // ... but as well a few metres further: no measurement
  // ... and says so: the poses that fit as well spread along the corridor (x), not across.
  EXPECT_NEAR(std::fabs(std::cos(r.along_yaw)), 1.0, 0.01);
  EXPECT_GT(r.sigma_along_m, 1.5);
  EXPECT_LT(r.sigma_across_m, 0.5);
}

TEST(Register, ReportsTheCorridorsAxisWhateverItsDirectionAndRefusesItWithoutAMargin) {
  const Points2 corridor = Corridor();
  const Points2 turned = Rotate(corridor, 0.6);  // a street 34 degrees off the x axis
  MatchOptions o;
  o.min_margin = 0.0;
  const Registration loose = Register(Rotate(turned, 0.0, 1.0, 1.0), turned, 0.0, o, 30.0);
  EXPECT_TRUE(loose.ok);  // with neither check a corridor passes ...
  EXPECT_NEAR(WrapAngle(2.0 * (loose.along_yaw - 0.6)), 0.0, 0.1);  // (an axis: modulo pi)
  o.max_sigma_along_m = 1.0;
  EXPECT_FALSE(Register(Rotate(turned, 0.0, 1.0, 1.0), turned, 0.0, o, 30.0).ok);  // ... not so
}

TEST(Register, AStreetWithTreesAndSideWallsIsDeterminedAlongItToo) {
  const Points2 stored = LocalStreet(5);
  MatchOptions o;
  o.max_sigma_along_m = 1.0;
  const Registration r = Register(Rotate(stored, 0.0, -2.0, 0.5), stored, 0.0, o, 28.0);
  EXPECT_TRUE(r.ok);
  EXPECT_NEAR(r.x, 2.0, 0.05);
  EXPECT_LT(r.sigma_along_m, 0.5);
  EXPECT_LT(r.sigma_across_m, 0.5);
}

// A stored map packed on its field grid: every cell lands on the pixel it would have been
// rasterised on (within half a pixel of its centre), in 1-2 bytes; the bytes read back, and
// anything else is refused.
TEST(PackedMap, KeepsEveryCellsPixelInAFewBytesAndRefusesCorruptBytes) {
  const Points2 local = LocalStreet(3);
  const FieldGrid grid = FieldGridFor(MatchOptions{}, 28.0);
  const PackedMap map(local, grid);
  EXPECT_EQ(map.cells(), local.size());
  EXPECT_LE(map.pixels(), map.cells());
  EXPECT_GT(map.pixels(), map.cells() * 9 / 10);  // cells 0.2 m apart: few share a pixel
  EXPECT_LT(map.bytes().size(), 2 * map.pixels());
  const Points2 centres = map.PixelCentres();
  ASSERT_EQ(centres.size(), map.pixels());
  const double half_pixel = 0.5 * grid.res_m + 1e-6;
  for (const auto& p : local) {
    const bool on_a_pixel = std::any_of(centres.begin(), centres.end(), [&](const auto& c) {
      return std::fabs(c.x() - p.x()) <= half_pixel && std::fabs(c.y() - p.y()) <= half_pixel;
    });
    ASSERT_TRUE(on_a_pixel) << p.transpose();
  }
  const PackedMap read(map.bytes(), map.pixels(), map.cells(), grid);
  EXPECT_EQ(read.Pixels(), map.Pixels());
  EXPECT_EQ(PackedMap(centres, grid).Pixels(), map.Pixels());  // centres stay on their pixels
  EXPECT_EQ(map.OnGrid(grid).bytes(), map.bytes());
  const PackedMap coarser = map.OnGrid(FieldGridFor(MatchOptions{}, 20.0));
  EXPECT_EQ(coarser.cells(), map.cells());
  EXPECT_EQ(coarser.pixels(), map.pixels());  // the same pixels, another origin
  EXPECT_THROW(PackedMap(map.bytes(), map.pixels() + 1, map.cells(), grid), std::invalid_argument);
  EXPECT_THROW(PackedMap(map.bytes() + "\x80", map.pixels(), map.cells(), grid),
               std::invalid_argument);
  EXPECT_THROW(PackedMap(std::string("\x05\x00", 2), 2, 2, grid), std::invalid_argument);
  EXPECT_THROW(PackedMap(std::string("\xff\xff\x7f", 3), 1, 1, grid), std::invalid_argument);
}

TEST(BvcOptions, ReadsEverySectionAndRejectsInconsistentValues) {
  const auto o = config::ParseString<BvcOptions>(
      "depth: {downscale: 3}\nmap: {trail_m: 50}\ncode: {n_directions: 36}\n"
      "match: {min_fitness: 0.7, rank_by_vo: false, max_sigma_along_m: 1.5}\n");
  EXPECT_EQ(o.depth.downscale, 3);
  EXPECT_EQ(o.map.trail_m, 50.0);
  EXPECT_EQ(o.code.n_directions, 36);
  EXPECT_EQ(o.match.min_fitness, 0.7);
  EXPECT_FALSE(o.match.rank_by_vo);
  EXPECT_EQ(o.match.max_sigma_along_m, 1.5);
  EXPECT_THROW(config::ParseString<BvcOptions>("depth: {num_disparities: 40}"),
               config::ConfigError);
  EXPECT_THROW(config::ParseString<BvcOptions>("code: {d_min_m: 5, d_max_m: 4}"),
               config::ConfigError);
  EXPECT_THROW(config::ParseString<BvcOptions>("match: {unknown: 1}"), config::ConfigError);
}

}  // namespace
}  // namespace cogmap::bvc
