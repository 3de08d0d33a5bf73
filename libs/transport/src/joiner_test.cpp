#include "cogmap/transport/joiner.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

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

TEST(Joiner, FrameOlderThanAFullBufferIsDroppedNotGivenAFreedSlot) {
  FrameJoiner<Pair> j(2);
  PutOnce(j.Slot(5)->a, 50);
  PutOnce(j.Slot(6)->a, 60);
  EXPECT_EQ(j.Slot(3), nullptr);
  EXPECT_EQ(j.counters().dropped, 1u);
  EXPECT_EQ(j.pending(), 2u);
  EXPECT_EQ(j.Slot(4), nullptr) << "frames before the oldest kept one are late now";
}

// Random arrival orders, gaps, duplicates and a small buffer, in both modes: whatever arrives,
// frames come out complete, strictly in order, with the values that were put in, and every
// slot handed out stays valid (the test is built with AddressSanitizer).
TEST(Joiner, PropertyRandomArrivalsReleaseCompleteFramesInOrder) {
  for (unsigned seed = 0; seed < 200; ++seed) {
    std::mt19937 rng(seed);
    const bool skip = seed % 2;
    FrameJoiner<Pair> j(1 + seed % 5);
    std::set<std::uint64_t> gaps;
    for (std::uint64_t f = 0; f < 60; ++f) {
      if (rng() % 7 == 0) gaps.insert(f);  // this frame's second input never comes
    }
    std::vector<std::pair<std::uint64_t, int>> arrivals;
    for (std::uint64_t f = 0; f < 60; ++f) {
      arrivals.push_back({f, 0});
      if (!gaps.count(f)) arrivals.push_back({f, 1});
      if (rng() % 5 == 0)
        arrivals.push_back({f, gaps.count(f) ? 0 : static_cast<int>(rng() % 2)});  // duplicate
    }
    for (std::size_t i = 0; i + 1 < arrivals.size(); ++i) {  // local reordering
      if (rng() % 3 == 0)
        std::swap(arrivals[i],
                  arrivals[i + 1 + rng() % std::min<std::size_t>(4, arrivals.size() - i - 1)]);
    }
    std::optional<std::uint64_t> last;
    auto drain = [&] {
      while (auto r = j.PopReady(skip)) {
        ASSERT_TRUE(!last || r->first > *last) << "seed " << seed;
        ASSERT_FALSE(gaps.count(r->first)) << "seed " << seed;
        EXPECT_EQ(*r->second.a, static_cast<int>(r->first) * 10);
        EXPECT_EQ(*r->second.b, static_cast<int>(r->first) * 10 + 1);
        last = r->first;
      }
    };
    for (const auto& [f, input] : arrivals) {
      if (Pair* p = j.Slot(f)) {
        auto& slot = input == 0 ? p->a : p->b;
        if (!PutOnce(slot, static_cast<int>(f) * 10 + input)) j.CountDuplicate();
      }
      ASSERT_LE(j.pending(), 1 + seed % 5);
      drain();
    }
  }
}

}  // namespace
}  // namespace cogmap::transport
