#include <gtest/gtest.h>

#include "cogmap/transport/node.h"

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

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

// A writer that floods a topic drops only its own oldest samples from a reader's full queue: a
// FrameDone flood once pushed the real FrameDone out and stalled the player.
TEST(Reader, AFloodingWriterDropsOnlyItsOwnSamples) {
  constexpr int kDomain = 92;  // (no other test uses it)
  auto reads_node = NodeOfRun(kDomain, "flood", Scope::kOwnRun);
  auto honest_node = NodeOfRun(kDomain, "flood", Scope::kOwnRun);
  auto flood_node = NodeOfRun(kDomain, "flood", Scope::kOwnRun);
  auto* reads = reads_node->CreateReader<msg::FrameDone>();
  auto honest = honest_node->CreateWriter<msg::FrameDone>();
  auto flood = flood_node->CreateWriter<msg::FrameDone>();
  ASSERT_TRUE(honest.WaitForMatched(1, std::chrono::seconds(10)));
  ASSERT_TRUE(flood.WaitForMatched(1, std::chrono::seconds(10)));
  const auto delivered = [&](std::uint64_t n) {  // waits until n samples reached the reader
    for (int i = 0; i < 500 && reads->Pending() + reads->Dropped() < n; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return reads->Pending() + reads->Dropped() >= n;
  };
  msg::FrameDone done;
  done.header().frame_seq(7);
  ASSERT_TRUE(honest.Write(done));
  ASSERT_TRUE(delivered(1));
  constexpr std::uint64_t kFlood = 200;  // far beyond any topic's history depth
  for (std::uint64_t i = 0; i < kFlood; ++i) {
    done.header().frame_seq(1000000 + i);
    ASSERT_TRUE(flood.Write(done));
    ASSERT_TRUE(delivered(i + 2)) << "sample " << i << " of the flood never arrived";
  }
  EXPECT_GT(reads->Dropped(), 0u);
  std::vector<std::uint64_t> got;
  msg::FrameDone sample;
  while (reads->Take(&sample, std::chrono::milliseconds(100))) {
    got.push_back(sample.header().frame_seq());
  }
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.front(), 7u) << "the honest writer's sample was pushed out by the flood";
  EXPECT_EQ(got.back(), 1000000 + kFlood - 1);  // the flood keeps its newest
}

// The serialised bytes of an Odometry sample, as a writer sends them (encapsulation first).
std::vector<unsigned char> OdometryPayload() {
  msg::Odometry m;
  m.header().frame_seq(5);
  m.dt(0.1);
  Topic<msg::Odometry>::PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
  EXPECT_TRUE(type.serialize(&m, &payload));
  return {payload.data, payload.data + payload.length};
}

// Whether the registered type decodes `bytes`, and what it noted for the taker.
bool Decodes(const std::vector<unsigned char>& bytes, msg::Odometry* out, bool* noted) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::copy(bytes.begin(), bytes.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(bytes.size());
  Topic<msg::Odometry>::PubSub type;
  ClearUndecodable();
  const bool ok = type.deserialize(&payload, out);
  *noted = WasUndecodable();
  return ok;
}

TEST(CheckedType, DecodesAPlainCdrPayload) {
  msg::Odometry m;
  bool noted = true;
  EXPECT_TRUE(Decodes(OdometryPayload(), &m, &noted));
  EXPECT_FALSE(noted);
  EXPECT_EQ(m.header().frame_seq(), 5u);
  EXPECT_DOUBLE_EQ(m.dt(), 0.1);
}

// Fast CDR throws on an encapsulation that is not CDR; thrown inside take_next_sample in a
// listener it would end the region. The checked type refuses the payload instead.
TEST(CheckedType, RefusesAnotherEncapsulationWithoutThrowing) {
  for (const unsigned char kind : {0x02, 0x06, 0x07, 0x10, 0xff}) {  // PL_CDR, XCDR2, junk
    auto bytes = OdometryPayload();
    bytes[1] = kind;
    msg::Odometry m;
    bool noted = false;
    bool ok = true;
    EXPECT_NO_THROW(ok = Decodes(bytes, &m, &noted)) << "encapsulation " << int{kind};
    EXPECT_FALSE(ok);
    EXPECT_TRUE(noted);
  }
}

TEST(CheckedType, NotesATruncatedPayload) {
  auto bytes = OdometryPayload();
  bytes.resize(bytes.size() / 2);
  msg::Odometry m;
  bool noted = false;
  EXPECT_FALSE(Decodes(bytes, &m, &noted));
  EXPECT_TRUE(noted);
}

// A node names the participants it discovered (a region not ready names them, so that a
// match that never forms points at a pair of participants); one that goes away is forgotten.
TEST(PeerWatch, NamesDiscoveredParticipantsAndForgetsDeletedOnes) {
  constexpr int kDomain = 93;  // (no other test uses it)
  Node watcher(kDomain, "watcher");
  auto other = std::make_unique<Node>(kDomain, "other-region");
  const auto seen = [&] {
    const auto peers = watcher.Peers();
    return std::find(peers.begin(), peers.end(), "other-region") != peers.end();
  };
  for (int i = 0; i < 500 && !seen(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(seen());
  other.reset();
  for (int i = 0; i < 500 && seen(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(seen());
}

}  // namespace
}  // namespace cogmap::transport
