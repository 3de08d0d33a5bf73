# Experience map (libs/expmap, cogmap::expmap::ExpMapOptions). Every option, with the evidence
# for each value the paper leaves open. "synthetic route" = cogmap-expmap-compare (built-in
# 1780-frame block route with known revisits, odometry with 1 % scale error, 3e-4 rad/m yaw bias).

# transform: integrate Odometry.T_prev_cur (the full VO motion); velocity: integrate v, omega, dt
# (the paper's readout). Both agree on a circular arc (expmap_test PlanarAlgebra); the transform
# keeps the lateral component VO measures.
odometry_source: transform

# New vertex when the frame is this far from its vertex. OpenRatSLAM-like spacing; a KITTI car
# moves ~1 m/frame, so ~3 frames per vertex (~1500 vertices on KITTI 00).
vertex_distance_m: 3.0
# ... or has turned this much relative to it (keeps corners represented).
vertex_turn_rad: 0.5
# ... or its place code overlaps the vertex's code less than this (the paper: a new place code
# is a new place).
vertex_code_overlap: 0.5

# Loop closure when a stored vertex's code overlaps the frame's code at least this much
# (overlap = |A ∩ B| / max(|A|, |B|)). DESIGN.md §5 asks codes >= 20 m apart to overlap <= 5 %
# and the same place on revisit >= 50 %; 0.35 sits between with margin on both sides. On the
# synthetic route (20-unit codes, 20 % dropout) 136/136 closures were correct at 0.35.
loop_overlap: 0.35
# Codes with fewer active units never match (an empty or nearly empty DG output says nothing).
loop_min_active: 4
# Also require the local view to agree: the frame's re-activated view cell must have been new
# within loop_view_window vertices of the candidate. Measured on 300 frames of the synthetic
# city with VO (no true revisit): the place code alone made 59 closures, all wrong, at ~82 m
# and ~200 m along straight streets where the three grid modules' phases nearly realign
# (4 x 20 = 80, 3 x 28 = 84, 2 x 39.2 = 78.4 m). The view check removes them (see README).
loop_require_view: true
loop_view_window: 5
# A closure needs this many consecutive frames whose matches walk along the old path (within
# loop_confirm_window vertices of each other). Measured by replaying the full half-resolution
# city run (3551 frames, VO, cogmap-expmap-replay): 1 frame -> 46 closures, 14 wrong, map ATE
# 92.7 m; 4 -> 29, 7 wrong, 62.6 m; 6 -> 18, 1 wrong, 4.6 m; 10 -> 16, 1 wrong, 4.5 m.
# With follow_hops 2 (below), replayed on synthetic 00 half / full res / city: 2, 3, 4, 6, 8
# frames all gave only correct closures (4-5 per run); map ATE 1.83/1.60/1.71/1.54/1.80 m (half),
# 1.26/1.15/1.19/1.21/1.09 m (full), 2.83/2.65/2.51/2.56/2.64 m (city): no value wins everywhere,
# 6 stays.
loop_confirm_frames: 6
loop_confirm_window: 4
# The newest N vertices are never candidates (they share the current code by construction).
# 30 vertices ≈ 90 m, well below the 300-frame revisit gap of the evaluation.
loop_exclude_recent: 30
# Follow a known path: after a closure, a frame that leaves its vertex moves onto a vertex at
# most follow_hops links away (the old path's next one) when that lies within vertex_distance_m
# and vertex_turn_rad of the frame's map pose and its code overlaps >= follow_overlap, instead of
# making a new vertex; the frame keeps its map pose (no snap). Without it a revisit stays
# localised only while the view keeps matching, and each gap costs a new vertex and a 6-frame
# re-confirmation. Measured with cogmap-expmap-replay --set follow_hops=N on recorded runs
# (revisit frames on a first-pass vertex | map ATE SE(3) | closures, all correct):
#   synthetic 00 half res (4541 frames): 0 -> 62.4 % | 1.641 m | 22;  2 -> 75.0 % | 1.538 m | 5
#   synthetic 00 full res (4541 frames): 0 -> 61.2 % | 1.786 m | 19;  2 -> 76.4 % | 1.205 m | 5
#   built-in city, half res (3551):      0 -> 23.1 % | 2.445 m |  9;  2 -> 24.1 % | 2.559 m | 4
# Hops 3 and 5 gave the same as 2 on synthetic 00; follow_overlap 0.2 / 0.35 / 0.5: 75.9 / 75.0 /
# 74.2 %, 1.543 / 1.538 / 1.506 m. Followed frames stand within 3.5 m (half) / 4.9 m (full) of the
# frame that made their vertex. The frame's heading is not corrected while following (a closure
# keeps it): with odometry drifting 0.1 rad per lap the frame leaves the path after ~30 m and
# makes new vertices again (expmap_test FollowingAKnownPath...).
follow_hops: 2
follow_overlap: 0.35
# Heading on a closure: keep = translation-only constraint (keep the current heading estimate);
# along_or_against = snap the heading to the matched vertex's (or its reverse). Synthetic
# route (odometry ATE 14.0 m): keep gave map ATE 10.4 m (relaxation) / 4.7 m (Ceres),
# along_or_against 25.8 / 12.4 m, because corners match at other headings.
loop_heading: keep

# relaxation: OpenRatSLAM's iterative correction (the paper's graph relaxation, Duckett 2002);
# ceres: SE(2) pose-graph optimisation after every closure. Synthetic route, same input:
# relaxation 10.4 m, Ceres 4.7 m map ATE (odometry 14.0 m). Relaxation stays the default as the
# paper's method; use ceres for the better map.
optimizer: relaxation
# Share of a link's disagreement moved per sweep, per end (OpenRatSLAM EXP_CORRECTION = 0.5).
relax_correction: 0.5
# Sweeps per frame (OpenRatSLAM exp_loops is 20-100). 100 instead of 20: synthetic map ATE
# 11.4 m instead of 10.4 m at 4x the run time (5.6 s vs 1.3 s for 1780 frames): no gain.
relax_iterations_per_frame: 20
# Sweeps at the end of the run (converges the long loops before map_poses.txt is written).
relax_iterations_final: 2000

# Ceres: iterations per optimisation and the link standard deviations.
ceres_max_iterations: 100
odom_sigma_xy: 0.05       # m per link (VO drift ~1 % of a 3 m link)
odom_sigma_yaw: 0.005     # rad per link
loop_sigma_xy: 1.0        # m: a code match says "same place" to about a code field's size
loop_sigma_yaw: 0.05      # rad (loop_heading keep makes this constraint uninformative)
loop_cauchy_scale: 0.0    # 0: plain least squares; > 0 damps wrong closures
