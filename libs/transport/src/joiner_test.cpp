#include "cogmap/transport/joiner.h"

#include <gtest/gtest.h>

namespace cogmap::transport {
namespace {

struct Pair {
  std::optional<int> a, b;
  bool Complete() const { return a && b; }
};

TEST(Joiner, ReleasesInFrameOrderOnlyWhenComplete) {
  FrameJoiner<Pair> j;
  PutOnce(j.Slot(1)->a, 10);
  PutOnce(j.Slot(0)->a, 0);
  EXPECT_FALSE(j.PopReady(false));
  PutOnce(j.Slot(1)->b, 11);
  EXPECT_FALSE(j.PopReady(false)) << "frame 1 must wait for frame 0 in lockstep";
  PutOnce(j.Slot(0)->b, 1);
  auto r0 = j.PopReady(false);
  ASSERT_TRUE(r0);
  EXPECT_EQ(r0->first, 0u);
  auto r1 = j.PopReady(false);
  ASSERT_TRUE(r1);
  EXPECT_EQ(r1->first, 1u);
  EXPECT_EQ(*r1->second.a, 10);
}

TEST(Joiner, LateAndDuplicateCounted) {
  FrameJoiner<Pair> j;
  PutOnce(j.Slot(5)->a, 1);
  PutOnce(j.Slot(5)->b, 2);
  ASSERT_TRUE(j.PopReady(false));
  EXPECT_EQ(j.Slot(5), nullptr);
  EXPECT_EQ(j.Slot(3), nullptr);
  EXPECT_EQ(j.counters().late, 2u);
  auto* s = j.Slot(6);
  EXPECT_TRUE(PutOnce(s->a, 1));
  EXPECT_FALSE(PutOnce(s->a, 2));
}

TEST(Joiner, FreeRunningSkipsIncomplete) {
  FrameJoiner<Pair> j;
  PutOnce(j.Slot(0)->a, 0);
  PutOnce(j.Slot(1)->a, 1);
  PutOnce(j.Slot(1)->b, 1);
  EXPECT_FALSE(j.PopReady(false));
  auto r = j.PopReady(true);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->first, 1u);
  EXPECT_EQ(j.counters().dropped, 1u);
}

TEST(Joiner, BoundedBuffer) {
  FrameJoiner<Pair> j(4);
  for (int i = 0; i < 10; ++i) PutOnce(j.Slot(i)->a, i);
  EXPECT_LE(j.pending(), 4u);
  EXPECT_EQ(j.counters().dropped, 6u);
}

TEST(Joiner, ResumeSkipsOldFrames) {
  FrameJoiner<Pair> j;
  j.SetNext(10);
  EXPECT_EQ(j.Slot(9), nullptr);
  PutOnce(j.Slot(10)->a, 1);
  PutOnce(j.Slot(10)->b, 1);
  EXPECT_EQ(j.PopReady(false)->first, 10u);
}

}  // namespace
}  // namespace cogmap::transport
