#include "template_index.h"

#include <cogmap/localview/local_view_cells.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "test_images.h"

namespace cogmap::localview {
namespace {

using testing::Perturb;
using testing::RandomScene;
using testing::ShiftRight;

TEST(TemplateIndexTest, FindsShiftedNoisyRevisitsAmongManyPlaces) {
  const LocalViewOptions o;
  TemplateIndex index(o.template_width, o.template_height, o.max_shift, {});
  const int n = 3000;  // past the first capacity (1024): the graph is resized twice
  for (int i = 0; i < n; ++i) index.Add(MakeTemplate(RandomScene(i, {320, 96}), o));
  ASSERT_EQ(index.size(), static_cast<std::size_t>(n));
  int found = 0;
  for (int q = 0; q < 40; ++q) {
    const int id = (q * 73) % n;
    const int dx = (q % 13 - 6) * 5;  // -6 .. +6 template columns (5 px each)
    const ViewTemplate t =
        MakeTemplate(Perturb(ShiftRight(RandomScene(id, {320, 96}), dx), q, 3.0), o);
    const std::vector<std::uint32_t> c = index.Candidates(t);
    EXPECT_TRUE(std::is_sorted(c.begin(), c.end()));
    EXPECT_EQ(std::adjacent_find(c.begin(), c.end()), c.end());
    // One lookup per template-column shift (-max_shift .. +max_shift).
    EXPECT_LE(c.size(), static_cast<std::size_t>((2 * o.max_shift + 1) * o.index.neighbours));
    found += std::binary_search(c.begin(), c.end(), static_cast<std::uint32_t>(id)) ? 1 : 0;
  }
  EXPECT_EQ(found, 40);
}

TEST(TemplateIndexTest, RefusesOtherSizesAndAnswersEmpty) {
  const LocalViewOptions o;
  TemplateIndex index(o.template_width, o.template_height, o.max_shift, {});
  EXPECT_TRUE(index.Candidates(MakeTemplate(RandomScene(1, {320, 96}), o)).empty());
  ViewTemplate small;
  small.width = 32;
  small.height = 8;
  small.pixels.assign(32 * 8 + 16, 0);
  EXPECT_THROW(index.Add(small), std::invalid_argument);
  EXPECT_THROW(TemplateIndex(8, 16, 6, {}), std::invalid_argument);
}

}  // namespace
}  // namespace cogmap::localview
