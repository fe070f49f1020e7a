# The low-frequency end of the plane-wave damping study (docs/plane_waves.md): two square, fully
# periodic packings of 8000 discs at P̂ = 10⁻¹ (packing.geometry: periodic, L ≈ 97 d, so the longest
# longitudinal wave lies below ω̂*/3).  Same reading as config/plane_wave_packings.yaml.
#   snakemake --cores 2 --configfile config/plane_wave_packings_large.yaml
name: plane_wave_packings_large
system: packing
dimension: 2
n_grains: 8000
packing:
  geometry: periodic      # a square box (~104 d a side), no walls
sweep:
  pressure: [0.1]
  seed: [1, 2]
