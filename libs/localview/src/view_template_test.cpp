#include "cogmap/localview/view_template.h"

#include <cogmap/localview/local_view_cells.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "test_images.h"

namespace cogmap::localview {
namespace {

using testing::Perturb;
using testing::RandomScene;
using testing::ShiftRight;

std::uint32_t ReferenceSad(const ViewTemplate& a, const ViewTemplate& b, int shift) {
  std::uint32_t sum = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const int xa = x + shift;
      if (xa < 0 || xa >= a.width) continue;
      sum += static_cast<std::uint32_t>(std::abs(int(a.row(y)[xa]) - int(b.row(y)[x])));
    }
  return sum;
}

TEST(ViewTemplate, SizeAndDeterminism) {
  LocalViewOptions o;
  const cv::Mat img = RandomScene(1, {1241, 376});
  const ViewTemplate a = MakeTemplate(img, o);
  const ViewTemplate b = MakeTemplate(img, o);
  EXPECT_EQ(a.width, o.template_width);
  EXPECT_EQ(a.height, o.template_height);
  EXPECT_EQ(a.pixels.size(), static_cast<std::size_t>(o.template_width * o.template_height + 16));
  EXPECT_EQ(a.pixels, b.pixels);
}

TEST(ViewTemplate, SimdSadEqualsReferenceForEveryShiftAndWidth) {
  for (int width : {16, 40, 64, 77}) {
    LocalViewOptions o;
    o.template_width = width;
    o.template_height = 11;
    const ViewTemplate a = MakeTemplate(RandomScene(2), o);
    const ViewTemplate b = MakeTemplate(RandomScene(3), o);
    for (int s = -width / 2 + 1; s < width / 2; ++s) {
      const std::uint32_t big = 1u << 30;
      EXPECT_EQ(ShiftedSad(a, b, s, big), ReferenceSad(a, b, s))
          << "width " << width << " shift " << s;
    }
  }
}

std::uint32_t ReferenceSad2(const ViewTemplate& a, const ViewTemplate& b, int dx, int dy) {
  std::uint32_t sum = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const int xa = x + dx, ya = y + dy;
      if (xa < 0 || xa >= a.width || ya < 0 || ya >= a.height) continue;
      sum += static_cast<std::uint32_t>(std::abs(int(a.row(ya)[xa]) - int(b.row(y)[x])));
    }
  return sum;
}

TEST(ViewTemplate, VerticalShiftSadEqualsReference) {
  LocalViewOptions o;
  o.template_width = 40;
  o.template_height = 11;
  const ViewTemplate a = MakeTemplate(RandomScene(12), o);
  const ViewTemplate b = MakeTemplate(RandomScene(13), o);
  for (int dy = -3; dy <= 3; ++dy)
    for (int dx = -5; dx <= 5; ++dx) {
      EXPECT_EQ(ShiftedSad(a, b, dx, 1u << 30, dy), ReferenceSad2(a, b, dx, dy))
          << "dx " << dx << " dy " << dy;
      EXPECT_EQ(OverlapPixels(a, dx, dy), (40 - std::abs(dx)) * (11 - std::abs(dy)));
    }
}

TEST(ViewTemplate, VerticalShiftSearchFindsAPitchChange) {
  LocalViewOptions o;
  const cv::Mat img = RandomScene(14);
  // The camera pitched: the scene moves down by about one template row (crop 122 px / 16 rows).
  cv::Mat moved;
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 0, 0, 1, 8);
  cv::warpAffine(img, moved, m, img.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  const ViewTemplate stored = MakeTemplate(img, o);
  const ViewTemplate now = MakeTemplate(Perturb(moved, 15, 2.0), o);
  const ShiftMatch flat = MatchShifted(now, stored, o.max_shift, 1, 2.0, 0);
  const ShiftMatch searched = MatchShifted(now, stored, o.max_shift, 1, 2.0, 1);
  EXPECT_EQ(searched.vshift, 1);
  EXPECT_LT(searched.score, 0.5 * flat.score);
}

TEST(ViewTemplate, EarlyTerminationGivesALowerBoundAboveTheBound) {
  LocalViewOptions o;
  const ViewTemplate a = MakeTemplate(RandomScene(4), o);
  const ViewTemplate b = MakeTemplate(RandomScene(5), o);
  const std::uint32_t full = ReferenceSad(a, b, 0);
  const std::uint32_t cut = ShiftedSad(a, b, 0, full / 4);
  EXPECT_GT(cut, full / 4);
  EXPECT_LE(cut, full);
  EXPECT_LT(cut, full);  // it really stopped before the last row
}

TEST(ViewTemplate, ShiftSearchFindsAHorizontalShift) {
  LocalViewOptions o;
  const cv::Mat img = RandomScene(6, {1280, 400});
  // 1280 px crop -> 64 columns: 20 px per template column; move by 3 columns.
  const ViewTemplate stored = MakeTemplate(img, o);
  const ViewTemplate moved = MakeTemplate(ShiftRight(img, 60), o);
  const ShiftMatch m = MatchShifted(moved, stored, o.max_shift, 1, 2.0);
  EXPECT_TRUE(m.exact);
  EXPECT_EQ(m.shift, 3);
  EXPECT_LT(m.score, 0.03);
  const ShiftMatch unshifted = MatchShifted(moved, stored, 0, 1, 2.0);
  EXPECT_GT(unshifted.score, 3 * m.score);
}

TEST(ViewTemplate, PatchNormalisationRemovesGainAndOffset) {
  LocalViewOptions o;
  const cv::Mat img = RandomScene(7, {1241, 376});
  const ViewTemplate a = MakeTemplate(img, o);
  const ViewTemplate darker = MakeTemplate(Perturb(img, 8, 0.0, 0.6, 10.0), o);
  EXPECT_LT(MatchShifted(darker, a, 0, 1, 2.0).score, 0.01);
  o.patch_radius = 0;  // without it the same change is a large difference
  EXPECT_GT(MatchShifted(MakeTemplate(Perturb(img, 8, 0.0, 0.6, 10.0), o), MakeTemplate(img, o), 0,
                         1, 2.0)
                .score,
            0.1);
}

TEST(ViewTemplate, BadImagesAreRecognised) {
  LocalViewOptions o;
  EXPECT_EQ(CheckImage(cv::Mat(), o), ImageQuality::kEmpty);
  EXPECT_EQ(CheckImage(cv::Mat(100, 100, CV_8UC1, cv::Scalar(128)), o), ImageQuality::kUniform);
  EXPECT_EQ(CheckImage(cv::Mat(100, 100, CV_8UC1, cv::Scalar(255)), o), ImageQuality::kSaturated);
  EXPECT_EQ(CheckImage(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), o), ImageQuality::kDark);
  EXPECT_EQ(CheckImage(RandomScene(9), o), ImageQuality::kOk);
}

TEST(ViewTemplate, CropRectStaysInsideTinyImages) {
  LocalViewOptions o;
  const cv::Rect r = CropRect({1, 1}, o);
  EXPECT_EQ(r, cv::Rect(0, 0, 1, 1));
  const cv::Rect k = CropRect({1241, 376}, o);
  EXPECT_EQ(k.width, 1241);
  EXPECT_EQ(k.height, 245);
}

}  // namespace
}  // namespace cogmap::localview
