"""Performance (docs/performance.md, 'What changed'): per-point chain size and sampled health sums.

* The sizing rule (:func:`grainsound.chain.plan.sized_chain`): n_grains is an upper bound, the plan
  records the simulated N and why, the deck simulates exactly that N.
* The 9-point performance sweep (``config/perf_sweep.yaml``) at its sized N, through the production
  steps: the same tolerances as the validation matrix (k̂ 1 %, α̂ 2 % against the exact lattice;
  2·10⁻⁴ against the time-discrete chain), the fit window ended by the signal well inside the
  chain, and the energy balance at the unchanged 10⁻⁶.
* The boundary term of the sampled sums (:func:`analysis.health.strided_sum_correction`) on a
  synthetic smooth-start, periodic-end signal, against the exact step sum.
* ``-m slow``: the validation matrix itself sized by the rule from an upper bound of 3000.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from analysis.chain_fit import MAX_REFLECTION
from analysis.health import ENERGY_RTOL, strided_sum_correction
from analysis.results import load_run
from grainsound.chain.plan import deck_variables, plan_chain_run, sized_chain
from grainsound.chain.validation import CONTINUOUS_MATRIX
from tests.conftest import PROJECT, make_run, run_points

PERF = yaml.safe_load((PROJECT / "config" / "perf_sweep.yaml").read_text())
PERF_POINTS = [(w, g) for w in PERF["sweep"]["omega_hat"] for g in PERF["sweep"]["gamma_hat"]]


def _perf_run(omega_hat, gamma_hat, cap=None):
    return dataclasses.replace(make_run(omega_hat, gamma_hat), n_grains=cap or int(PERF["n_grains"]))


def test_n_grains_is_an_upper_bound_and_the_plan_says_why():
    for w, g in PERF_POINTS:
        run = _perf_run(w, g)
        plan = plan_chain_run(run)
        n, reason = sized_chain(run)
        assert plan.n_grains == n <= run.n_grains
        assert plan.as_dict()["n_grains"] == n and plan.as_dict()["n_grains_reason"] == reason
        assert deck_variables(run, plan)["n_grains"] == n
        assert plan.duration <= n - 1 + 1e-9          # the light cone: no reflection returns
        assert plan.n_steps % plan.health_every == 0 and plan.health_every == plan.timestep.sample_every
    # the weakly damped point needs more than the cap: it keeps all 2500 grains
    assert plan_chain_run(_perf_run(0.3, 0.05)).n_grains == 2500
    assert plan_chain_run(_perf_run(1.3, 0.7)).n_grains < 200
    # undamped and pulse runs keep the configured N
    assert sized_chain(make_run(0.5, 0.0, n_grains=300)) == (300, "configured (no decay: light cone)")
    assert sized_chain(make_run(0.5, 0.2, mode="pulse", n_grains=700))[0] == 700
    assert plan_chain_run(make_run(0.5, 0.2, mode="pulse", n_grains=700)).health_every == 1


def test_boundary_term_of_the_sampled_sum_is_exact_for_a_periodic_end():
    period, k = 32 * 13, 13
    n = np.arange(0, 40 * period + 1)
    ramp_end = 3 * period
    r = np.where(n < ramp_end, np.sin(np.pi * n / (2 * ramp_end)) ** 2, 1.0)
    theta = 2 * np.pi / period
    # a dashpot loss D^n: quadratic in the ramped drive (harmonics 0 and 2ω); the ramp's kink in r''
    # at 3 periods is what is left (W's preload share, first harmonic, is taken out exactly by the
    # health code, never through this term)
    g = r**2 * (0.7 + 0.3 * np.cos(2 * theta * n + 0.4)) * 1e-9
    exact = g[1:].sum()
    steps = n[k::k]
    sampled = k * g[k::k].sum()
    corrected = sampled + strided_sum_correction(steps, g[k::k], k, period)
    assert abs(sampled / exact - 1) > 1e-4                         # the plain rectangle rule is not enough
    assert corrected == pytest.approx(exact, rel=1e-8)
    assert strided_sum_correction(steps, g[k::k], 1, period) == 0.0



@pytest.fixture(scope="module")
def perf_results(tmp_path_factory):
    runs = [_perf_run(w, g) for w, g in PERF_POINTS]
    paths = run_points(runs, tmp_path_factory.mktemp("perf"))
    return {run.run_id: load_run(paths[run.run_id]) for run in runs}


@pytest.mark.lammps
@pytest.mark.parametrize("omega_hat,gamma_hat", PERF_POINTS)
def test_perf_sweep_point_matches_the_exact_lattice(perf_results, omega_hat, gamma_hat):
    result = perf_results[_perf_run(omega_hat, gamma_hat).run_id]
    fit, th, plan, h = result.fit, result.theory, result.plan, result.health
    assert fit["status"] == "ok"
    assert fit["alpha_hat"] * fit["n_fit"] >= 1.0
    assert fit["k_hat"] == pytest.approx(th["k_hat_lattice"], rel=0.01)
    assert fit["alpha_hat"] == pytest.approx(th["alpha_hat_lattice"], rel=0.02)
    assert fit["k_hat"] == pytest.approx(th["k_hat_verlet"], rel=2e-4)
    assert fit["alpha_hat"] == pytest.approx(th["alpha_hat_verlet"], rel=2e-4)
    # the window is chosen by the signal (noise floor / steadiness), not by the end of the shortened
    # chain: it ends more than the extraction's reflection distance before the far end
    if plan["n_grains"] < 2500:
        alpha = th["alpha_hat_lattice"]
        assert fit["j_last"] < plan["n_grains"] - 1 - math.log(1 / MAX_REFLECTION) / (2 * alpha)
    assert h["energy_ok"] and h["valid"] and h["energy_residual"] < ENERGY_RTOL
    assert h["contacts_opened"] == 0


@pytest.fixture(scope="module")
def sized_matrix_results(tmp_path_factory):
    runs = [_perf_run(w, g, cap=3000) for w, g in CONTINUOUS_MATRIX]
    paths = run_points(runs, tmp_path_factory.mktemp("sized_matrix"))
    return {run.run_id: load_run(paths[run.run_id]) for run in runs}


@pytest.mark.lammps
@pytest.mark.slow
@pytest.mark.parametrize("omega_hat,gamma_hat", CONTINUOUS_MATRIX)
def test_validation_matrix_sized_by_the_rule(sized_matrix_results, omega_hat, gamma_hat):
    result = sized_matrix_results[_perf_run(omega_hat, gamma_hat, cap=3000).run_id]
    fit, th, h = result.fit, result.theory, result.health
    assert fit["status"] == "ok"
    assert fit["k_hat"] == pytest.approx(th["k_hat_lattice"], rel=0.01)
    assert fit["alpha_hat"] == pytest.approx(th["alpha_hat_lattice"], rel=0.02)
    assert fit["k_hat"] == pytest.approx(th["k_hat_verlet"], rel=2e-4)
    assert fit["alpha_hat"] == pytest.approx(th["alpha_hat_verlet"], rel=2e-4)
    assert h["energy_ok"] and h["valid"]
