#include <gtest/gtest.h>

#include "cogmap/transport/node.h"

#include <cstdlib>
#include <memory>
#include <thread>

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

// A node of run `id` ("" : no run, the default partition), as `cogmap run` makes one.
std::unique_ptr<Node> NodeOfRun(int domain, const std::string& id, Scope scope) {
  if (id.empty()) {
    unsetenv(kRunEnv);
  } else {
    setenv(kRunEnv, id.c_str(), 1);
  }
  auto node = std::make_unique<Node>(domain, "node-of-" + id, nullptr, scope);
  unsetenv(kRunEnv);
  return node;
}

// Two runs on one domain: a run's reader matches its own run's writer only, and an observer
// (the viewer, `cogmap echo`) sees every run and the regions started without a run.
TEST(Partition, RunsOnOneDomainStayApartAndObserversSeeEvery) {
  constexpr int kDomain = 91;  // (no other test uses it)
  auto run_a = NodeOfRun(kDomain, "a", Scope::kOwnRun);
  auto run_b = NodeOfRun(kDomain, "b", Scope::kOwnRun);
  auto no_run = NodeOfRun(kDomain, "", Scope::kOwnRun);
  auto observer = NodeOfRun(kDomain, "", Scope::kEveryRun);
  auto* a_reads = run_a->CreateReader<msg::FrameDone>();
  auto* b_reads = run_b->CreateReader<msg::FrameDone>();
  auto* none_reads = no_run->CreateReader<msg::FrameDone>();
  auto* observer_reads = observer->CreateReader<msg::FrameDone>();
  auto a_writes = run_a->CreateWriter<msg::FrameDone>();
  auto none_writes = no_run->CreateWriter<msg::FrameDone>();
  ASSERT_TRUE(a_writes.WaitForMatched(2, std::chrono::seconds(10)));  // a's reader, observer
  ASSERT_TRUE(none_writes.WaitForMatched(2, std::chrono::seconds(10)));
  msg::FrameDone done;
  done.header().frame_seq(7);
  ASSERT_TRUE(a_writes.Write(done));
  msg::FrameDone got;
  ASSERT_TRUE(a_reads->Take(&got, std::chrono::seconds(10)));
  EXPECT_EQ(got.header().frame_seq(), 7u);
  ASSERT_TRUE(observer_reads->Take(&got, std::chrono::seconds(10)));
  EXPECT_EQ(got.header().frame_seq(), 7u);
  // Matching is decided at discovery: b and the run-less reader never matched a's writer, and
  // b never matched the run-less writer either.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(a_writes.Matched(), 2);
  EXPECT_EQ(none_writes.Matched(), 2);  // its own partition's reader and the observer
  EXPECT_EQ(b_reads->Matched(), 0);
  EXPECT_EQ(b_reads->Pending(), 0u);
  EXPECT_EQ(none_reads->Matched(), 1);
  EXPECT_EQ(a_reads->Matched(), 1);
}

}  // namespace
}  // namespace cogmap::transport
