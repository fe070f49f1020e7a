# The 3D ensemble sized for a workstation (docs/waves.md, "3D campaign"): 3200 spheres in a W = 4
# channel (about 200 d long, 4.9 d square cross-section; packing.DIMENSION_DEFAULTS), three pressures x
# ten seeds, 8 frequencies x 3 dashpots, coherent slabs: the ensemble-coherent wave of waves_coherent.csv
# (analysis.coherent) with jackknife errors over the seeds; engine: linear (LAMMPS cross-check points:
# scripts/studies/waves_lammps_subset.py).  Packings build in one to three minutes each on one core.
#   snakemake --cores 2 --configfile config/thesis_3d.yaml
#   .venv/bin/python scripts/studies/coherent_campaign.py results/thesis_3d
name: thesis_3d
system: waves
engine: linear
dimension: 3
n_grains: 3200
packing:
  width_factor: 4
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
resources:
  mpi_ranks: 1            # two packings at once on two cores
sweep:
  pressure: [0.1, 0.01, 0.001]
  seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  omega_hat: [0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0]
  gamma_hat: [0.1, 0.3, 1.0]
