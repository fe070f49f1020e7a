# Square, fully periodic 2D packings for the plane-wave damping study (docs/plane_waves.md): 2000
# bidisperse discs, W = 38 so that the jammed box is square (L_x = N/W ≈ L_y = (N v̄/φ_J)/L_x, v̄ the
# mean disc area: W = √(N φ_J/v̄) ≈ √(N/1.38)), P̂ = 10⁻³, 10⁻², 10⁻¹ × 3 seeds.  The wave-run
# wall flags are ignored by the study (every grain is free, every direction periodic).
#   snakemake --cores 2 --configfile config/plane_wave_packings.yaml
# Read by scripts/studies/plane_wave_damping.py from results/plane_wave_packings/packings/<id>/packing.h5.
name: plane_wave_packings
system: packing
dimension: 2
n_grains: 2000
packing:
  width_factor: 38
sweep:
  pressure: [0.001, 0.01, 0.1]
  seed: [1, 2, 3]
