# The thesis-scale 2D campaign (docs/waves.md, 'The thesis-scale ensemble'; Swartz 2023 ch. 4-5): 10,000
# bidisperse discs, width factor W = 10 (a ~1000 d x 14 d channel), 9 frequencies x 3 dashpots at the
# thesis's pressures as mapped from its rms overlaps (docs/packings.md: "P = 0.1" -> P̂ ≈ 0.066,
# "P = 0.01" -> P̂ ≈ 0.0058) plus P̂ = 1e-3, 30 seeds each: the ensemble-coherent wave of
# waves_coherent.csv (analysis.coherent), with jackknife errors over the seeds.  The linear engine (the
# exact steady state; LAMMPS and its time-discrete form agree to 1e-4 grain by grain):
#   snakemake --cores 2 --configfile config/thesis_2d.yaml
#   .venv/bin/python scripts/studies/coherent_campaign.py results/thesis_2d
# The LAMMPS subset on the same packings: config/thesis_2d_lammps.yaml.  Cost: 90 packings of 10^4 discs
# (~1.8 core-hours) and 90 solve jobs of 27 points (docs/waves.md).
name: thesis_2d
system: waves
engine: linear
dimension: 2
n_grains: 10000
packing:
  width_factor: 10
drive:
  mode: continuous
  amplitude: auto      # 2A = 1e-3 of each packing's mean overlap (docs/waves.md, 'The absorber and the drive amplitude')
  ramp_periods: 2
  lockin_periods: 4
  samples_per_period: 32
timestep:
  tolerance: 1.0e-2
waves:
  absorber_length: auto   # two wavelengths at each run's ω̂, strength and slabs designed (docs/waves.md, 'The absorber')
  slab_width: 1.0
  slab_average: coherent  # the cross-section mean per slab (docs/waves.md)
resources:
  mpi_ranks: 1            # two packings at once on two cores: more throughput than one on two ranks (docs/performance.md)
sweep:
  pressure: [0.066, 0.0058, 0.001]
  seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30]
  omega_hat: [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0]
  gamma_hat: [0.1, 0.3, 1.0]
