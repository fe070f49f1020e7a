"""Run specifications of every system: frozen dataclasses, one per system.

This is a leaf module: it imports nothing of the project, so every other module
can import it and no import circle can form through it.  A spec holds every value
that defines *what* a run is (and so its identity, ``run_id``, and its rendered
deck); *how* it is executed (MPI ranks, threads, runtime, memory) is not part of
it, so changing those reruns nothing (see ``workflow/rules/common.smk``).

Units are the project's dimensionless ones (κ = m_small = d_small = 1):
ω̂ = ω√(m/κ), γ̂ = γ/√(κm), t̂ = t√(κ/m), lengths in d_small.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

__all__ = ["ConfigError", "ChainRun", "PackingRun", "WavesRun", "spec_from_dict"]


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type or out of range."""


@dataclass(frozen=True)
class ChainRun:
    """One chain run of a sweep: every value that reaches the deck, validated.

    Attributes
    ----------
    name : str
        Sweep name.
    n_grains : int
        N grains; grain 1 is driven, grain N fixed.
    overlap : float
        Static overlap δ0/d of neighbours (spacing a = 1 − δ0).
    omega_hat, gamma_hat : float
        Drive frequency ω̂ and dashpot γ̂.
    mode : str
        ``continuous`` or ``pulse``.
    amplitude : float
        Drive amplitude A/d.
    ramp_periods, lockin_periods : int
        Start-up ramp and lock-in window, in drive periods.
    pulse_cycles, pulse_peak_factor : float
        Pulse half-power width τ in periods, envelope peak at ``pulse_peak_factor``·τ.
    samples_per_period : int
        Recorded frames per drive period.
    tolerance : float
        Integrator error bound on q̂ (``grainsound.timestep``).
    engine : str
        ``lammps`` (the time-domain simulation) or ``linear`` (the frequency-domain solve of the
        same chain, ``analysis.linear_response``).
    dashpot_correction : bool
        Render the corrected κ̂', γ̂' that make the integrator exact at ω̂ (continuous drive;
        ``grainsound.timestep``, ``timestep.dashpot_correction``).
    """

    name: str
    n_grains: int
    overlap: float
    omega_hat: float
    gamma_hat: float
    mode: str
    amplitude: float
    ramp_periods: int
    lockin_periods: int
    pulse_cycles: float
    pulse_peak_factor: float
    samples_per_period: int
    tolerance: float
    engine: str = "lammps"
    dashpot_correction: bool = True

    @property
    def run_id(self) -> str:
        """Stable folder name, e.g. ``continuous_w0.5_g0.1``."""
        return f"{self.mode}_w{self.omega_hat:.6g}_g{self.gamma_hat:.6g}"

    def as_dict(self) -> dict:
        out = asdict(self)
        out["run_id"] = self.run_id
        return out


@dataclass(frozen=True)
class PackingRun:
    """One packing of a sweep: every parameter, validated (see the config schema).

    Attributes
    ----------
    name : str
        Sweep name.
    dimension : int
        D = 2 (discs) or 3 (spheres).
    n_grains : int
        N.
    pressure_target : float
        Target P̂ = P d^(D-2)/κ.
    seed : int
        Seed of the initial placement and of the species assignment.
    diameter_ratio, fraction_large : float
        Large/small diameter ratio (thesis 1.4) and number fraction of large grains (0.5).
    polydispersity : float
        Relative standard deviation σ of the diameter within each species (0: none).
    size_bins : int
        Number of discrete diameters per species when σ > 0 (each is one LAMMPS type).
    width_factor : float
        W of eq. 3.2: the final channel length is about N d / W^(D-1).
    wall_thickness : float
        Thickness of each frozen wall slab at the x faces, in d_small.
    phi_init : float or None
        Packing fraction of the random initial state (None: φ_J + 0.03).
    pressure_tolerance : float
        Allowed relative deviation of every diagonal stress component from the target.
    max_cycles : int
        Minimise-and-rescale cycles before the protocol gives up.
    check_time : float
        Duration t̂ of the free static check under ``pair granular``.
    kappa : float
        Contact stiffness κ (1 in the project's units).
    """

    name: str
    dimension: int
    n_grains: int
    pressure_target: float
    seed: int
    diameter_ratio: float = 1.4
    fraction_large: float = 0.5
    polydispersity: float = 0.0
    size_bins: int = 1
    width_factor: float = 10.0
    wall_thickness: float = 3.0
    phi_init: float | None = None
    pressure_tolerance: float = 2.0e-3
    max_cycles: int = 120
    check_time: float = 20.0
    kappa: float = 1.0

    @property
    def run_id(self) -> str:
        """Stable folder name, e.g. ``d2_p0.01_s1``."""
        return f"d{self.dimension}_p{self.pressure_target:.6g}_s{self.seed}"

    @property
    def n_species_types(self) -> int:
        """LAMMPS types of the bulk grains: two species, each split into size bins if polydisperse."""
        return 2 * (self.size_bins if self.polydispersity > 0 else 1)

    def as_dict(self) -> dict:
        out = asdict(self)
        out["run_id"] = self.run_id
        return out


@dataclass(frozen=True)
class WavesRun:
    """One wall-driven wave run through a packing (system ``waves``), validated.

    Its identity is the packing it runs on (``packing_id`` and the values that name it) plus
    the drive, the absorber and the engine.  The timestep and the schedule are derived from
    the packing at render time (``grainsound.waves.plan_waves_run``); execution settings are
    not part of it.

    Attributes
    ----------
    name : str
        Sweep name.
    packing_id : str
        Run id of the packing (``PackingRun.run_id``, e.g. ``d2_p0.01_s1``).
    dimension : int
        D = 2 or 3.
    pressure : float
        Target pressure P̂ of the packing.
    seed : int
        Seed of the packing.
    omega_hat, gamma_hat : float
        Drive frequency ω̂ = ω√(m_small/κ) and dashpot γ̂ = γ/√(κ m_small).
    mode : str
        ``continuous`` (sin² ramp, then steady) or ``pulse`` (Gaussian-enveloped carrier at ω̂: one
        broadband record for :mod:`analysis.spectral`).
    amplitude : float
        Wall displacement amplitude A/d_small.
    ramp_periods, lockin_periods : int
        sin² start-up ramp and lock-in window, in drive periods.
    samples_per_period : int
        Recorded frames per drive period.
    tolerance : float
        Integrator error bound on q̂ at ω̂ (``grainsound.timestep``).
    pulse_cycles, pulse_peak_factor : float
        Pulse: half-power full width τ in carrier periods, envelope peak at ``pulse_peak_factor``·τ.
    absorber_length : float
        Length (d_small) of the graded viscous layer in front of the right wall; 0 disables it.
    absorber_strength : float
        Largest ``fix viscous`` coefficient γ_abs (at the wall side), in √(κ m_small).
    absorber_slabs : int
        Number of slabs of the quadratic ramp γ_i = γ_abs ((i − ½)/n)².
    slab_width : float
        Width (d_small) of the slabs along x in which the extraction takes medians.
    slab_average : str
        How a slab's amplitude and phase are formed (:func:`analysis.waves.slab_medians`): ``median``
        (robust per-grain medians) or ``coherent`` (the cross-section mean Z̄, the coherent wave).
    engine : str
        ``lammps`` (the time-domain MD, ``lammps_inputs/waves.lmp``) or ``linear`` (the packing's
        exact steady state, ``grainsound.waves_jobs.solve_linear_run``).
    record : str
        LAMMPS frames kept: ``lockin`` (the last ``lockin_periods`` periods, the default) or ``run``
        (every sample from t̂ = 0, for the grain-motion figure, thesis Fig. 5.1; the lock-in still
        uses the last ``lockin_periods`` only).
    network : str
        ``contacts`` (Hookean contacts that may open and close) or ``bonds`` (the contact network held
        fixed: an unstressed spring-dashpot bond at every contact, no pre-stress; docs/waves.md).
    dashpot_correction : bool
        Render the corrected κ̂', γ̂' (``grainsound.timestep``; exact at ω̂ up to the pre-stress
        residual of docs/timestep.md).
    """

    name: str
    packing_id: str
    dimension: int
    pressure: float
    seed: int
    omega_hat: float
    gamma_hat: float
    mode: str = "continuous"
    amplitude: float = 1.0e-5
    ramp_periods: int = 3
    lockin_periods: int = 4
    samples_per_period: int = 32
    tolerance: float = 1.0e-3
    pulse_cycles: float = 1.0
    pulse_peak_factor: float = 3.0
    absorber_length: float = 0.0
    absorber_strength: float = 0.0
    absorber_slabs: int = 8
    slab_width: float = 1.0
    slab_average: str = "median"
    engine: str = "lammps"
    record: str = "lockin"
    network: str = "contacts"
    dashpot_correction: bool = True

    @property
    def run_id(self) -> str:
        """Stable folder name, e.g. ``d2_p0.01_s1_w0.5_g1`` (``_bonds`` appended for the bonded network,
        ``_pulse`` for a pulse, then ``_<engine>`` unless lammps)."""
        base = f"{self.packing_id}_w{self.omega_hat:.6g}_g{self.gamma_hat:.6g}"
        if self.network != "contacts":
            base = f"{base}_{self.network}"
        if self.mode != "continuous":
            base = f"{base}_{self.mode}"
        return base if self.engine == "lammps" else f"{base}_{self.engine}"

    def as_dict(self) -> dict:
        out = asdict(self)
        if out["record"] == "lockin":
            # the default is left out, so that runs made before the key existed keep their params
            del out["record"]
        out["run_id"] = self.run_id
        return out


def spec_from_dict(cls, params: dict):
    """Rebuild a spec from its :meth:`as_dict` (e.g. Snakemake params); unknown keys are an error."""
    known = {f.name for f in fields(cls)}
    extra = sorted(set(params) - known - {"run_id"})
    if extra:
        raise ConfigError(f"{cls.__name__}: unknown parameter(s) {extra}")
    return cls(**{k: v for k, v in params.items() if k in known})
