# Model dentate gyrus (cogmap-dg, libs/dg): 3 grid sheets (N = 1200) -> sparse place code (M = 6400).
# Paper: "Model from Grid Cells to Dentate Gyrus Granule Cells". Evidence numbers below come from
# `dg_evidence` on idealised grid sheets along the ground truth of KITTI 00 (4541 frames); see
# docs/dg_evidence.md. Overlap = |A n B| / sqrt(|A| |B|) of the active sets.

# learned: the paper's threshold-linear code with competitive Hebbian learning.
# flyhash: the fruit-fly hash (Dasgupta et al. 2017) the paper compares against; same PlaceCode.
impl: learned

n_cells: 6400     # M, paper
n_modules: 3      # paper: three grid layers
n_inputs: 1200    # N = 3 x 20 x 20, paper

# a: the paper fixes mean activity = sparsity = a but gives no value. Measured (idealised sheets,
# KITTI 00, eps 1e-6):
#   a = 0.005: 59 active cells (43..85), revisit overlap 0.882, far (>= 20 m) overlap 0.035
#   a = 0.01 : 117 active cells (95..154), revisit overlap 0.893, far overlap 0.045
#   a = 0.02 : 231 active cells (199..275), revisit overlap 0.902, far overlap 0.077 (fails <= 5 %)
# 0.005 keeps the revisit overlap and gives the far-place bar (<= 5 %) the widest margin.
sparsity: 0.005

# eps: paper value. Larger values hurt on KITTI 00 with unit-peak sheets (a = 0.005):
#   eps 1e-4: far overlap 0.100, revisit 0.757; eps 1e-3: far 0.133, revisit 0.638
# (winning rows align with the common bump shape and keep winning). The weight change scales with
# eps x sheet amplitude: with eps 1e-6 and unit-peak sheets W moves by 0.04 % over the whole run.
learning_rate: 1.0e-6
learning: true    # false: frozen weights, for localisation in a saved map
seed: 1           # initial weights U[0,1] (row-normalised) / fly-hash connections

flyhash:
  # Dasgupta et al.: each Kenyon cell samples ~6 of 50 projection neurons (12 %); 120 of 1200 is
  # 10 %. Measured far overlap 0.029 / 0.029 / 0.028 for 40 / 120 / 400 connections (a = 0.005):
  # insensitive.
  connections: 120
  # 0 = the active count of a threshold-linear code with sparsity a on Gaussian inputs
  # (ExpectedActiveFraction): 59 for a = 0.005, 117 for a = 0.01; the learned code's measured
  # median active count on KITTI 00 is 58 and 116: the model matches within 2 %.
  winners: 0
