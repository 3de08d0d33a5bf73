#include <gtest/gtest.h>

#include "cogmap/transport/node.h"

namespace cogmap::transport {
namespace {

constexpr std::uint64_t kMB = 1 << 20;
constexpr std::uint64_t kSegment = 8 * kMB;

TEST(Shm, DefaultContainerSizeFallsBackToUdp) {
  EXPECT_FALSE(ShmFits({64 * kMB, 64 * kMB}, kSegment));
}

TEST(Shm, LargeTmpfsKeepsSharedMemory) {
  EXPECT_TRUE(ShmFits({24576 * kMB, 24000 * kMB}, kSegment));
}

TEST(Shm, FullTmpfsFallsBackEvenWhenLarge) {
  EXPECT_FALSE(ShmFits({1024 * kMB, kSegment}, kSegment));
}

TEST(Shm, MeasuresAMountedFilesystem) {
  const auto space = MeasureShm("/tmp");
  ASSERT_TRUE(space.has_value());
  EXPECT_GT(space->total_bytes, 0u);
  EXPECT_LE(space->free_bytes, space->total_bytes);
  EXPECT_FALSE(MeasureShm("/nonexistent/dir").has_value());
}

TEST(Peers, ARunningParticipantIsFoundAndAnEmptyDomainIsEmpty) {
  constexpr int kDomain = 91;  // (no other test uses it)
  EXPECT_TRUE(PeersOnDomain(kDomain, std::chrono::milliseconds(300)).empty());
  Node other(kDomain, "cogmap-run");
  const auto peers = PeersOnDomain(kDomain, std::chrono::milliseconds(1000));
  ASSERT_EQ(peers.size(), 1u);
  EXPECT_EQ(peers[0], "cogmap-run");
}

}  // namespace
}  // namespace cogmap::transport
