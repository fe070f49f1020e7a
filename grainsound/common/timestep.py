"""Timestep rule for the driven chain: stable for every γ̂ and accurate to a set tolerance.

The thesis uses Δt = 0.002 · 2π/√(κ/m − (γ/2m)²) (eq. 3.1), which has no
real value for overdamped contacts (γ̂ > 2), exactly the physical regime of
Table 2.1 (γ̂ ≈ 40 and ≈ 550).  grainsound instead takes the largest Δt̂
that satisfies both of

* **stability** of every chain mode under LAMMPS' velocity Verlet with a
  half-step-velocity dashpot and the deck's coefficients κ̂', γ̂'.  The mode with
  Laplacian eigenvalue μ has amplification factors that solve
  λ² + (μκ̂'Δt̂² + μγ̂'Δt̂ − 2)λ + (1 − μγ̂'Δt̂) = 0; the Jury criterion for every
  0 < μ ≤ 4 gives κ̂' > 0 and κ̂'Δt̂² + 2γ̂'Δt̂ < 1.  With the physical coefficients
  (κ̂' = 1, γ̂' = γ̂) this is Δt̂ < Δt̂_s = 1/(γ̂ + √(γ̂² + 1)) (→ 1 undamped,
  → 1/(2γ̂) overdamped).  We use ``STABILITY_SAFETY`` · Δt̂_s, which also damps
  the stiff modes fast;
* **accuracy**: the relative error of k̂ and of α̂ of the time-discrete chain
  (:func:`analysis.theory.q_hat_lattice_verlet`, with the deck's coefficients)
  against the exact continuous-time lattice is at most ``tolerance`` at the drive
  frequency.

**Corrected dashpot** (the default, ``timestep.dashpot_correction``): the deck gets
κ̂', γ̂' of :func:`analysis.theory.corrected_contact`, for which the time-discrete chain's
response at the drive frequency *is* the exact lattice's (to round-off, ~10⁻¹⁵).  The
accuracy condition then never binds for a chain, and Δt̂ is set by stability, by the ceiling
``DT_HAT_CEILING_CORRECTED`` (0.2 instead of 0.05) and by the frames (a period holds at least
``samples_per_period`` steps).  Without the correction (κ̂' = 1, γ̂' = γ̂) the error is first
order, ≈ ω̂Δt̂/2 · ω̂γ̂/|1 − iω̂γ̂| + (ω̂Δt̂)²/24, so for the default 10⁻³ a weakly damped
chain needs ~60 steps per period and a strongly damped one ~3000.  The correction holds at
the drive frequency only, so a pulse (broadband) runs uncorrected.

The step is then shortened so that a drive period holds a whole number of
steps, and a whole number of samples (lock-in over exact periods); the corrected
coefficients are computed for that final step.  The accuracy study behind these numbers is
``scripts/timestep_study.py`` and ``docs/timestep.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.theory import corrected_contact, q_hat_lattice, q_hat_lattice_verlet

__all__ = ["TimestepPlan", "DT_HAT_CEILING", "DT_HAT_CEILING_CORRECTED", "stability_limit", "deck_coefficients", "jury_limit", "integrator_error",
           "plan_timestep", "timestep_from_limit"]

STABILITY_SAFETY = 0.5
#: Never coarser than this, whatever the drive: resolves the band edge ω̂ = 2 with > 60 steps.
DT_HAT_CEILING = 0.05
#: The ceiling with the corrected dashpot.  The drive frequency is then exact at any Δt̂; what the
#: ceiling still bounds is the start-up transient near the band edge ω̂ = 2 (> 15 steps per period;
#: its Verlet phase error (ω̂Δt̂)²/24 ≤ 0.7 %, in a part of the record the steadiness test excludes).
#: Measured: at 0.2 the perf-sweep points are within 2·10⁻⁶ of the exact lattice (docs/timestep.md).
DT_HAT_CEILING_CORRECTED = 0.2


def stability_limit(gamma_hat: float) -> float:
    """Largest stable Δt̂ for the stiffest chain mode, 1/(γ̂ + √(γ̂² + 1))."""
    return 1.0 / (gamma_hat + math.sqrt(gamma_hat**2 + 1.0))


def deck_coefficients(omega_hat: float, gamma_hat: float, dt_hat: float,
                      corrected: bool) -> tuple[float, float]:
    """(κ̂', γ̂') that the deck gets: :func:`analysis.theory.corrected_contact` or (1, γ̂)."""
    if corrected:
        return corrected_contact(omega_hat, gamma_hat, dt_hat)
    return 1.0, float(gamma_hat)


def _jury_ok(omega_hat: float, gamma_hat: float, dt_hat: float, corrected: bool, scale: float) -> bool:
    if corrected and omega_hat * dt_hat >= math.pi:
        return False
    kappa, gamma = deck_coefficients(omega_hat, gamma_hat, dt_hat, corrected)
    return kappa > 0 and scale**2 * (kappa * dt_hat**2 + 2.0 * gamma * dt_hat) < 1.0


def jury_limit(omega_hat: float, gamma_hat: float, corrected: bool = True, scale: float = 1.0) -> float:
    """Largest stable Δt̂ (no safety factor) with the deck's coefficients at that Δt̂.

    Stable means κ̂' > 0 and s²(κ̂'Δt̂² + 2γ̂'Δt̂) < 1 (module docstring), with s² = μ_max/4
    (s = 1: a chain; a packing's Gershgorin bound otherwise).  Uncorrected, this is
    ``stability_limit(s γ̂) / s`` exactly.  Corrected, κ̂' and γ̂' depend on Δt̂: the first
    failure is found on a log grid (40 points per decade, so a step below it is stable) and
    refined by bisection.
    """
    if not corrected:
        return stability_limit(scale * gamma_hat) / scale
    dt_top = min(math.pi / omega_hat, 1.0 / scale)  # the undamped bound s·Δt̂ < 1 holds for κ̂' ≤ 1
    grid = dt_top * 10.0 ** (-np.arange(0, 12 * 40 + 1)[::-1] / 40.0)
    lo = None
    for dt in grid:
        if not _jury_ok(omega_hat, gamma_hat, dt, True, scale):
            hi = dt
            break
        lo = dt
    else:
        return float(dt_top)
    if lo is None:
        raise ValueError(f"no stable timestep found for ω̂={omega_hat}, γ̂={gamma_hat}")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _jury_ok(omega_hat, gamma_hat, mid, True, scale):
            lo = mid
        else:
            hi = mid
    return float(lo)


def integrator_error(omega_hat: float, gamma_hat: float, dt_hat: float, corrected: bool = False) -> float:
    """Largest relative integrator error of k̂ and of α̂ at the drive frequency.

    max(|k̂_V/k̂ − 1|, |α̂_V/α̂ − 1|) with q̂_V from the time-discrete chain with the deck's
    coefficients (:func:`deck_coefficients`); α̂ is skipped when the exact α̂ vanishes
    (undamped chain below cut-off).  Corrected, it is round-off (~10⁻¹⁵).
    """
    kappa, gamma = deck_coefficients(omega_hat, gamma_hat, dt_hat, corrected)
    exact = complex(q_hat_lattice(omega_hat, gamma_hat))
    discrete = complex(q_hat_lattice_verlet(omega_hat, gamma, dt_hat, kappa))
    err = abs(discrete.real / exact.real - 1.0)
    if exact.imag > 0:
        err = max(err, abs(discrete.imag / exact.imag - 1.0))
    return err


@dataclass(frozen=True)
class TimestepPlan:
    """Timestep and sampling of a driven run.

    Attributes
    ----------
    dt_hat : float
        Timestep Δt̂ (units of √(m/κ)).
    steps_per_period : int
        Whole timesteps in one drive period 2π/ω̂.
    sample_every : int
        Steps between recorded frames; ``steps_per_period / samples_per_period``.
    samples_per_period : int
        Frames per drive period.
    error_estimate : float
        Integrator error |q̂_Verlet/q̂ − 1| at the chosen Δt̂.
    limited_by : str
        ``"stability"``, ``"accuracy"`` or ``"ceiling"`` (a packing: also ``"packing stability"``).
    dashpot_correction : bool
        Whether the deck's coefficients are the corrected ones (:func:`deck_coefficients`).
    kappa_deck, gamma_deck : float
        κ̂' (units of κ) and γ̂' (units of √(κm)) rendered into the deck at ``dt_hat``; the
        physical κ̂ = 1 and γ̂ are those of the run.
    """

    dt_hat: float
    steps_per_period: int
    sample_every: int
    samples_per_period: int
    error_estimate: float
    limited_by: str
    dashpot_correction: bool = False
    kappa_deck: float = 1.0
    gamma_deck: float = math.nan


def plan_timestep(omega_hat: float, gamma_hat: float, tolerance: float = 1e-3,
                  samples_per_period: int = 32, corrected: bool = True) -> TimestepPlan:
    """Choose Δt̂ for a chain driven at ω̂ with dashpot γ̂.

    Parameters
    ----------
    omega_hat : float
        Drive frequency ω̂ > 0 (the carrier frequency for a pulse).
    gamma_hat : float
        Dashpot γ̂ ≥ 0.
    tolerance : float
        Allowed relative integrator error on k̂ and α̂ at ω̂.
    samples_per_period : int
        Frames recorded per drive period.
    corrected : bool
        Render the corrected coefficients of :func:`analysis.theory.corrected_contact`
        (continuous drive; a pulse passes False).

    Returns
    -------
    TimestepPlan
    """
    if not omega_hat > 0:
        raise ValueError(f"omega_hat must be positive, got {omega_hat}")
    candidates = {
        "stability": STABILITY_SAFETY * jury_limit(omega_hat, gamma_hat, corrected),
        "ceiling": DT_HAT_CEILING_CORRECTED if corrected else DT_HAT_CEILING,
    }
    # The error grows monotonically with Δt̂ over the range of interest; bisect in log Δt̂.
    hi = min(candidates.values())
    if integrator_error(omega_hat, gamma_hat, hi, corrected) > tolerance:
        lo = hi * 1e-6
        for _ in range(80):
            mid = math.sqrt(lo * hi)
            if integrator_error(omega_hat, gamma_hat, mid, corrected) > tolerance:
                hi = mid
            else:
                lo = mid
        candidates["accuracy"] = lo
    limited_by = min(candidates, key=candidates.get)
    return timestep_from_limit(omega_hat, gamma_hat, candidates[limited_by], limited_by, samples_per_period,
                               corrected)


def timestep_from_limit(omega_hat: float, gamma_hat: float, dt_max: float, limited_by: str,
                        samples_per_period: int, corrected: bool) -> TimestepPlan:
    """The plan for the largest commensurate Δt̂ ≤ ``dt_max``, with the deck's coefficients at it."""
    period = 2.0 * math.pi / omega_hat
    n_samples = int(samples_per_period)
    sample_every = max(1, math.ceil(period / dt_max / n_samples))
    steps_per_period = sample_every * n_samples
    dt_hat = period / steps_per_period
    kappa, gamma = deck_coefficients(omega_hat, gamma_hat, dt_hat, corrected)
    return TimestepPlan(
        dt_hat=dt_hat,
        steps_per_period=steps_per_period,
        sample_every=sample_every,
        samples_per_period=n_samples,
        error_estimate=integrator_error(omega_hat, gamma_hat, dt_hat, corrected),
        limited_by=limited_by,
        dashpot_correction=bool(corrected),
        kappa_deck=kappa,
        gamma_deck=gamma,
    )
