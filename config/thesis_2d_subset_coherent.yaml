# The ensemble-coherent 2D campaign at 3000 discs (channel ~300 d), W = 10: the thesis's pressures as
# mapped from its rms overlaps (docs/packings.md: "P = 0.1" -> P̂ ≈ 0.066, "P = 0.01" -> P̂ ≈ 0.0058) plus
# P̂ = 1e-3, twenty seeds each, 9 frequencies x 3 dashpots, coherent slabs, the linear engine (the exact
# steady state; LAMMPS and its time-discrete form agree to 1e-4).  The ensemble average over seeds,
# its jackknife errors and the reliability are in waves_coherent.csv (analysis.coherent, docs/waves.md).
#   snakemake --cores 2 --configfile config/thesis_2d_subset_coherent.yaml
name: thesis_2d_subset_coherent
system: waves
engine: linear
dimension: 2
n_grains: 3000
packing:
  width_factor: 10
drive:
  mode: continuous
  amplitude: auto         # 2A = 1e-3 of the packing's mean overlap (docs/waves.md, 'The absorber and the drive amplitude')
  ramp_periods: 2
  lockin_periods: 4
  samples_per_period: 32
timestep:
  tolerance: 1.0e-2
waves:
  absorber_length: auto   # two wavelengths at each run's ω̂, strength and slabs designed (docs/waves.md, 'The absorber')
  slab_width: 1.0
  slab_average: coherent  # the cross-section mean per slab (docs/waves.md)
sweep:
  pressure: [0.066, 0.0058, 0.001]
  seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
  omega_hat: [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0]
  gamma_hat: [0.1, 0.3, 1.0]
