# cogmap-vo: direct sparse stereo visual odometry (after Stereo DSO). Every option is listed.
# Evidence quoted below was measured with build-vo/bin/cogmap-vo-run on the real KITTI 06 clip
# (../shared/data/kitti/images/KITTI_sequence_1, 51 frames, 59.9 m) unless stated otherwise.

# Image pyramid depth: 1226x370 -> 153x46 at level 3. With 4 levels and the constant-velocity
# guess every frame of the clip (1.2 m/frame) converges.
pyramid_levels: 4
# m/frame; forward motions tried when there is no motion prior (first frame after (re)init).
# KITTI 06 starts at 12 m/s: from a zero guess the first frames failed (lost twice, 12 % drift);
# with this fan all 50 frames track.
init_forward_guesses: [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, -0.5]
# With a motion prior the tracker tries constant velocity, then "no motion" if that alignment is
# degraded; the fallback wins only when its score (inlier share / rms) beats it by this fraction.
# In the sharp slow turns of KITTI 06's U-turn at 620x188 both alignments are degraded and about
# as good, and "no motion" won three frames in a wrong basin (terrain 06 half res, frames
# 697-702: -24 deg). cogmap-vo-run t_err, 0 -> 0.1: terrain 06 620x188 (tuned on) 11-13 % ->
# 3.35 % (1.0: the same), held-out out-and-back along 06 620x188 (seed 31) 15.4 -> 5.9 %;
# synthetic 00 full res, held-out synthetic 06, terrain 06 / 00 full res unchanged byte for byte
# (the fallback never wins there); city frames 0-999 0.4915 -> 0.4911 % (frame 925 changes).
motion_prior_margin: 0.1

selection:
  target_points: 1500   # per keyframe, DSO uses 2000 at 640x480; 1500 keeps stereo matching < 10 ms
  block_size: 32        # DSO's pixel selector uses 32x32 blocks for the median gradient
  grad_offset: 7.0      # DSO's setting_minGradHistAdd
  border: 8

stereo:
  patch_radius: 2       # 5x5 zero-mean SSD along the rectified row
  min_disparity: 0.5    # px; beyond ~770 m depth is not observable
  max_disparity: 160.0  # px; nearest depth f*b/160 = 2.4 m
  uniqueness: 0.85      # best cost < 0.85 * best cost outside +-2 px
  max_rms_error: 14.0   # grey levels
  # Sub-pixel refinement. parabola (through the three integer SSD costs) "pixel-locks": on the
  # real 06 clip the mean |disparity - round(disparity)| of the keyframe points is 0.217 (0.25
  # when unbiased); affine (Gauss-Newton on the disparity, patch gain/offset solved per step,
  # half the shift on each image) gives 0.255. Measured (cogmap-vo-run, end drift | path length ratio):
  #   real 06 clip 51 frames    parabola 0.919 % | 1.00322    affine 0.893 % | 1.00228
  #   synth 00 full res 0-499   parabola t_err 0.119 %        affine t_err 0.114 %
  #   synth highway 620x188     parabola t_err 0.250 %        affine t_err 0.335 % (clean)
  #     (--highway, 300 fr)              0.701 %                     0.741 % (--camera-effects)
  # Cost: select + stereo of a keyframe 15.9 -> 20.6 ms CPU (bench_vo, mean of 3 interleaved
  # runs); whole pipeline 63.5 vs 64.8 ms per 1241x376 pair, within the +-3 ms run spread.
  # parabola stays the default for now: every whole-system figure in the README was measured
  # with it, and affine is worse on the clean synthetic highway; affine is opt-in.
  subpixel: parabola
  subpixel_iterations: 4
  # px added to every measured disparity (a known rectification error of the rig), in the static
  # stereo and the window's stereo residuals alike. Real 06 clip path length ratio: 0 -> 1.00322,
  # +0.1 -> 1.00004, +0.15 -> 0.99821, +0.2 -> 0.99663 (window.estimate_disparity_offset reads
  # +0.142 there). Before the window used it too, +-0.3 moved the ratio by < 0.1 %.
  disparity_offset: 0.0
  # px, vertical rectification error of the right camera (the right image is resampled by it);
  # the start value when estimated. Synthetic highway rendered with a 0.3 px offset: t_err 0.713 %
  # with 0, 0.578 % with -0.3 (the right sign), 2.834 % with +0.3.
  vertical_offset: 0.0
  # Online estimate (EstimateRowOffset: joint Gauss-Newton of one row offset and every match's
  # disparity over the static-stereo matches of a keyframe, median over the first
  # vertical_offset_keyframes keyframes, then fixed; applied only beyond the deadband, so exact
  # rigs are unchanged byte for byte). Real image moved by 0.3 rows, with noise and gain: reads
  # -0.297 (vo_test). cogmap-vo-run t_err, synthetic highway 620x188, 300 frames, off -> on:
  # --camera-effects seed 1 (tuning) 0.701 -> 0.655 % (reads -0.168), seed 2 (held out) 0.783 ->
  # 0.663 % (-0.169); only --right-v-offset 0.3: 0.713 -> 0.728 % (-0.137); clean: 0.250 % both.
  # Real 06 clip: reads -0.03, synthetic 00 0-999 0.000: inside the deadband, unchanged.
  estimate_vertical_offset: true
  vertical_offset_keyframes: 5
  vertical_offset_deadband: 0.05  # px
  # px, Gaussian blur of both images before estimating: the renderer point-samples edges (one
  # ray per pixel), which a fractional offset does not move like the bilinear model; highway
  # --camera-effects t_err (reading) at sigma 1 / 1.5 / 2: 0.655 (-0.17) / 0.673 (-0.23) / 0.570 %
  # (-0.25); held-out seed 2: 0.663 / 0.653 / 0.779 %. The VO's t_err scatters by ~0.1 % here.
  vertical_offset_smoothing: 1.0
  # Far points: keep candidates whose unique match lies below min_disparity (clouds ~2 km away,
  # far hills) with the inverse depth of far_disparity and no stereo depth (the window and the
  # row-offset estimate leave them out): their flow is rotation only. Off: measured with
  # cogmap-vo-run t_err (default -> far_points: true), it is not a fix on every route:
  #   hill route 06, 620x188, 1101 fr (data/hills06_v3_half)   25.48 -> 18.91 %
  #   out-and-back 06, 620x188, 1465 fr (data/outback06b_half)  4.1  ->  2.14 %
  #   held-out hill route, seed 17, 620x188, 1101 fr            8.97 -> 27.58 %
  #   synthetic 00 full res frames 0-999                        0.113 -> 0.118 %
  far_points: false
  far_disparity: 0.1    # px, must be below min_disparity

tracker:
  iterations: [5, 6, 8, 10]   # Gauss-Newton/LM iterations per level, index 0 = finest
  huber: 9.0                  # DSO's setting_huberTH
  gradient_c: 50.0            # weight c^2/(c^2+|grad|^2), DSO's setting_outlierTHSumComponent = 50^2
  outlier_cutoff: 30.0        # grey levels; widened x2 (twice at most) when < 60 % are inliers
  min_step: 1.0e-5
  # Coarse levels stop once an accepted step lowers the normalised energy by less than this
  # fraction (they only bring the pose into the next level's basin; the finest level keeps
  # all its iterations). Synthetic 00 full res frames 0-999 (cogmap-vo-run, window 2 its):
  # 0 -> 0.01: tracking-only frames 9.4 -> 6.9 ms CPU, t_err 0.114 -> 0.115 % (0.001: 0.110 %).
  # Off (0): in the sharp turns after frame 2000 (3.75 deg per frame) a coarse level stopped in
  # the wrong basin: the whole synthetic 00 run went to VO ATE 9.74 m, t_err 0.359 %, yaw RMS
  # 2.65 deg (cogmap run); frames 0-2799 with 0.01 / 0: yaw RMS 0.915 / 0.272 deg, t_err
  # 0.115 % with 0 (with 0.01 and defer off: 0.206 %; with 0.01 and 4 window iterations: 0.139 %).
  coarse_min_improvement: 0.0
  max_points_per_level: 2000

keyframe:
  # DSO's criterion: rms optical flow of translation-only and full motion, |a|, visibility.
  # At 12 m/s DSO's own thresholds (~36/71 px at this size) make every frame a keyframe (51 of
  # 51): drift 0.99 % without and 0.88 % with the window. With these values 26 keyframes are
  # made (visibility decides), drift 0.90 %, at half the CPU time (2.4 s vs 4.2 s for 51 frames).
  max_flow_t_px: 100.0
  max_flow_px: 200.0
  # The two flow thresholds hold for 1241x376 (flow_reference_width; 0 = px at any size) and
  # scale with the width: as px, at 620x188 a keyframe waited
  # for twice the turn it waits for at 1241x376. Scaled (cogmap-vo-run t_err, ATE
  # SE(3), yaw RMS): hill route 06 (data/hills06_v3_half) 25.48 -> 19.91 %; held-out hill route
  # (make_hill_route.py --amplitude 8 --wavelength 600, synth --seed 17) 8.97 -> 4.66 %, ATE 71.2
  # -> 33.6 m, yaw RMS 20.0 -> 8.1 deg; out-and-back 06 (data/outback06b_half) 4.12 -> 1.47 %, ATE
  # 20.7 -> 7.8 m; city_half frames 0-1499 0.391 -> 0.310 %, ATE 1.82 -> 1.21 m. 1241x376 runs are
  # unchanged byte for byte (synthetic 00 0-999 t_err 0.113 %). On by default since the window's
  # native solver (window.solver) halved a keyframe's cost; before, with the Ceres window, a
  # 620x188 keyframe cost 35-70 ms and it was opt-in. cogmap-vo-run with the native window, 0 ->
  # 1241: terrain route 06 620x188 (data/terrain06_half, 1101 fr) t_err 7.10 -> 0.648 %;
  # out-and-back along 06 620x188 (outback06c_half, seed 31, 1465 fr, rendered as a held-out
  # check) 5.27 -> 0.718 %; city_half 3551 fr 0.279 -> 0.338 %, CPU 8.65 -> 10.85 ms per frame
  # (1395 -> 1902 keyframes). Whole cogmap runs, Ceres window and 0 -> native and 1241, HD heading
  # RMS: terrain 06 half 3.09 -> 0.77 deg, out-and-back 17.7 -> 1.22 deg, city 0.95 -> 0.59 deg (map
  # ATE 0.97 -> 1.31 m). 0: thresholds in pixels.
  flow_reference_width: 1241
  max_brightness: 0.25
  min_visible: 0.6
  min_points: 150

health:
  min_inlier_fraction: 0.45   # good frames on the clip have 0.91-0.96
  max_rms: 22.0               # good frames: 8-9.5 grey levels
  degraded_rms: 12.0
  min_residuals: 400
  max_speed: 60.0             # m/s
  max_rotation_rate: 3.0      # rad/s

input:
  min_mean: 6.0
  max_mean: 245.0
  min_stddev: 2.0
  exposure_jump: 0.35         # |log mean ratio| between frames; ~ a 30 % exposure change

# Windowed joint optimisation (Ceres). Old keyframes leave by "fix and drop" instead of
# marginalisation: the oldest `fixed` keyframes are held constant (gauge + anchor to the past),
# and the oldest keyframe and its points are dropped when the window is full. No Schur
# marginalisation prior is kept, so nothing goes inconsistent after relinearisation (DSO needs
# first-estimate Jacobians for that). Measured (real clip 51 frames | synthetic 00, 230 frames,
# 160 m: end drift, devkit t_err, r_err, user CPU seconds of cogmap-vo-run incl. PNG decoding):
#   window off           0.99 % | 0.139 %, 0.108 %, 0.131 deg/100m | 1.2 s, 5.0 s
#   size 4, fixed 1      0.89 % | 0.087 %, 0.118 %, 0.108 deg/100m | 1.7 s, 6.3 s
#   size 6, fixed 1      0.90 % | 0.040 %, 0.075 %, 0.087 deg/100m | 2.3 s, 8.5 s   <- chosen
#   size 6, fixed 2      0.91 % | 0.046 %, 0.070 %, 0.092 deg/100m | 2.1 s, 8.4 s
#   size 8, fixed 1      0.90 % | 0.030 %, 0.079 %, 0.072 deg/100m | 3.2 s, 13.6 s
# (These runs used the first synthetic render, since replaced.) Size 6 cuts the synthetic r_err
# by a third against no window at 35 ms per 1241x376 pair (bench_vo, CPU time); size 8 is
# slightly better but 60 % slower.
window:
  enabled: true
  size: 6                     # keyframes (Stereo DSO: 7)
  fixed: 1
  points_per_keyframe: 100
  # LM iterations per new keyframe (each keyframe is optimised again in the next 4 windows).
  # Synthetic 00 full res frames 0-999, t_err | CPU ms per frame (mean, same load): 4: 0.113 % |
  # 28.1, 3: 0.114 % | 26.0, 2: 0.112 % | 23.2, 1: 0.112 % | 21.2 (before the tracker changes);
  # with them and defer: 2: 0.108 %, 1: 0.124 % (above the 0.12 % bar). But on the whole
  # synthetic 00 (4541 frames, cogmap-vo-run, two runs side by side on the 2 cores; t_err |
  # CPU ms mean, p99): 4 without defer 0.099 % | 24.6, 86.6; 4 with defer 0.098 % | 30.0, 77.3;
  # 2 without 0.116 % | 21.9, 58.8; 2 with 0.123 % | 19.2, 55.2 (the 0.12 % bar lost), so 4.
  iterations: 4
  stereo_weight: 1.0          # lambda of the paper's joint energy
  huber: 9.0
  gradient_c: 50.0
  # Who runs Levenberg-Marquardt on the window: native (the inverse depths eliminated by a Schur
  # complement, iteratively reweighted Huber as in DSO, Ceres' trust-region schedule, poses
  # relinearised at every step) or ceres (the baseline it replaced, the same residuals). Measured
  # with cogmap-vo-run (synthetic 00 alone on the machine, 06 the two side by side), CPU ms per
  # frame mean | p99, t_err:
  #   whole synthetic 00 (4541 fr)    ceres 15.97 | 40.73, 0.099 %   native 11.41 | 25.54, 0.109 %
  #   held-out synthetic 06 (1101 fr) ceres 19.64 | 58.19, 0.569 %   native 12.92 | 44.17, 0.589 %
  # (window per keyframe 22.98 -> 11.60 ms on synthetic 00; bench_vo BM_WindowOptimize on the real
  # clip's window 24.4 -> 15.5 ms). On one real-clip window both reach the same poses to 4 um
  # (vo_test Window.NativeSolverAgreesWithCeres).
  solver: native
  linear_solver: dense_schur  # ceres only; sparse_schur and sparse_normal_cholesky measured no faster
  max_idepth_change: 0.5
  # Estimate the rig's disparity offset (a horizontal rectification error of the right camera) in
  # every window's stereo residuals; the mean over windows corrects new keyframes' stereo depths.
  # Real 06 clip: reads +0.142 px, path length ratio 1.00322 -> 0.99969, end drift 0.919 ->
  # 0.867 %. Not reliable, so off: the estimate depends on the scene. Synthetic 00 full res
  # (frames 0-999, exact rig): one window's scatters by 0.07 px, mean +0.007, t_err 0.113 ->
  # 0.143 %; synthetic highway (620x188, 300 frames) exact rig: reads -0.144, t_err 0.250 ->
  # 1.153 %; rendered with --right-u-offset -0.15: reads +0.054 (true +0.15), t_err
  # 1.475 -> 1.199 %.
  estimate_disparity_offset: false
  # Optimise a new keyframe's window at the start of the next frame, not in the keyframe's own
  # frame (which already carries point selection and stereo matching): the two heavy parts of
  # a keyframe land on different frames (p99 per frame), deterministic. The keyframe frame
  # reports its tracked pose, the next frame carries the window's correction. Off: with 4
  # iterations it did not lower the mean and cut p99 only 87 -> 77 ms (above).
  defer: false
