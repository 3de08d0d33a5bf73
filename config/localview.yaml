# cogmap-localview: local view cells (paper: "Calibration from Local View Cells").
# Every key of cogmap::localview::LocalViewOptions, with its default. Evidence for the choices
# the paper leaves open is in libs/localview/README.md (numbers from localview_evidence and the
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

# A template re-activates when its mean absolute difference (0..1) is below this.
# Measured (README): true revisits on the synthetic KITTI 00 world scored 0.052-0.088; the best
# wrong template scored >= 0.090 there and >= 0.092 on the real KITTI 06 clip (frames >= 10.8 m
# apart). Synthetic 00 (1648 rendered frames): 0.080 -> 12/12 correct, 0.085 -> 15/15,
# 0.090 -> 16/17 (94 %), 0.100 -> 16/220. 0.085 is the largest value measured at 100 %.
match_threshold: 0.085

# Ratio test: the best template must also score below ratio * second_score (the best other
# place). 1.0 = off.
max_score_ratio: 1.0

# Templates younger than this many frames are not candidates: consecutive frames of a drive
# never count as revisits (10 s at KITTI's 10 Hz; KITTI 00's revisits are >= 300 frames apart).
min_rematch_frames: 100

# second_score ignores templates created within this many frames of the best one (they show the
# same place); it is the best score of another place.
competitor_exclusion_frames: 50

# Bad input: such images create no view cell and match nothing (valid = false).
min_image_stddev: 6.0        # grey levels of the crop; below = blank / uniform
saturated_level: 250
max_saturated_fraction: 0.4  # fraction of crop pixels >= saturated_level
dark_level: 5
max_dark_fraction: 0.6       # fraction of crop pixels <= dark_level
