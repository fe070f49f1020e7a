# The 2D packings of the linear-response physics studies (docs/linear_response.md): 2000 bidisperse
# discs, W = 10 (a ~200 d channel, 13.6 d wide), P̂ = 10⁻³, 10⁻², 10⁻¹ × 72 seeds = 216 packings,
# 2-28 s each on one core (about 20 min in all on 2 cores).
#   snakemake --cores 2 --configfile config/lr_packings.yaml
# The studies read results/lr_packings/packings/<id>/packing.h5: scripts/studies/lr_attenuation_split.py
# (seeds 1-8), attenuation_budget.py (all 72), lr_boson_peak.py (seeds 1, 2), lr_table21.py (seed 1),
# scripts/benchmarks/lr_cost.py.
name: lr_packings
system: packing
dimension: 2
n_grains: 2000
packing:
  width_factor: 10
sweep:
  pressure: [0.001, 0.01, 0.1]
  seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24,
         25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48,
         49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64, 65, 66, 67, 68, 69, 70, 71, 72]
