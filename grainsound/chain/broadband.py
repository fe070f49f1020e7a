"""Broadband dispersion curves of the chain from a few pulse runs (docs/performance.md, 'Broadband pulses').

One pulse record gives q̂(ω̂) over a band (:func:`analysis.spectral.chain_spectral_ratio`), but the
band of one run is limited from both sides by the same trade-off:

* its **low edge** needs a record of about one period of the lowest frequency (measured on the
  chain: the band starts near ω̂ ≈ 2π/T for a record of T = N − 1 time units; the truncation probe
  and the 0.5 % certainty on α̂ ∝ ω̂² set it), so N ≈ T grains;
* its **high edge** needs the timestep that keeps the first-order dashpot error at the band's top
  within the tolerance (and a drive spectrum that reaches there: a one-cycle pulse at ω̂₀ is usable
  to about 2ω̂₀).

The cost N·T/Δt̂ of one pulse spanning 3 decades would be that of the longest record at the
finest step, about as much as the continuous run at the lowest frequency.  So a curve is split
into one pulse per decade (:func:`pulse_runs`), each with the record for its own bottom and the
timestep for its own top; the lowest decade costs the most, and still ≈ (T_cont/T_pulse)² less
than its continuous run (ramp, settling and lock-in: ≥ 10 periods against ≈ 2).

:func:`continuous_runs` gives the reference: one continuous run per curve frequency, sized by
:func:`grainsound.chain.plan.sized_chain` with the cap at the shortest chain that the continuous
schedule accepts (10 periods plus the fit's margin; an uncapped decay rule would ask for 10⁷
grains at ω̂ = 10⁻³), so it is a lower bound on that cost.

Units: ω̂ = ω√(m/κ), γ̂ = γ/√(κm), t̂ = t√(κ/m); atom-steps = grains × timesteps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grainsound.chain.plan import SETTLING_PERIODS, plan_chain_run
from grainsound.chain.spec import ChainRun
from grainsound.common.timestep import integrator_error, plan_timestep

__all__ = ["PulseBand", "curve_frequencies", "continuous_runs", "pulse_runs", "atom_steps",
           "RECORD_PERIODS", "CARRIER_FRACTION", "CONTINUOUS_MARGIN_GRAINS"]

#: A pulse's record lasts this many periods of the lowest frequency it must deliver (the measured
#: band edge is at about one; two leave the certainty test room).
RECORD_PERIODS = 2.0
#: Carrier ω̂₀ as a fraction of the top of the decade the pulse must deliver (one-cycle pulses are
#: usable to about 2ω̂₀).
CARRIER_FRACTION = 0.5
#: Continuous reference: grains beyond the schedule's ramp + settling + lock-in + one period.
CONTINUOUS_MARGIN_GRAINS = 60


@dataclass(frozen=True)
class PulseBand:
    """One pulse of a curve: the run and the decade [omega_lo, omega_hi] it must deliver."""

    run: ChainRun
    omega_lo: float
    omega_hi: float


def curve_frequencies(omega_min: float, omega_max: float, n_points: int = 20) -> np.ndarray:
    """n log-spaced ω̂ from ``omega_min`` to ``omega_max`` (the curve's points)."""
    return np.logspace(math.log10(omega_min), math.log10(omega_max), n_points)


def _run(omega_hat: float, gamma_hat: float, mode: str, n_grains: int, tolerance: float,
         amplitude: float = 1e-4) -> ChainRun:
    return ChainRun(name="broadband", n_grains=int(n_grains), overlap=0.1, omega_hat=float(omega_hat),
                    gamma_hat=float(gamma_hat), mode=mode, amplitude=float(amplitude), ramp_periods=3, lockin_periods=4,
                    pulse_cycles=1.0, pulse_peak_factor=3.0, samples_per_period=32, tolerance=float(tolerance))


def continuous_runs(omegas, gamma_hat: float, tolerance: float = 1e-3) -> list[ChainRun]:
    """One continuous run per ω̂, capped at the shortest chain the continuous schedule accepts."""
    runs = []
    for w in omegas:
        period = 2 * math.pi / w
        cap = int(math.ceil((3 + SETTLING_PERIODS + 4 + 1) * period)) + CONTINUOUS_MARGIN_GRAINS
        runs.append(_run(w, gamma_hat, "continuous", cap, tolerance))
    return runs


def pulse_runs(omega_min: float, omega_max: float, gamma_hat: float, tolerance: float = 1e-3,
               decades_per_pulse: float = 1.0, amplitude: float = 1e-4) -> list[PulseBand]:
    """Pulses covering [omega_min, omega_max], ``decades_per_pulse`` each.

    Each pulse: carrier ``CARRIER_FRACTION``·ω̂_hi, N = 1 + ``RECORD_PERIODS``·2π/ω̂_lo grains (the
    run lasts N − 1), and the timestep tolerance at the carrier chosen so that the integrator error
    at ω̂_hi is within ``tolerance`` (the chain's plan sets Δt̂ at the carrier;
    :func:`grainsound.common.timestep.integrator_error` grows with ω̂).  ``amplitude`` A/d: the chain with
    closed Hookean contacts is exactly linear, so A only sets the signal against the round-off floor
    (a larger A lowers the band's bottom, where α̂ ∝ ω̂² is small over the receivers' span).
    """
    n = max(1, int(math.ceil(math.log10(omega_max / omega_min) / decades_per_pulse - 1e-9)))
    edges = np.logspace(math.log10(omega_min), math.log10(omega_max), n + 1)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        carrier = CARRIER_FRACTION * hi
        grains = int(math.ceil(RECORD_PERIODS * 2 * math.pi / lo)) + 1
        dt_top = plan_timestep(float(hi), gamma_hat, tolerance).dt_hat
        tol = min(tolerance, max(1e-6, integrator_error(carrier, gamma_hat, dt_top)))
        out.append(PulseBand(run=_run(carrier, gamma_hat, "pulse", grains, tol, amplitude), omega_lo=float(lo),
                             omega_hi=float(hi)))
    return out


def atom_steps(run: ChainRun) -> int:
    """Grains × timesteps of ``run`` as planned."""
    plan = plan_chain_run(run)
    return int(plan.n_grains) * int(plan.n_steps)
