# Grid-by-velocity networks (libs/grid, cogmap::grid::GridOptions), the three modules.
# Paper-fixed: 20x20 spatial x 7x7 velocity units per module, k = 2, tau = 10 ms, gains x1.4.
# The constants the paper leaves open start from docs/architecture.md §9 and were
# re-measured on this C++ implementation (float, folded-FFT operator) with the commands named.
# "grid_test" = build-grid/tests/grid_test; "evidence" = build/bin/cogmap-evidence-grid.

n_theta: 20          # paper: 400 grid cells per module
n_nu: 7              # paper: 7x7 velocity units; nu = linspace(-L_t, L_t, 7)
k: 2                 # paper: two bumps per axis -> 2x2 lattice. Kernel distance measured on the
                     # lattice cell (mod(d + pi/k, 2pi/k) - pi/k), the one change to the paper's
                     # form: with the 2pi-torus distance 5/5 seeds formed a staggered 4-bump
                     # pattern (note). With it: grid_test SquareLatticeFormsFromRandomStarts,
                     # 4/4 seeds give 4 peaks on one square lattice after 1 s.
L_t: 0.5             # note; the velocity bump stays well inside (|u| <= 0.09 at 25 m/s, module 0)
lambda: 1.7          # note: one bump in nu
J0: -2.0             # note: uniform inhibition
Jk: 30.0             # note: forms the lattice from random starts, no blow-up
I_t: 1.0             # only scales activity
epsilon: 0.8         # note
sigma_t: 0.3         # note
tau: 0.010           # paper
max_substep: 0.004   # forward Euler step (network time). 5 ms is unstable (note). grid_test
                     # SubstepConverges: 2 s at 10 m/s, heading 0.7, module 0 from one state,
                     # displacement at 4 / 2 / 1 ms within 1 % of the 0.5 ms run, error
                     # decreasing with the step.
max_frame_dt: 1.0    # longer frame gaps are clamped (a stalled player must not run 1000s of steps)
mixing_tolerance: 1.0e-4  # low-rank cos(lambda|nu-nu'|): rank 8 of 49 at this tolerance;
                     # grid_test FastOperatorMatchesDirectSum: fast input within 1e-3 of
                     # max|h| of a direct sum with the exact 49x49 C and the full 20x20 kernel.
init_amplitude: 0.1  # random initial activity in [0, 0.1)
warmup: 0.5          # s of network time without input in the constructor: the lattice has formed
                     # (it forms within 1 s from random starts; 0.5 s gives 4 clean peaks)
seed: 1              # initial activity seed (+ module index)
injection:
  strength: 1.0      # I_view = strength * I_t * m_stored / max(m_stored), on every nu row.
                     # A lattice displaced by half a period along the diagonal (the farthest it
                     # can be; seen at the end of synthetic KITTI 00) returns within one frame
                     # for c >= 0.85 in every module (0.7 fails module 2, 0.5 all three); along x
                     # c >= 0.25 suffices. grid_test HalfPeriod/CalibrationTest checks both.
  frames: 1          # injection lasts the recurrence frame only (the note: one frame suffices)
  # Gate and move, as in hd.yaml: only a verified re-activation measured this near calibrates;
  # the stored sheet is moved (bilinearly on the torus) by the measured displacement rotated by
  # the heading stored with it, n_theta / (k S) samples per metre. grid_test
  # CalibrationMovesSnapshotByMeasuredDisplacement (5.6 m, two headings): moved injection
  # leaves the lattice 0.044 / 0.006 / 0.026 rad from where integration put it in modules
  # 0 / 1 / 2, unmoved it pulls it back 1.52 / 1.06 / 0.71 rad of 1.59 / 1.13 / 0.81.
  max_distance_m: 2.5  # as hd.yaml: no injection from a view stored > 3 m away in ground truth
  max_yaw_deg: 30.0    # as hd.yaml

# S: velocity scale of u(V) = (1/k) atan(2 pi tau beta V / S); gains x1.4 (paper).
# time_compression beta: the low-speed fix (note's suggestion, paper's form kept): feed beta*V
# and integrate dt/beta of network time per frame. The phase advance per frame stays
# 2 pi V dt / S; the neural velocity rises above the speed at which the 20x20 sampling pins
# the lattice. beta = 1.4 * S / 20 gives every module the same neural velocity u for the same V
# (so the coarse modules no longer pin first) and cuts the substeps to 18 / 13 / 10 per frame.
# evidence sweep (synthetic straight runs, 4 headings, >= 40 m per point), gain = decoded /
# true displacement with the design S:
#   beta 1 (paper as is): module 2 at 0.5 / 1 / 2 m/s: 0.20-0.50 / 0.65-0.92 / 0.93-0.995
#     (20 frames per point), module 0 at 1 m/s 0.94-0.97;
#   beta 2.5 / 3.5 for module 0: 1 m/s 0.98-1.00, but 25 m/s only 0.94-0.96 / 0.91-0.94
#     (the velocity bump saturates at large u);
#   chosen 1.4 * S / 20 (>= 40 m per point), gain min-max over the headings, modules 0 / 1 / 2:
#     0.5 m/s 0.917-0.932 / 0.910-0.937 / 0.917-0.934 (direction error <= 4.5 deg)
#     1 m/s   0.971-0.977 / 0.974-0.980 / 0.973-0.979 (<= 0.8 deg)
#     2 m/s   0.985-0.987 / 0.985-0.990 / 0.984-0.988
#     3-20 m/s 0.980-0.991 in all modules;  25 m/s 0.974-0.981 in all modules
#   i.e. linear within +-0.8 % of 0.984 over 2-25 m/s (grid_test
#   SpeedIsLinearInVelocityInAllDirections checks +-1.5 % and |gain - 1| < 3.5 %).
# Measured spacing = S / 0.988 on average (the network's gain), KITTI 00 oracle frames 0-999:
# measured spacings 20.11 / 28.17 / 39.42 m, ratios 1.401 / 1.399 (evidence kitti).
modules:
  - {S: 20.0, time_compression: 1.4}
  - {S: 28.0, time_compression: 1.96}
  - {S: 39.2, time_compression: 2.744}

