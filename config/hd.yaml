# HD-by-velocity network (cogmap::hd::HdOptions, libs/hd). Every option is listed.
# Paper: "HD-by-Velocity Cell Model" (sparse-spatial-codes.tex). The paper fixes tau, the form
# of J, f, u(V), I_nu and the readouts; the constants it leaves open start from
# a numerical study of the paper's equations (docs/architecture.md §9) and were re-measured with
#   build/bin/cogmap-evidence-hd        (sections named [..] below; synthetic unless "KITTI")
#   build-hd/tests/hd_test              (unit tests)
# KITTI numbers: oracle odometry from poses/00.txt, frames 0-999, no noise, no calibration.

tau: 0.010          # s, the paper's 10 ms
n_theta: 768        # [sensitivity] the theta grid pins a slow bump: speed/V at V = 0.005 rad/s is
                    # 0.72 with 128, 0.92 with 192, 1.002 with 256 units. VO odometry is noisier:
                    # its small per-frame turns (~0.05 deg) pin a 256-unit ring, and the bump
                    # drifts off the integrated yaw. [kitti] with --poses OUT/vo_poses.txt of the
                    # city (3551 frames, no calibration): heading RMS vs integrated VO yaw 0.424 /
                    # 0.237 / 0.171 / 0.119 / 0.117 deg with 256 / 384 / 512 / 768 / 1024 units
                    # (0.011 deg at 768 with the 12 ms lag compensated: no drift left); synthetic
                    # 00 VO (4541 frames) 0.219 deg at 256, 0.144 at 768. Cost: bench_hd
                    # 0.33 ms (256) / 0.72 ms (768) per frame
n_nu: 41            # nu = linspace(-L_r, L_r, 41): a 2e-3 step, ~3.5 samples per sigma_r
L_r: 0.04           # nu range: |V| <= tan(L_r)/tau = 4.0 rad/s, 2.7 x arctan(tau * 1.5 rad/s);
                    # KITTI 00 peaks at 0.667 rad/s in the first 1000 frames [kitti]
lambda: 39.27       # pi / (2 L_r): lambda*nu spans [-pi/2, pi/2], so the phi readout
                    # arg(sum m e^{i lambda nu}) / lambda is unambiguous over the whole nu axis.
                    # [sensitivity] one bump along nu for lambda L_r = 0.5 .. 1.25 pi (the
                    # velocity input confines it); the study's second bump at pi was not reproduced
J0: -8.0            # uniform inhibition; with J1 one bump forms from 100/100 random starts,
                    # median 0.27 s, max 0.36 s [formation]
J1: 12.0            # interaction strength; bump contrast |m_1|/m_0 = 0.75 (hd_test)
I_r: 1.0            # only scales the activity (peak unit ~1.06, peak of sum over nu 10.7 [calib])
eps_r: 0.8          # velocity tuning strength
sigma_r: 0.007      # velocity tuning width. With eps_r: speed law speed/V within 0.31 % for
                    # 0.005 <= |V| <= 1.5 rad/s, readout tan(phi)/tau within 0.6 % [speed];
                    # heading RMS error 0.145 deg, max 0.464 deg vs integrated yaw [kitti]
max_substep: 0.005  # s, forward Euler (exponential Euler would scale the speed by
                    # (1-e^-h/tau)/(h/tau)). [sensitivity] 20/20 random starts form a bump for
                    # h <= 0.72 tau, 0/20 at 0.75, 0.83, 1.0 tau (hence the 0.71 tau limit).
                    # [substep] on KITTI vs a 0.3125 ms reference: max heading difference
                    # 2.5e-3 deg at 5 ms, 3.5e-3 deg at 7 ms: converged. 20 substeps per 100 ms
                    # frame cost 0.25 ms CPU (bench_hd)
fallback_dt: 0.1    # s, a frame with dt <= 0 (first frame, kInitialising) still relaxes, at V = 0,
                    # for one KITTI frame period
init_bump_at_zero: true  # start with the bump at psi = 0, so psi = integrated yaw from frame 0
settle_time: 0.5    # s at V = 0 in the constructor; a random start forms its bump in <= 0.36 s
seed: 1             # random initial activity (only with init_bump_at_zero: false)
injection:          # calibration: I_view = strength * m_stored(theta) on every nu row,
                    # m_stored = sum over nu of m at the novel view (peak 10.7)
  strength: 0.1     # [calib] a bump displaced by 45/90/179 deg is back within 0.45/0.78/0.04 deg
                    # after one frame, single bump throughout; 0.05 needs two frames, 0.02 does
                    # not bring back 179 deg within 5 frames. Weaker is safer against a false view
                    # match, so the smallest strength that corrects any displacement in one frame
  frames: 1         # frames per recurrence; a view that keeps matching re-injects every frame
  # Gate (docs/architecture.md §1: a recognised place is a measurement): only a verified re-activation
  # (localview PnP on the stored stereo keypoints) measured this near calibrates, and the stored
  # m(theta) is rotated by the measured yaw first (linear interpolation between theta samples;
  # hd_test CalibrationRotatesSnapshotByMeasuredYaw: a 0.4 rad turn, rotated injection moves the
  # bump 0.007 deg, unrotated 22.7 deg back towards the stored heading). Views stored 10-40 m
  # away had pulled the bump 26 deg off on a held-out route.
  max_distance_m: 2.5  # measured sqrt(x^2 + y^2); the aim is no injection from a view stored
                       # > 3 m away in ground truth, leaving 0.5 m for the measurement's error
  max_yaw_deg: 30.0    # measured |yaw|; the rotation itself is exact, the limit rejects the
                       # registrations of a view seen at a wide angle (few shared keypoints)
