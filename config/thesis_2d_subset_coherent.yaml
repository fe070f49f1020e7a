# config/thesis_2d_subset.yaml with coherent slabs (waves.slab_average), on the same packings
# 3000 discs (channel ~300 d), W = 10, three pressures x three seeds, 8 frequencies x 3 dashpots,
# engine: linear (the exact steady state; LAMMPS and its time-discrete form agree to 1e-4).
#   snakemake --cores 2 --configfile config/thesis_2d_subset.yaml
name: thesis_2d_subset_coherent
system: waves
engine: linear
dimension: 2
n_grains: 3000
packing:
  width_factor: 10
drive:
  mode: continuous
  amplitude: auto      # 2A = 1e-3 of each packing's mean overlap (docs/waves.md, 'Drive amplitude')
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
  pressure: [0.1, 0.01, 0.001]
  seed: [1, 2, 3]
  omega_hat: [0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0]
  gamma_hat: [0.1, 0.3, 1.0]
