# The 2D packings of the linear-response physics studies (docs/linear_response.md): 2000 bidisperse
# discs, W = 10 (a ~200 d channel, 13.6 d wide), P̂ = 10⁻³, 10⁻², 10⁻¹ × 24 seeds = 72 packings,
# 2-28 s each on one core (about 10 min in all on 2 cores).
#   snakemake --cores 2 --configfile config/lr_packings.yaml
# The studies read results/lr_packings/packings/<id>/packing.h5: scripts/studies/lr_attenuation_split.py
# (seeds 1-8), attenuation_budget.py (all 24), lr_boson_peak.py (seeds 1, 2), lr_table21.py (seed 1),
# scripts/benchmarks/lr_cost.py.
name: lr_packings
system: packing
dimension: 2
n_grains: 2000
packing:
  width_factor: 10
sweep:
  pressure: [0.001, 0.01, 0.1]
  seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24]
