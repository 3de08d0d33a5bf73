#include "cogmap/transport/prefetch.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>

namespace cogmap::transport {
namespace {

TEST(Prefetcher, ItemsComeInIndexOrder) {
  Prefetcher<std::string> p(10, 110, 4, [](std::uint64_t k) { return std::to_string(k * k); });
  for (std::uint64_t k = 10; k < 110; ++k) EXPECT_EQ(p.Next(), std::to_string(k * k));
}

TEST(Prefetcher, NeverMoreThanDepthAhead) {
  constexpr std::size_t kDepth = 3;
  std::atomic<std::uint64_t> requested{0};  // Next() calls begun
  std::atomic<std::uint64_t> worst{0};
  Prefetcher<std::uint64_t> p(0, 200, kDepth, [&](std::uint64_t k) {
    // Items 0..k-1 exist; at most kDepth of them may be waiting for the consumer.
    const std::uint64_t ahead = k - std::min(k, requested.load());
    if (ahead > worst) worst = ahead;
    return k;
  });
  for (std::uint64_t k = 0; k < 200; ++k) {
    ++requested;
    EXPECT_EQ(p.Next(), k);
  }
  EXPECT_LE(worst.load(), kDepth);
}

TEST(Prefetcher, ErrorArrivesAtItsIndexAndStopsProducing) {
  std::atomic<std::uint64_t> highest{0};
  Prefetcher<int> p(0, 100, 8, [&](std::uint64_t k) {
    highest = k;
    if (k == 5) throw std::runtime_error("frame 5 is corrupt");
    return static_cast<int>(k);
  });
  for (int k = 0; k < 5; ++k) EXPECT_EQ(p.Next(), k);
  try {
    p.Next();
    FAIL() << "item 5 should rethrow its error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "frame 5 is corrupt");
  }
  EXPECT_EQ(highest.load(), 5u);
}

TEST(Prefetcher, DestroyedBeforeTheEndStopsItsThread) {
  std::atomic<std::uint64_t> produced{0};
  {
    Prefetcher<int> p(0, 1000000, 2, [&](std::uint64_t k) {
      ++produced;
      return static_cast<int>(k);
    });
    EXPECT_EQ(p.Next(), 0);
    EXPECT_EQ(p.Next(), 1);
  }
  EXPECT_LE(produced.load(), 5u);
}

}  // namespace
}  // namespace cogmap::transport
