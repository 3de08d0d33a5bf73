#pragma once
// Local view cells (paper: "Calibration from Local View Cells"). Every valid left image is
// turned into a view template and compared against the stored templates; the best match under
// match_threshold re-activates its view cell, otherwise a new view cell is created (novel).
// Templates created in the last min_rematch_frames frames are not candidates, so consecutive
// frames of a drive never count as revisits: a re-activation always means "I was here before".
#include <cogmap/config/reader.h>
#include <cogmap/core/types.h>
#include <cogmap/localview/view_geometry.h>
#include <cogmap/localview/view_template.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cogmap::localview {

class TemplateIndex;

// Coarse index in front of the shift search (issue "Performance", item 5; src/template_index.h):
// above min_templates stored cells, only the index's candidates get the exact shift search.
struct TemplateIndexOptions {
  int min_templates = 5000;   ///< use the index above this many cells (0 = never: exhaustive)
  int neighbours = 24;        ///< candidates per template-column shift
  int ef_search = 32;         ///< HNSW search breadth (>= neighbours)
  int ef_construction = 200;  ///< HNSW build breadth
  int links = 16;             ///< HNSW M
  int seed = 100;             ///< HNSW level generator seed
};
void ReadOptions(config::Reader& r, TemplateIndexOptions* o);

struct LocalViewOptions {
  double crop_left = 0.0;        ///< crop, fraction of image width where the template starts
  double crop_right = 1.0;       ///< crop, fraction of image width where it ends
  double crop_top = 0.0;         ///< crop, fraction of image height where it starts
  double crop_bottom = 0.65;     ///< crop, fraction of image height where it ends (drops the road)
  int template_width = 64;       ///< downsampled template columns
  int template_height = 16;      ///< downsampled template rows
  double smoothing_sigma = 0.8;  ///< Gaussian blur of the downsampled template, template pixels
  int patch_radius = 4;          ///< patch normalisation half size, template pixels (0 = off)
  int max_shift = 6;             ///< horizontal shift search range, +- template columns
  int shift_step = 1;            ///< shift search step, template columns
  int max_vshift = 1;            ///< vertical shift search range, +- template rows
  int vshift_candidates = 32;    ///< ... searched only for this many best cells without it
  double match_threshold = 0.080;  ///< mean abs difference (0..1) below which a template matches
  double max_score_ratio = 0.8;    ///< also require score < ratio * second_score (1 = off)
  int min_rematch_frames = 100;    ///< templates younger than this many frames are not candidates
  int competitor_exclusion_frames = 50;  ///< second_score skips templates this close to the best
  double min_image_stddev = 6.0;         ///< grey levels; lower contrast = uniform image, refused
  int saturated_level = 250;             ///< grey level counted as saturated
  double max_saturated_fraction = 0.4;   ///< refuse images with more saturated pixels than this
  int dark_level = 5;                    ///< grey level counted as black
  double max_dark_fraction = 0.6;        ///< refuse images with more black pixels than this
  // Sequence matching (SeqSLAM-style): a frame also re-activates cell j when the last
  // sequence_length frames, compared with the cells created just before j (at the relative
  // speeds sequence_speeds), score a mean below sequence_threshold. 1 = single frames only.
  int sequence_length = 1;  // 1 = off (config/localview.yaml: look-alike streets of the city)
  double sequence_threshold = 0.086;  ///< mean score of the aligned sequence below which it matches
  double sequence_max_ratio = 1.0;    ///< also best < ratio * best other place's sequence (1 = off)
  std::vector<double> sequence_speeds{0.7, 0.85, 1.0, 1.2,
                                      1.4};  ///< first-visit cells per current frame to try
  double score_cap = 0.15;     ///< scores are exact below this (early termination above it)
  GeometryOptions geometry;    ///< geometric verification of re-activations (section `geometry`)
  TemplateIndexOptions index;  ///< coarse index above many templates (section `index`)
};
void ReadOptions(config::Reader& r, LocalViewOptions* o);

// One stored view cell.
struct ViewCell {
  std::uint32_t id = 0;
  std::uint64_t frame_seq = 0;  ///< frame on which it was created
  std::int64_t t_ns = 0;
  bool previous_session = false;  ///< loaded from an earlier run's map: always a candidate
  ViewTemplate view;
  ViewFeatures features;  ///< stereo keypoints of the creating frame (empty: cannot verify)
};

// One stereo frame for Step.
struct StereoView {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  cv::Mat left, right;  ///< CV_8UC1, rectified
  io::StereoCalib camera;
};

class LocalViewCells {
 public:
  explicit LocalViewCells(const LocalViewOptions& options);
  ~LocalViewCells();
  LocalViewCells(LocalViewCells&&) noexcept;
  LocalViewCells& operator=(LocalViewCells&&) noexcept;

  // One frame: `left` is CV_8UC1 of any size (throws std::invalid_argument for another type).
  // Invalid images (empty/uniform/saturated/dark) return valid = false, view_id 0, and change
  // nothing. Otherwise view_id is the re-activated cell (novel = false) or a new one
  // (novel = true, score = best candidate score or 1 when there was none).
  //
  // The stereo Step is the region's: with geometry.verify, a template match becomes a
  // re-activation only when the cell's stored keypoints register to this frame (the result
  // carries the measured T_view_cur, inliers and covariance: verified = true); a match that
  // does not verify makes a new cell, like an unmatched frame. Every new cell stores this
  // frame's keypoints with depth. The left-only Step matches templates only (verified is
  // false on every re-activation).
  ViewActivation Step(const StereoView& frame);
  ViewActivation Step(std::uint64_t frame_seq, std::int64_t t_ns, const cv::Mat& left);

  // Quality of the last image given to Step (why it was refused).
  ImageQuality last_quality() const { return last_quality_; }
  // Shift (template columns) of the last match or best candidate.
  int last_shift() const { return last_shift_; }
  // Best mean sequence score of the last frame given to Step (1 when sequence matching is off
  // or the history is too short) and whether the re-activation came from the sequence test
  // only (the frame alone scored above match_threshold).
  double last_sequence_score() const { return last_sequence_score_; }
  bool last_by_sequence() const { return last_by_sequence_; }
  // The registration tried on the last stereo frame (ok = false, reason "not tried" when the
  // template did not match).
  const Registration& last_registration() const { return last_registration_; }

  const std::vector<ViewCell>& cells() const { return cells_; }
  std::size_t size() const { return cells_.size(); }
  const LocalViewOptions& options() const { return options_; }

  // Templates and their creation frames (protobuf cogmap.localview.proto.LocalViewState).
  // DeserializeState replaces the state only when the whole message is valid and its template
  // size equals the options'; otherwise it throws std::runtime_error and keeps the current state.
  // new_session = false: a restart of the same run (frame numbers continue). true: a map from an
  // earlier run (--load-map): its cells are revisit candidates from the first frame on.
  std::string SerializeState() const;
  void DeserializeState(const std::string& bytes, bool new_session = false);

 private:
  friend struct LocalViewCellsAccess;  // src/local_view_cells_internal.h: tools, benchmarks

  struct Candidate {
    std::uint32_t index = 0;
    double score = 1.0;
    int shift = 0;
  };
  // Scores of one frame against every cell that existed then (capped at score_cap; cells that
  // were not eligible hold the cap), for the sequence test of the following frames.
  struct Row {
    std::uint64_t frame_seq = 0;
    std::vector<float> scores;
  };
  // What Decide found besides the activation (Step keeps it).
  struct Decision {
    ViewActivation out;
    int shift = 0;
    double sequence_score = 1.0;
    bool by_sequence = false;
    long best_id = -1;
    Row row;
  };
  // Best and best competing eligible templates for `current`; fills row (capped scores).
  void FindBest(const ViewTemplate& current, std::uint64_t frame_seq, Candidate* best,
                Candidate* second, Row* row) const;
  // Best aligned sequence ending in `row` (index npos when none) and the best other place's.
  void FindSequence(const Row& row, Candidate* best, Candidate* second) const;
  // Mean capped score of the sequence ending at cell j (current frame) at speed v; inf if the
  // cells before j are not a contiguous stretch of one drive.
  double SequenceScore(const Row& row, std::uint32_t j, double v) const;
  bool Evaluate(std::uint64_t frame_seq, std::int64_t t_ns, const cv::Mat& left,
                ViewTemplate* current, ImageQuality* quality, Decision* d) const;
  Decision Decide(std::uint64_t frame_seq, std::int64_t t_ns, const ViewTemplate& current) const;
  void Commit(Decision&& d, ViewTemplate&& current, ViewFeatures&& features = {});
  // Registers the matched cell to `current`; on failure turns the decision into a new cell.
  void Verify(const ViewFeatures& current, const io::StereoCalib& camera, Decision* d);
  // The cell with keypoints nearest in creation frame to cell `index` (within
  // geometry.store_every frames), or -1.
  long NearestWithKeypoints(std::uint32_t index) const;
  // Whether a new cell made on this frame keeps keypoints (none of the last store_every - 1
  // frames' cells did).
  bool StoresKeypoints(std::uint64_t frame_seq) const;
  bool Eligible(const ViewCell& c, std::uint64_t frame_seq) const;
  // The cells that get the exact search on `frame_seq`: every eligible one or, above
  // index.min_templates cells, the eligible ones among the index's candidates (ascending).
  std::vector<std::uint32_t> SearchSet(const ViewTemplate& current, std::uint64_t frame_seq) const;
  bool Competes(const ViewCell& c, const ViewCell& best) const;

  LocalViewOptions options_;
  std::vector<ViewCell> cells_;
  ImageQuality last_quality_ = ImageQuality::kOk;
  int last_shift_ = 0;
  double last_sequence_score_ = 1.0;
  bool last_by_sequence_ = false;
  long last_best_id_ = -1;  // cell with the best single-frame score, matched or not (or -1)
  Registration last_registration_;
  // Rows of the last sequence_length - 1 valid frames, oldest first (not serialised: after a
  // restart sequence matching resumes once the history has refilled).
  std::vector<Row> history_;
  // The coarse index holds cells [0, indexed_): a cell joins once it is eligible (young cells,
  // the current frame's near-duplicates, would crowd out the revisit candidates), in id order,
  // so the index is a deterministic function of the cells and the frame numbers. It is a cache
  // of cells_, brought up to date by the const search (mutable); DeserializeState rebuilds it.
  mutable std::unique_ptr<TemplateIndex> index_;
  mutable std::size_t indexed_ = 0;
};

}  // namespace cogmap::localview
