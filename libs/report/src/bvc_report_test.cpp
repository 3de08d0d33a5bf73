#include "cogmap/report/bvc_report.h"

#include <cogmap/expmap/experience_map.h>
#include <gtest/gtest.h>

namespace cogmap::report {
namespace {

// Out along +x at 1 m per frame (frames 0-199), back along -x 3 m to the left (200-399).
std::vector<Pose2> OutAndBack() {
  std::vector<Pose2> gt;
  for (int k = 0; k < 200; ++k) gt.push_back({double(k), 0.0, 0.0});
  for (int k = 200; k < 400; ++k) gt.push_back({double(399 - k), 3.0, M_PI});
  return gt;
}

bvc::BvcRow Row(std::uint64_t frame, std::int64_t candidate, const Pose2& pose, double fitness,
                double margin, bool accepted) {
  bvc::BvcRow r{frame, candidate, {}};
  r.attempt.frame_seq = static_cast<std::uint64_t>(candidate);
  r.attempt.pose = pose;
  r.attempt.fitness = fitness;
  r.attempt.margin = margin;
  r.attempt.accepted = accepted;
  return r;
}

// Outbound stored frames every 10 m have no candidate; four return frames, each 3.2 m from an
// outbound stored frame, are the revisit queries (opposite direction):
//   300: correct, fitness 0.9, accepted;       310: 0.3 m off (correct), fitness 0.5, refused;
//   320: 2 m off at 0.7 with no margin, then correct at 0.6, accepted;  330: 5 m off at 0.4.
TEST(BvcReport, PrecisionAndRecallFollowTheThresholdAndTheGroundTruth) {
  const std::vector<Pose2> gt = OutAndBack();
  std::vector<bvc::BvcRow> rows;
  for (std::uint64_t f = 0; f < 200; f += 10) rows.push_back(Row(f, -1, {}, 0, 0, false));
  const auto truth = [&](std::uint64_t f, std::int64_t c) {
    return expmap::Between(gt[static_cast<std::size_t>(c)], gt[f]);
  };
  const auto off = [](Pose2 p, double dy) { return p.y += dy, p; };
  rows.push_back(Row(300, 100, truth(300, 100), 0.9, 0.3, true));
  rows.push_back(Row(310, 90, off(truth(310, 90), 0.3), 0.5, 0.2, false));
  rows.push_back(Row(320, 80, off(truth(320, 80), 2.0), 0.7, 0.05, false));
  rows.push_back(Row(320, 80, truth(320, 80), 0.6, 0.15, true));
  rows.push_back(Row(330, 70, off(truth(330, 70), 5.0), 0.4, 0.3, false));
  const BvcReportOptions o;  // 0.5 m, 1 deg; operating margin 0.1
  const BvcScore s = ScoreBvc(rows, gt, o);
  EXPECT_EQ(s.stored, 24);
  EXPECT_EQ(s.revisits, 4);
  EXPECT_EQ(s.opposite_revisits, 4);
  EXPECT_EQ(s.operating.accepted, 2);
  EXPECT_EQ(s.operating.correct, 2);
  EXPECT_DOUBLE_EQ(s.operating.precision, 1.0);
  EXPECT_DOUBLE_EQ(s.operating.recall, 0.5);
  EXPECT_EQ(s.opposite_correct, 2);
  EXPECT_EQ(s.opposite_accepted, 2);
  EXPECT_EQ(s.consistent, 2);
  EXPECT_DOUBLE_EQ(s.operating.min_fitness, 0.6);
  ASSERT_EQ(s.curve.size(), 101u);
  const BvcPrPoint& t45 = s.curve[45];  // 310 joins, correct; 320 keeps its margin-passing one
  EXPECT_EQ(t45.accepted, 3);
  EXPECT_DOUBLE_EQ(t45.precision, 1.0);
  EXPECT_DOUBLE_EQ(t45.recall, 0.75);
  const BvcPrPoint& t30 = s.curve[30];  // 330's wrong registration joins
  EXPECT_EQ(t30.accepted, 4);
  EXPECT_DOUBLE_EQ(t30.precision, 0.75);
  EXPECT_DOUBLE_EQ(t30.recall, 0.75);
  const BvcPrPoint& n45 = s.curve_no_margin[45];  // without the margin 320 takes the 2 m one
  EXPECT_EQ(n45.accepted, 3);
  EXPECT_EQ(n45.correct, 2);
  EXPECT_DOUBLE_EQ(n45.recall, 0.5);
  // The margin swept at the operating fitness 0.55: with none, 320 takes its 2 m registration.
  ASSERT_EQ(s.curve_margin.size(), 61u);
  EXPECT_EQ(s.curve_margin[0].accepted, 2);
  EXPECT_EQ(s.curve_margin[0].correct, 1);
  EXPECT_EQ(s.curve_margin[20].correct, 2);   // margin 0.1
  EXPECT_EQ(s.curve_margin[60].accepted, 1);  // margin 0.3: 300 only
  EXPECT_EQ(s.correct_loose, 2);
  EXPECT_EQ(s.curve[95].accepted, 0);
  EXPECT_DOUBLE_EQ(s.curve[95].precision, 1.0);

  // A stricter criterion turns 310's 0.3 m into a wrong accept below 0.5.
  BvcReportOptions strict = o;
  strict.correct_m = 0.2;
  const BvcScore st = ScoreBvc(rows, gt, strict);
  EXPECT_EQ(st.curve[45].correct, 2);
  EXPECT_TRUE(st.wrong.empty());
  // A wrong accept at the operating point is listed.
  rows[rows.size() - 2].attempt.pose.x += 1.0;
  const BvcScore w = ScoreBvc(rows, gt, o);
  ASSERT_EQ(w.wrong.size(), 1u);
  EXPECT_EQ(w.wrong[0].frame, 320u);
  EXPECT_NEAR(w.wrong[0].error_m, 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(w.operating.precision, 0.5);
}

// A street's match: 2 m off along the street (x), exact across it and in yaw. Strictly wrong;
// within its own uncertainty only when its sigma along the street's axis says 2 m is possible.
TEST(BvcReport, AMatchOffAlongTheStreetIsConsistentOnlyWhenItsSigmaSaysSo) {
  const std::vector<Pose2> gt = OutAndBack();
  const auto row = [&](double along_yaw, double sigma_along) {
    Pose2 p = expmap::Between(gt[100], gt[300]);
    p.x += 2.0;
    bvc::BvcRow r = Row(300, 100, p, 0.9, 0.3, true);
    r.attempt.along_yaw = along_yaw;
    r.attempt.sigma_along_m = sigma_along;
    r.attempt.sigma_across_m = 0.2;
    return r;
  };
  const BvcReportOptions o;
  const auto score = [&](const bvc::BvcRow& r) { return ScoreBvc({r}, gt, o); };
  EXPECT_EQ(score(row(0.0, 1.2)).consistent, 1);         // 2 m <= 2 x 1.2 along the axis
  EXPECT_EQ(score(row(0.0, 1.2)).operating.correct, 0);  // but not within 0.5 m
  EXPECT_EQ(score(row(0.0, 1.2)).opposite_consistent, 1);
  EXPECT_EQ(score(row(0.0, 0.5)).consistent, 0);       // its sigma does not cover 2 m
  EXPECT_EQ(score(row(M_PI / 2, 1.2)).consistent, 0);  // the weak axis is across: 2 m along
}

}  // namespace
}  // namespace cogmap::report
