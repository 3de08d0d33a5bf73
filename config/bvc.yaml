# Boundary vector cells (cogmap::bvc::BvcOptions, libs/bvc). Every option is listed.
# Evidence: build/tests/bvc_test (synthetic street driven out and back on the other side of the
# road, 7 m apart) and build/bin/bench_bvc (one core; synthetic 00 full res frame 1400).
depth:
  downscale: 3             # StereoBM at 1/3 size: 3.0 ms CPU per 1241x376 pair (bench_bvc
                           # BM_BoundaryPoints/3/48); 1/2 size costs 6.8 ms, over the 5 ms bar
  num_disparities: 48      # at 1/3 size: depth >= 3.2 m (fx/3 * b / 48)
  block_size: 11
  pixel_step: 2            # every 2nd disparity pixel: ~2300 boundary points per frame
  min_depth_m: 3.0
  max_depth_m: 30.0        # depth error grows as z^2; at 1/3 size 1 px is ~7 m at 30 m
  camera_height_m: 1.65    # KITTI rig (the synthetic renderer uses the same)
  min_height_m: 0.5        # above the ground plane: kerbs and road texture stay out
  max_height_m: 4.0
map:
  cell_m: 0.25             # one boundary point per 25 cm cell
  trail_m: 40.0            # what was seen over the last 40 m of travel stays in the map
  radius_m: 30.0           # a code's local map: cells within 30 m of the agent
  lag_m: 0.0               # > 0: a frame's code is made lag_m of travel later, of the map centred
                           # on the frame, so that what lies ahead of it was seen from near too
                           # (the opposite passes' along-street bias: the map ahead of the agent is
                           # seen from afar only). Off: with lag 20, radius 25, trail 50 and
                           # max_depth 12, the city's opposite passes gave 10 correct matches,
                           # 0 wrong (VO, 0.5 m / 1 deg), but 2 wrong same-direction on the city,
                           # 6 on synthetic 00, 9 on held-out synthetic 06 (yaw 1-1.8 deg) and 10
                           # wrong on the held-out out-and-back route (cogmap-evidence-bvc)
code:
  n_directions: 60         # 6-degree allocentric direction bins
  n_distances: 12          # preferred distances 2 .. 30 m, geometric
  d_min_m: 2.0
  d_max_m: 30.0
  sigma0_m: 0.4            # distance tuning width sigma0 (1 + d / beta) (Hartley et al. 2000)
  beta_m: 8.0
  sigma_dir_rad: 0.1
match:
  store_every_m: 3.0       # one code per 3 m of travel, as the map's vertices
  cover_m: 0.0             # > 0: a code is not kept when a same-direction registration puts it
                           # within cover_m of a stored place at fitness >= cover_fitness (that
                           # place stands for it; a revisit adds no place). Off for now: at 5 m /
                           # 0.55 the evidence kept 914 of 1081 codes on synthetic 00 and 791 of 917
                           # on the city, synthetic 00 losing 1 of 63 correct matches (3416 -> 2461,
                           # a third pass onto a second-pass place not kept; cogmap-evidence-bvc);
                           # whole runs gave the same loops and map (city: all five files
                           # identical, bvc.ckpt 6.3 -> 5.5 MB; synthetic 00: 8.4 vs 10.1 MB), the
                           # held-out routes are not tried yet
  cover_fitness: 0.55
  exclude_recent_m: 80.0   # the last 80 m of travel are not a revisit
  max_vo_distance_m: 25.0  # candidates within 25 m by VO: the key alone does not find the
                           # street driven on its other side (bvc_test: 0 of 59 returns had the
                           # outbound place among 30 key-nearest, all were return-pass places)
  candidates: 3            # candidates registered per stored frame (~10 ms CPU each, bench_bvc)
  rank_by_vo: true         # candidates: the stored places nearest by VO (false: nearest by the
                           # rotation-invariant key). With the key, the candidates of every
                           # opposite pass lay 13-25 m from the query, out of the +-10 m search
                           # (synthetic 00 1383-1421, outback route); by VO 3-10 m (bvc_test:
                           # outbound place within reach for all returns, by key far fewer)
  max_heading_error_rad: 0.35
  min_code_similarity: 0.0 # off: 7 m sideways the true place's code cosine is ~0.2 (bvc_test)
  min_points: 150
  search_xy_m: 10.0        # the opposite pass of synthetic 00 is 6.8-9.9 m from the first
  search_step_m: 1.0
  search_yaw_rad: 0.2      # around the allocentric prior (the maps share the HD's heading)
  search_yaw_step_rad: 0.04
  inlier_m: 0.5
  min_fitness: 0.55        # bvc_test street: true matches 0.86-0.97
  min_margin: 0.1          # a pose 2 m away must fit clearly worse (corridor test refuses)
  ambiguity_m: 2.0
  # Registration uncertainty (published with the match: along_yaw, sigma_along_m,
  # sigma_across_m): translations within +-8 inlier distances of the registered pose scoring
  # within plateau_share of the best are poses the maps cannot tell apart; their spread along
  # its principal axis (a street's direction) and across it. bvc_test: a corridor > 1.5 m
  # along its axis, < 0.5 m across; a street with trees and side walls < 0.5 m both ways.
  plateau_share: 0.05
  max_sigma_along_m: 0.0    # refuse matches with a larger sigma_along (0: none refused). Off:
                           # at 0.75-2 m it refused nothing wrong (cogmap-evidence-bvc, synthetic
                           # 00 / city / synthetic 06 / outback: the wrong ones had 0.62, 0.72 m)
  max_relative_yaw_rad: 1.5707963267948966 # pi/2: refuse opposite-direction matches (> 90 deg): registered and
                           # listed in bvc.csv, not published; 0 of 6 accepted on the outback
                           # route were correct, and of 1108 on the city's opposite passes 72
                           # (fitness and margin do not tell them apart; across the street and
                           # in yaw they are mostly right, along it off by -1.2..2.9 m)
  opposite_lag_m: 0.0      # > 0: opposite-direction places are registered this far after the
                           # query's frame, on the maps centred on the two frames, of the cells
                           # seen at most opposite_near_m deep (the along-street bias: ahead of
                           # the agent the map was seen from afar only). 0: off, all registered
                           # alike. Off: with lag 20, trail 50, radius 25 the city gave 7 correct
                           # opposite-direction matches, 1 wrong (VO, 0.5 m / 1 deg; 1 same-
                           # direction wrong); with the opposite radius above trail - lag (20 m
                           # behind the frame, 30 ahead) 0 correct: the halves must match
                           # (cogmap-evidence-bvc)
  opposite_near_m: 12.0
  opposite_radius_m: 25.0  # <= trail_m - opposite_lag_m and opposite_lag_m + opposite_near_m
  # With the map's drift gate (expmap.bvc_gate_m, bvc_gate_per_m) and the opposite modes on
  # (max_relative_yaw_rad pi, opposite_lag_m 15, trail 40; whole runs, VO): wrong opposite matches
  # refused 1/1 city, 1/1 synthetic 06, 8/9 out-and-back 06 (the 9th not confirmed), 14/14 on a
  # fresh out-and-back along KITTI 00 (without the gate 2 links 15.6 / 17.6 m wrong there), 0 wrong
  # closures, but no opposite-direction closure either; with lag 20 / trail 50 the city closes
  # 2653-2662 onto 52 (link 0.506 m / 0.41 deg off) and same-direction matches get worse. Off.
