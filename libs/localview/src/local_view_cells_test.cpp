#include "cogmap/localview/local_view_cells.h"

#include <cogmap/io/kitti.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "test_images.h"

namespace cogmap::localview {
namespace {

using testing::Perturb;
using testing::RandomScene;
using testing::ShiftRight;

LocalViewOptions Options(const std::string& yaml) {
  return config::ParseString<LocalViewOptions>(yaml);
}

TEST(LocalViewOptions, ParsesAndRejects) {
  const LocalViewOptions o = Options("match_threshold: 0.05\nmin_rematch_frames: 7\n");
  EXPECT_DOUBLE_EQ(o.match_threshold, 0.05);
  EXPECT_EQ(o.min_rematch_frames, 7);
  EXPECT_THROW(Options("max_shift: 40\n"), config::ConfigError);  // >= width / 2
  EXPECT_THROW(Options("crop_left: 0.8\ncrop_right: 0.2\n"), config::ConfigError);
  EXPECT_THROW(Options("match_treshold: 0.1\n"), config::ConfigError);
}

TEST(LocalViewOptions, DefaultConfigFileParsesAndEqualsTheDefaults) {
  const char* src = std::getenv("COGMAP_SOURCE_DIR");
  const std::string path = std::string(src ? src : ".") + "/config/localview.yaml";
  const LocalViewOptions f = config::ParseFile<LocalViewOptions>(path);
  const LocalViewOptions d;
  EXPECT_EQ(f.crop_left, d.crop_left);
  EXPECT_EQ(f.crop_right, d.crop_right);
  EXPECT_EQ(f.crop_top, d.crop_top);
  EXPECT_EQ(f.crop_bottom, d.crop_bottom);
  EXPECT_EQ(f.template_width, d.template_width);
  EXPECT_EQ(f.template_height, d.template_height);
  EXPECT_EQ(f.smoothing_sigma, d.smoothing_sigma);
  EXPECT_EQ(f.patch_radius, d.patch_radius);
  EXPECT_EQ(f.max_shift, d.max_shift);
  EXPECT_EQ(f.shift_step, d.shift_step);
  EXPECT_EQ(f.match_threshold, d.match_threshold);
  EXPECT_EQ(f.max_score_ratio, d.max_score_ratio);
  EXPECT_EQ(f.min_rematch_frames, d.min_rematch_frames);
  EXPECT_EQ(f.competitor_exclusion_frames, d.competitor_exclusion_frames);
  EXPECT_EQ(f.min_image_stddev, d.min_image_stddev);
  EXPECT_EQ(f.saturated_level, d.saturated_level);
  EXPECT_EQ(f.max_saturated_fraction, d.max_saturated_fraction);
  EXPECT_EQ(f.dark_level, d.dark_level);
  EXPECT_EQ(f.max_dark_fraction, d.max_dark_fraction);
  EXPECT_EQ(f.max_vshift, d.max_vshift);
  EXPECT_EQ(f.vshift_candidates, d.vshift_candidates);
  EXPECT_EQ(f.sequence_length, d.sequence_length);
  EXPECT_EQ(f.sequence_threshold, d.sequence_threshold);
  EXPECT_EQ(f.sequence_max_ratio, d.sequence_max_ratio);
  EXPECT_EQ(f.sequence_speeds, d.sequence_speeds);
  EXPECT_EQ(f.score_cap, d.score_cap);
  EXPECT_EQ(f.index.min_templates, d.index.min_templates);
  EXPECT_EQ(f.index.neighbours, d.index.neighbours);
  EXPECT_EQ(f.index.ef_search, d.index.ef_search);
  EXPECT_EQ(f.index.ef_construction, d.index.ef_construction);
  EXPECT_EQ(f.index.links, d.index.links);
  EXPECT_EQ(f.index.seed, d.index.seed);
  const GeometryOptions& fg = f.geometry;
  const GeometryOptions& dg = d.geometry;
  EXPECT_EQ(fg.verify, dg.verify);
  EXPECT_EQ(fg.max_features, dg.max_features);
  EXPECT_EQ(fg.max_stored, dg.max_stored);
  EXPECT_EQ(fg.fast_threshold, dg.fast_threshold);
  EXPECT_EQ(fg.orb_levels, dg.orb_levels);
  EXPECT_EQ(fg.stereo_patch, dg.stereo_patch);
  EXPECT_EQ(fg.min_depth_m, dg.min_depth_m);
  EXPECT_EQ(fg.max_depth_m, dg.max_depth_m);
  EXPECT_EQ(fg.store_every, dg.store_every);
  EXPECT_EQ(fg.stereo_max_cost, dg.stereo_max_cost);
  EXPECT_EQ(fg.stereo_uniqueness, dg.stereo_uniqueness);
  EXPECT_EQ(fg.match_ratio, dg.match_ratio);
  EXPECT_EQ(fg.max_hamming, dg.max_hamming);
  EXPECT_EQ(fg.guided_radius_px, dg.guided_radius_px);
  EXPECT_EQ(fg.max_hamming_guided, dg.max_hamming_guided);
  EXPECT_EQ(fg.ransac_reprojection_px, dg.ransac_reprojection_px);
  EXPECT_EQ(fg.ransac_iterations, dg.ransac_iterations);
  EXPECT_EQ(fg.min_inliers, dg.min_inliers);
  EXPECT_EQ(fg.min_inlier_ratio, dg.min_inlier_ratio);
  EXPECT_EQ(fg.max_rms_px, dg.max_rms_px);
  EXPECT_EQ(fg.max_translation_m, dg.max_translation_m);
  EXPECT_EQ(fg.max_height_m, dg.max_height_m);
  EXPECT_EQ(fg.max_tilt_rad, dg.max_tilt_rad);
}

// Single frames never match here (threshold ~0): only the sequence test can recognise the route.
LocalViewOptions SequenceOnly() {
  return Options(
      "match_threshold: 0.0001\nmin_rematch_frames: 10\nsequence_length: 5\n"
      "sequence_threshold: 0.08\nsequence_speeds: [1.0]\nscore_cap: 0.15\nmax_vshift: 0\n");
}

TEST(LocalViewCells, SequenceOfFramesRecognisesARouteDrivenAgain) {
  LocalViewCells cells(SequenceOnly());
  std::uint64_t seq = 0;
  for (std::uint64_t place = 0; place < 20; ++place) cells.Step(seq++, 0, RandomScene(300 + place));
  ASSERT_EQ(cells.size(), 20u);
  for (std::uint64_t place = 0; place < 20; ++place) {
    const ViewActivation a = cells.Step(seq++, 0, Perturb(RandomScene(300 + place), place, 4.0));
    ASSERT_TRUE(a.valid);
    if (place < 4) {  // the history is still too short for a sequence of 5
      EXPECT_TRUE(a.novel) << place;
      continue;
    }
    EXPECT_FALSE(a.novel) << place;
    EXPECT_EQ(a.view_id, place);
    EXPECT_TRUE(cells.last_by_sequence());
    EXPECT_LT(cells.last_sequence_score(), 0.08);
  }
}

TEST(LocalViewCells, SequenceOutOfOrderDoesNotMatch) {
  LocalViewCells cells(SequenceOnly());
  std::uint64_t seq = 0;
  for (std::uint64_t place = 0; place < 20; ++place) cells.Step(seq++, 0, RandomScene(300 + place));
  // The same places in another order: every frame alone resembles a stored cell, but the frames
  // before it do not resemble the cells before that one.
  for (std::uint64_t k = 0; k < 20; ++k) {
    const std::uint64_t place = (7 * k) % 20;
    const ViewActivation a = cells.Step(seq++, 0, Perturb(RandomScene(300 + place), k, 4.0));
    EXPECT_TRUE(a.novel) << k;
    EXPECT_FALSE(cells.last_by_sequence());
  }
}

TEST(LocalViewCells, RefusedImageBreaksTheSequence) {
  LocalViewCells cells(SequenceOnly());
  std::uint64_t seq = 0;
  for (std::uint64_t place = 0; place < 20; ++place) cells.Step(seq++, 0, RandomScene(300 + place));
  for (std::uint64_t place = 0; place < 6; ++place)
    cells.Step(seq++, 0, Perturb(RandomScene(300 + place), place, 4.0));
  EXPECT_TRUE(cells.last_by_sequence());
  EXPECT_FALSE(cells.Step(seq++, 0, cv::Mat(188, 620, CV_8UC1, cv::Scalar(128))).valid);
  const ViewActivation a = cells.Step(seq++, 0, Perturb(RandomScene(307), 7, 4.0));
  EXPECT_TRUE(a.novel);  // history restarts after the blank frame
  EXPECT_FALSE(cells.last_by_sequence());
}

TEST(LocalViewCells, NovelThenRevisitAfterTheExclusionWindow) {
  LocalViewCells cells(Options("min_rematch_frames: 5\n"));
  std::uint64_t seq = 0;
  // Five distinct places, then the first one again (with sensor noise).
  for (std::uint64_t place = 0; place < 5; ++place) {
    const ViewActivation a = cells.Step(seq++, 0, RandomScene(100 + place));
    EXPECT_TRUE(a.valid);
    EXPECT_TRUE(a.novel);
    EXPECT_EQ(a.view_id, place);
  }
  const ViewActivation again = cells.Step(seq++, 0, Perturb(RandomScene(100), 1, 4.0));
  EXPECT_TRUE(again.valid);
  EXPECT_FALSE(again.novel);
  EXPECT_EQ(again.view_id, 0u);
  EXPECT_LT(again.score, cells.options().match_threshold);
  EXPECT_GT(again.second_score, 2 * again.score);
  EXPECT_EQ(cells.size(), 5u);
}

TEST(LocalViewCells, RecentTemplatesAreNotRevisits) {
  LocalViewCells cells(Options("min_rematch_frames: 10\n"));
  const cv::Mat img = RandomScene(200);
  // The same view for 12 frames (a parked car): a new cell for each of the first 10 frames, then
  // re-activation of the one made 10 frames earlier.
  for (std::uint64_t k = 0; k < 12; ++k) {
    const ViewActivation a = cells.Step(k, 0, Perturb(img, k, 3.0));
    if (k < 10) {
      EXPECT_TRUE(a.novel) << k;
      EXPECT_EQ(a.view_id, k);
    } else {
      EXPECT_FALSE(a.novel) << k;
      EXPECT_LE(a.view_id, k - 10);
    }
  }
}

TEST(LocalViewCells, MatchesUnderShiftNoiseAndExposureButNotOtherPlaces) {
  LocalViewCells cells(Options("min_rematch_frames: 0\n"));
  const cv::Size size(1241, 376);
  for (std::uint64_t place = 0; place < 50; ++place)
    cells.Step(place, 0, RandomScene(300 + place, size));
  ASSERT_EQ(cells.size(), 50u);
  const cv::Mat seen = RandomScene(310, size);
  const ViewActivation a = cells.Step(50, 0, Perturb(ShiftRight(seen, 40), 2, 5.0, 0.7, 20.0));
  EXPECT_FALSE(a.novel);
  EXPECT_EQ(a.view_id, 10u);
  EXPECT_EQ(cells.last_shift(), 2);
  const ViewActivation b = cells.Step(51, 0, RandomScene(999, size));
  EXPECT_TRUE(b.novel);
  EXPECT_GT(b.score, 1.5 * cells.options().match_threshold);
}

TEST(LocalViewCells, BlankSaturatedAndDarkImagesCreateNothingAndMatchNothing) {
  LocalViewCells cells(Options("min_rematch_frames: 0\n"));
  std::uint64_t seq = 0;
  for (std::uint64_t place = 0; place < 20; ++place) cells.Step(seq++, 0, RandomScene(400 + place));
  // Include near-uniform images that earlier frames could resemble after normalisation.
  const std::vector<cv::Mat> bad = {cv::Mat(),
                                    cv::Mat(376, 1241, CV_8UC1, cv::Scalar(0)),
                                    cv::Mat(376, 1241, CV_8UC1, cv::Scalar(255)),
                                    cv::Mat(376, 1241, CV_8UC1, cv::Scalar(128)),
                                    Perturb(cv::Mat(376, 1241, CV_8UC1, cv::Scalar(128)), 5, 2.0),
                                    Perturb(cv::Mat(376, 1241, CV_8UC1, cv::Scalar(252)), 6, 2.0)};
  for (const cv::Mat& img : bad) {
    const ViewActivation a = cells.Step(seq++, 0, img);
    EXPECT_FALSE(a.valid);
    EXPECT_FALSE(a.novel);
    EXPECT_NE(cells.last_quality(), ImageQuality::kOk);
  }
  EXPECT_EQ(cells.size(), 20u);
  EXPECT_THROW(cells.Step(seq++, 0, cv::Mat(10, 10, CV_8UC3)), std::invalid_argument);
}

TEST(LocalViewCells, SecondScoreSkipsTheBestsNeighbours) {
  LocalViewCells cells(Options("min_rematch_frames: 0\ncompetitor_exclusion_frames: 3\n"));
  const cv::Mat place = RandomScene(500);
  // Frames 0-2: the same place (neighbours of the best), 3-9: other places.
  for (std::uint64_t k = 0; k < 3; ++k) cells.Step(k, 0, Perturb(place, k, 3.0));
  EXPECT_EQ(cells.size(), 1u);  // frames 1 and 2 re-activated cell 0 (no exclusion window)
  for (std::uint64_t k = 3; k < 10; ++k) cells.Step(k, 0, RandomScene(600 + k));
  const ViewActivation a = cells.Step(10, 0, Perturb(place, 77, 3.0));
  EXPECT_EQ(a.view_id, 0u);
  // Competitors are cells created more than 3 frames from cell 0 (frame 0), i.e. other places.
  EXPECT_GT(a.second_score, 3 * a.score);
}

TEST(LocalViewCells, RatioTestRejectsAmbiguousMatches) {
  // Two stored places A and B; the query is a 50/50 blend: both are about equally close.
  const cv::Mat a = RandomScene(1100), b = RandomScene(1101);
  cv::Mat blend;
  cv::addWeighted(a, 0.5, b, 0.5, 0.0, blend);
  for (double ratio : {1.0, 0.8}) {
    LocalViewOptions o = Options("min_rematch_frames: 0\ncompetitor_exclusion_frames: 0\n");
    o.match_threshold = 0.12;  // random scenes score ~0.16 against each other, the blend ~0.1
    o.max_score_ratio = ratio;
    LocalViewCells cells(o);
    cells.Step(0, 0, a);
    cells.Step(1, 0, b);
    const ViewActivation x = cells.Step(2, 0, blend);
    EXPECT_GT(x.score, 0.8 * x.second_score);  // ambiguous
    EXPECT_EQ(x.novel, ratio < 1.0) << "ratio " << ratio;
    // An unambiguous revisit passes the ratio test.
    const ViewActivation y = cells.Step(3, 0, Perturb(a, 3, 3.0));
    EXPECT_FALSE(y.novel);
    EXPECT_EQ(y.view_id, 0u);
  }
}

TEST(LocalViewCells, DeterministicAndStateRoundTrip) {
  const LocalViewOptions o = Options("min_rematch_frames: 3\n");
  LocalViewCells a(o), b(o);
  for (std::uint64_t k = 0; k < 8; ++k) {
    const cv::Mat img = RandomScene(700 + k % 5);
    const ViewActivation va = a.Step(k, k * 100, img);
    const ViewActivation vb = b.Step(k, k * 100, img);
    EXPECT_EQ(va.view_id, vb.view_id);
    EXPECT_EQ(va.novel, vb.novel);
    EXPECT_EQ(va.score, vb.score);
    EXPECT_EQ(va.second_score, vb.second_score);
  }
  const std::string bytes = a.SerializeState();
  LocalViewCells restored(o);
  restored.DeserializeState(bytes);
  ASSERT_EQ(restored.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(restored.cells()[i].frame_seq, a.cells()[i].frame_seq);
    EXPECT_EQ(restored.cells()[i].t_ns, a.cells()[i].t_ns);
    EXPECT_EQ(restored.cells()[i].view.pixels, a.cells()[i].view.pixels);
  }
  EXPECT_EQ(restored.SerializeState(), bytes);
  const cv::Mat next = Perturb(RandomScene(702), 9, 3.0);
  const ViewActivation x = a.Step(20, 0, next);
  const ViewActivation y = restored.Step(20, 0, next);
  EXPECT_EQ(x.view_id, y.view_id);
  EXPECT_EQ(x.score, y.score);
}

// Above index.min_templates cells only the coarse index's candidates are searched: revisits
// (shifted, noisy) find the same cell as the search over every cell, a cell younger than
// min_rematch_frames is still no candidate, and a restart from the state (the index rebuilt
// from the templates) continues exactly as the running cells do.
TEST(LocalViewCells, CoarseIndexFindsWhatTheFullSearchFindsAndSurvivesARestart) {
  const std::string common = "min_rematch_frames: 20\nsequence_length: 1\n";
  LocalViewCells indexed(Options(common + "index:\n  min_templates: 100\n"));
  LocalViewCells full(Options(common + "index:\n  min_templates: 0\n"));
  std::uint64_t seq = 0;
  for (int i = 0; i < 300; ++i, ++seq) {
    const cv::Mat img = RandomScene(5000 + i, {320, 96});
    ASSERT_TRUE(indexed.Step(seq, 0, img).novel);
    ASSERT_TRUE(full.Step(seq, 0, img).novel);
  }
  LocalViewCells restored(indexed.options());
  restored.DeserializeState(indexed.SerializeState());
  for (int q = 0; q < 30; ++q, ++seq) {
    // First five frames: the last cells again, too young to be candidates (1 + 2q frames old).
    const bool young = q < 5;
    const int id = young ? 299 - q : (q * 37) % 280;
    const int dx = (q % 13 - 6) * 5;  // -6 .. +6 template columns
    const cv::Mat img = Perturb(ShiftRight(RandomScene(5000 + id, {320, 96}), dx), q, 3.0);
    const ViewActivation a = indexed.Step(seq, 0, img);
    const ViewActivation b = full.Step(seq, 0, img);
    const ViewActivation c = restored.Step(seq, 0, img);
    EXPECT_EQ(a.novel, young) << q;
    if (!young) {
      EXPECT_EQ(a.view_id, static_cast<std::uint32_t>(id)) << q;
    }
    EXPECT_EQ(a.view_id, b.view_id) << q;
    if (!young) {  // a novel frame's best may be another cell
      EXPECT_EQ(a.score, b.score) << q;
    }
    EXPECT_EQ(a.view_id, c.view_id) << q;
    EXPECT_EQ(a.score, c.score) << q;
    EXPECT_EQ(a.second_score, c.second_score) << q;
  }
  EXPECT_EQ(indexed.SerializeState(), restored.SerializeState());
}

TEST(LocalViewCells, CorruptOrMismatchedStateIsRefusedWithoutChange) {
  const LocalViewOptions o = Options("min_rematch_frames: 0\n");
  LocalViewCells a(o);
  for (std::uint64_t k = 0; k < 4; ++k) a.Step(k, 0, RandomScene(800 + k));
  const std::string good = a.SerializeState();
  LocalViewCells target(o);
  target.Step(0, 0, RandomScene(900));
  const std::string before = target.SerializeState();
  std::string truncated = good.substr(0, good.size() - 7);
  EXPECT_THROW(target.DeserializeState(truncated), std::runtime_error);
  EXPECT_THROW(target.DeserializeState("not a protobuf \xff\xff\xff"), std::runtime_error);
  LocalViewCells other_size(Options("template_width: 32\nmax_shift: 4\n"));
  try {
    other_size.DeserializeState(good);
    FAIL() << "size mismatch accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("64x16"), std::string::npos) << e.what();
  }
  EXPECT_EQ(target.SerializeState(), before);
}

TEST(LocalViewCells, LoadedMapCellsAreCandidatesInANewSession) {
  const LocalViewOptions o = Options("min_rematch_frames: 100\n");
  LocalViewCells first(o);
  for (std::uint64_t k = 0; k < 5; ++k) first.Step(k, 0, RandomScene(1000 + k));
  LocalViewCells second(o);
  second.DeserializeState(first.SerializeState(), /*new_session=*/true);
  const ViewActivation a = second.Step(2, 0, Perturb(RandomScene(1003), 1, 3.0));
  EXPECT_FALSE(a.novel);
  EXPECT_EQ(a.view_id, 3u);
}

}  // namespace
}  // namespace cogmap::localview
