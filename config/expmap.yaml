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
# (overlap = |A ∩ B| / max(|A|, |B|)). docs/architecture.md §11 asks codes >= 20 m apart to overlap <= 5 %
# and the same place on revisit >= 50 %; 0.35 sits between with margin on both sides. On the
# synthetic route (20-unit codes, 20 % dropout) 136/136 closures were correct at 0.35.
loop_overlap: 0.35
# Codes with fewer active units never match (an empty or nearly empty DG output says nothing).
loop_min_active: 4
# A closure also needs the local view to agree: the frame's re-activated view cell must be
# geometrically verified and must have been new within loop_view_window vertices of the
# candidate; the loop link then goes to that view's home vertex and holds the view's measured
# transform (unverified template matches never close). Measured on 300 frames of the synthetic
# city with VO (no true revisit): the place code alone made 59 closures, all wrong, at ~82 m
# and ~200 m along straight streets where the three grid modules' phases nearly realign
# (4 x 20 = 80, 3 x 28 = 84, 2 x 39.2 = 78.4 m). The view check removes them (see README).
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
# ... unless the verified view puts the frame within loop_agree_m and loop_agree_yaw_rad of where
# the map has it already: code, view and odometry then agree, so it closes (or re-attaches to
# the old path, keeping its map pose) at once. Replayed with cogmap-expmap-replay on recorded
# runs (revisit frames on a first-pass vertex | map ATE SE(3) | map t_err / VO t_err):
#   synthetic 00 full res (4541 frames): off -> 71.5 % | 0.310 m | 1.153
#     0.5 m -> 72.9 % | 0.298 m | 1.244 and 1 m -> 75.3 % | 0.304 m | 1.243 when the frame also
#     moves to the measured pose; keeping its map pose: 1 m -> 75.3 % | 0.327 m | 1.184,
#     2 m -> 75.9 % | 0.328 m | 1.187 (3, 4 m, yaw 0.02-0.1 rad and 3-6 confirmation frames: the
#     same); all closures correct
#   built-in city half res (3551): off -> 23.6 % | 1.027 m;  2 m -> 24.4 % | 1.020 m
#   synthetic 06 (held out, 1101):  off -> 94.2 % | 0.589 m;  2 m -> the same
# With the faster view verification (geometry.refine_corners: used, FAST 20, AP3P), replayed on
# its own synthetic 00 full-res run: off -> 71.9 % | 0.289 m | 1.184;  1 m -> 75.4 % | 0.300 m |
# 1.220;  2 m -> 76.0 % | 0.300 m | 1.222 (moving the frame to the measurement also on a new
# closure: 1.268; only near the current path: 71.9 % | 1.212). 2 m stays: the map stands on the
# old path for 37 more of the 912 revisit frames, at 3 % more local error (1.222 vs 1.184 x VO).
loop_agree_m: 2.0
loop_agree_yaw_rad: 0.05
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
# A closure no longer has a heading option: the loop link holds the verified view's measured
# x, y, yaw and height (expmap_test LoopLinkHoldsTheMeasuredOffset), and the frame continues
# from the measured pose (no snap onto the vertex).

# ceres: SE(2)-plus-height pose-graph optimisation after every closure and at the end;
# relaxation: OpenRatSLAM's iterative correction (the paper's graph relaxation, Duckett 2002),
# each link's share weighted by its stiffness. Synthetic route (cogmap-expmap-compare
# --loop-confirm 6, exact verified views with sigma 0.1 m / 0.01 rad, odometry ATE 13.99 m):
# relaxation 1.64 m, Ceres 1.06 m map ATE (132/132 closures correct). Relaxation with the loop
# links as soft as 1 m / 0.1 rad (close to the old unweighted behaviour) gave 3.96 m; Ceres
# 1.16 m. Ceres is the default: it solves the weighted least-squares problem the weights define,
# relaxation only approaches it (0.7 s vs 1.2 s for the 1780 frames).
optimizer: ceres
# Share of a link's disagreement moved per sweep, per end, for the stiffest link at that end
# (OpenRatSLAM EXP_CORRECTION = 0.5).
relax_correction: 0.5
# Sweeps per frame (OpenRatSLAM exp_loops is 20-100).
relax_iterations_per_frame: 20
# Sweeps at the end of the run (converges the long loops before map_poses.txt is written).
relax_iterations_final: 2000

# Ceres iterations per optimisation.
ceres_max_iterations: 100
# Bounded closure cost (issue "Performance", item 5): at a closure only the ceres_local_vertices
# vertices nearest in links to the loop link's two ends are optimised (breadth-first from both),
# the vertices linked to them held; Finish() optimises the whole map. 0 = the whole map at every
# closure (the cost grows with the map). bench_expmap, one core, 15k / 55k / 105k vertices: a
# closure 20 / 22 / 22 ms (whole map: 278 / 726 / 1204 ms); replay of the recorded inputs
# (cogmap-expmap-replay): synthetic 00 full res map ATE 0.312 m with 0 (whole map), 1000 and
# 500, 0.314 m with 300, 0.316 m with 200; city 1.027 m (1.028 with 500); held-out 06 0.581 m.
ceres_local_vertices: 1000
# Link standard deviations (both optimisers). Odometric link: min + per_m * length. VO drifts
# ~0.1 % of the distance, but mostly systematically (scale, heading bias), which a random-walk
# model underestimates over a loop of ~100 links by ~sqrt(100): 1 % per metre keeps the chain
# as soft as the drift it really accumulates. Synthetic route (Ceres): per_m 0.001 / 0.01 / 0.03
# (yaw 1e-4 / 1e-3 / 3e-3 rad/m) gave map ATE 1.10 / 1.06 / 1.04 m (relaxation 1.88 / 1.64 /
# 1.80 m); the middle one keeps relaxation best. z uses the xy deviation.
odom_sigma_xy_min: 0.01     # m
odom_sigma_xy_per_m: 0.01   # m per m of link
odom_sigma_yaw_min: 0.001   # rad
odom_sigma_yaw_per_m: 0.001 # rad per m of link
# Loop link: the view measurement's own deviations, floored (PnP covariances are optimistic
# and the place may have changed).
loop_sigma_xy_min: 0.05     # m
loop_sigma_yaw_min: 0.01    # rad
# Robust loss on loop links (Ceres), scale in standard deviations: a wrong closure that got
# through the code, view and verification checks pulls with a bounded force. Huber is convex,
# so a correct closure with a large initial error still converges; on the synthetic route none,
# huber 3 and cauchy 3 gave 1.058 / 1.058 / 1.057 m (all closures correct there).
loop_loss: huber
loop_loss_scale: 3.0
# Closures from boundary vector cells (cogmap-bvc; BoundaryMatch): a place recognised by the
# layout of the boundaries around it, whatever the direction of travel, measured by registering
# the two boundary maps (BVC matches on synthetic 00 / city / synthetic 06: median 0.15 / 0.14 /
# 0.08 m, at most 0.79 m and 0.8 deg off the ground truth: cogmap-evidence-bvc).
# A match that puts the frame within loop_agree_m / loop_agree_yaw_rad of its map pose acts at
# once; otherwise bvc_confirm_matches consecutive matches must agree within bvc_confirm_m /
# bvc_confirm_yaw_rad on the correction they apply to the map. Sessions in a stored map
# (--load-map) ignore them (their codes name frames of the stored session).
# On since the BVC region refuses opposite-direction registrations and ranks candidates by VO
# (their along-street error is a bias of 1-3 m; before, three of them closed a link 2.0 m off
# the ground truth on the out-and-back route of scripts/make_outback_route.py). Replays
# (cogmap-expmap-replay) of the recorded runs, off -> on: synthetic 00 map ATE 0.313 -> 0.312
# m (links 4 -> 7), city 1.036 -> 1.027 m (4 -> 7), held-out synthetic 06 0.590 -> 0.581 m
# (3 -> 5), held-out out-and-back 20.73 m either way (no BVC link); every link within 0.13 m
# and 0.18 deg of the ground truth.
bvc_closures: true
bvc_confirm_matches: 2
bvc_confirm_m: 1.0
bvc_confirm_yaw_rad: 0.02
bvc_sigma_xy: 0.3           # m: twice the median error of a match
bvc_sigma_yaw: 0.01         # rad
# The drift gate: a BVC match whose relative yaw exceeds bvc_gate_min_yaw_rad (pi/2: the
# opposite-direction ones, whose registration can slide along the street by metres with a
# good fit) must put the frame within bvc_gate_m + bvc_gate_per_m * d of its map pose, d the
# odometric length of the shortest chain of links to the matched vertex (loop links count
# 0). VO relative-pose error over revisit pairs (GT within 12 m, VO of the runs
# out/final4_*): synthetic 00 at most 0.11 % of the path (2.0 m), city 0.35 % (5.7 m), so
# 0.5 % + 2 m holds them; held-out synthetic 06 drifts 1.5 %, the out-and-back route up to
# 4.9 %: there it refuses correct matches too (the map's prediction is off by more).
# Refusals: bvc_gate.csv in the run folder and the expmap log line.
bvc_gate_m: 2.0             # m, tolerance at d = 0 (1e9: gate off)
bvc_gate_per_m: 0.005       # 0.5 % of d
bvc_gate_min_yaw_rad: 1.5707963267948966 # pi/2; rad: gate the opposite-direction matches (0: all)
# Why the gated opposite matches of the city (frames 2214-2251, registration 0.33-0.42 m off the
# ground truth) close nothing: they are within loop_agree_m of the map, and a BVC match that
# agrees with the map only re-attaches where already linked; the confirmation is never reached.
# Rules tried by replay (cogmap-expmap-replay, runs with the opposite modes on, lag 20 m, trail
# 50 m and lag 15 m, trail 40 m; link errors from cogmap report): letting them through the
# streak closes 2662 (0.51 m) and 2671 (0.61 m) instead (correct opposite matches are 0.22-0.74
# m off, so some link misses 0.5 m); with the gate as the only confirmation the city gets three
# links within 0.47 m (map ATE 1.034 -> 0.735 m), but the held-out out-and-back route closes a
# link 14.6 m off (frame 1301: a wrong match inside the gate's 6.8 m). No stretch more is
# closed by any of them (3 of 5), so the rule stays and the opposite modes stay off.
# Frame poses in map_poses.txt: their vertex's pose (+) their offset, smoothed with their own
# VO steps over about this many frames (0: not smoothed). A revisit frame that passes onto the
# next vertex of the first pass jumps by the two passes' disagreement (0.1-0.3 m on synthetic
# 00, against a VO step error of 6 mm median): all of the map's local error came at such changes
# of vertex. Replays (cogmap-expmap-replay) of synthetic 00 full res / city half res, map t_err
# over VO t_err: 0 -> 1.228 / 1.118, 10 -> 1.217 / 1.113, 30 -> 1.199 / 1.100,
# 40 -> 1.188 / 1.094, 100 -> 1.117 / 1.080 with map ATE 0.300 / 1.038 m up to 40 and 0.309 /
# 1.046 m at 100: 40 ~ 0.25 m / 6 mm. Without a change onto an older pass it changes nothing.
# With this session's VO (synthetic 00 VO t_err 0.099 %, was 0.114 %) 40 left the map at 1.256x
# VO's t_err on synthetic 00 (bar 1.2x); replays of the final runs, map t_err / VO t_err and map
# ATE at 40 / 80 / 120 / 200: synthetic 00 1.256 1.209 1.160 1.086, 0.284 0.289 0.298 0.319 m;
# city 1.042 1.031 1.033 1.050, 0.930 0.934 0.937 0.944 m; held out: synthetic 06 0.668 0.630
# 0.635 0.710; terrain 06 0.920 0.844 0.800 0.792, 0.295 0.309 0.344 0.407 m; terrain 00
# 0.635 0.631 0.630 0.633. 120: the least that meets 1.2x on synthetic 00.
frame_smoothing_frames: 120
