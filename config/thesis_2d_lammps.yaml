# The LAMMPS subset of the thesis-scale 2D campaign: the 10,000-disc channels of config/thesis_2d.yaml
# (packings_from: build them first), three pressures x three seeds x three frequencies at γ̂ = 1, run
# by LAMMPS (lammps_inputs/waves.lmp); each run is held to the time-discrete linear solve of its own
# packing on the same window (scripts/studies/waves_lammps_subset.py, docs/waves.md).
#   snakemake --cores 2 --configfile config/thesis_2d.yaml          # the packings (and the linear ensemble)
#   snakemake --cores 2 --configfile config/thesis_2d_lammps.yaml
#   snakemake --cores 1 --configfile config/thesis_2d_lammps.yaml estimate   # its cost before it runs
name: thesis_2d_lammps
packings_from: thesis_2d   # the packings of config/thesis_2d.yaml (reused, identity checked)
system: waves
engine: lammps
dimension: 2
n_grains: 10000
packing:
  width_factor: 10
drive:
  mode: continuous
  start: linear        # on the linear steady state: no start-up transient (docs/waves.md, 'Starting from the linear steady state')
  amplitude: auto      # 2A = 1e-3 of each packing's mean overlap (docs/waves.md, 'The absorber and the drive amplitude')
  ramp_periods: 2
  lockin_periods: 4
  samples_per_period: 32
timestep:
  tolerance: 1.0e-2
waves:
  absorber_length: auto   # two wavelengths at each run's ω̂ (docs/waves.md, 'The absorber')
  slab_width: 1.0
  slab_average: coherent  # as the linear ensemble's
  crop: auto              # the default: only the channel the window and the absorber need (docs/waves.md, 'Cropped runs')
resources:
  mpi_ranks: 1            # two runs at once on two cores (docs/performance.md, strong scaling under load)
sweep:
  pressure: [0.066, 0.0058, 0.001]
  seed: [1, 2, 3]
  omega_hat: [0.3, 0.7, 1.4]
  gamma_hat: [1.0]
