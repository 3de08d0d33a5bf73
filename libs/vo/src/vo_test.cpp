#include <cogmap/config/reader.h>
#include <cogmap/io/kitti.h>
#include <cogmap/vo/rig_offset.h>
#include <cogmap/vo/vo.h>
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>

namespace cogmap::vo {
namespace {

// The real KITTI 06 clip (51 frames), loaded once for all tests.
struct Clip {
  std::unique_ptr<io::KittiDataset> data;
  std::vector<io::StereoPair> pairs;
};

const Clip& RealClip() {
  static Clip clip = [] {
    Clip c;
    const auto shared = io::SharedDataDir();
    if (!shared) return c;
    c.data = std::make_unique<io::KittiDataset>(*shared + "/kitti/images/KITTI_sequence_1");
    for (std::size_t i = 0; i < c.data->size(); ++i) c.pairs.push_back(c.data->Load(i));
    return c;
  }();
  return clip;
}

#define REQUIRE_CLIP()                           \
  if (RealClip().pairs.empty())                  \
  GTEST_SKIP() << "shared KITTI data not found " \
                  "(kitti/images/KITTI_sequence_1)"

io::Poses GroundTruthFromFirst(const io::KittiDataset& data, std::size_t n) {
  io::Poses gt;
  const Eigen::Isometry3d T0_inv = data.poses()[0].inverse();
  for (std::size_t i = 0; i < n; ++i) gt.push_back(T0_inv * data.poses()[i]);
  return gt;
}

double PathLength(const io::Poses& p) {
  double l = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    l += (p[i].translation() - p[i - 1].translation()).norm();
  return l;
}

TEST(Velocity, PaperFormulaSignsFollowTheCogmapConvention) {
  // Camera turning left (CCW seen from above) = rotation about the camera's -y axis.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.05, -Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(-0.03, 0.01, 1.2);
  double v = 0, omega = 0;
  VelocityFromMotion(T, 0.1, &v, &omega);
  EXPECT_NEAR(omega, 0.5, 1e-9);
  EXPECT_NEAR(v, std::hypot(0.03, 1.2) / 0.1, 1e-9);  // the vertical component is ignored
  T.translation() = Eigen::Vector3d(0, 0, -0.5);
  VelocityFromMotion(T, 0.1, &v, &omega);
  EXPECT_NEAR(v, -5.0, 1e-9);
  VelocityFromMotion(T, 0.0, &v, &omega);
  EXPECT_EQ(v, 0.0);
  EXPECT_EQ(omega, 0.0);
}

TEST(Velocity, IntegrateComposesRelativeMotions) {
  std::vector<Odometry> odo(3);
  odo[1].T_prev_cur.translation() = Eigen::Vector3d(0, 0, 1);
  odo[2].T_prev_cur.linear() =
      Eigen::AngleAxisd(M_PI / 2, -Eigen::Vector3d::UnitY()).toRotationMatrix();
  odo[2].T_prev_cur.translation() = Eigen::Vector3d(0, 0, 1);
  const io::Poses poses = IntegrateOdometry(odo);
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_TRUE(poses[0].isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_NEAR(poses[2].translation().z(), 2.0, 1e-12);
  // After a left turn the camera's forward axis points to world -x.
  EXPECT_NEAR((poses[2].linear() * Eigen::Vector3d::UnitZ()).x(), -1.0, 1e-12);
}

// The "no motion" fallback displaces the constant-velocity alignment only when clearly better;
// without a prior (the forward fan after initialisation) the best score wins.
TEST(Tracking, FallbackAlignmentNeedsItsMarginToReplaceThePriors) {
  const double cv = 0.070;  // inlier share 0.87 / rms 12.4: degraded
  EXPECT_FALSE(ReplacesBestAlignment(0.072, cv, /*fallback=*/true, 0.1));
  EXPECT_TRUE(ReplacesBestAlignment(0.080, cv, /*fallback=*/true, 0.1));
  EXPECT_TRUE(ReplacesBestAlignment(0.072, cv, /*fallback=*/true, 0.0));
  EXPECT_TRUE(ReplacesBestAlignment(0.072, cv, /*fallback=*/false, 0.1));
  EXPECT_FALSE(ReplacesBestAlignment(cv, cv, /*fallback=*/false, 0.0));
  EXPECT_TRUE(ReplacesBestAlignment(0.0, -1.0, /*fallback=*/false, 0.1));  // the first guess
}

TEST(Options, DefaultConfigFileParsesAndBadValuesAreRejected) {
  const VoOptions o = config::ParseFile<VoOptions>("config/vo.yaml");
  const VoOptions d;
  EXPECT_EQ(o.pyramid_levels, d.pyramid_levels);
  EXPECT_EQ(o.window.size, d.window.size);
  EXPECT_EQ(o.tracker.iterations, d.tracker.iterations);
  EXPECT_THROW(config::ParseString<VoOptions>("window:\n  size: 3\n  fixed: 3\n"),
               config::ConfigError);
  EXPECT_THROW(config::ParseString<VoOptions>("tracker:\n  hubr: 3\n"), config::ConfigError);
  EXPECT_EQ(config::ParseString<VoOptions>("tracker:\n  huber: 5\n").tracker.huber, 5.0f);
}

TEST(Stereo, RecoversAKnownSubpixelShiftOnRealImage) {
  REQUIRE_CLIP();
  const cv::Mat& left = RealClip().pairs[0].left;
  // Right image = left shifted by 12.5 px (average of two integer shifts), so the true
  // disparity of every pixel is 12.5.
  cv::Mat right(left.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < left.rows; ++y) {
    for (int x = 0; x + 13 < left.cols; ++x) {
      right.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(
          (left.at<std::uint8_t>(y, x + 12) + left.at<std::uint8_t>(y, x + 13) + 1) / 2);
    }
  }
  const auto cam = CameraFromCalib(RealClip().data->calib());
  const auto pyr = BuildPyramid(left, cam, 1);
  const StereoOptions so;
  int matched = 0, within_tenth = 0, gross = 0;
  std::vector<float> ds;
  const auto points = SelectPoints(pyr[0], SelectionOptions());
  ASSERT_GT(points.size(), 1000u);
  for (const auto& px : points) {
    const float d = MatchDisparity(left, right, px.x(), px.y(), so);
    if (d < 0) continue;
    ++matched;
    within_tenth += std::abs(d - 12.5f) < 0.1f;
    gross += std::abs(d - 12.5f) > 1.0f;
    ds.push_back(d);
  }
  ASSERT_GT(matched, static_cast<int>(points.size() / 2));
  std::sort(ds.begin(), ds.end());
  EXPECT_NEAR(ds[ds.size() / 2], 12.5f, 0.02f);               // median: no subpixel bias
  EXPECT_GT(within_tenth, static_cast<int>(0.75 * matched));  // most within 0.1 px
  EXPECT_LT(gross, static_cast<int>(0.01 * matched) + 1);     // few mismatches (> 1 px)
}

// Sky and clouds kilometres away match at disparity 0: dropped by default (no depth), kept as far
// points (MatchDisparity returns 0) only with stereo.far_points. Near matches are unchanged.
TEST(Stereo, MatchesAtInfinityAreFarPointsOnlyWhenAsked) {
  cv::Mat left(120, 200, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(left, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(left, left, cv::Size(5, 5), 1.0);
  cv::Mat near(left.size(), CV_8UC1, cv::Scalar(0));
  left.colRange(7, left.cols).copyTo(near.colRange(0, left.cols - 7));  // disparity 7
  StereoOptions keep;
  keep.far_points = true;
  int dropped = 0, far = 0, near_same = 0, tried = 0;
  for (int v = 20; v < 100; v += 9) {
    for (int u = 60; u < 180; u += 11) {
      ++tried;
      dropped += MatchDisparity(left, left, u, v, StereoOptions()) < 0;
      far += MatchDisparity(left, left, u, v, keep) == 0.0f;
      near_same += MatchDisparity(left, near, u, v, keep) ==
                   MatchDisparity(left, near, u, v, StereoOptions());
    }
  }
  EXPECT_EQ(dropped, tried);
  EXPECT_GT(far, tried * 9 / 10);
  EXPECT_EQ(near_same, tried);
  EXPECT_THROW(config::ParseString<VoOptions>("stereo:\n  far_disparity: 0.5\n"),
               config::ConfigError);
}

// A rig whose right image is the real left image moved by 12 px and by `rows` rows (bilinear),
// with a gain, an offset and independent sensor noise (sigma 1.5) on both images: the row
// offset estimate must read -rows (L(u, v) = R(u - d, v + dv)).
double EstimateOnShiftedRealImage(float rows) {
  const cv::Mat& image = RealClip().pairs[0].left;
  cv::RNG rng(21);
  auto noisy = [&rng](const cv::Mat& img) {
    cv::Mat noise(img.size(), CV_32F), out;
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.5);
    img.convertTo(out, CV_32F);
    out += noise;
    out.convertTo(out, CV_8U);
    return out;
  };
  cv::Mat moved(image.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x + 12 < image.cols; ++x) {
      moved.at<std::uint8_t>(y, x) =
          cv::saturate_cast<std::uint8_t>(1.06 * image.at<std::uint8_t>(y, x + 12) + 3.0);
    }
  }
  const cv::Mat left = noisy(image);
  const cv::Mat right = noisy(ShiftRows(moved, rows));
  const ImageLevel l0 = BuildPyramid(left, CameraFromCalib(RealClip().data->calib()), 1)[0];
  std::vector<StereoMatch> matches;
  for (const auto& px : SelectPoints(l0, SelectionOptions())) {
    const float d = MatchDisparity(left, right, px.x(), px.y(), StereoOptions());
    if (d > 0) matches.push_back({static_cast<float>(px.x()), static_cast<float>(px.y()), d});
  }
  const RowOffsetEstimate est = EstimateRowOffset(left, right, matches, 0.0, RowOffsetOptions());
  EXPECT_GT(est.matches, 500);
  return est.offset;
}

TEST(Stereo, RowOffsetOfTheRightCameraIsEstimated) {
  REQUIRE_CLIP();
  for (const float rows : {0.0f, 0.3f, -0.5f, 0.12f}) {
    const double est = EstimateOnShiftedRealImage(rows);
    RecordProperty("estimate_" + std::to_string(rows), std::to_string(est));
    EXPECT_NEAR(est, -rows, 0.05) << "right image moved by " << rows << " rows";
  }
}

// Real 4-view matches of KITTI 00 (l1avgvo): triangulating the previous stereo pair and moving
// the points by the ground-truth motion must land on the current left and right matches. This
// checks the stereo conventions (disparity sign, baseline side, inverse depth) the VO uses.
TEST(Stereo, TriangulationAgreesWithRealFourViewMatchesAndGroundTruth) {
  const auto shared = io::SharedDataDir();
  if (!shared) GTEST_SKIP() << "shared KITTI data not found";
  const std::string dir = *shared + "/kitti/l1avgvo/seq00_part1/";
  const io::Poses gt = io::ReadKittiPoses(*shared + "/kitti/poses/00.txt");
  const PinholeCamera cam{718.856f, 718.856f, 607.1928f, 185.2157f};
  const double baseline = 0.5372;
  for (int k : {100, 150, 200, 250}) {
    std::ifstream in(dir + std::to_string(k) + "_to_" + std::to_string(k + 1) + ".txt");
    ASSERT_TRUE(in.good()) << k;
    const Eigen::Isometry3d T_cur_prev = gt[k + 1].inverse() * gt[k];
    std::vector<double> err_left, err_right, err_static;
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::vector<double> f;
      for (double x; ls >> x;) f.push_back(x);
      if (f.size() != 9 || f[0] - f[2] < 5) continue;  // malformed rows; far points are noise
      const Eigen::Vector3d X_prev = TriangulateRectified(cam, baseline, f[0], f[1], f[2]);
      const Eigen::Vector3d X_cur = T_cur_prev * X_prev;
      err_left.push_back(
          (ProjectRectified(cam, baseline, X_cur, false) - Eigen::Vector2d(f[4], f[5])).norm());
      err_right.push_back(
          (ProjectRectified(cam, baseline, X_cur, true) - Eigen::Vector2d(f[6], f[7])).norm());
      err_static.push_back(
          (ProjectRectified(cam, baseline, X_prev, false) - Eigen::Vector2d(f[4], f[5])).norm());
    }
    ASSERT_GT(err_left.size(), 100u) << k;
    ASSERT_EQ(err_static.size(), err_left.size());
    std::sort(err_left.begin(), err_left.end());
    std::sort(err_right.begin(), err_right.end());
    // Integer match coordinates: about a pixel of noise, amplified by depth from disparity.
    EXPECT_LT(err_left[err_left.size() / 2], 2.0) << "frame " << k;
    EXPECT_LT(err_right[err_right.size() / 2], 2.0) << "frame " << k;
    // The check has teeth: ignoring the motion leaves much larger errors.
    std::sort(err_static.begin(), err_static.end());
    EXPECT_GT(err_static[err_static.size() / 2], 2 * err_left[err_left.size() / 2])
        << "frame " << k;
  }
}

TEST(Tracker, AlignsTheSecondRealFrameToGroundTruth) {
  REQUIRE_CLIP();
  const Clip& clip = RealClip();
  VoOptions o;
  o.window.enabled = false;
  StereoVo vo(o, clip.data->calib());
  EXPECT_EQ(vo.Step(clip.pairs[0]).status, OdometryStatus::kInitialising);
  const Odometry odo = vo.Step(clip.pairs[1]);
  EXPECT_EQ(odo.status, OdometryStatus::kOk);
  const Eigen::Isometry3d gt = clip.data->poses()[0].inverse() * clip.data->poses()[1];
  EXPECT_LT((odo.T_prev_cur.translation() - gt.translation()).norm(), 0.04);
  EXPECT_LT(Eigen::AngleAxisd(odo.T_prev_cur.linear().transpose() * gt.linear()).angle(), 0.003);
  EXPECT_NEAR(odo.dt, clip.data->times()[1] - clip.data->times()[0], 1e-6);
  EXPECT_GT(odo.v, 10.0);  // KITTI 06 starts at about 12 m/s
}

TEST(Vo, RealKitti06ClipEndPointDriftBelowTwoPercent) {
  REQUIRE_CLIP();
  const Clip& clip = RealClip();
  StereoVo vo(config::ParseFile<VoOptions>("config/vo.yaml"), clip.data->calib());
  std::vector<Odometry> odo;
  for (const auto& p : clip.pairs) odo.push_back(vo.Step(p));
  const io::Poses est = IntegrateOdometry(odo);
  const io::Poses gt = GroundTruthFromFirst(*clip.data, clip.pairs.size());
  const double drift = (est.back().translation() - gt.back().translation()).norm();
  const double length = PathLength(gt);
  RecordProperty("drift_percent", std::to_string(100 * drift / length));
  EXPECT_LT(drift, 0.02 * length) << "drift " << drift << " m over " << length << " m";
  for (std::size_t i = 1; i < odo.size(); ++i) EXPECT_EQ(odo[i].status, OdometryStatus::kOk) << i;
  EXPECT_GT(vo.num_keyframes_created(), 3u);
}

struct ClipRun {
  double drift_pct = 0;    // end-point drift, % of the ground-truth path
  double ratio = 0;        // VO / ground-truth path length
  double offset_px = 0;    // the VO's disparity offset at the end (configured or estimated)
  double vertical_px = 0;  // the VO's vertical offset at the end (configured or estimated)
};

ClipRun RunRealClip(const VoOptions& options) {
  const Clip& clip = RealClip();
  StereoVo vo(options, clip.data->calib());
  std::vector<Odometry> odo;
  for (const auto& p : clip.pairs) odo.push_back(vo.Step(p));
  const io::Poses est = IntegrateOdometry(odo);
  const io::Poses gt = GroundTruthFromFirst(*clip.data, clip.pairs.size());
  ClipRun r;
  r.drift_pct = 100 * (est.back().translation() - gt.back().translation()).norm() / PathLength(gt);
  r.ratio = PathLength(est) / PathLength(gt);
  r.offset_px = vo.disparity_offset();
  r.vertical_px = vo.vertical_offset();
  ::testing::Test::RecordProperty("drift_percent", std::to_string(r.drift_pct));
  ::testing::Test::RecordProperty("path_length_ratio", std::to_string(r.ratio));
  return r;
}

// Pins the real clip's drift and scale (numbers in libs/vo/README.md, issue 21). The default
// (rectification taken as exact) reads the clip 0.32 % long: its static stereo depths come out
// too far, as from disparities read ~0.1-0.15 px short. With the window estimating the right
// camera's horizontal offset the scale is in (0.9987); the rest of the drift is the heading
// (+0.53 deg over frames 1-5) and translation direction offset (+0.2 deg up) that an
// independent feature-based VO and ORB-SLAM2 (on KITTI 00) show against the ground truth too.
TEST(Vo, RealKitti06ClipDriftAndPathLengthRatioPinned) {
  REQUIRE_CLIP();
  const VoOptions defaults = config::ParseFile<VoOptions>("config/vo.yaml");
  const ClipRun plain = RunRealClip(defaults);
  EXPECT_NEAR(plain.drift_pct, 0.919, 0.03);
  EXPECT_NEAR(plain.ratio, 1.0032, 0.0005);
  EXPECT_EQ(plain.offset_px, 0.0);

  VoOptions estimate = defaults;
  estimate.window.estimate_disparity_offset = true;
  const ClipRun est = RunRealClip(estimate);
  EXPECT_NEAR(est.drift_pct, 0.867, 0.03);
  EXPECT_LT(est.drift_pct, plain.drift_pct);
  EXPECT_NEAR(est.ratio, 1.0, 0.003);  // the bar
  // Pinned with the defaults (4 window iterations per keyframe, the window in the keyframe's
  // frame); 0.9987 with 2 and the window deferred to the next frame (issue 18).
  EXPECT_NEAR(est.ratio, 0.9997, 0.0005);
  EXPECT_NEAR(est.offset_px, 0.142, 0.03);
}

// A known disparity offset reaches the window's stereo residuals too (it used to correct the
// static stereo depths only, and the window undid it: +-0.1 px moved the ratio by < 0.03 %).
TEST(Vo, RealKitti06ClipKnownDisparityOffsetSetsTheScale) {
  REQUIRE_CLIP();
  VoOptions options = config::ParseFile<VoOptions>("config/vo.yaml");
  options.stereo.disparity_offset = 0.1f;
  const ClipRun r = RunRealClip(options);
  EXPECT_NEAR(r.ratio, 1.0000, 0.0005);
  EXPECT_NEAR(r.drift_pct, 0.863, 0.03);
  EXPECT_FLOAT_EQ(r.offset_px, 0.1);
}

// The online vertical offset estimate reads the real rig as rectified (|median of the first five
// keyframes| < the 0.05 px deadband, -0.03), so the clip's numbers stay those of the default.
TEST(Vo, RealKitti06ClipVerticalOffsetEstimateLeavesTheRigAlone) {
  REQUIRE_CLIP();
  VoOptions options = config::ParseFile<VoOptions>("config/vo.yaml");
  options.stereo.estimate_vertical_offset = true;
  const ClipRun r = RunRealClip(options);
  EXPECT_EQ(r.vertical_px, 0.0);
  EXPECT_NEAR(r.drift_pct, 0.919, 0.03);
  EXPECT_NEAR(r.ratio, 1.0032, 0.0005);
}

TEST(Vo, BadInputIsFlaggedAndTrackingRecovers) {
  REQUIRE_CLIP();
  const Clip& clip = RealClip();
  StereoVo vo(VoOptions(), clip.data->calib());
  const std::size_t n = 24;
  std::vector<Odometry> odo;
  std::vector<OdometryStatus> expected_bad;
  for (std::size_t i = 0; i < n; ++i) {
    io::StereoPair p = clip.pairs[i];
    p.left = p.left.clone();
    p.right = p.right.clone();
    if (i >= 16) {  // exposure jump: 40 % darker from frame 16 on
      p.left.convertTo(p.left, CV_8UC1, 0.6);
      p.right.convertTo(p.right, CV_8UC1, 0.6);
    }
    odo.push_back(vo.Step(p));
    // Inject a bad pair after frames 4, 7, 10, 12, 13 (same timestamps +1 ns).
    io::StereoPair bad = p;
    bad.t_ns += 1;
    bool inject = true;
    if (i == 4) {
      bad.left = cv::Mat::zeros(p.left.size(), CV_8UC1);  // black
    } else if (i == 7) {
      bad.left = cv::Mat(p.left.size(), CV_8UC1, cv::Scalar(255));  // saturated
      bad.right = bad.left.clone();
    } else if (i == 10) {
      // repeated frame (same content, later time stamp)
    } else if (i == 12) {
      bad.right = p.right(cv::Rect(0, 0, p.right.cols - 2, p.right.rows)).clone();  // sizes
    } else if (i == 13) {
      cv::resize(p.left, bad.left, cv::Size(640, 200));
      cv::resize(p.right, bad.right, cv::Size(640, 200));  // consistent, but not the stream's size
    } else {
      inject = false;
    }
    if (inject) {
      const Odometry b = vo.Step(bad);
      EXPECT_EQ(b.status, OdometryStatus::kBadInput) << "after frame " << i;
      EXPECT_EQ(b.dt, 0.0);
      EXPECT_EQ(b.v, 0.0);
      EXPECT_TRUE(b.T_prev_cur.isApprox(Eigen::Isometry3d::Identity()));
    }
  }
  // Every real frame after the first is still tracked; the exposure jump is flagged as degraded.
  for (std::size_t i = 1; i < n; ++i) {
    const OdometryStatus want = i == 16 ? OdometryStatus::kDegraded : OdometryStatus::kOk;
    EXPECT_EQ(odo[i].status, want) << "frame " << i;
    EXPECT_GT(odo[i].v, 10.0) << "frame " << i;  // 12 m/s throughout, also across the gaps
  }
  const io::Poses est = IntegrateOdometry(odo);
  const io::Poses gt = GroundTruthFromFirst(*clip.data, n);
  EXPECT_LT((est.back().translation() - gt.back().translation()).norm(), 0.03 * PathLength(gt));
}

TEST(Vo, TrackingLossIsReportedAndReinitialisedFromStereo) {
  REQUIRE_CLIP();
  const Clip& clip = RealClip();
  StereoVo vo(VoOptions(), clip.data->calib());
  for (std::size_t i = 0; i < 6; ++i) vo.Step(clip.pairs[i]);
  // A textured but unrelated image pair (noise): passes the input check, cannot be tracked.
  io::StereoPair noise = clip.pairs[6];
  std::mt19937 rng(3);
  noise.left = cv::Mat(clip.pairs[6].left.size(), CV_8UC1);
  noise.right = cv::Mat(clip.pairs[6].left.size(), CV_8UC1);
  for (cv::Mat* m : {&noise.left, &noise.right}) {
    for (int y = 0; y < m->rows; ++y) {
      for (int x = 0; x < m->cols; ++x)
        m->at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(rng() % 256);
    }
  }
  const Odometry lost = vo.Step(noise);
  EXPECT_EQ(lost.status, OdometryStatus::kLost);
  EXPECT_EQ(lost.v, 0.0);
  EXPECT_EQ(lost.omega, 0.0);
  // Frame 7 cannot be tracked against the noise keyframe either: lost again, re-initialised
  // from its stereo pair; frames 8.. track normally again with a sane speed.
  std::vector<Odometry> after;
  for (std::size_t i = 7; i < 14; ++i) after.push_back(vo.Step(clip.pairs[i]));
  EXPECT_NE(after[0].status, OdometryStatus::kOk);
  for (std::size_t k = 2; k < after.size(); ++k) {
    EXPECT_EQ(after[k].status, OdometryStatus::kOk) << "frame " << 7 + k;
    EXPECT_NEAR(after[k].v, 12.0, 1.0);
  }
}

// vo_run --probe-gt: aligning from the ground-truth motion changes nothing in the VO, and on
// good frames it lands where Step's own alignment does.
TEST(Vo, ProbeAlignmentFromGroundTruthLeavesTheStateAlone) {
  REQUIRE_CLIP();
  const Clip& clip = RealClip();
  StereoVo a(VoOptions(), clip.data->calib()), b(VoOptions(), clip.data->calib());
  for (std::size_t i = 0; i < 8; ++i) {
    TrackResult probe;
    if (i > 0)
      probe = b.ProbeAlignment(clip.pairs[i],
                               clip.data->poses()[i - 1].inverse() * clip.data->poses()[i]);
    const Odometry oa = a.Step(clip.pairs[i]), ob = b.Step(clip.pairs[i]);
    EXPECT_EQ(oa.T_prev_cur.matrix(), ob.T_prev_cur.matrix()) << "frame " << i;
    if (i < 2) continue;
    const Eigen::Isometry3d apart = probe.T_cur_ref * b.last_track().T_cur_ref.inverse();
    EXPECT_LT(Eigen::AngleAxisd(apart.linear()).angle(), 0.2 * M_PI / 180) << "frame " << i;
    EXPECT_LT(apart.translation().norm(), 0.1) << "frame " << i;
    EXPECT_NEAR(probe.rms, b.last_track().rms, 0.5) << "frame " << i;
    EXPECT_GT(b.last_track().yaw_sigma, 0.0);
  }
}

// keyframe.flow_reference_width: at half resolution the same turn moves the points half as many
// pixels, so px thresholds made keyframes half as often (the held-out hill routes lost their
// sharp turns at 620x188); scaled with the width, a half-res run keyframes more often, and a run
// at the reference width is unchanged.
TEST(Vo, KeyframeFlowThresholdsScaleWithTheImageWidth) {
  REQUIRE_CLIP();
  const Clip& clip = RealClip();
  io::StereoCalib half = clip.data->calib();
  half.fx /= 2;
  half.fy /= 2;
  half.cx = (half.cx + 0.5) / 2 - 0.5;
  half.cy = (half.cy + 0.5) / 2 - 0.5;
  half.width /= 2;
  half.height /= 2;
  VoOptions px, scaled;
  px.keyframe.flow_reference_width = 0;
  scaled.keyframe.flow_reference_width = clip.pairs[0].left.cols;
  StereoVo px_half(px, half), scaled_half(scaled, half);
  StereoVo px_full(px, clip.data->calib()), scaled_full(scaled, clip.data->calib());
  for (std::size_t i = 0; i < 30; ++i) {
    io::StereoPair p = clip.pairs[i];
    cv::resize(clip.pairs[i].left, p.left, cv::Size(half.width, half.height), 0, 0, cv::INTER_AREA);
    cv::resize(clip.pairs[i].right, p.right, cv::Size(half.width, half.height), 0, 0,
               cv::INTER_AREA);
    px_half.Step(p);
    scaled_half.Step(p);
    if (i < 12) {
      const Odometry a = px_full.Step(clip.pairs[i]), b = scaled_full.Step(clip.pairs[i]);
      EXPECT_EQ(a.T_prev_cur.matrix(), b.T_prev_cur.matrix()) << "frame " << i;
    }
  }
  EXPECT_GT(scaled_half.num_keyframes_created(), px_half.num_keyframes_created() + 2);
}

// The native window solver (the default) against Ceres (the baseline it replaced) on one full
// window of the real clip collected without optimisation: both lower the same cost to within 0.1 %
// of each other and move the keyframes to the same poses (to 1 mm; measured 4 um of a 7 cm move).
TEST(Window, NativeSolverAgreesWithCeres) {
  REQUIRE_CLIP();
  const Clip& clip = RealClip();
  VoOptions collect;
  collect.window.enabled = false;
  StereoVo vo(collect, clip.data->calib());
  for (std::size_t i = 0; i < clip.pairs.size() && vo.window().size() < 6; ++i)
    vo.Step(clip.pairs[i]);
  ASSERT_EQ(vo.window().size(), 6u);
  auto optimise = [&](WindowSolver solver, WindowStats* stats) {
    std::deque<std::shared_ptr<Keyframe>> window;
    for (const auto& kf : vo.window()) window.push_back(std::make_shared<Keyframe>(*kf));
    WindowOptions o;
    o.solver = solver;
    *stats = WindowOptimizer(o, clip.data->calib().baseline, 0.0).Optimize(&window);
    return window;
  };
  WindowStats native_stats, ceres_stats;
  const auto native = optimise(WindowSolver::kNative, &native_stats);
  const auto ceres = optimise(WindowSolver::kCeres, &ceres_stats);
  EXPECT_EQ(native_stats.temporal_residuals, ceres_stats.temporal_residuals);
  EXPECT_NEAR(native_stats.initial_cost, ceres_stats.initial_cost, 1e-9 * ceres_stats.initial_cost);
  EXPECT_LT(native_stats.final_cost, 0.95 * native_stats.initial_cost);
  EXPECT_NEAR(native_stats.final_cost, ceres_stats.final_cost, 1e-3 * ceres_stats.final_cost);
  double moved = 0, apart = 0;
  for (std::size_t k = 0; k < native.size(); ++k) {
    const Eigen::Isometry3d d = native[k]->T_w_c.inverse() * ceres[k]->T_w_c;
    apart = std::max(apart, d.translation().norm());
    EXPECT_LT(d.translation().norm(), 0.001) << "keyframe " << k;
    EXPECT_LT(Eigen::AngleAxisd(d.linear()).angle(), 1e-4) << "keyframe " << k;
    moved = std::max(moved,
                     (native[k]->T_w_c.translation() - vo.window()[k]->T_w_c.translation()).norm());
  }
  EXPECT_GT(moved, 0.005) << "the window did not move the poses: nothing was compared";
  RecordProperty("largest_correction_m", std::to_string(moved));
  RecordProperty("largest_solver_difference_m", std::to_string(apart));
  RecordProperty("final_cost_native_over_ceres",
                 std::to_string(native_stats.final_cost / ceres_stats.final_cost));
}

TEST(Vo, DeterministicForTheSameInput) {
  REQUIRE_CLIP();
  const Clip& clip = RealClip();
  StereoVo a(VoOptions(), clip.data->calib()), b(VoOptions(), clip.data->calib());
  for (std::size_t i = 0; i < 6; ++i) {
    const Odometry oa = a.Step(clip.pairs[i]), ob = b.Step(clip.pairs[i]);
    EXPECT_EQ(oa.T_prev_cur.matrix(), ob.T_prev_cur.matrix());
    EXPECT_EQ(oa.v, ob.v);
  }
}

}  // namespace
}  // namespace cogmap::vo
