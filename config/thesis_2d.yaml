# The thesis-scale 2D campaign (docs/waves.md, 'Campaign'; Swartz 2023 ch. 4-5): 10,000 bidisperse discs,
# width factor W = 10 (a ~1000 d x 14 d channel), three pressures, five seeds, a frequency sweep
# at three dashpots.  Both engines from the same packings:
#   snakemake --cores 2 --configfile config/thesis_2d.yaml                          # LAMMPS
#   snakemake --cores 2 --configfile config/thesis_2d.yaml --config engine=linear   # exact steady state
# Projected cost (docs/performance.md, "Waves run overheads"; scripts/benchmarks/waves_campaign_cost.py): 15 packings ~1 core-hour;
# 405 LAMMPS runs ~7 core-hours (the cost model's calibration, corrected dashpot); the linear engine ~3 core-minutes.
# The documented on-machine subset is config/thesis_2d_subset.yaml.
name: thesis_2d
system: waves
engine: lammps
dimension: 2
n_grains: 10000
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
sweep:
  pressure: [0.1, 0.01, 0.001]
  seed: [1, 2, 3, 4, 5]
  omega_hat: [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0]
  gamma_hat: [0.1, 0.3, 1.0]
