# cogmap-localview: local view cells (paper: "Calibration from Local View Cells").
# Every key of cogmap::localview::LocalViewOptions, with its default. Evidence for the choices
# the paper leaves open is in libs/localview/README.md (numbers from cogmap-evidence-localview and the
# unit tests on the real KITTI 06 clip and the synthetic KITTI 00 world).

# Crop of the left image, as fractions of its size. The bottom 35 % is mostly road surface just
# in front of the car: it changes fastest with forward motion and carries little place identity
# (real KITTI 06 clip: crop_bottom 0.65 separated 1.2 m from >= 10 m better than 0.5 or 0.8 at
# patch_radius 3-4).
crop_left: 0.0
crop_right: 1.0
crop_top: 0.0
crop_bottom: 0.65

# Template size (OpenRatSLAM-style intensity profile, uint8). 64x16 = 1 KB per view cell;
# 48x12 and 32x8 separated near from far frames about as well on the real clip, 64x16 keeps
# more detail for the synthetic world's revisits.
template_width: 64
template_height: 16

# Gaussian blur after the area downsampling, template pixels. Without it a scene moved by half a
# template column scored 0.051 against itself (KITTI 06 clip, 12 px shift), a third of the
# score of unrelated frames; with 0.8 it scores 0.024.
smoothing_sigma: 0.8

# Patch normalisation half size (template pixels): (I - local mean) / local std, mapped from
# [-3, 3] sigma to [0, 255]. Radius 4 gave the lowest self-match scores under shift + noise and
# the widest near/far gap on the real clip (radius 2: 0.029 vs 0.024 at half a column).
patch_radius: 4

# Horizontal shift search, +- template columns (6 columns = +-9.4 % of the image width, about
# +-7 degrees of yaw on KITTI's 82-degree field of view).
max_shift: 6
shift_step: 1

# Vertical shift search, +- template rows (1 row = 6 % of the crop height). Camera pitch and
# height differ between visits: synthetic 00 frame 1600 is 0.54 m from frame 156, same heading,
# and scored 0.104 against it without the vertical search (it is a revisit the old template
# missed). --pr-curve recall at precision >= 99.5 %: 56.0 % without, 74.2 % with +-1 row on every
# template, 73.0 % with the cascade below; +-2 rows gave no more (67.2 % vs 67.0 % for +-1 in an
# earlier cascade run). 64x12 templates with +-1: 73.3 %, 64x8: 54.6 %.
max_vshift: 1
# Cascade: the vertical search runs only on this many cells that scored best without it (exact
# scores below score_cap), so the matching cost stays that of the horizontal search
# (bench_localview: well under 5 ms per frame at 3000 templates).
vshift_candidates: 32

# A template re-activates when its mean absolute difference (0..1) is below this.
# Synthetic KITTI 00 world (data/synth00, all 4541 half-res frames, cogmap-evidence-localview):
#   --pr-curve (single frame, every threshold from one run): precision >= 99.5 % up to 0.0819
#   (recall 73.0 %) with max_vshift 1; 0.0830 / 56.0 % without the vertical search.
#   Full runs: 0.080 -> 658/659 correct (99.85 %); 0.082 -> 666/668 (99.70 %). The one wrong
#   re-activation at 0.080 (frame 2853 -> the cell of frame 1930, 479 m away, a look-alike
#   crossing) scores 0.0800. Real KITTI 06 clip: frames >= 10.8 m apart score >= 0.092.
match_threshold: 0.080

# Ratio test: the best template must also score below ratio * second_score (the best other
# place). 1.0 = off. The built-in city has look-alike streets: cogmap-evidence-localview on the
# half-res city (3551 frames, threshold 0.080, no sequence test): ratio 1.0 -> 91.8 % correct
# (438/477), 0.9 -> 93.9 %, 0.8 -> 99.77 % (426/427, same-direction recall 78.9 %); on
# synthetic 00 (4541 frames) 0.8 -> 100 % (645/645), recall 70.7 %.
max_score_ratio: 0.8

# Templates younger than this many frames are not candidates: consecutive frames of a drive
# never count as revisits (10 s at KITTI's 10 Hz; KITTI 00's revisits are >= 300 frames apart).
min_rematch_frames: 100

# second_score ignores templates created within this many frames of the best one (they show the
# same place); it is the best score of another place.
competitor_exclusion_frames: 50

# Sequence matching (SeqSLAM-style, Milford & Wyeth 2012): a frame that is not recognised alone
# still re-activates cell j when it and the sequence_length - 1 frames before it, compared with
# the cells created just before j at a relative speed from sequence_speeds (first-visit cells per
# current frame: the car rarely drives a street at the same speed twice), score a mean below
# sequence_threshold. Averaging over the sequence cuts the frame-to-frame noise of the scores,
# so it accepts frames above match_threshold without admitting look-alike places.
# Synthetic 00, all 4541 frames, match_threshold 0.080 (cogmap-evidence-localview --seq-thresholds):
#   off: 658/659 correct, recall 72.2 %;  0.086: 702/703 correct (99.86 %), recall 77.0 %.
# Without the vertical search (earlier run, threshold 0.085): 0.085 -> recall 57.4 -> 60.3 %,
# 0.090 -> 62.4 % at the same 5 wrong, 0.095 -> 90 % precision (look-alike streets match as
# whole sequences), so the sequence threshold stays close to match_threshold.
# OFF by default (1): on the city the sequence test admits whole look-alike streets —
# ratio 0.8, sequence_threshold 0.082/0.084/0.086 (sequence ratio 0.8): 98.87/98.88/98.65 %
# correct, below the 99 % bar, while synthetic 00 stays at 100 % (recall 75.8-76.8 %).
sequence_length: 1
sequence_threshold: 0.086
sequence_max_ratio: 1.0      # ratio test on sequences (best < ratio * best other place); off
sequence_speeds: [0.7, 0.85, 1.0, 1.2, 1.4]
# Scores are computed exactly below this (early termination above it): the sequence test and
# the cascade need exact scores of near-miss templates. The reported best score stays exact.
score_cap: 0.15

# Coarse index in front of the shift search (issue "Performance", item 5): above min_templates
# stored cells the exact search runs only on the candidates of an HNSW graph (hnswlib) over
# 2x2-averaged templates in bytes, compared by their sum of absolute differences, looked up once
# per template-column shift (-max_shift .. +max_shift); below it every cell is searched, so runs
# with fewer cells are unchanged (the e2e city, synthetic 00 and the city stay under 5000).
# A cell joins the index once it is a candidate (min_rematch_frames old), in id order; a loaded
# map or a checkpoint rebuilds it from the templates on the first search above min_templates.
# Recall of the full search's best cell over 100 shifted, noisy revisits at 100k cells (index
# alone): random textures 100 % (ef_construction 100: 99 %), real KITTI 06 near-duplicates
# 100 % (neighbours 16: 99 %). Floats compared by L2 at every second shift (the first index)
# cost 3x as much and ranked near-duplicates seen an odd number of columns off out (98 % at 10k).
index:
  min_templates: 5000  # 0 = never (exhaustive search at every size)
  neighbours: 24       # candidates per shift (13 shifts at max_shift 6)
  ef_search: 32        # HNSW search breadth (>= neighbours)
  ef_construction: 200
  links: 16            # HNSW M
  seed: 100            # HNSW level generator: the graph is a function of seed and insertion order

# Bad input: such images create no view cell and match nothing (valid = false).
min_image_stddev: 6.0        # grey levels of the crop; below = blank / uniform
saturated_level: 250
max_saturated_fraction: 0.4  # fraction of crop pixels >= saturated_level
dark_level: 5
max_dark_fraction: 0.6       # fraction of crop pixels <= dark_level

# Geometric verification (issue "Metric loop closure"): every new cell keeps up to max_stored
# ORB keypoints of its frame with stereo depth; a template match re-activates the cell only
# when those points register to this frame (PnP + RANSAC, LM refinement) with enough inliers,
# a small reprojection error and a vehicle-like relative pose. The measured transform and its
# covariance travel in ViewActivation; a match that does not verify makes a new cell.
# Speed (issue 16, one core, bench_localview BM_Verify): the corners are refined to sub-pixel
# only where used (300 stored + the guided matches, not all 1000 detected), FAST threshold 20
# (12 before: the same strongest corners survive ORB's per-level cut, FAST runs faster), AP3P
# in RANSAC (EPnP before). The old settings (refine_corners: all, fast_threshold: 12,
# ransac_solver: epnp) on the real KITTI 06 clip / synthetic 00 (287 verified re-activations of
# a full run, every second one): verified 106/138 / 287/287, error median 0.042 / 0.030 m;
# these: 106/138 / 287/287, 0.035 / 0.032 m, and the unit tests' bounds hold with both.
# ransac_solver prosac (before: ap3p): real 06 verified 111 (112) of 144, median 0.034 (0.035)
# m; synthetic 00 285/285, 0.029 (0.030) m; verification p50 ~0.1-0.3 ms faster (README).
geometry:
  verify: true
  max_features: 1000
  max_stored: 300
  fast_threshold: 20
  orb_levels: 4
  # A verification first tries the quick keypoints (2 levels, FAST 40, 600 corners: about a
  # third of ORB's cost, which dominates); a match they refuse is registered again with the
  # full set (1000, 4 levels, FAST 20). quick_levels: 0 = full set only (before 2026-12-18).
  quick_levels: 2
  quick_fast_threshold: 40
  quick_features: 600
  refine_corners: used     # all (every detected corner) | used | none
  stereo_patch: 9
  min_depth_m: 3.0
  max_depth_m: 80.0
  store_every: 3
  stereo_max_cost: 0.2
  stereo_uniqueness: 0.8
  match_ratio: 0.8
  max_hamming: 64
  guided_radius_px: 6.0
  max_hamming_guided: 80
  ransac_reprojection_px: 2.0
  ransac_iterations: 200
  # prosac: AP3P in our own loop, samples drawn from the best descriptor matches first (PROSAC),
  # inliers counted without OpenCV's per-hypothesis overhead, the standard 0.999 stop;
  # ap3p / epnp: cv::solvePnPRansac (ap3p was the default before, epnp the first one).
  ransac_solver: prosac    # prosac | ap3p | epnp
  min_inliers: 24    # 30 before: approaching a stored path at a small angle (synthetic 00 frames
                      # 1573-1595, 0.6-1.5 m off it, 1.7-14 deg turned) registered with 14-29
                      # inliers, so the closure waited for frame 1596; with 24 it closes at 1583
                      # (link 0.02 m off), revisit frames on a first-pass vertex 696 -> 704 of 912
  min_inlier_ratio: 0.25
  max_rms_px: 1.5
  max_translation_m: 20.0
  max_height_m: 2.0
  max_tilt_rad: 0.15
