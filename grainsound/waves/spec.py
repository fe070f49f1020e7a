"""The spec of one wall-driven wave run through a packing.

Units are the project's dimensionless ones (κ = m_small = d_small = 1); see
:mod:`grainsound.common.specs` for what a spec holds and what it leaves out.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["WavesRun"]


@dataclass(frozen=True)
class WavesRun:
    """One wall-driven wave run through a packing (system ``waves``), validated.

    Its identity is the packing it runs on (``packing_id`` and the values that name it) plus
    the drive, the absorber and the engine.  The timestep and the schedule are derived from
    the packing at render time (``grainsound.waves.plan.plan_waves_run``); execution settings are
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
        Integrator error bound on q̂ at ω̂ (``grainsound.common.timestep``).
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
        exact steady state, ``grainsound.waves.jobs.solve_linear_run``).
    record : str
        LAMMPS frames kept: ``lockin`` (the last ``lockin_periods`` periods, the default) or ``run``
        (every sample from t̂ = 0, for the grain-motion figure, thesis Fig. 5.1; the lock-in still
        uses the last ``lockin_periods`` only).
    network : str
        ``contacts`` (Hookean contacts that may open and close) or ``bonds`` (the contact network held
        fixed: an unstressed spring-dashpot bond at every contact, no pre-stress; docs/waves.md).
    dashpot_correction : bool
        Render the corrected κ̂', γ̂' (``grainsound.common.timestep``; exact at ω̂ up to the pre-stress
        residual of docs/timestep.md).
    start : str
        Continuous LAMMPS runs: ``rest`` (the packing at rest, the drive ramped up) or ``linear`` (every
        grain started on the time-discrete linear steady state of its packing, the drive at full
        amplitude from t̂ = 0: the run then measures the departure from the linear model, with no
        start-up transient to wait out; docs/waves.md, 'Starting from the linear steady state').
    crop : str
        LAMMPS continuous runs on the contact network: ``auto`` (simulate only the part of the channel the
        fit window and the absorber need, :mod:`grainsound.waves.crop`) or ``none`` (the whole channel).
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
    start: str = "rest"
    crop: str = "auto"

    @property
    def run_id(self) -> str:
        """Stable folder name, e.g. ``d2_p0.01_s1_w0.5_g1`` (``_bonds`` appended for the bonded network,
        ``_pulse`` for a pulse, ``_linstart`` for a start from the linear steady state, then ``_<engine>``
        unless lammps)."""
        base = f"{self.packing_id}_w{self.omega_hat:.6g}_g{self.gamma_hat:.6g}"
        if self.network != "contacts":
            base = f"{base}_{self.network}"
        if self.mode != "continuous":
            base = f"{base}_{self.mode}"
        if self.start != "rest":
            base = f"{base}_linstart"
        return base if self.engine == "lammps" else f"{base}_{self.engine}"

    def as_dict(self) -> dict:
        out = asdict(self)
        if out["record"] == "lockin":
            # the default is left out, so that runs made before the key existed keep their params
            del out["record"]
        if out["start"] == "rest":
            del out["start"]
        if out["crop"] == "auto":
            del out["crop"]
        out["run_id"] = self.run_id
        return out
