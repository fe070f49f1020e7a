"""The timestep rule: stability from the amplification matrix, accuracy from the discrete relation."""

import math

import numpy as np
import pytest

from grainsound.common.timestep import jury_limit, plan_timestep, stability_limit

GAMMAS = [0.0, 0.01, 1.0, 2.0, 40.0, 550.0]


def zone_boundary_growth(gamma_hat: float, dt_hat: float, n_steps: int = 4000) -> float:
    """Iterate LAMMPS' velocity Verlet for the q̂ = π mode (Laplacian eigenvalue −4) directly.

    u'' = −4u − 4γ̂ v with the dashpot on the half-step velocity, as in LAMMPS;
    returns |state| after n_steps from a unit start.  Independent of the closed form.
    """
    u, v_half = 1.0, 0.0
    force = -4.0 * u - 4.0 * gamma_hat * v_half
    for _ in range(n_steps):
        v_half = v_half + 0.5 * dt_hat * force   # (velocity at t) + half kick
        u = u + dt_hat * v_half
        force = -4.0 * u - 4.0 * gamma_hat * v_half
        v_half = v_half + 0.5 * dt_hat * force
        if not math.isfinite(u) or abs(u) > 1e12:
            return math.inf
    return math.hypot(u, v_half)


@pytest.mark.parametrize("gamma", GAMMAS)
def test_stability_limit_is_sharp(gamma):
    limit = stability_limit(gamma)
    assert zone_boundary_growth(gamma, 0.98 * limit) < 10.0
    assert zone_boundary_growth(gamma, 1.02 * limit) > 1e6


@pytest.mark.parametrize("omega", [0.01, 0.3, 1.5])
@pytest.mark.parametrize("gamma", GAMMAS)
def test_plan_is_stable_accurate_and_commensurate(omega, gamma):
    if gamma == 0 and omega >= 2:
        pytest.skip("no propagating wave")
    plan = plan_timestep(omega, gamma, tolerance=1e-3, samples_per_period=32)
    # the limit with the deck's (corrected) coefficients; uncorrected it is stability_limit(γ̂)
    assert plan.dt_hat <= 0.5 * jury_limit(omega, gamma, plan.dashpot_correction) * (1 + 1e-12)
    assert plan.error_estimate <= 1e-3
    assert plan.steps_per_period == plan.sample_every * 32
    assert plan.dt_hat * plan.steps_per_period == pytest.approx(2 * np.pi / omega, rel=1e-12)


def test_overdamped_physical_cases_have_a_real_timestep():
    # Thesis eq. 3.1 has no real value for γ̂ > 2; the rule covers Table 2.1's γ̂ ≈ 40 and 550.
    for gamma in (40.0, 550.0):
        plan = plan_timestep(1.0 / gamma, gamma)
        assert plan.limited_by == "stability"
        assert 0 < plan.dt_hat < 1.0 / (2 * gamma)
