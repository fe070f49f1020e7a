"""The chain's acceptance matrix and the run sizing used to validate it against the exact lattice.

The tests (``tests/test_chain_validation.py``) and the scripts that reproduce the
documented numbers (``scripts/studies/validation_matrix.py``, ``scripts/benchmarks/chain.py``,
``scripts/studies/energy_balance.py``) share these definitions, so a number in the docs is
measured on exactly the points the tests check.
"""

from __future__ import annotations

import math

from analysis.theory import q_hat_lattice
from grainsound.chain.spec import ChainRun

__all__ = ["CONTINUOUS_MATRIX", "PULSE_MATRIX", "chain_length", "validation_run"]

#: (ω̂, γ̂): ω̂γ̂ = 0.01 … 100, γ̂ = 0.01 … 100, ω̂ ≤ 1.5.
CONTINUOUS_MATRIX = [
    (1.0, 0.01), (1.5, 0.02), (1.2, 0.05), (0.1, 1.0), (0.5, 0.2), (1.0, 0.3), (0.5, 2.0),
    (1.5, 1.0), (0.3, 10.0), (1.0, 10.0), (0.2, 50.0), (0.3, 100.0), (1.0, 100.0),
]
#: Pulse points whose decay length 1/α̂ exceeds ~20 grains.
PULSE_MATRIX = [(1.0, 0.01), (1.5, 0.02), (0.5, 0.2), (0.8, 0.1), (0.5, 0.3), (0.3, 0.5)]


def chain_length(omega_hat: float, gamma_hat: float, mode: str) -> int:
    """A chain long enough for the drive schedule and for ≥ 3 e-folds of decay (capped at 3000)."""
    period = 2 * math.pi / omega_hat
    alpha = complex(q_hat_lattice(omega_hat, gamma_hat)).imag
    if mode == "continuous":
        schedule = (3 + 4 + 2) * period * 1.15 + 2     # ramp + lock-in + settling, plus margin
        # 3 e-folds to fit, plus ln(1e4)/(2α̂) grains that the extraction leaves out near the
        # fixed end when the steady-state reflection could exceed 1e-4 of the outgoing wave.
        decay = (3.0 + 4.7) / alpha + 10 if alpha > 0 else 0
    else:
        schedule = 2 * 4 * 5 * period + 20 / 0.8 + 2  # the whole pulse plus 20 grains
        decay = 3.0 / alpha + 8 * 5 * period if alpha > 0 else 0
    return int(min(max(schedule, decay, 60), 3000))


def validation_run(omega_hat: float, gamma_hat: float, mode: str = "continuous", n_grains: int | None = None,
                   amplitude: float = 1e-4) -> ChainRun:
    """The run the validation uses at (ω̂, γ̂): the demo's drive settings, sized by :func:`chain_length`."""
    return ChainRun(name="test", n_grains=n_grains or chain_length(omega_hat, gamma_hat, mode), overlap=0.1,
                    omega_hat=omega_hat, gamma_hat=gamma_hat, mode=mode, amplitude=amplitude,
                    ramp_periods=3, lockin_periods=4, pulse_cycles=5.0, pulse_peak_factor=4.0,
                    samples_per_period=32, tolerance=1e-3)
