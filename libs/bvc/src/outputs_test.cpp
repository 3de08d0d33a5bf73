#include <cogmap/bvc/outputs.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace cogmap::bvc {
namespace {

namespace fs = std::filesystem;

std::string TempFile(const std::string& name) {
  return (fs::temp_directory_path() / (name + std::to_string(::getpid()))).string();
}

// What the region writes, the report reads back: every registration, the accepted one marked,
// and a stored frame without candidates as one row with candidate -1.
TEST(BvcOutputs, RowsAndCodesRoundTrip) {
  BvcActivation a;
  a.frame_seq = 42;
  a.stored = true;
  a.matched = true;
  a.n_directions = 2;
  a.n_distances = 3;
  a.code = {0.5f, 0.0f, 0.25f, 0.125f, 0.0f, 0.75f};
  a.attempts.push_back({7, {1.5, -2.25, 0.125}, 0.75, 0.2, 0.1, 0.3, 0.6, 0.5, 2.5, 0.25, true});
  a.attempts.push_back({9, {-3.0, 0.5, -0.5}, 0.4, 0.01, 0.2, 0.35, 0.5, -1.0, 0.5, 0.5, false});
  BvcActivation none;
  none.frame_seq = 45;
  none.stored = true;
  BvcActivation not_stored;
  not_stored.frame_seq = 46;
  EXPECT_TRUE(RowsOf(not_stored).empty());
  const std::string path = TempFile("cogmap_bvc_csv_"), codes = TempFile("cogmap_bvc_codes_");
  {
    std::ofstream out(path);
    out << kBvcHeader << "\n";
    for (const auto* act : {&a, &none, &not_stored})
      for (const BvcRow& r : RowsOf(*act)) out << FormatBvcRow(r) << "\n";
    std::ofstream(codes) << kBvcCodesHeader << "\n" << FormatBvcCodeRow(a) << "\n";
  }
  const auto rows = ReadBvcCsv(path);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].frame, 42u);
  EXPECT_EQ(rows[0].candidate, 7);
  EXPECT_TRUE(rows[0].attempt.accepted);
  EXPECT_DOUBLE_EQ(rows[0].attempt.pose.y, -2.25);
  EXPECT_DOUBLE_EQ(rows[0].attempt.fitness, 0.75);
  EXPECT_DOUBLE_EQ(rows[0].attempt.along_yaw, 0.5);
  EXPECT_DOUBLE_EQ(rows[0].attempt.sigma_along_m, 2.5);
  EXPECT_DOUBLE_EQ(rows[0].attempt.sigma_across_m, 0.25);
  EXPECT_EQ(rows[1].candidate, 9);
  EXPECT_FALSE(rows[1].attempt.accepted);
  EXPECT_DOUBLE_EQ(rows[1].attempt.margin, 0.01);
  EXPECT_EQ(rows[2].frame, 45u);
  EXPECT_EQ(rows[2].candidate, -1);
  const auto c = ReadBvcCodesCsv(codes);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].n_directions, 2);
  EXPECT_EQ(c[0].rates, a.code);  // these values print exactly with 3 digits

  // A file of the first version (no uncertainty columns) still reads.
  std::ofstream(path) << kBvcHeaderV1 << "\n1,2,0,0,0.5,0,0,1,2,0,1\n";
  const auto v1 = ReadBvcCsv(path);
  ASSERT_EQ(v1.size(), 1u);
  EXPECT_DOUBLE_EQ(v1[0].attempt.pose.y, 2.0);
  EXPECT_EQ(v1[0].attempt.sigma_along_m, 0.0);
  std::ofstream(path) << kBvcHeaderV1 << "\n1,2,0,0,0.5,0,0,1,2,0,1,0,0,0\n";
  EXPECT_THROW(ReadBvcCsv(path), std::runtime_error);
  std::ofstream(path) << kBvcHeader << "\n1,2,x,0,0,0,0,0,0,0,0,0,0,0\n";
  EXPECT_THROW(ReadBvcCsv(path), std::runtime_error);
  std::ofstream(codes) << kBvcCodesHeader << "\n1,2,3,0.5 0.5\n";
  EXPECT_THROW(ReadBvcCodesCsv(codes), std::runtime_error);
  fs::remove(path);
  fs::remove(codes);
}

}  // namespace
}  // namespace cogmap::bvc
