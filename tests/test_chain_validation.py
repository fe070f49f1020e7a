"""LAMMPS chains against the exact lattice dispersion (the acceptance matrix: README, 'What is validated (1D chain)').

The matrix spans ω̂γ̂ from 10⁻² to 10², γ̂ from 0.01 to 100 and ω̂ up to 1.5.
Each point runs the production path (render → LAMMPS → extract), so this
checks the deck, the drive, the capture, the fit window and the fit together.

Two references are used:

* the exact continuous-time lattice relation (the physics).  Targets:
  k̂ within 1 % and α̂ within 2 % (continuous drive); 2 % and 5 % (pulse).
  The timestep rule bounds the integrator's share of the error at 0.1 %, so
  the rest of the budget is for extraction;
* the exact relation of the *time-discrete* chain LAMMPS integrates
  (:func:`analysis.theory.q_hat_lattice_verlet`).  Against it, the lock-in
  extraction is limited only by the steadiness criterion (10⁻³ between
  lock-in halves, at the far end of the window) and round-off; we require
  2·10⁻⁴, an order of magnitude inside the physics tolerance, so a
  regression in the extraction cannot hide inside the integrator error.
"""

from __future__ import annotations

import pytest

from analysis.results import load_run
from grainsound.chain.validation import CONTINUOUS_MATRIX, PULSE_MATRIX
from tests.conftest import make_run, run_points

pytestmark = pytest.mark.lammps


@pytest.fixture(scope="module")
def continuous_results(tmp_path_factory):
    base = tmp_path_factory.mktemp("continuous")
    runs = [make_run(w, g, "continuous") for w, g in CONTINUOUS_MATRIX]
    return {run.run_id: load_run(path) for run, path in zip(runs, run_points(runs, base).values())}


@pytest.fixture(scope="module")
def pulse_results(tmp_path_factory):
    base = tmp_path_factory.mktemp("pulse")
    runs = [make_run(w, g, "pulse") for w, g in PULSE_MATRIX]
    return {run.run_id: load_run(path) for run, path in zip(runs, run_points(runs, base).values())}


def test_matrix_spans_the_required_range():
    x = [w * g for w, g in CONTINUOUS_MATRIX]
    assert len(CONTINUOUS_MATRIX) >= 12
    assert min(x) <= 1e-2 and max(x) >= 1e2
    assert min(g for _, g in CONTINUOUS_MATRIX) <= 0.01 and max(g for _, g in CONTINUOUS_MATRIX) >= 100
    assert max(w for w, _ in CONTINUOUS_MATRIX) <= 1.5


@pytest.mark.parametrize("omega_hat,gamma_hat", CONTINUOUS_MATRIX)
def test_continuous_drive_matches_exact_lattice(continuous_results, omega_hat, gamma_hat):
    result = continuous_results[make_run(omega_hat, gamma_hat).run_id]
    fit, th = result.fit, result.theory
    assert fit["status"] == "ok"
    # "decays visibly": the fit window covers at least one e-fold of amplitude loss
    assert fit["alpha_hat"] * fit["n_fit"] >= 1.0, fit
    assert fit["k_hat"] == pytest.approx(th["k_hat_lattice"], rel=0.01)
    assert fit["alpha_hat"] == pytest.approx(th["alpha_hat_lattice"], rel=0.02)


@pytest.mark.parametrize("omega_hat,gamma_hat", CONTINUOUS_MATRIX)
def test_continuous_drive_matches_time_discrete_chain(continuous_results, omega_hat, gamma_hat):
    result = continuous_results[make_run(omega_hat, gamma_hat).run_id]
    fit, th = result.fit, result.theory
    assert fit["k_hat"] == pytest.approx(th["k_hat_verlet"], rel=2e-4)
    assert fit["alpha_hat"] == pytest.approx(th["alpha_hat_verlet"], rel=2e-4)


@pytest.mark.parametrize("omega_hat,gamma_hat", PULSE_MATRIX)
def test_pulse_drive_matches_exact_lattice(pulse_results, omega_hat, gamma_hat):
    result = pulse_results[make_run(omega_hat, gamma_hat, "pulse").run_id]
    fit, th = result.fit, result.theory
    assert 1.0 / th["alpha_hat_lattice"] > 20  # the regime the pulse target is stated for
    assert fit["status"] == "ok"
    assert fit["k_hat"] == pytest.approx(th["k_hat_lattice"], rel=0.02)
    assert fit["alpha_hat"] == pytest.approx(th["alpha_hat_lattice"], rel=0.05)
    # The spectral phase at the carrier is the exact transfer function: it must agree with the
    # time-discrete chain far better than the 2 % target (1e-5: round-off and record truncation).
    assert fit["k_hat"] == pytest.approx(th["k_hat_verlet"], rel=1e-5)


def test_pulse_group_speed_is_lattice_group_speed(pulse_results):
    from analysis.theory import group_speed_hat_lattice

    for (w, g) in PULSE_MATRIX:
        if w > 1.0:
            # Near the band edge v_g changes by ±7 % across the pulse's bandwidth (σ_ω/ω ≈ 0.053 at
            # ω̂ = 1.5), so "the" peak speed is not v_g at the carrier; no 2 % claim is made there.
            continue
        fit = pulse_results[make_run(w, g, "pulse").run_id].fit
        # Peak arrival tracks dω/dk, not ω/k; 2 % covers the drift of the peak in a dispersive,
        # damped chain (the spectrum is reshaped as it travels).
        assert fit["group_speed_hat"] == pytest.approx(float(group_speed_hat_lattice(w, g)), rel=0.02)
