#include "cogmap/calib/snapshot_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace cogmap::calib {
namespace {

TEST(SnapshotTable, StoreFindReplace) {
  SnapshotTable t;
  EXPECT_EQ(t.Find(3), nullptr);
  t.Store(3, {1.f, 2.f});
  t.Store(1, {4.f});
  ASSERT_NE(t.Find(3), nullptr);
  EXPECT_EQ(*t.Find(3), (std::vector<float>{1.f, 2.f}));
  t.Store(3, {5.f});
  EXPECT_EQ(*t.Find(3), std::vector<float>{5.f});
  EXPECT_EQ(t.size(), 2u);
  EXPECT_TRUE(t.Contains(1));
  EXPECT_FALSE(t.Contains(2));
}

TEST(SnapshotTable, RoundTripIsBitExact) {
  SnapshotTable t;
  const float tiny = std::numeric_limits<float>::denorm_min();
  t.Store(7, {0.1f, -0.0f, tiny, 1e30f});
  t.Store(2, {});
  SnapshotTable u;
  u.Deserialize(t.Serialize());
  ASSERT_EQ(u.size(), 2u);
  const auto* a = t.Find(7);
  const auto* b = u.Find(7);
  ASSERT_NE(b, nullptr);
  ASSERT_EQ(a->size(), b->size());
  EXPECT_EQ(std::memcmp(a->data(), b->data(), a->size() * sizeof(float)), 0);
  EXPECT_TRUE(u.Find(2)->empty());
  EXPECT_EQ(u.Serialize(), t.Serialize());
}

TEST(SnapshotTable, CorruptInputThrowsAndKeepsTable) {
  SnapshotTable t;
  t.Store(1, {1.f, 2.f, 3.f});
  const std::string good = t.Serialize();
  SnapshotTable u;
  u.Store(9, {9.f});
  EXPECT_THROW(u.Deserialize("\xff\xff\xff garbage"), std::runtime_error);
  EXPECT_THROW(u.Deserialize(good, /*expected_length=*/4), std::runtime_error);
  EXPECT_THROW(u.Deserialize(""), std::runtime_error);  // format_version 0
  ASSERT_EQ(u.size(), 1u);
  EXPECT_NE(u.Find(9), nullptr);
  u.Deserialize(good, 3);
  EXPECT_EQ(u.size(), 1u);
  EXPECT_NE(u.Find(1), nullptr);
}

TEST(SnapshotTable, RejectsNonFiniteValues) {
  SnapshotTable t;
  t.Store(1, {std::nanf("")});
  SnapshotTable u;
  EXPECT_THROW(u.Deserialize(t.Serialize()), std::runtime_error);
}

TEST(InjectionOptions, ReadsAndChecksRanges) {
  const auto o = config::ParseString<InjectionOptions>("strength: 0.25\nframes: 3\n");
  EXPECT_DOUBLE_EQ(o.strength, 0.25);
  EXPECT_EQ(o.frames, 3);
  EXPECT_THROW(config::ParseString<InjectionOptions>("frames: -1\n"), config::ConfigError);
  EXPECT_THROW(config::ParseString<InjectionOptions>("strenght: 1\n"), config::ConfigError);
}

}  // namespace
}  // namespace cogmap::calib
