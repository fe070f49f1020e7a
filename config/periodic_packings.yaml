# Fully periodic 2D packings for the scattering and density-of-states studies: 100,000 bidisperse
# discs in a square box periodic in x and y (packing.geometry: periodic, no walls; a waves sweep
# refuses them), P̂ = 10⁻³, 3·10⁻³, 10⁻², 10⁻¹, seed 1.  The P̂ = 10⁻³ box starts from the seed's
# P̂ = 3·10⁻³ box and is decompressed (packing.decompress_from): from the random state it was still
# compressing after 40 min of CPU.  Cost: docs/packings.md ("Fully periodic packings", "Decompressed
# packings").
#   snakemake --cores 2 --configfile config/periodic_packings.yaml
# Readers: analysis.results.load_packing(results/periodic_packings/packings/<id>/packing.h5) and
# analysis.linear_response.LinearSystem.from_packing(packing) (periodic in every direction by default).
name: periodic_packings
system: packing
dimension: 2
n_grains: 100000
packing:
  geometry: periodic      # a square box (~360 d a side at 10⁵ discs); width_factor, wall_thickness unused
  decompress_from: 0.003  # P̂ = 10⁻³ from the P̂ = 3·10⁻³ box of the same seed
sweep:
  pressure: [0.001, 0.003, 0.01, 0.1]
  seed: [1]
resources:
  runtime_minutes: 240    # per packing job on a cluster (one 10⁵-disc build: docs/packings.md)
  mem_mb: 4000
