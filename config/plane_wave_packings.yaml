# Square, fully periodic 2D packings for the plane-wave damping study (docs/plane_waves.md): 2000
# bidisperse discs (packing.geometry: periodic), P̂ = 10⁻³, 10⁻², 10⁻¹ × 3 seeds.
#   snakemake --cores 2 --configfile config/plane_wave_packings.yaml
# Read by scripts/studies/plane_wave_damping.py from results/plane_wave_packings/packings/<id>/packing.h5.
name: plane_wave_packings
system: packing
dimension: 2
n_grains: 2000
packing:
  geometry: periodic      # a square box (~52 d a side), no walls
sweep:
  pressure: [0.001, 0.01, 0.1]
  seed: [1, 2, 3]
