$schema: "https://json-schema.org/draft/2020-12/schema"
title: grainsound sweep configuration
description: >
  One sweep of grainsound. Snakemake merges --configfile over config/config.yaml, so
  keys that only another `system` uses may be present and are ignored; a key this
  schema does not know is an error.
type: object
additionalProperties: false
required: [name, system]
properties:
  name:
    type: string
    description: Sweep name; results go under results/<name>/. Letters, digits, '_' and '-'.
    pattern: "^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
    default: demo
  system:
    type: string
    description: >
      What to do. `chain`: the 1D grain chain of thesis ch. 2-4. `fit`: fit the one-parameter
      granular model (c0, f*) to measured sediment data (the `fit` block). `packing`: jammed
      2D/3D packings at target pressures (the `packing` block, sweep.pressure × sweep.seed).
      `waves`: sound through those packings, driven by the left wall (the packings of the
      `packing` block × sweep.omega_hat × sweep.gamma_hat; the `waves` block), docs/waves.md.
    enum: [chain, fit, packing, waves]
    default: chain
  engine:
    type: string
    description: >
      How a run is computed. `lammps`: the time-domain LAMMPS simulation. `linear`: the exact
      frequency-domain steady state of the same contact network, (K - iωC - ω²M)û = f̂
      (analysis/linear_response.py, docs/linear_response.md): continuous drive only, no time
      step, any γ̂ and ω̂. Both give the same summary.csv columns, with `engine` a column.
    enum: [lammps, linear]
    default: lammps
  packings_from:
    type: [string, "null"]
    description: >
      System waves only: reuse the packings that another sweep (its `name`, i.e. its folder
      results/<packings_from>/) built, with no rebuild. Every packing this config defines (dimension,
      n_grains, the packing block, sweep.pressure x sweep.seed) must exist there with exactly these
      values, else the run stops before any LAMMPS time naming the key. null = build them here.
    pattern: "^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
    default: null
  dimension:
    type: integer
    description: >
      Spatial dimension D of a packing (system packing): 2 = discs (periodic in y), 3 = spheres
      (periodic in y and z). A chain is 1D and ignores this key.
    enum: [2, 3]
    default: 2
  n_grains:
    type: integer
    description: >
      Number of grains N. Chain: the upper bound; a continuous-drive run simulates the grains its
      fit needs (noise floor of the exact lattice wave, reflection margin, ramp, transit and
      lock-in; recorded as plan n_grains and n_grains_reason in params.json), at most N. A run of
      N' grains lasts N'-1 time units (t̂ = t√(κ/m)) so that no signal can reach the fixed far end
      and come back; longer chains fit weaker decay. Packing: grains
      in the channel, whose length is about N d / W^(D-1) (packing.width_factor W; thesis 10,000).
    minimum: 20
    maximum: 200000
    default: 400
  overlap:
    type: number
    description: Initial overlap δ0/d of neighbouring grains; spacing a = (1 - overlap) d. Thesis 0.1.
    exclusiveMinimum: 0
    maximum: 0.5
    default: 0.1
  drive:
    type: object
    description: >
      How grain 1 (chain) or the left wall (waves) is driven (thesis §3.3). Waves: continuous or pulse
      (pulse: LAMMPS only, pulse_cycles 1-10, pulse_peak_factor 2-6), and the amplitude must stay below
      5 % of the packing's mean overlap (checked when the packing exists).
    additionalProperties: false
    default: {}
    properties:
      mode:
        type: string
        enum: [continuous, pulse]
        description: continuous sine with a smooth ramp (eq. 3.12) or Gaussian pulse (eq. 3.13).
        default: continuous
      amplitude:
        type: [number, string]
        description: >
          Drive amplitude A in grain diameters, or `auto`. Must stay well below the overlap so no contact
          opens (chain: checked against the strain amplitude |q̂|A/a at the driven contact; waves: 2A below
          10 % of the packing's mean overlap, checked when the packing exists, before LAMMPS). `auto`:
          chain 1.0e-4; waves 2A = 1e-3 of the packing's mean contact overlap (a hundredth of the limit),
          resolved per packing when it exists (grainsound/waves/plan.py resolve_run), for both engines.
        exclusiveMinimum: 0
        maximum: 0.01
        pattern: "^auto$"
        default: auto
      ramp_periods:
        type: integer
        description: Continuous drive, length of the sin² start-up ramp in drive periods (0 = abrupt start).
        minimum: 0
        maximum: 50
        default: 3
      lockin_periods:
        type: integer
        description: Continuous drive, whole periods at the end of the run used for the lock-in amplitudes.
        minimum: 2
        maximum: 200
        default: 4
      pulse_cycles:
        type: number
        description: Pulse, half-power full width τ in drive periods (thesis 5).
        minimum: 1
        maximum: 50
        default: 5
      pulse_peak_factor:
        type: number
        description: Pulse, envelope peak time t_max in units of τ (thesis 4).
        minimum: 2
        maximum: 10
        default: 4
      start:
        type: string
        enum: [rest, linear]
        description: >
          Waves, continuous, engine lammps: rest (the packing at rest, the drive ramped up over ramp_periods)
          or linear (every grain started on its packing's time-discrete linear steady state, the drive at
          full amplitude from t = 0, no ramp; needs an absorber). A run from the linear start measures the
          departure from the linear model without a start-up transient (docs/waves.md).
        default: rest
      samples_per_period:
        type: integer
        description: Recorded frames per drive period.
        minimum: 8
        maximum: 256
        default: 32
  timestep:
    type: object
    description: Timestep rule (grainsound.common.timestep), see docs/timestep.md.
    additionalProperties: false
    default: {}
    properties:
      tolerance:
        type: number
        description: Allowed relative integrator error on the complex wavenumber at the drive frequency.
        minimum: 1.0e-6
        maximum: 1.0e-2
        default: 1.0e-3
      dashpot_correction:
        type: boolean
        description: >-
          Continuous drive: render the corrected contact coefficients κ', γ' for which velocity
          Verlet with the half-step-velocity dashpot is exact at the drive frequency (the true κ, γ
          stay in params.json and the results); false renders κ, γ as they are (first-order error,
          a smaller Δt̂). Pulses always run uncorrected. See docs/timestep.md.
        default: true
  sweep:
    type: object
    description: Values to sweep; every combination is one run.
    additionalProperties: false
    default: {}
    properties:
      omega_hat:
        type: array
        description: Drive frequencies ω̂ = ω√(m/κ). Below the lattice cut-off 2 when γ̂ = 0.
        items: {type: number, exclusiveMinimum: 0, maximum: 10}
        minItems: 1
        default: [0.2, 0.5, 1.0]
      gamma_hat:
        type: array
        description: Dashpots γ̂ = γ/√(κm).
        items: {type: number, minimum: 0, maximum: 1000}
        minItems: 1
        default: [0.1, 1.0, 10.0]
      pressure:
        type: array
        description: >
          Target pressures P̂ = P d^(D-2)/κ of packings (system packing): the virial stress of the
          grains, not the thesis's rms overlap. Tested from 1e-4 to 1e-1. A chain ignores it.
        items: {type: number, minimum: 1.0e-5, maximum: 0.2}
        minItems: 1
        default: [0.01]
      seed:
        type: array
        description: Packing seeds (initial placement and species assignment); a chain ignores it.
        items: {type: integer, minimum: 0, maximum: 2147483647}
        minItems: 1
        default: [1]
  packing:
    type: object
    description: Jammed packings (system packing), see grainsound/packing/plan.py and docs/packings.md.
    additionalProperties: false
    default: {}
    properties:
      geometry:
        type: string
        description: >
          channel (the default): a box long in x, about N d / W^(D-1), whose grains within
          wall_thickness of either x face become the rigid walls of wave runs, periodic in y (and
          z). periodic: a square (2D) or cubic (3D) box periodic in every direction, no walls (the
          scattering and density-of-states studies; a waves sweep refuses it); width_factor and
          wall_thickness are then unused. Both are jammed in a fully periodic box (docs/packings.md).
        enum: [channel, periodic]
        default: channel
      diameter_ratio:
        type: number
        description: Diameter of the large grains in units of the small ones (thesis 1.4).
        minimum: 1.0
        maximum: 3.0
        default: 1.4
      fraction_large:
        type: number
        description: Number fraction of large grains (thesis 0.5).
        minimum: 0.0
        maximum: 1.0
        default: 0.5
      polydispersity:
        type: number
        description: >
          Relative standard deviation σ of the diameter within each species (0 = strictly
          bidisperse). Realised as size_bins equally likely diameters per species.
        minimum: 0.0
        maximum: 0.2
        default: 0.0
      size_bins:
        type: integer
        description: Discrete diameters per species when polydispersity > 0 (one LAMMPS type each).
        minimum: 2
        maximum: 20
        default: 5
      width_factor:
        type: [number, "null"]
        description: >
          W of thesis eq. 3.2: the channel is about N d / W^(D-1) long and about W d wide
          (thesis 10: 10,000 discs in a 1000 d channel). null = the dimension's default,
          10 in 2D and 4 in 3D (grainsound.packing.plan.DIMENSION_DEFAULTS: in 3D W = 10 would
          leave 1000 spheres a channel 10 d long, shorter than its two walls).
        minimum: 2.0
        maximum: 1000.0
        default: null
      wall_thickness:
        type: number
        description: >
          Thickness (in d_small) of the slab of grains at each x face that becomes a rigid wall in
          wave runs. Must exceed the largest contact distance (the large diameter).
        minimum: 1.5
        maximum: 20.0
        default: 3.0
      phi_init:
        type: [number, "null"]
        description: >
          Packing fraction of the random initial state; null = jamming fraction + 0.03
          (0.872 in 2D, 0.678 in 3D). Must lie above jamming so the first minimisation jams.
        minimum: 0.5
        maximum: 0.95
        default: null
      decompress_from:
        type: [number, "null"]
        description: >
          null (the default): every packing is compressed from its seeded random state. A pressure
          P̂_s of sweep.pressure: every packing with a lower target starts from the same seed's
          packing at P̂_s (built from random by the same sweep) and is decompressed to its target,
          the standard route near jamming, where 10⁵ random discs had not been compressed to
          P̂ = 10⁻³ after 40 min of CPU (docs/packings.md, "Decompressed packings"). Packings at P̂_s
          and above are built from random as before. Must equal one of sweep.pressure exactly.
        exclusiveMinimum: 0.0
        maximum: 1.0
        default: null
      pressure_tolerance:
        type: number
        description: Allowed relative deviation of every diagonal stress component from the target.
        minimum: 1.0e-5
        maximum: 1.0e-2
        default: 2.0e-3
      max_cycles:
        type: integer
        description: Minimise-and-rescale cycles before the protocol gives up.
        minimum: 5
        maximum: 1000
        default: 120
      check_time:
        type: number
        description: >
          Duration t̂ of the free (no barostat, no damping) static check under pair granular; at
          least a few contact oscillation periods (2π/ω with ω ~ √(κ/m)).
        minimum: 5.0
        maximum: 10000.0
        default: 20.0
  waves:
    type: object
    description: Wave runs through packings (system waves), see grainsound/waves/plan.py and docs/waves.md.
    additionalProperties: false
    default: {}
    properties:
      absorber_length:
        type: [number, string]
        description: >
          Length (d_small) of the graded viscous absorbing layer of bulk grains in front of the right
          wall, or `auto` (the default): designed per run from its frequency (analysis/absorber.py,
          docs/waves.md "The absorber"): two wavelengths of the plane-wave estimate with the packing's
          c_L, or shorter where the wave has decayed (its round trip alone reaches 1e-3), at most half
          the channel. 0 disables it (LAMMPS only: the run is then cut short so the wall's reflection
          cannot reach the fit window; the linear engine refuses 0).
        minimum: 0.0
        maximum: 10000.0
        pattern: "^auto$"
        default: auto
      absorber_strength:
        type: [number, string]
        description: >
          Largest fix viscous coefficient γ_abs of the layer (units √(κ m_small)), reached at the wall;
          slab i of n has γ_abs ((i - 1/2)/n)². `auto` (the default): the value that minimises the
          layer's exact reflection over a ±25 % band of wave speeds (analysis/absorber.py).
        exclusiveMinimum: 0.0
        maximum: 100.0
        pattern: "^auto$"
        default: auto
      absorber_slabs:
        type: [integer, string]
        description: >
          Slabs of the absorber's quadratic ramp, or `auto` (the default): 8 per wavelength, half a
          grain wide where that would be comparable to a grain, 8 to 24 (each slab is one LAMMPS group;
          a deck holds at most 32).
        minimum: 1
        maximum: 24
        pattern: "^auto$"
        default: auto
      crop:
        type: string
        enum: [auto, none]
        description: >
          LAMMPS continuous runs on the contact network: auto simulates only the part of the channel that the
          fit window and the absorber need (from the absorber's plane-wave estimate of the decay, the wave
          reaching the absorber below 1e-6 of its wall amplitude at half the estimated attenuation; the
          schedule follows the shorter window), none the whole channel (docs/waves.md, 'Cropped runs').
        default: auto
      slab_width:
        type: number
        description: >
          Width (d_small) of the slabs along x in which the extraction takes medians of ln|Z| and of the
          phase; k̂·slab_width must stay below π/2 (a run whose slab phases jump more is flagged).
        exclusiveMinimum: 0.0
        maximum: 20.0
        default: 1.0
      slab_average:
        type: string
        description: >
          How each slab's ln|Z| and phase are formed: median (robust medians over its grains, the
          default) or coherent (the cross-section mean of the complex amplitudes, the coherent wave;
          the incoherent scattered field averages out). See docs/waves.md, "How far reliable
          extraction reaches".
        enum: [median, coherent]
        default: median
      record:
        type: string
        description: >
          LAMMPS frames kept in signal.dump and result.h5: lockin (the last drive.lockin_periods
          periods, the default) or run (every sample from t = 0, for the grain-motion figure, thesis
          Fig. 5.1; larger files; the lock-in still uses the last lockin_periods only).
        enum: [lockin, run]
        default: lockin
      network:
        type: string
        description: >
          The contact law of the waves runs. contacts: Hookean contacts with a normal dashpot, which
          open and close (pair granular). bonds: the contact network held fixed, a bond at every
          initial contact with the same spring κ and normal dashpot γ (bond_style bpm/spring), but
          unstressed: the bonds carry no preload, so the linearised network lacks the pre-stress
          term (the linear engine drops it too). Either way contacts that open or close are counted
          and flagged; with bonds only a closed unbonded pair invalidates a run. See docs/waves.md.
        enum: [contacts, bonds]
        default: contacts
  fit:
    type: object
    description: Data fit (system fit), see analysis/fitting.py and docs/physical_units.md.
    additionalProperties: false
    default: {}
    properties:
      data:
        type: string
        description: >
          CSV with columns frequency_hz, speed_ratio, attenuation_db_per_m and optional 1σ columns
          speed_ratio_err, attenuation_db_per_m_err; path relative to the working directory.
        pattern: "^[A-Za-z0-9_./-]+[.]csv$"
        default: data/sediment/zhou2009_sandy_lf.csv
      c_water_m_s:
        type: number
        description: Sound speed of the pore water c_water (m/s) that speed_ratio is relative to.
        minimum: 1300
        maximum: 1700
        default: 1500
      c0_m_s:
        type: [number, "null"]
        description: Hold c0 (m/s) fixed at this value; null fits it.
        exclusiveMinimum: 0
        maximum: 10000
        default: null
      f_star_hz:
        type: [number, "null"]
        description: Hold f* (Hz) fixed at this value; null fits it.
        exclusiveMinimum: 0
        maximum: 1.0e8
        default: null
  resources:
    type: object
    description: >
      How LAMMPS jobs are executed, not what they compute: these values reach Snakemake's
      `threads:` and `resources:` (never a rule's params or a run's identity), so changing
      them reruns nothing. A profile's set-resources/set-threads still override them.
    additionalProperties: false
    default: {}
    properties:
      mpi_ranks:
        type: [integer, string]
        description: >
          MPI ranks per LAMMPS job (chain runs, packing builds, wave runs; 1 = serial), or `auto`:
          one rank per 4000 grains of the job's system, at least 1 and at most `max_mpi_ranks`
          (grainsound/common/execution.py; a 10,000-grain packing gets 2). The job reserves this many
          cores (threads; locally never more than --cores), so `--cores 2` with 2 ranks runs one
          job at a time; under the slurm profile it is one SLURM job of this many tasks × 1 CPU,
          the ranks started by `srun` (docs/cluster.md).
        minimum: 1
        maximum: 1024
        pattern: "^auto$"
        default: auto
      max_mpi_ranks:
        type: integer
        description: The largest rank count that `mpi_ranks = auto` chooses (an explicit mpi_ranks is not capped).
        minimum: 1
        maximum: 1024
        default: 8
      runtime_minutes:
        type: integer
        description: Wall-time limit requested per LAMMPS job (Snakemake resource `runtime`, minutes).
        minimum: 1
        maximum: 100000
        default: 120
      mem_mb:
        type: integer
        description: Memory requested per LAMMPS job (Snakemake resource `mem_mb`).
        minimum: 100
        maximum: 10000000
        default: 2000
