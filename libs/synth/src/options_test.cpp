#include <cogmap/io/kitti.h>
#include <cogmap/synth/options.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace cogmap::synth {
namespace {

TEST(SynthOptions, ParsesNestedSections) {
  const auto o = config::ParseString<SynthOptions>(
      "world:\n  seed: 7\n  clearance: 5.0\nphotometric:\n  noise: false\n  noise_sigma: 3\n"
      "city:\n  block_size: 90\npng_compression: 3\n");
  EXPECT_EQ(o.world.seed, 7u);
  EXPECT_DOUBLE_EQ(o.world.clearance, 5.0);
  EXPECT_FALSE(o.photometric.noise);
  EXPECT_DOUBLE_EQ(o.photometric.noise_sigma, 3.0);
  EXPECT_DOUBLE_EQ(o.city.block_size, 90.0);
  EXPECT_EQ(o.png_compression, 3);
}

TEST(SynthOptions, RejectsUnknownKeysAndBadRanges) {
  EXPECT_THROW(config::ParseString<SynthOptions>("world:\n  sede: 3\n"), config::ConfigError);
  EXPECT_THROW(config::ParseString<SynthOptions>("photometric:\n  vignette_strength: 2\n"),
               config::ConfigError);
  EXPECT_THROW(config::ParseString<SynthOptions>("world:\n  fog_start: 500\n  max_distance: 200\n"),
               config::ConfigError);
}

TEST(SynthOptions, DefaultConfigFileParses) {
  const char* src = std::getenv("COGMAP_SOURCE_DIR");
  const std::string path = std::string(src ? src : ".") + "/config/synth.yaml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found";
  const auto o = config::ParseFile<SynthOptions>(path);
  const SynthOptions d;
  EXPECT_EQ(o.world.seed, d.world.seed);
  EXPECT_DOUBLE_EQ(o.world.clearance, d.world.clearance);
}

// The command-line program end to end on a tiny dataset, and its error path.
TEST(SynthCli, WritesAReadableKittiFolderAndFailsCleanly) {
  const char* bin = std::getenv("COGMAP_BIN_DIR");
  const std::string exe = std::string(bin ? bin : "") + "/cogmap-synth";
  if (!bin || !std::filesystem::exists(exe)) GTEST_SKIP() << "cogmap-synth not built";
  const auto dir = std::filesystem::temp_directory_path() / "cogmap_synth_cli_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string missing = exe + " --poses " + (dir / "none.txt").string() + " --out " +
                              (dir / "out").string() + " 2> " + (dir / "err.txt").string();
  EXPECT_EQ(WEXITSTATUS(std::system(missing.c_str())), 1);
  std::ifstream err(dir / "err.txt");
  std::string line;
  std::getline(err, line);
  EXPECT_NE(line.find("none.txt"), std::string::npos) << line;
  {
    std::ofstream poses(dir / "bad.txt");
    poses << "1 0 0 0 0 1 0 0 0 0 1 x\n";
  }
  const std::string bad = exe + " --poses " + (dir / "bad.txt").string() + " --out " +
                          (dir / "out").string() + " 2>/dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 1);
  {
    std::ofstream poses(dir / "poses.txt");
    for (int i = 0; i < 5; ++i) poses << "1 0 0 0 0 1 0 0 0 0 1 " << i << "\n";
  }
  const std::string ok = exe + " --poses " + (dir / "poses.txt").string() + " --out " +
                         (dir / "out").string() +
                         " --start 1 --frames 3 --scale 2 --width 96 --height 40 2>/dev/null";
  ASSERT_EQ(WEXITSTATUS(std::system(ok.c_str())), 0);
  const io::KittiDataset ds((dir / "out").string());
  ASSERT_EQ(ds.size(), 3u);
  EXPECT_EQ(ds.calib().width, 96);
  EXPECT_NEAR(ds.calib().baseline, 0.53716, 1e-6);
  EXPECT_NEAR(ds.poses()[0].translation().z(), 2.0, 1e-9);  // pose 1 scaled by 2
  EXPECT_NEAR(ds.times()[1] - ds.times()[0], 0.1, 1e-9);
  EXPECT_EQ(ds.Load(2).left.cols, 96);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cogmap::synth
