#include "cogmap/services/convert.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace cogmap::services {
namespace {

// The checksum is the standard CRC-32 (zlib's) of the left then the right pixels, so an outside
// reader can verify a frame with any zlib; rows of a non-continuous image count as its pixels.
TEST(Convert, ChecksumIsCrc32OfLeftThenRightPixels) {
  std::string left = "1234", right = "56789";
  const cv::Mat l(1, 4, CV_8UC1, left.data()), r(1, 5, CV_8UC1, right.data());
  EXPECT_EQ(Crc32(l, r), 0xCBF43926u);  // the CRC-32 check value of "123456789"
  cv::Mat big(40, 60, CV_8UC1);
  cv::randu(big, 0, 255);
  const cv::Mat roi = big(cv::Rect(3, 5, 31, 17));
  ASSERT_FALSE(roi.isContinuous());
  EXPECT_EQ(Crc32(roi, big), Crc32(roi.clone(), big));
  EXPECT_NE(Crc32(roi, big), Crc32(big, roi));
}

TEST(Convert, StereoFrameRoundTripAndChecksum) {
  io::StereoPair p;
  p.frame_seq = 7;
  p.t_ns = 123456789;
  p.left = cv::Mat(37, 53, CV_8UC1);
  p.right = cv::Mat(37, 53, CV_8UC1);
  cv::randu(p.left, 0, 255);
  cv::randu(p.right, 0, 255);
  io::StereoCalib c;
  auto m = ToMsg(p, c, "player");
  io::StereoPair q;
  io::StereoCalib d;
  ASSERT_EQ(FromMsg(m, &q, &d), "");
  EXPECT_EQ(q.frame_seq, 7u);
  EXPECT_EQ(q.t_ns, 123456789);
  EXPECT_EQ(cv::norm(p.left, q.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(d.width, 53);
  m.left()[5] ^= 1;
  EXPECT_NE(FromMsg(m, &q, &d), "");
  m.left().pop_back();
  EXPECT_NE(FromMsg(m, &q, &d), "");
}

TEST(Convert, OdometryRoundTrip) {
  Odometry o;
  o.frame_seq = 3;
  o.dt = 0.1;
  o.v = 9.5;
  o.omega = -0.2;
  o.T_prev_cur.translation() << 0.1, 0.2, 0.95;
  o.status = OdometryStatus::kDegraded;
  o.oracle = true;
  Odometry b;
  ASSERT_EQ(FromMsg(ToMsg(o, "vo"), &b), "");
  EXPECT_EQ(b.v, o.v);
  EXPECT_EQ(b.status, o.status);
  EXPECT_TRUE(b.T_prev_cur.isApprox(o.T_prev_cur));
  EXPECT_TRUE(b.oracle);
  auto bad = ToMsg(o, "vo");
  bad.v(std::nan(""));
  EXPECT_NE(FromMsg(bad, &b), "");
  // A NaN in the motion itself used to reach every pose written after it (vo_poses.txt).
  bad = ToMsg(o, "vo");
  bad.T_prev_cur()[3] = std::nan("");
  EXPECT_NE(FromMsg(bad, &b), "");
  bad = ToMsg(o, "vo");
  bad.quality(std::numeric_limits<double>::infinity());
  EXPECT_NE(FromMsg(bad, &b), "");
}

TEST(Convert, NeuralStatesRoundTripAndShapeCheck) {
  HdState h;
  h.n_theta = 4;
  h.n_nu = 2;
  h.activity = {1, 2, 3, 4, 5, 6, 7, 8};
  h.heading = 0.5;
  HdState hb;
  ASSERT_EQ(FromMsg(ToMsg(h, "hd"), &hb), "");
  EXPECT_EQ(hb.activity, h.activity);
  auto hm = ToMsg(h, "hd");
  hm.n_nu(3);
  EXPECT_NE(FromMsg(hm, &hb), "");

  GridState g;
  g.module = 2;
  g.n_theta = 2;
  g.n_nu = 1;
  g.sheet = {1, 2, 3, 4};
  g.activity = {1, 2, 3, 4};
  g.phase_x = 1.0;
  GridState gb;
  ASSERT_EQ(FromMsg(ToMsg(g, "grid2"), &gb), "");
  EXPECT_EQ(gb.module, 2);
  EXPECT_EQ(gb.sheet, g.sheet);

  PlaceCode c;
  c.ids = {1, 5, 9};
  c.rates = {0.1f, 0.2f, 0.3f};
  c.n_cells = 6400;
  PlaceCode cb;
  ASSERT_EQ(FromMsg(ToMsg(c, "learned", "dg"), &cb), "");
  EXPECT_EQ(cb.ids, c.ids);
  auto cm = ToMsg(c, "learned", "dg");
  cm.ids()[1] = 0;
  EXPECT_NE(FromMsg(cm, &cb), "");

  ViewActivation v;
  v.view_id = 42;
  v.novel = true;
  ViewActivation vb;
  ASSERT_EQ(FromMsg(ToMsg(v, "lv"), &vb), "");
  EXPECT_EQ(vb.view_id, 42u);
  auto vm = ToMsg(v, "lv");
  vm.second_score(std::numeric_limits<double>::infinity());  // "no competitor": kept
  EXPECT_EQ(FromMsg(vm, &vb), "");
  vm.score(std::nan(""));
  EXPECT_NE(FromMsg(vm, &vb), "");
  vm = ToMsg(v, "lv");
  vm.covariance()[7] = std::nan("");
  EXPECT_NE(FromMsg(vm, &vb), "");

  hm = ToMsg(h, "hd");
  hm.omega(std::nan(""));
  EXPECT_NE(FromMsg(hm, &hb), "");
  cm = ToMsg(c, "learned", "dg");
  cm.rates()[2] = std::nan("");
  EXPECT_NE(FromMsg(cm, &cb), "");
}

TEST(Convert, BvcActivationRoundTripAndShapeCheck) {
  bvc::BvcActivation a;
  a.frame_seq = 7;
  a.stored = a.matched = true;
  a.match_frame_seq = 3;
  a.pose = {1.5, -7.0, 3.0};
  a.fitness = 0.9;
  a.n_directions = 2;
  a.n_distances = 3;
  a.code = {1, 2, 3, 4, 5, 6};
  a.along_yaw = 0.25;
  a.sigma_along_m = 1.5;
  a.sigma_across_m = 0.125;
  bvc::BvcActivation b;
  ASSERT_EQ(FromMsg(ToMsg(a, "bvc"), &b), "");
  EXPECT_EQ(b.along_yaw, 0.25);
  EXPECT_EQ(b.sigma_along_m, 1.5);
  EXPECT_EQ(b.sigma_across_m, 0.125);
  EXPECT_EQ(b.frame_seq, 7u);
  EXPECT_TRUE(b.matched);
  EXPECT_EQ(b.match_frame_seq, 3u);
  EXPECT_EQ(b.pose.y, -7.0);
  EXPECT_EQ(b.pose.yaw, 3.0);
  EXPECT_EQ(b.code, a.code);
  a.code.pop_back();
  EXPECT_NE(FromMsg(ToMsg(a, "bvc"), &b), "");
  a.code.push_back(6);
  a.sigma_along_m = std::nan("");
  EXPECT_NE(FromMsg(ToMsg(a, "bvc"), &b), "");
}

}  // namespace
}  // namespace cogmap::services
