"""The corrected dashpot (docs/timestep.md): deck coefficients κ̂', γ̂' for which LAMMPS' velocity
Verlet with the half-step-velocity dashpot is exact at the drive frequency.

References, each independent of the closed form it checks:

* the exact continuous-time lattice (:func:`analysis.theory.q_hat_lattice`) against the
  time-discrete chain with the corrected coefficients;
* the sparse linear solve (:mod:`analysis.linear_response`), continuous time with the true
  coefficients against its time-discrete variant with the corrected ones, grain by grain;
* a direct iteration of the integrator for the stiffest mode (stability).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.linear_response import chain_system, driven_response
from analysis.theory import corrected_contact, q_hat_lattice, q_hat_lattice_verlet
from grainsound.chain.plan import deck_variables, expand, plan_chain_run
from grainsound.chain.validation import validation_run
from grainsound.common.config import load_config
from grainsound.common.timestep import (STABILITY_SAFETY, integrator_error, jury_limit, plan_timestep,
                                 stability_limit)

OMEGAS = [1e-3, 0.05, 0.3, 0.9, 1.3, 1.9]
GAMMAS = [0.0, 0.01, 0.7, 1.0, 40.0, 552.0]
DTS = [1e-4, 1e-3, 0.0126, 0.05, 0.2]


def _grid():
    for w in OMEGAS:
        for g in GAMMAS:
            for dt in DTS:
                if g == 0 and w >= 2:
                    continue
                yield w, g, dt


@pytest.mark.parametrize("omega_hat", OMEGAS)
def test_corrected_chain_is_the_exact_lattice_at_the_drive_frequency(omega_hat):
    """(a) q̂ of the time-discrete chain with κ̂', γ̂' equals the exact lattice's, γ̂ up to 552 (overdamped)
    and Δt̂ up to 0.2.  Measured worst 5.6e-16; 1e-12 leaves room for the arcsin's round-off near
    the band edge, far below any Δt̂ effect (the uncorrected error at these points is 1e-8 … 0.1)."""
    for w, g, dt in _grid():
        if w != omega_hat:
            continue
        kappa, gamma = corrected_contact(w, g, dt)
        exact = complex(q_hat_lattice(w, g))
        corrected = complex(q_hat_lattice_verlet(w, gamma, dt, kappa))
        assert abs(corrected - exact) <= 1e-12 * abs(exact), (w, g, dt, corrected, exact)
        first_order = 0.5 * w * dt * min(w * g, 1.0)  # the uncorrected error's size
        if first_order > 1e-6:  # where the raw scheme is visibly off, the check can fail
            raw = complex(q_hat_lattice_verlet(w, g, dt))
            assert abs(raw - exact) > 0.1 * first_order * abs(exact)


@pytest.mark.parametrize("omega_hat,gamma_hat,dt_hat", [(0.3, 0.05, 0.05), (1.3, 0.7, 0.0378), (1.0, 1.0, 0.049),
                                                        (0.9, 40.0, 0.0062), (0.05, 552.0, 9e-4)])
def test_linear_solve_of_the_corrected_chain_matches_the_continuous_one(omega_hat, gamma_hat, dt_hat):
    """(a') Independent of q̂ closed forms: the sparse solve of the 60-grain chain (driven grain 0,
    fixed grain 59), time-discrete with κ̂', γ̂' against continuous-time with κ = 1, γ̂, grain by
    grain.  The solves are exact to ~1e-15 relative; 1e-11 of the drive covers the conditioning
    of the overdamped chain.  Without the correction the same comparison is off by > 1e-7 (4.6e-7 at γ̂ = 552, more elsewhere)."""
    kappa, gamma = corrected_contact(omega_hat, gamma_hat, dt_hat)
    exact = driven_response(chain_system(60), omega_hat, gamma_hat).x_amplitude
    corrected = driven_response(chain_system(60, kappa=kappa), omega_hat, gamma, dt_hat=dt_hat).x_amplitude
    raw = driven_response(chain_system(60), omega_hat, gamma_hat, dt_hat=dt_hat).x_amplitude
    assert np.max(np.abs(corrected - exact)) <= 1e-11
    assert np.max(np.abs(raw - exact)) > 1e-7


def _top_mode_growth(kappa: float, gamma: float, dt: float, n_steps: int = 4000) -> float:
    """Velocity Verlet for the q̂ = π mode (eigenvalue 4) with deck coefficients κ̂', γ̂', the dashpot
    on the half-step velocity as in LAMMPS; |state| after n_steps from a unit start."""
    u, v = 1.0, 0.0
    force = -4.0 * kappa * u
    for _ in range(n_steps):
        v += 0.5 * dt * force
        u += dt * v
        force = -4.0 * kappa * u - 4.0 * gamma * v
        v += 0.5 * dt * force
        if not math.isfinite(u) or abs(u) > 1e12:
            return math.inf
    return math.hypot(u, v)


@pytest.mark.parametrize("omega_hat,gamma_hat", [(0.3, 0.05), (1.3, 0.7), (1.0, 1.0), (1.3, 40.0), (0.3, 550.0)])
def test_corrected_jury_limit_is_sharp(omega_hat, gamma_hat):
    """The corrected coefficients move the stability limit (κ̂' < 1, γ̂' > γ̂); the limit the rule
    uses is found to ±2 % by iterating the scheme with the coefficients at that Δt̂."""
    limit = jury_limit(omega_hat, gamma_hat, corrected=True)
    below = corrected_contact(omega_hat, gamma_hat, 0.98 * limit)
    above = corrected_contact(omega_hat, gamma_hat, 1.02 * limit)
    assert _top_mode_growth(*below, 0.98 * limit) < 10.0
    assert _top_mode_growth(*above, 1.02 * limit) > 1e6
    assert jury_limit(omega_hat, gamma_hat, corrected=False) == stability_limit(gamma_hat)


@pytest.mark.parametrize("omega_hat", [0.01, 0.3, 0.9, 1.3, 1.9])
@pytest.mark.parametrize("gamma_hat", [0.0, 0.05, 0.7, 1.0, 40.0, 550.0])
def test_corrected_plan_is_stable_exact_and_never_finer_than_uncorrected(omega_hat, gamma_hat):
    if gamma_hat == 0 and omega_hat >= 2:
        pytest.skip("no propagating wave")
    plan = plan_timestep(omega_hat, gamma_hat, 1e-3, 32)
    old = plan_timestep(omega_hat, gamma_hat, 1e-3, 32, corrected=False)
    assert plan.dashpot_correction and not old.dashpot_correction
    assert (plan.kappa_deck, plan.gamma_deck) == corrected_contact(omega_hat, gamma_hat, plan.dt_hat)
    assert (old.kappa_deck, old.gamma_deck) == (1.0, gamma_hat)
    assert plan.dt_hat <= STABILITY_SAFETY * jury_limit(omega_hat, gamma_hat) * (1 + 1e-12)
    assert plan.kappa_deck > 0
    assert plan.error_estimate <= 1e-12
    assert old.error_estimate <= 1e-3
    assert integrator_error(omega_hat, gamma_hat, old.dt_hat, corrected=False) == old.error_estimate
    assert plan.steps_per_period <= old.steps_per_period
    if gamma_hat < 2:  # thesis eq. 3.1 exists: never more steps than it
        dt_31 = 0.002 * 2 * math.pi / math.sqrt(1 - gamma_hat**2 / 4)
        assert plan.steps_per_period <= 2 * math.pi / omega_hat / dt_31


def test_target_five_times_fewer_steps_near_the_crossover():
    """The corrected dashpot's target: ≥ 5× fewer steps per point at tolerance 1e-3 for ω̂γ̂ ≈ 1 (measured 14.8–21×)."""
    for w, g in [(0.9, 0.7), (1.3, 0.7), (1.0, 1.0), (0.5, 2.0)]:
        new = plan_timestep(w, g, 1e-3, 32).steps_per_period
        old = plan_timestep(w, g, 1e-3, 32, corrected=False).steps_per_period
        assert old >= 5 * new, (w, g, old, new)


def test_the_switch_and_the_rendered_coefficients(tmp_path):
    """Default on: the deck gets κ̂', γ̂' and the plan records both; off: κ = 1 and γ̂ as before.
    A pulse always runs uncorrected (the correction holds at one frequency)."""
    on = validation_run(1.3, 0.7)
    plan = plan_chain_run(on)
    values = deck_variables(on, plan)
    assert (values["kappa"], values["gamma"]) == corrected_contact(1.3, 0.7, plan.timestep.dt_hat)
    assert values["kappa"] < 1.0 and values["gamma"] > 0.7
    recorded = plan.as_dict()
    assert recorded["dashpot_correction"] and recorded["kappa_deck"] == values["kappa"]
    from dataclasses import replace
    off = replace(on, dashpot_correction=False)
    values_off = deck_variables(off)
    assert (values_off["kappa"], values_off["gamma"]) == (1.0, 0.7)
    pulse = deck_variables(replace(on, mode="pulse", n_grains=3000))
    assert (pulse["kappa"], pulse["gamma"]) == (1.0, 0.7)
    cfg = tmp_path / "c.yaml"
    cfg.write_text("name: t\nn_grains: 200\ntimestep: {dashpot_correction: false}\n"
                   "sweep: {omega_hat: [1.0], gamma_hat: [1.0]}\n")
    runs = expand(load_config(cfg))
    assert runs and not runs[0].dashpot_correction
    cfg.write_text("name: t\nn_grains: 200\nsweep: {omega_hat: [1.0], gamma_hat: [1.0]}\n")
    assert expand(load_config(cfg))[0].dashpot_correction
