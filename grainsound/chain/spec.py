"""The run spec of the 1D chain: every value that reaches the deck.

Units are the project's dimensionless ones (κ = m_small = d_small = 1); see
:mod:`grainsound.common.specs` for what a spec holds and what it leaves out.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["ChainRun"]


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
        Integrator error bound on q̂ (``grainsound.common.timestep``).
    engine : str
        ``lammps`` (the time-domain simulation) or ``linear`` (the frequency-domain solve of the
        same chain, ``analysis.linear_response``).
    dashpot_correction : bool
        Render the corrected κ̂', γ̂' that make the integrator exact at ω̂ (continuous drive;
        ``grainsound.common.timestep``, ``timestep.dashpot_correction``).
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
