# The performance sweep (docs/performance.md, 'Benchmark table'): 9 continuous-drive chain points,
# n_grains 2500 as the upper bound (each run simulates the grains its fit needs), on 2 cores.
#   PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/perf.py            # times it, checks accuracy
#   .venv/bin/snakemake --cores 2 --configfile config/perf_sweep.yaml     # the sweep alone
name: perf_sweep
system: chain
engine: lammps
n_grains: 2500             # upper bound; plan.n_grains in params.json is what is simulated
overlap: 0.1
drive:
  mode: continuous
  amplitude: 1.0e-4
  ramp_periods: 3
  lockin_periods: 4
  samples_per_period: 32
timestep:
  tolerance: 1.0e-3
sweep:
  omega_hat: [0.3, 0.9, 1.3]
  gamma_hat: [0.05, 0.7, 40]
resources:
  mpi_ranks: 1
