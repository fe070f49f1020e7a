"""The effective 1D medium fit (analysis.effective_medium; docs/waves.md, 'Campaign')."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.effective_medium import effective_q, fit_effective_medium
from analysis.theory import q_hat_continuum, q_hat_lattice


def test_effective_chain_reduces_to_the_chain():
    w = np.array([0.1, 0.5, 1.0])
    assert np.allclose(effective_q(w, 1.0, 0.3, "lattice"), q_hat_lattice(w, 0.3), rtol=1e-14)
    assert np.allclose(effective_q(w, 1.0, 0.3, "continuum"), q_hat_continuum(w, 0.3), rtol=1e-14)


@pytest.mark.parametrize("model", ["continuum", "lattice"])
def test_recovers_known_parameters(model):
    """Noise-free data of an effective chain c = 0.7, τ = 2.5 at γ̂ = 1: recovered to 1e-6 (the
    optimizer's tolerance), γ_eff/γ = τ/γ̂ = 2.5, misfits at round-off."""
    w = np.geomspace(0.05, 1.0, 8)
    q = effective_q(w, 0.7, 2.5, model)
    fit = fit_effective_medium(w, q.real, q.imag, gamma_hat=1.0, model=model)
    assert fit.c_eff == pytest.approx(0.7, rel=1e-6)
    assert fit.tau_eff == pytest.approx(2.5, rel=1e-6)
    assert fit.gamma_ratio == pytest.approx(2.5, rel=1e-6)
    assert fit.kappa_eff == pytest.approx(0.49, rel=1e-6) and fit.gamma_eff == pytest.approx(2.5 * 0.49, rel=1e-6)
    assert fit.rms_k < 1e-8 and fit.rms_alpha < 1e-8


def test_noisy_data_give_errors_that_cover_the_truth():
    """2 % Gaussian noise on k̂ and α̂ (seeded): truth within 3 reported standard errors."""
    rng = np.random.default_rng(4)
    w = np.geomspace(0.05, 1.0, 12)
    q = effective_q(w, 0.8, 1.5)
    k = q.real * (1 + 0.02 * rng.standard_normal(len(w)))
    a = q.imag * (1 + 0.02 * rng.standard_normal(len(w)))
    fit = fit_effective_medium(w, k, a, gamma_hat=0.3, k_err=0.02 * q.real, alpha_err=0.02 * q.imag)
    assert abs(fit.c_eff - 0.8) < 3 * fit.c_eff_err
    assert abs(fit.tau_eff - 1.5) < 3 * fit.tau_eff_err
    assert fit.gamma_ratio == pytest.approx(fit.tau_eff / 0.3)
