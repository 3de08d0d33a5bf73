# Model dentate gyrus (cogmap-dg, libs/dg): 3 grid sheets (N = 1200) -> sparse place code (M = 6400).
# Paper: "Model from Grid Cells to Dentate Gyrus Granule Cells". Evidence numbers below come from
# `cogmap-evidence-dg` on idealised grid sheets along the ground truth of KITTI 00 (4541 frames); see
# docs/dg_evidence.md (and docs/dg_evidence_realgrid.md for the libs/grid modules under oracle
# odometry). Overlap = |A n B| / sqrt(|A| |B|) of the active sets; revisit = nearest frame >= 300
# frames earlier within 3 m; far = uniformly drawn frame pairs >= 20 m apart.

# learned: the paper's threshold-linear code with competitive Hebbian learning.
# flyhash: the fruit-fly hash (Dasgupta et al. 2017) the paper compares against; same PlaceCode.
impl: learned

n_cells: 6400     # M, paper
n_modules: 3      # paper: three grid layers
n_inputs: 1200    # N = 3 x 20 x 20, paper

# a: the paper fixes mean activity = sparsity = a but gives no value. Measured (idealised sheets,
# KITTI 00, eps 1e-6; far = mean over pairs >= 20 m, band = mean over all pairs 20-30 m apart):
#   a = 0.005: 59 active cells (43..85),    revisit 0.882, far 0.025, band 0.044
#   a = 0.01 : 117 active cells (95..154),  revisit 0.893, far 0.038, band 0.064
#   a = 0.02 : 231 active cells (199..275), revisit 0.902, far 0.060, band 0.093 (fails <= 5 %)
# 0.005 keeps the revisit overlap and gives the far-place bar (<= 5 %) the widest margin, also in
# the 20-30 m band where the 20/28/40 m grid periods partly realign.
sparsity: 0.005

# eps: paper value. Larger values hurt on KITTI 00 with unit-peak sheets (a = 0.005):
#   eps 1e-4: far 0.080, revisit 0.757; eps 1e-3: far 0.101, revisit 0.638, only 3508 units ever
#   fire (winning rows align with the common bump shape and keep winning).
# The weight change scales with eps x sheet amplitude: over the whole run W moves by 0.03 % with
# unit-peak idealised sheets and by 0.8 % with the libs/grid sheets (larger amplitude).
learning_rate: 1.0e-6
learning: true    # false: frozen weights, for localisation in a saved map
seed: 1           # initial weights U[0,1] (row-normalised) / fly-hash connections

flyhash:
  # Dasgupta et al.: each Kenyon cell samples ~6 of 50 projection neurons (12 %); 120 of 1200 is
  # 10 %. Measured far overlap 0.0215 / 0.0216 / 0.0211 and revisit 0.875 / 0.873 / 0.877 for
  # 40 / 120 / 400 connections (a = 0.005): insensitive.
  connections: 120
  # 0 = the active count of a threshold-linear code with sparsity a on Gaussian inputs
  # (ExpectedActiveFraction): 59 for a = 0.005, 117 for a = 0.01; the learned code's measured
  # median active count on KITTI 00 is 58 and 116 with idealised sheets (64 at a = 0.005 with the
  # libs/grid sheets): the model matches within 2 % (8 %).
  winners: 0
