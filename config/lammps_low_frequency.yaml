# LAMMPS at low frequency, started on the linear steady state (docs/waves.md, 'Starting from the linear
# steady state'): 3000 discs (channel ~300 d), W = 10, P̂ = 0.01 and 0.001, one seed, ω̂ = 0.1, γ̂ = 1.
# From rest these runs have no steady window (the start-up transient of the channel's low modes); from
# the linear start the lock-in measures only the departure from the linear model.
#   snakemake --cores 2 --configfile config/lammps_low_frequency.yaml
#   python scripts/studies/waves_lammps_subset.py --config config/lammps_low_frequency.yaml \
#       --sweep results/lammps_low_frequency --out results/waves_lammps_subset/lammps_low_frequency.csv
name: lammps_low_frequency
system: waves
engine: lammps
dimension: 2
n_grains: 3000
packing:
  width_factor: 10
drive:
  mode: continuous
  start: linear
  amplitude: auto      # 2A = 1e-3 of each packing's mean overlap (docs/waves.md, 'Drive amplitude')
  lockin_periods: 4
  samples_per_period: 32
timestep:
  tolerance: 1.0e-2
waves:
  absorber_length: auto   # two wavelengths at each run's ω̂ (docs/waves.md, 'The absorber')
  slab_width: 1.0
sweep:
  pressure: [0.01, 0.001]
  seed: [1]
  omega_hat: [0.1]
  gamma_hat: [1.0]
