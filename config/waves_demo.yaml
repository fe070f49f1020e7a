# Sound through two 2D packings (400 discs, P̂ = 0.1 and 0.01, one seed), two frequencies, one
# dashpot: 2 packings + 4 wave runs, about a minute on 2 cores.
#   snakemake --cores 2 --configfile config/waves_demo.yaml
# Every key is described in workflow/schemas/config.schema.yaml; the method in docs/waves.md.
name: waves_demo
system: waves
engine: lammps
dimension: 2
n_grains: 400
packing:
  width_factor: 5       # channel ~80 d long, ~7 d wide
drive:
  mode: continuous
  amplitude: auto      # 2A = 1e-3 of each packing's mean overlap (docs/waves.md, 'Drive amplitude')
  ramp_periods: 2
  lockin_periods: 4
  samples_per_period: 32
timestep:
  tolerance: 1.0e-2     # integrator error on q̂ at ω̂ (docs/timestep.md)
waves:
  absorber_length: auto   # two wavelengths at each run's ω̂, strength and slabs designed (docs/waves.md, 'The absorber')
  slab_width: 1.0
sweep:
  pressure: [0.1, 0.01]
  seed: [1]
  omega_hat: [0.5, 1.0]
  gamma_hat: [1.0]
