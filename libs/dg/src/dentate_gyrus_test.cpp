#include "cogmap/dg/dentate_gyrus.h"

#include "proto/dg_state.pb.h"  // generated (build tree)

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "cogmap/config/reader.h"
#include "cogmap/core/code_overlap.h"
#include "cogmap/dg/ideal_grid.h"

namespace cogmap::dg {
namespace {

std::vector<const GridState*> Pointers(const std::vector<GridState>& g) {
  std::vector<const GridState*> p;
  for (const auto& s : g) p.push_back(&s);
  return p;
}

PlaceCode StepAt(DentateGyrus* dg, double x, double y, std::uint64_t seq = 0) {
  const auto grids = IdealGridStates(IdealGridOptions{}, x, y, seq);
  return dg->Step(Pointers(grids));
}

DgOptions Small(const std::string& impl) {
  DgOptions o;
  o.impl = *config::ValueOf(impl, DgImplNames());
  o.n_cells = 1600;
  return o;
}

TEST(DgOptions, ParsesYamlStrictly) {
  const auto o = config::ParseString<DgOptions>(
      "impl: flyhash\nsparsity: 0.02\nlearning: false\nflyhash: {connections: 60, winners: 150}\n");
  EXPECT_EQ(o.impl, DgImpl::kFlyhash);
  EXPECT_DOUBLE_EQ(o.sparsity, 0.02);
  EXPECT_FALSE(o.learning);
  EXPECT_EQ(o.flyhash.connections, 60);
  EXPECT_EQ(o.flyhash.winners, 150);
  EXPECT_EQ(o.n_cells, 6400);
  EXPECT_THROW(config::ParseString<DgOptions>("impl: hash\n"), config::ConfigError);
  EXPECT_THROW(config::ParseString<DgOptions>("sparsity: 0\n"), config::ConfigError);
  EXPECT_THROW(config::ParseString<DgOptions>("flyhash: {connections: 2000}\n"),
               config::ConfigError);
  EXPECT_THROW(config::ParseString<DgOptions>("learning_rat: 1\n"), config::ConfigError);
}

TEST(DgOptions, DefaultConfigFileParses) {
  // ctest runs in the source root; config/dg.yaml must hold every option, valid.
  const auto o = config::ParseFile<DgOptions>("config/dg.yaml");
  EXPECT_EQ(o.n_cells, 6400);
  EXPECT_EQ(o.n_inputs, 1200);
  EXPECT_DOUBLE_EQ(o.learning_rate, 1e-6);
}

TEST(DentateGyrus, InitialWeightsAreUnitNonNegativeRows) {
  DentateGyrus dg(Small("learned"));
  const auto& w = dg.weights();
  ASSERT_EQ(w.rows(), 1600);
  ASSERT_EQ(w.cols(), 1200);
  EXPECT_GE(w.minCoeff(), 0.0f);
  EXPECT_NEAR(w.rowwise().norm().minCoeff(), 1.0f, 1e-5f);
  EXPECT_NEAR(w.rowwise().norm().maxCoeff(), 1.0f, 1e-5f);
}

TEST(DentateGyrus, LearnedCodeHasConfiguredSparsityAndMean) {
  for (double a : {0.005, 0.02}) {
    DgOptions o;
    o.sparsity = a;
    DentateGyrus dg(o);
    for (int f = 0; f < 3; ++f) {
      const PlaceCode c = StepAt(&dg, 7.0 * f, -3.0 * f, f);
      EXPECT_EQ(c.frame_seq, static_cast<std::uint64_t>(f));
      EXPECT_EQ(c.n_cells, 6400u);
      EXPECT_NEAR(c.sparsity, a, 1e-6);
      EXPECT_NEAR(c.mean, a, 1e-6);
      ASSERT_EQ(c.ids.size(), c.rates.size());
      EXPECT_TRUE(std::is_sorted(c.ids.begin(), c.ids.end()));
      for (float r : c.rates) EXPECT_GT(r, 0.0f);
    }
  }
}

TEST(DentateGyrus, LearningKeepsRowsNonNegativeAndUnit) {
  DgOptions o = Small("learned");
  o.learning_rate = 0.05;  // large, so that clipping at zero really happens
  DentateGyrus dg(o);
  const WeightMatrix before = dg.weights();
  PlaceCode c;
  for (int f = 0; f < 30; ++f) c = StepAt(&dg, 2.0 * f, 0.5 * f, f);
  const auto& w = dg.weights();
  EXPECT_GE(w.minCoeff(), 0.0f);
  EXPECT_EQ((w.array() == 0.0f).count() > 0, true) << "expected some clipped weights";
  const Eigen::VectorXf norms = w.rowwise().norm();
  EXPECT_NEAR(norms.minCoeff(), 1.0f, 1e-5f);
  EXPECT_NEAR(norms.maxCoeff(), 1.0f, 1e-5f);
  // Rows of the last code changed; a row that never fired did not.
  EXPECT_GT((w.row(c.ids.front()) - before.row(c.ids.front())).norm(), 1e-4f);
  int unchanged = 0;
  for (int i = 0; i < w.rows(); ++i) unchanged += (w.row(i) == before.row(i));
  EXPECT_GT(unchanged, 0);
  EXPECT_LT(unchanged, w.rows());
}

TEST(DentateGyrus, LearningOffFreezesWeightsAndRepeatsCodes) {
  DgOptions o = Small("learned");
  o.learning = false;
  DentateGyrus dg(o);
  const WeightMatrix before = dg.weights();
  const PlaceCode a = StepAt(&dg, 12.0, 34.0);
  StepAt(&dg, 100.0, -50.0);
  const PlaceCode b = StepAt(&dg, 12.0, 34.0);
  EXPECT_EQ(a.ids, b.ids);
  EXPECT_EQ(a.rates, b.rates);
  EXPECT_TRUE(dg.weights() == before);
}

TEST(DentateGyrus, DeterministicForASeed) {
  for (const std::string impl : {"learned", "flyhash"}) {
    DgOptions o = Small(impl);
    o.learning_rate = 1e-3;
    DentateGyrus a(o), b(o);
    o.seed = 2;
    DentateGyrus other(o);
    for (int f = 0; f < 10; ++f) {
      const PlaceCode ca = StepAt(&a, 3.0 * f, 1.0 * f), cb = StepAt(&b, 3.0 * f, 1.0 * f);
      EXPECT_EQ(ca.ids, cb.ids);
      EXPECT_EQ(ca.rates, cb.rates);
      EXPECT_NE(ca.ids, StepAt(&other, 3.0 * f, 1.0 * f).ids);
    }
    EXPECT_TRUE(a.weights() == b.weights());
  }
}

TEST(DentateGyrus, SerializeRoundTripResumesBitIdentically) {
  for (const std::string impl : {"learned", "flyhash"}) {
    DgOptions o = Small(impl);
    o.learning_rate = 1e-3;
    DentateGyrus original(o);
    for (int f = 0; f < 5; ++f) StepAt(&original, 4.0 * f, 0.0);
    const std::string bytes = original.SerializeState();
    DentateGyrus restored(o);
    restored.DeserializeState(bytes);
    EXPECT_EQ(restored.frames(), original.frames());
    EXPECT_TRUE(restored.weights() == original.weights());
    for (int f = 5; f < 10; ++f) {
      const PlaceCode a = StepAt(&original, 4.0 * f, 1.0), b = StepAt(&restored, 4.0 * f, 1.0);
      EXPECT_EQ(a.ids, b.ids) << impl;
      EXPECT_EQ(a.rates, b.rates) << impl;
    }
    EXPECT_TRUE(restored.weights() == original.weights());
    EXPECT_EQ(restored.SerializeState(), original.SerializeState());
  }
}

TEST(DentateGyrus, FullSizeCheckpointRoundTrip) {
  DentateGyrus a(DgOptions{});
  StepAt(&a, 1.0, 2.0);
  const std::string bytes = a.SerializeState();
  EXPECT_GT(bytes.size(), 6400u * 1200u * 4u);
  DentateGyrus b(DgOptions{});
  b.DeserializeState(bytes);
  EXPECT_TRUE(a.weights() == b.weights());
}

// Version 1 checkpoints (an FNV-1a 64 checksum, before the CRC-32 of version 2) are still read
// and their checksum still verified.
TEST(DentateGyrus, VersionOneCheckpointIsStillRead) {
  DentateGyrus a(Small("learned"));
  StepAt(&a, 1.0, 1.0);
  proto::DgState s;
  ASSERT_TRUE(s.ParseFromString(a.SerializeState()));
  EXPECT_EQ(s.version(), 2u);
  s.set_version(1);
  std::uint64_t fnv = 1469598103934665603ull;
  for (unsigned char c : s.weights() + s.connections()) {
    fnv ^= c;
    fnv *= 1099511628211ull;
  }
  s.set_checksum(fnv);
  DentateGyrus b(Small("learned"));
  b.DeserializeState(s.SerializeAsString());
  EXPECT_TRUE(b.weights() == a.weights());
  s.set_checksum(fnv ^ 1);
  DentateGyrus c(Small("learned"));
  EXPECT_THROW(c.DeserializeState(s.SerializeAsString()), std::runtime_error);
}

TEST(DentateGyrus, CorruptOrForeignCheckpointIsRejectedWithoutChange) {
  DgOptions o = Small("learned");
  DentateGyrus a(o);
  StepAt(&a, 1.0, 1.0);
  std::string bytes = a.SerializeState();
  o.seed = 5;
  DentateGyrus b(o);
  const WeightMatrix before = b.weights();
  EXPECT_THROW(b.DeserializeState(bytes), std::runtime_error);  // other seed
  EXPECT_THROW(b.DeserializeState("not a checkpoint"), std::runtime_error);
  DentateGyrus c(Small("learned"));
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x5a;
  EXPECT_THROW(c.DeserializeState(flipped), std::runtime_error);
  EXPECT_THROW(c.DeserializeState(bytes.substr(0, bytes.size() / 2)), std::runtime_error);
  EXPECT_TRUE(b.weights() == before);
  DentateGyrus fly(Small("flyhash"));
  EXPECT_THROW(fly.DeserializeState(bytes), std::runtime_error);  // other impl
}

// The screened projection (bfloat16 bounds, exact rows where the threshold reads) gives the
// dense projection's codes bit for bit, with learning, at the paper's size; and its exact rows
// hold the dense values and include every input the threshold reads.
TEST(DentateGyrus, ScreenedProjectionGivesTheDenseCodes) {
  DentateGyrus screened(DgOptions{}), dense(DgOptions{});
  dense.set_screening(false);
  const int need = ThresholdCandidates(6400, DgOptions{}.sparsity) + 1;
  for (int f = 0; f < 60; ++f) {
    const auto grids = IdealGridStates(IdealGridOptions{}, 1.7 * f, 0.6 * f, f);
    const PlaceCode a = screened.Step(Pointers(grids));
    const PlaceCode b = dense.Step(Pointers(grids));
    ASSERT_FALSE(a.ids.empty());
    ASSERT_EQ(a.ids, b.ids) << "frame " << f;
    ASSERT_EQ(a.rates, b.rates) << "frame " << f;
    ASSERT_EQ(a.mean, b.mean);
    ASSERT_EQ(a.sparsity, b.sparsity);
  }
  Eigen::VectorXf m(1200), h_dense, h_screened;
  int j = 0;
  for (const auto& g : IdealGridStates(IdealGridOptions{}, 5.0, 9.0)) {
    for (float v : g.sheet) m[j++] = v;
  }
  dense.Project(m, &h_dense);
  ASSERT_TRUE(screened.ProjectScreened(m, &h_screened));
  std::vector<float> sorted(h_dense.data(), h_dense.data() + h_dense.size());
  std::nth_element(sorted.begin(), sorted.begin() + (need - 1), sorted.end(), std::greater<>());
  int exact = 0;
  for (int i = 0; i < h_dense.size(); ++i) {
    if (std::isinf(h_screened[i])) {
      EXPECT_LT(h_dense[i], sorted[need - 1]) << "cell " << i << " is read but was skipped";
    } else {
      EXPECT_EQ(h_screened[i], h_dense[i]) << "cell " << i;
      ++exact;
    }
  }
  EXPECT_GE(exact, need);
  EXPECT_LT(exact, 3200);  // the screen skips most rows
}

TEST(DentateGyrus, FlyHashHasExactlyKWinners) {
  DgOptions o = Small("flyhash");
  o.flyhash.winners = 37;
  DentateGyrus dg(o);
  for (int f = 0; f < 5; ++f) {
    const PlaceCode c = StepAt(&dg, 9.0 * f, 2.0 * f);
    EXPECT_EQ(c.ids.size(), 37u);
    EXPECT_TRUE(std::is_sorted(c.ids.begin(), c.ids.end()));
    EXPECT_EQ(std::adjacent_find(c.ids.begin(), c.ids.end()), c.ids.end());
    EXPECT_DOUBLE_EQ(c.sparsity, 37.0 / 1600.0);
  }
  o.flyhash.winners = 0;  // from the sparsity
  EXPECT_EQ(DentateGyrus(o).winners(), FlyHashWinners(o));
  EXPECT_GT(FlyHashWinners(o), o.sparsity * o.n_cells);
}

TEST(DentateGyrus, NearbyPlacesOverlapFarPlacesDoNot) {
  for (const std::string impl : {"learned", "flyhash"}) {
    DgOptions o;
    o.impl = *config::ValueOf(impl, DgImplNames());
    o.learning = false;
    DentateGyrus dg(o);
    const PlaceCode here = StepAt(&dg, 50.0, 20.0);
    const PlaceCode near = StepAt(&dg, 50.7, 20.3);
    const PlaceCode far = StepAt(&dg, 187.0, -230.0);
    EXPECT_GT(CosineOverlap(here.ids, near.ids), 0.5) << impl;
    EXPECT_LT(CosineOverlap(here.ids, far.ids), 0.1) << impl;
    EXPECT_DOUBLE_EQ(CosineOverlap(here.ids, here.ids), 1.0);
    EXPECT_NEAR(RateCosine(here, here), 1.0, 1e-9);
  }
}

TEST(DentateGyrus, BadJoinThrows) {
  DentateGyrus dg(Small("learned"));
  auto grids = IdealGridStates(IdealGridOptions{}, 0.0, 0.0, 4);
  auto two = Pointers(grids);
  two.pop_back();
  EXPECT_THROW(dg.Step(two), std::invalid_argument);
  auto dup = Pointers(grids);
  dup[2] = dup[1];
  EXPECT_THROW(dg.Step(dup), std::invalid_argument);
  grids[1].frame_seq = 5;
  EXPECT_THROW(dg.Step(Pointers(grids)), std::invalid_argument);
  grids[1].frame_seq = 4;
  grids[2].sheet.pop_back();
  EXPECT_THROW(dg.Step(Pointers(grids)), std::invalid_argument);
  grids[2].sheet.push_back(std::nanf(""));
  EXPECT_THROW(dg.Step(Pointers(grids)), std::invalid_argument);
  // Order of modules does not matter.
  grids[2].sheet.back() = 0.0f;
  auto shuffled = Pointers(grids);
  std::swap(shuffled[0], shuffled[2]);
  DentateGyrus a(Small("learned")), b(Small("learned"));
  EXPECT_EQ(a.Step(shuffled).ids, b.Step(Pointers(grids)).ids);
}

TEST(DentateGyrus, ZeroInputGivesAnEmptyCode) {
  DentateGyrus dg(Small("learned"));
  const PlaceCode c = dg.StepInput(Eigen::VectorXf::Zero(1200), 3);
  EXPECT_TRUE(c.ids.empty());
  EXPECT_EQ(c.frame_seq, 3u);
  EXPECT_EQ(c.n_cells, 1600u);
}

}  // namespace
}  // namespace cogmap::dg
