// Local view cells on real images: the 51-frame KITTI 06 clip (frames 0-50, a straight street,
// 1.2 m per frame, 60 m in all). What "sensible under real image noise" means here:
//  1. no real frame is refused as a bad image;
//  2. a frame seen again at the same spot with sensor noise, an exposure change and a 12 px
//     horizontal offset matches its own template far below the threshold;
//  3. the score grows with distance: frames 1.2 m apart score clearly lower than frames >= 10 m
//     apart;
//  4. with the exclusion window shortened to 9 frames (10.7 m) no frame re-activates anything:
//     driving forward never produces a false revisit of a template >= 10 m behind;
//  5. with no exclusion window at all (plain OpenRatSLAM behaviour), re-activations only ever
//     pick a template of the last 3 frames (<= 3.6 m back), never an older one.
#include <cogmap/io/kitti.h>
#include <cogmap/localview/local_view_cells.h>
#include <gtest/gtest.h>

#include "test_images.h"

namespace cogmap::localview {
namespace {

using testing::Perturb;
using testing::ShiftRight;

std::vector<cv::Mat> Clip() {
  std::vector<cv::Mat> frames;
  const auto shared = io::SharedDataDir();
  if (!shared) return frames;
  io::KittiDataset ds(*shared + "/kitti/images/KITTI_sequence_1");
  for (std::size_t i = 0; i < ds.size(); ++i) frames.push_back(ds.Load(i).left);
  return frames;
}

const std::vector<cv::Mat>& Frames() {
  static const std::vector<cv::Mat> frames = Clip();
  return frames;
}

#define REQUIRE_CLIP() \
  if (Frames().empty()) GTEST_SKIP() << "../shared/data absent: real KITTI 06 clip not tested"

TEST(LocalViewKitti06, RealFramesAreValidAndMatchThemselvesUnderNoise) {
  REQUIRE_CLIP();
  const LocalViewOptions o;
  ASSERT_EQ(Frames().size(), 51u);
  for (std::size_t i = 0; i < Frames().size(); ++i) {
    const cv::Mat& f = Frames()[i];
    EXPECT_EQ(CheckImage(f(CropRect(f.size(), o)), o), ImageQuality::kOk) << i;
    if (i % 5) continue;
    const ViewTemplate stored = MakeTemplate(f, o);
    const ViewTemplate again = MakeTemplate(Perturb(ShiftRight(f, 12), i, 3.0, 0.85, 10.0), o);
    const double score = MatchShifted(again, stored, o.max_shift, o.shift_step, 2.0).score;
    EXPECT_LT(score, 0.5 * o.match_threshold) << "frame " << i;
  }
}

TEST(LocalViewKitti06, ScoreGrowsWithDistanceTravelled) {
  REQUIRE_CLIP();
  const LocalViewOptions o;
  std::vector<ViewTemplate> t;
  for (const cv::Mat& f : Frames()) t.push_back(MakeTemplate(f, o));
  double near_sum = 0, far_sum = 0, far_min = 1;
  int near_n = 0, far_n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    for (std::size_t j = i + 1; j < t.size(); ++j) {
      const double s = MatchShifted(t[j], t[i], o.max_shift, o.shift_step, 2.0).score;
      if (j - i == 1) {
        near_sum += s;
        ++near_n;
      } else if (j - i >= 9) {
        far_sum += s;
        far_min = std::min(far_min, s);
        ++far_n;
      }
    }
  const double near_mean = near_sum / near_n, far_mean = far_sum / far_n;
  EXPECT_LT(near_mean + 0.025, far_mean) << "1.2 m apart " << near_mean << ", >= 10 m " << far_mean;
  EXPECT_GT(far_min, o.match_threshold) << "frames >= 10 m apart would match";
}

TEST(LocalViewKitti06, DrivingForwardMakesNoFalseRevisits) {
  REQUIRE_CLIP();
  LocalViewOptions o;
  o.min_rematch_frames = 9;
  LocalViewCells cells(o);
  for (std::size_t i = 0; i < Frames().size(); ++i) {
    const ViewActivation a = cells.Step(i, 0, Frames()[i]);
    EXPECT_TRUE(a.valid);
    EXPECT_TRUE(a.novel) << "frame " << i << " re-activated view " << a.view_id << " (score "
                         << a.score << ")";
  }
  EXPECT_EQ(cells.size(), Frames().size());
}

TEST(LocalViewKitti06, WithoutExclusionOnlyTheLastFewTemplatesAreReactivated) {
  REQUIRE_CLIP();
  LocalViewOptions o;
  o.min_rematch_frames = 0;
  LocalViewCells cells(o);
  int reactivations = 0;
  for (std::size_t i = 0; i < Frames().size(); ++i) {
    const ViewActivation a = cells.Step(i, 0, Frames()[i]);
    if (a.novel) continue;
    ++reactivations;
    const std::uint64_t age = i - cells.cells()[a.view_id].frame_seq;
    EXPECT_LE(age, 3u) << "frame " << i << " matched a template " << age << " frames old";
  }
  std::printf("[ info ] no exclusion window: %zu view cells for 51 frames, %d re-activations\n",
              cells.size(), reactivations);
}

}  // namespace
}  // namespace cogmap::localview
