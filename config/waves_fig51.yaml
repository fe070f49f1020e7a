# Thesis Fig. 5.1 through the pipeline: the waves demo's packings at ω̂ = 0.5 with every LAMMPS frame kept
# (waves.record: run), so the report's waves_grain_motion figure shows each run from t = 0 (docs/waves.md).
#   snakemake --cores 2 --configfile config/waves_fig51.yaml
name: waves_fig51
system: waves
engine: lammps
dimension: 2
n_grains: 400
packing:
  width_factor: 5
drive:
  mode: continuous
  amplitude: 1.0e-6
  ramp_periods: 2
  lockin_periods: 4
  samples_per_period: 32
timestep:
  tolerance: 1.0e-2
waves:
  absorber_length: 15.0
  absorber_strength: 1.0
  slab_width: 1.0
  record: run
sweep:
  pressure: [0.1, 0.01]
  seed: [1]
  omega_hat: [0.5]
  gamma_hat: [1.0]
