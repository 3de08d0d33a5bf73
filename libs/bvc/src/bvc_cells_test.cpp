#include <cogmap/bvc/bvc_cells.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "proto/bvc.pb.h"  // generated (build tree)
#include "synthetic_street.h"

namespace cogmap::bvc {
namespace {

// A drive along the synthetic street: out on the right lane (y = -2, heading +x) to x = 300,
// then back on the other side of the road 7 m away (y = +5, heading -x), one frame per metre.
// The VO pose is the true one, turned and shifted a little (rigidly) on the way back (drift).
struct Drive {
  std::vector<Pose2> truth, vo;
};
Drive OutAndBack() {
  Drive d;
  for (int x = 0; x <= 300; ++x) d.truth.push_back({double(x), -2.0, 0.0});
  for (int k = 0; k <= 30; ++k) {  // the U-turn
    const double a = M_PI * k / 30.0;
    d.truth.push_back({300.0 + 3.5 * std::sin(a), 1.5 - 3.5 * std::cos(a), a});
  }
  for (int x = 300; x >= 0; --x) d.truth.push_back({double(x), 5.0, M_PI});
  for (std::size_t k = 0; k < d.truth.size(); ++k) {
    const double drift = k > 301 ? 0.02 : 0.0;  // rad, after the turn
    const Pose2& t = d.truth[k];
    const double c = std::cos(drift), s = std::sin(drift);
    d.vo.push_back({c * t.x - s * t.y + (k > 301 ? 1.5 : 0.0), s * t.x + c * t.y, t.yaw + drift});
  }
  return d;
}

Eigen::Isometry3d CameraPose(const Pose2& p) { return CameraFromPlanar(p); }

// Drives OutAndBack along SyntheticStreet(300 m, seed) and calls on_return(k, activation, drive)
// for each stored frame of the return pass along the street's middle (x 40-260); returns their
// number.
template <typename F>
int DriveBack(const BvcOptions& o, unsigned seed, F on_return) {
  const Points2 street = testing::SyntheticStreet(300.0, seed);
  BvcCells cells(o);
  const Drive d = OutAndBack();
  int returns = 0;
  for (std::size_t k = 0; k < d.truth.size(); ++k) {
    const auto a =
        cells.Step(k, 0, testing::ViewFrom(street, d.truth[k]), CameraPose(d.vo[k]), d.vo[k].yaw);
    if (!a.stored || k < 332 || d.truth[k].x < 40.0 || d.truth[k].x > 260.0) continue;
    ++returns;
    on_return(k, a, d);
  }
  return returns;
}

// The return pass registered to the outbound one: every published match is of an outbound
// frame and within 0.25 m / max_yaw_error rad of the truth (this frame in the matched frame's
// planar frame); returns the matches and the return-pass queries.
std::pair<int, int> CheckReturnMatches(const BvcOptions& o, double max_yaw_error = 0.01) {
  int matched = 0;
  const int returns = DriveBack(o, 3, [&](std::size_t k, const BvcActivation& a, const Drive& d) {
    // Every registration is listed; the match is the one accepted, with the published pose.
    ASSERT_EQ(static_cast<int>(a.attempts.size()), a.tried) << k;
    const auto accepted = std::count_if(a.attempts.begin(), a.attempts.end(),
                                        [](const BvcAttempt& t) { return t.accepted; });
    ASSERT_EQ(accepted, a.matched ? 1 : 0) << k;
    if (!a.matched) return;
    ++matched;
    const auto& t = *std::find_if(a.attempts.begin(), a.attempts.end(),
                                  [](const BvcAttempt& t) { return t.accepted; });
    EXPECT_EQ(t.frame_seq, a.match_frame_seq) << k;
    EXPECT_EQ(t.pose.x, a.pose.x) << k;
    EXPECT_EQ(t.fitness, a.fitness) << k;
    // The measured pose of this frame in the matched frame's planar frame, against the truth.
    const Pose2 truth = [&] {
      const Pose2& m = d.truth[a.match_frame_seq];
      const Pose2& c = d.truth[k];
      const double cs = std::cos(m.yaw), sn = std::sin(m.yaw);
      return Pose2{cs * (c.x - m.x) + sn * (c.y - m.y), -sn * (c.x - m.x) + cs * (c.y - m.y),
                   WrapAngle(c.yaw - m.yaw)};
    }();
    EXPECT_LT(a.match_frame_seq, 301u) << k;  // an outbound frame
    EXPECT_NEAR(a.pose.x, truth.x, 0.25) << k;
    EXPECT_NEAR(a.pose.y, truth.y, 0.25) << k;
    EXPECT_NEAR(WrapAngle(a.pose.yaw - truth.yaw), 0.0, max_yaw_error) << k;
  });
  return {matched, returns};
}

TEST(BvcCells, RecognisesTheStreetDrivenTheOtherWayAndMeasuresWhereTheAgentIs) {
  BvcOptions o;
  o.match.max_relative_yaw_rad = M_PI;  // opposite-direction matches published
  const auto [matched, returns] = CheckReturnMatches(o);
  EXPECT_GT(returns, 50);
  EXPECT_GT(matched, returns * 8 / 10);
}

// lag_m: a frame's code is made 15 m later, of the map centred on the frame; the match is of
// that frame, carried by VO to the frame that publishes it (CheckReturnMatches compares it
// with the truth of the publishing frame).
TEST(BvcCells, ALaggedCodeIsMatchedAndCarriedToTheFrameThatPublishesIt) {
  BvcOptions o;
  o.match.max_relative_yaw_rad = M_PI;
  o.map.lag_m = 15.0;
  o.map.radius_m = 20.0;
  const auto [matched, returns] = CheckReturnMatches(o);
  EXPECT_GT(returns, 50);
  EXPECT_GT(matched, returns * 8 / 10);
}

// opposite_lag_m: opposite-direction places are registered 15 m later on the near maps centred
// on the two frames (the street's facades are seen from within 20 m only), carried by VO to the
// frame that publishes the match.
TEST(BvcCells, OppositePlacesAreRegisteredLaterOnNearMapsAndCarriedToTheCurrentFrame) {
  BvcOptions o;
  o.match.max_relative_yaw_rad = M_PI;
  o.match.opposite_lag_m = 15.0;
  o.match.opposite_radius_m = 20.0;
  o.match.opposite_near_m = 20.0;
  o.map.radius_m = 20.0;
  // The near maps hold fewer and nearer boundaries: they fix the yaw less well (6 of the
  // matches 0.7-0.9 deg off).
  const auto [matched, returns] = CheckReturnMatches(o, 0.02);
  EXPECT_GT(returns, 50);
  EXPECT_GT(matched, returns * 8 / 10);
  o.map.lag_m = 10.0;
  EXPECT_THROW(BvcCells{o}, std::invalid_argument);  // one lag or the other
}

// By default an opposite-direction registration is listed (bvc.csv) but not published.
TEST(BvcCells, OppositeDirectionMatchesAreRegisteredButNotPublishedByDefault) {
  int passing = 0, matched = 0;
  const int returns = DriveBack(BvcOptions{}, 3, [&](std::size_t, const BvcActivation& a, auto&) {
    matched += a.matched;
    passing += std::any_of(a.attempts.begin(), a.attempts.end(), [](const BvcAttempt& t) {
      return t.fitness >= MatchOptions{}.min_fitness && std::fabs(t.pose.yaw) > 3.0;
    });
  });
  EXPECT_GT(passing, returns / 2);
  EXPECT_EQ(matched, 0);
}

// The share of return-pass queries that register an outbound place within reach (at most
// 1.5 m along the street from the query by the truth; the passes are 7 m apart).
double ReachableShare(bool rank_by_vo) {
  BvcOptions o;
  o.match.rank_by_vo = rank_by_vo;
  int reachable = 0;
  const int returns = DriveBack(o, 3, [&](std::size_t k, const BvcActivation& a, const Drive& d) {
    reachable += std::any_of(a.attempts.begin(), a.attempts.end(), [&](const BvcAttempt& t) {
      return t.frame_seq < 301 && std::fabs(d.truth[t.frame_seq].x - d.truth[k].x) <= 1.5;
    });
  });
  return returns ? static_cast<double>(reachable) / returns : 0.0;
}

TEST(BvcCells, CandidatesNearestByVoReachTheOtherSideOfTheStreetWhereTheKeysDoNot) {
  const double by_vo = ReachableShare(true), by_key = ReachableShare(false);
  EXPECT_GT(by_vo, 0.95);
  EXPECT_LT(by_key, by_vo - 0.2) << by_key;
}

// The street driven twice the same way (the second pass 1 m further left, VO a little off):
// with cover_m, the second pass registers to the first and keeps (almost) none of its codes;
// without, every code is kept. Returns {codes kept, second-pass codes, of them kept, matched}.
struct TwoPasses {
  int kept = 0, second = 0, second_kept = 0, second_matched = 0;
};
TwoPasses DriveTwice(const BvcOptions& o) {
  const Points2 street = testing::SyntheticStreet(300.0, 5);
  BvcCells cells(o);
  TwoPasses r;
  std::uint64_t seq = 0;
  for (const int pass : {0, 1}) {
    for (int x = 0; x <= 300; ++x) {
      const Pose2 truth{double(x), pass ? -1.0 : -2.0, 0.0};
      const Pose2 vo{truth.x + 0.8 * pass, truth.y, truth.yaw};
      const auto a = cells.Step(seq++, 0, testing::ViewFrom(street, truth), CameraPose(vo), 0.0);
      r.kept += a.kept;
      if (!pass || !a.stored || x < 40 || x > 260) continue;
      ++r.second;
      r.second_kept += a.kept;
      r.second_matched += a.matched;
    }
  }
  EXPECT_EQ(static_cast<int>(cells.places().size()), r.kept);
  return r;
}

TEST(BvcCells, ARevisitThatRegistersToAStoredPlaceKeepsNoNewPlace) {
  BvcOptions o;
  const TwoPasses all = DriveTwice(o);
  EXPECT_GT(all.second, 50);
  EXPECT_EQ(all.second_kept, all.second);
  EXPECT_GT(all.second_matched, all.second * 8 / 10);
  o.match.cover_m = 5.0;
  const TwoPasses covered = DriveTwice(o);
  EXPECT_EQ(covered.second, all.second);
  EXPECT_LT(covered.second_kept, covered.second / 10);
  EXPECT_EQ(covered.second_matched, all.second_matched);  // the first pass is what they match
  EXPECT_LT(covered.kept, all.kept - covered.second * 8 / 10);
}

// A checkpoint of format_version 1 (the stored maps as points, before PackedMap) still loads:
// the model continues as the one that saved it.
TEST(BvcCells, AStateOfFormatVersion1LoadsAndContinuesIdentically) {
  const Points2 street = testing::SyntheticStreet(300.0, 4);
  BvcCells a{BvcOptions{}}, b{BvcOptions{}};
  const Drive d = OutAndBack();
  const auto step = [&](BvcCells& m, std::size_t k) {
    return m.Step(k, 0, testing::ViewFrom(street, d.truth[k]), CameraPose(d.vo[k]), d.vo[k].yaw);
  };
  for (std::size_t k = 0; k < 400; ++k) step(a, k);
  pb::BvcState v1;
  ASSERT_TRUE(v1.ParseFromString(a.SerializeState()));
  v1.set_format_version(1);
  for (std::size_t k = 0; k < a.places().size(); ++k) {
    pb::Place* q = v1.mutable_places(static_cast<int>(k));
    q->clear_map_pixels();
    q->clear_map_pixel_count();
    q->clear_map_cells();
    for (const auto& p : a.places()[k].map.PixelCentres()) {
      q->add_points(p.x());
      q->add_points(p.y());
    }
  }
  b.DeserializeState(v1.SerializeAsString());
  ASSERT_EQ(b.places().size(), a.places().size());
  for (std::size_t k = 0; k < a.places().size(); ++k) {
    EXPECT_EQ(b.places()[k].map.Pixels(), a.places()[k].map.Pixels()) << k;
  }
  std::size_t registered = 0;
  for (std::size_t k = 400; k < d.truth.size(); ++k) {
    const auto ra = step(a, k), rb = step(b, k);
    ASSERT_EQ(ra.matched, rb.matched) << k;
    ASSERT_EQ(ra.pose.x, rb.pose.x) << k;
    ASSERT_EQ(ra.attempts.size(), rb.attempts.size()) << k;
    registered += ra.attempts.size();
  }
  EXPECT_GT(registered, 50u);
  v1.set_format_version(3);
  EXPECT_THROW(b.DeserializeState(v1.SerializeAsString()), std::runtime_error);
}

// The lag modes: none, map.lag_m, match.opposite_lag_m.
enum class Lag { kNone, kCode, kOpposite };
class RestoredModel : public ::testing::TestWithParam<Lag> {};

// With lag_m, the restored state includes the frames waiting for their codes.
TEST_P(RestoredModel, ContinuesIdentically) {
  const Points2 street = testing::SyntheticStreet(300.0, 4);
  BvcOptions o;
  if (GetParam() != Lag::kNone) o.map.radius_m = 20.0;
  if (GetParam() == Lag::kCode) o.map.lag_m = 15.0;
  if (GetParam() == Lag::kOpposite) {
    o.match.opposite_lag_m = 15.0;
    o.match.opposite_radius_m = 20.0;
    o.match.opposite_near_m = 20.0;  // a facade 7-15 m to the side is seen from 11-22 m
  }
  BvcCells a(o), b(o);
  const Drive d = OutAndBack();
  const auto step = [&](BvcCells& m, std::size_t k) {
    return m.Step(k, 0, testing::ViewFrom(street, d.truth[k]), CameraPose(d.vo[k]), d.vo[k].yaw);
  };
  for (std::size_t k = 0; k < 400; ++k) step(a, k);
  b.DeserializeState(a.SerializeState());
  for (std::size_t k = 400; k < d.truth.size(); ++k) {
    const auto ra = step(a, k), rb = step(b, k);
    ASSERT_EQ(ra.stored, rb.stored) << k;
    ASSERT_EQ(ra.matched, rb.matched) << k;
    ASSERT_EQ(ra.match_frame_seq, rb.match_frame_seq) << k;
    ASSERT_EQ(ra.pose.x, rb.pose.x) << k;
    ASSERT_EQ(ra.code, rb.code) << k;
    ASSERT_EQ(ra.attempts.size(), rb.attempts.size()) << k;
    for (std::size_t t = 0; t < ra.attempts.size(); ++t) {
      ASSERT_EQ(ra.attempts[t].fitness, rb.attempts[t].fitness) << k;
    }
  }
  EXPECT_THROW(b.DeserializeState("not a state"), std::runtime_error);
}
INSTANTIATE_TEST_SUITE_P(Lag, RestoredModel,
                         ::testing::Values(Lag::kNone, Lag::kCode, Lag::kOpposite));

}  // namespace
}  // namespace cogmap::bvc
