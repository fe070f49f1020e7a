# grainsound demo sweep: a 1D chain, 3 frequencies x 3 dashpots, about a minute on 2 cores.
# Every key is described (with its range and default) in workflow/schemas/config.schema.yaml.
name: demo                 # results go under results/demo/
system: chain              # the 1D grain chain of thesis ch. 2-4
engine: lammps             # lammps (time domain) or linear (exact frequency-domain solve, continuous drive)
n_grains: 400              # upper bound on the chain length; each run takes what its fit needs (plan.n_grains)
overlap: 0.1               # spacing a = (1 - overlap) d = 0.9 d as in the thesis
drive:
  mode: continuous         # continuous (smooth sin² ramp) or pulse (Gaussian, eq. 3.13)
  amplitude: auto          # in diameters; auto: 1.0e-4 for the chain (1000x smaller than the overlap), from the packing's overlap for waves
  ramp_periods: 3          # start-up ramp, periods
  lockin_periods: 4        # whole periods at the end used for the lock-in
  pulse_cycles: 5          # pulse only: half-power width τ in periods
  pulse_peak_factor: 4     # pulse only: t_max = 4 τ
  samples_per_period: 32   # recorded frames per period
timestep:
  tolerance: 1.0e-3        # integrator error bound on q̂ (docs/timestep.md)
sweep:
  omega_hat: [0.2, 0.5, 1.0]
  gamma_hat: [0.1, 1.0, 10.0]
resources:                 # how jobs run, not what they compute: changing these reruns nothing
  mpi_ranks: auto          # ranks per LAMMPS job: auto = 1 per 4000 grains (<= max_mpi_ranks), or an integer
  max_mpi_ranks: 8         # the most ranks `auto` chooses; locally also never more than --cores
  runtime_minutes: 120     # wall-time request per LAMMPS job (cluster profiles)
  mem_mb: 2000             # memory request per LAMMPS job
