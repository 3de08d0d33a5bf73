// Geometric verification on real images: the 51-frame KITTI 06 clip (a straight street, 1.2 m
// per frame) with its ground truth. A view stored at frame i must register to frame i + k with
// the ground-truth relative pose, and must refuse a frame of another stretch of the street.
#include <cogmap/io/kitti.h>
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/localview/view_geometry.h>
#include <gtest/gtest.h>

#include <cmath>

namespace cogmap::localview {
namespace {

struct Clip {
  std::vector<io::StereoPair> pairs;
  io::Poses poses;
  io::StereoCalib camera;
};

const Clip& Kitti06() {
  static const Clip clip = [] {
    Clip c;
    const auto shared = io::SharedDataDir();
    if (!shared) return c;
    io::KittiDataset ds(*shared + "/kitti/images/KITTI_sequence_1");
    for (std::size_t i = 0; i < ds.size(); ++i) c.pairs.push_back(ds.Load(i));
    c.poses = ds.poses();
    c.camera = ds.calib();
    return c;
  }();
  return clip;
}

#define REQUIRE_CLIP() \
  if (Kitti06().pairs.empty()) GTEST_SKIP() << "../shared/data absent: real KITTI 06 not tested"

ViewFeatures Features(std::size_t i, const GeometryOptions& o) {
  return ExtractFeatures(Kitti06().pairs[i].left, o);
}
ViewFeatures Stored(std::size_t i, const GeometryOptions& o) {
  const Clip& c = Kitti06();
  return StoredFeatures(Features(i, o), c.pairs[i].left, c.pairs[i].right, c.camera, o);
}

TEST(ViewGeometryKitti06, StereoDepthMatchesTheBaseline) {
  REQUIRE_CLIP();
  const GeometryOptions o;
  const ViewFeatures f = Features(0, o);
  const ViewFeatures stored = Stored(0, o);
  EXPECT_GE(f.size(), 500u);
  EXPECT_EQ(static_cast<int>(stored.size()), o.max_stored);
  for (const cv::Point3f& p : stored.points) {
    EXPECT_GE(p.z, o.min_depth_m);
    EXPECT_LE(p.z, o.max_depth_m);
  }
}

// Measured on the clip: errors 0.01-0.15 m at 1.2-3.6 m; at 6 m half of the stored views still
// register (errors up to 0.30 m), the rest are refused, none is wrong. With depths up to 200 m
// instead of 80 m, 36 -> 37 (1.2 m) came out 0.28 m off: a far point's depth is too uncertain.
TEST(ViewGeometryKitti06, RegistersFramesUpToSixMetresApartToTheGroundTruth) {
  REQUIRE_CLIP();
  const GeometryOptions o;
  const Clip& c = Kitti06();
  double worst_deg = 0.0;
  int far_ok = 0, far_tried = 0;
  for (std::size_t i = 0; i + 5 < c.pairs.size(); i += 9) {
    const ViewFeatures stored = Stored(i, o);
    for (std::size_t k = 1; k <= 5; k += 2) {
      const Registration r = Register(stored, Features(i + k, o), c.camera, o);
      if (k == 5) {
        ++far_tried;
        far_ok += r.ok;
        if (!r.ok) continue;
      }
      ASSERT_TRUE(r.ok) << i << " -> " << i + k << ": " << r.reason;
      const Eigen::Isometry3d gt = c.poses[i].inverse() * c.poses[i + k];
      const Eigen::Isometry3d err = gt.inverse() * r.T_view_cur;
      const double bound = k == 5 ? 0.4 : 0.2;  // m
      EXPECT_LT(err.translation().norm(), bound) << i << " -> " << i + k;
      worst_deg = std::max(worst_deg, Eigen::AngleAxisd(err.linear()).angle() * 180.0 / M_PI);
      // The covariance must be a covariance and not absurdly optimistic or pessimistic.
      const Eigen::Matrix<double, 6, 6>& S = r.covariance;
      EXPECT_GT(S.diagonal().minCoeff(), 0.0);
      EXPECT_LT(std::sqrt(S(2, 2)), 0.5);
    }
  }
  EXPECT_LT(worst_deg, 0.5) << "deg";
  EXPECT_GE(far_ok, far_tried / 2) << "views registered 6 m on";
}

TEST(ViewGeometryKitti06, RefusesAnotherStretchOfTheStreet) {
  REQUIRE_CLIP();
  const GeometryOptions o;
  const Clip& c = Kitti06();
  // 30 frames = 36 m: the same kind of street, other facades.
  for (std::size_t i = 0; i + 30 < c.pairs.size(); i += 10) {
    const ViewFeatures stored = Stored(i, o);
    const Registration r = Register(stored, Features(i + 30, o), c.camera, o);
    EXPECT_FALSE(r.ok) << i << " -> " << i + 30;
  }
}

// The quick keypoints (a verification's first attempt) alone register frames 1.2 m on (measured
// 0.013-0.033 m off, full set 0.012-0.043 m) and refuse another stretch of the street.
TEST(ViewGeometryKitti06, QuickKeypointsRegisterTheNextFrameAndRefuseAnotherStretch) {
  REQUIRE_CLIP();
  const GeometryOptions o;
  ASSERT_GT(o.quick_levels, 0);
  const Clip& c = Kitti06();
  for (std::size_t i = 0; i + 1 < c.pairs.size(); i += 9) {
    const ViewFeatures stored = Stored(i, o);
    const ViewFeatures quick = ExtractQuickFeatures(c.pairs[i + 1].left, o);
    // About quick_features (ORB keeps the corners that tie with its last one).
    EXPECT_LE(static_cast<double>(quick.size()), 1.05 * o.quick_features);
    const Registration r = Register(stored, quick, c.camera, o);
    ASSERT_TRUE(r.ok) << i << " -> " << i + 1 << ": " << r.reason;
    const Eigen::Isometry3d err = (c.poses[i].inverse() * c.poses[i + 1]).inverse() * r.T_view_cur;
    EXPECT_LT(err.translation().norm(), 0.1) << i << " -> " << i + 1;
    EXPECT_LT(Eigen::AngleAxisd(err.linear()).angle() * 180.0 / M_PI, 0.5) << i << " -> " << i + 1;
    if (i + 30 >= c.pairs.size()) continue;
    EXPECT_FALSE(Register(stored, ExtractQuickFeatures(c.pairs[i + 30].left, o), c.camera, o).ok)
        << i << " -> " << i + 30;
  }
}

TEST(ViewGeometry, FeaturesSurviveTheirBytes) {
  REQUIRE_CLIP();
  const GeometryOptions o;
  const ViewFeatures f = Stored(3, o);
  std::string pts, desc;
  FeaturesToBytes(f, &pts, &desc);
  const ViewFeatures g = FeaturesFromBytes(pts, desc);
  ASSERT_EQ(g.size(), f.size());
  for (std::size_t i = 0; i < f.size(); ++i) EXPECT_EQ(g.points[i], f.points[i]);
  EXPECT_EQ(cv::norm(g.descriptors, f.descriptors, cv::NORM_HAMMING), 0.0);
  EXPECT_THROW(FeaturesFromBytes(pts.substr(1), desc), std::runtime_error);
}

TEST(LocalViewCellsStereo, ReactivationIsVerifiedWithTheMeasuredPose) {
  REQUIRE_CLIP();
  // Drive the clip forward, then see frame 10 again from frame 12's spot: the template of 12
  // matches cell 10 (exclusion off), and the measurement is 12 relative to 10.
  LocalViewOptions o = config::ParseString<LocalViewOptions>(
      "min_rematch_frames: 0\ncompetitor_exclusion_frames: 0\nmatch_threshold: 0.2\n"
      "max_score_ratio: 1.0\n");
  const Clip& c = Kitti06();
  LocalViewCells cells(o);
  const auto step = [&](std::size_t i) {
    return cells.Step(StereoView{i, 0, c.pairs[i].left, c.pairs[i].right, c.camera});
  };
  const ViewActivation first = step(10);
  EXPECT_TRUE(first.novel);
  EXPECT_FALSE(first.verified);
  EXPECT_EQ(first.view_frame_seq, 10u);
  const ViewActivation again = step(12);
  ASSERT_FALSE(again.novel) << cells.last_registration().reason;
  ASSERT_TRUE(again.verified);
  EXPECT_EQ(again.view_frame_seq, 10u);
  EXPECT_GE(again.inliers, 30u);
  const Eigen::Isometry3d gt = c.poses[10].inverse() * c.poses[12];
  EXPECT_LT((gt.translation() - again.T_view_cur.translation()).norm(), 0.15);
  // Far away: appearance may match at this loose threshold, geometry must not.
  const ViewActivation far = step(45);
  EXPECT_TRUE(far.novel || far.verified);
  if (far.verified) {
    const Eigen::Isometry3d g = c.poses[far.view_frame_seq].inverse() * c.poses[45];
    EXPECT_LT((g.translation() - far.T_view_cur.translation()).norm(), 0.5);
  }
}

TEST(LocalViewCellsStereo, StateKeepsTheKeypoints) {
  REQUIRE_CLIP();
  LocalViewOptions o = config::ParseString<LocalViewOptions>(
      "min_rematch_frames: 0\ncompetitor_exclusion_frames: 0\nmatch_threshold: 0.2\n");
  const Clip& c = Kitti06();
  LocalViewCells a(o);
  a.Step(StereoView{20, 0, c.pairs[20].left, c.pairs[20].right, c.camera});
  LocalViewCells b(o);
  b.DeserializeState(a.SerializeState());
  ASSERT_EQ(b.size(), 1u);
  const ViewActivation v = b.Step(StereoView{21, 0, c.pairs[21].left, c.pairs[21].right, c.camera});
  EXPECT_TRUE(v.verified) << b.last_registration().reason;
}

}  // namespace
}  // namespace cogmap::localview
