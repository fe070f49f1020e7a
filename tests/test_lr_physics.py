"""analysis.lr_physics against analytic cases (pure numpy/scipy, < 2 s)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from analysis.linear_response import LinearSystem, chain_system, driven_response
from analysis.coherent import ensemble_fit, jackknife_ensemble_fit, slab_profile
from analysis.lr_physics import (TABLE_2_1, boson_peak_frequency, copies_for_length, excess_coordination,
                                 lammps_cost_estimate, physical_case, power_law_fit)
from analysis.theory import q_hat_lattice
from tests.test_linear_response import triangular_crystal


def test_power_law_fit_recovers_an_exact_power_law():
    x = np.geomspace(0.01, 1.0, 7)
    law = power_law_fit(x, 2.5 * x**3)
    # exact data: round-off only
    assert law.exponent == pytest.approx(3.0, abs=1e-12)
    assert law.prefactor == pytest.approx(2.5, rel=1e-12)
    assert law.exponent_stderr < 1e-10


def test_power_law_fit_error_matches_the_scatter():
    # 5 % log-normal noise on 8 points: the weighted error of n is σ/√(Σ(ln x − mean)²); over
    # 400 realisations the spread of n must match the reported error within 15 % (sampling error
    # of a standard deviation from 400 draws is 3.5 %, the χ² inflation adds a few %).
    rng = np.random.default_rng(4)
    x = np.geomspace(0.05, 0.5, 8)
    n_fit, n_err = [], []
    for _ in range(400):
        y = x**2 * np.exp(0.05 * rng.standard_normal(len(x)))
        law = power_law_fit(x, y, 0.05 * y)
        n_fit.append(law.exponent)
        n_err.append(law.exponent_stderr)
    assert np.std(n_fit) / np.mean(n_err) == pytest.approx(1.0, abs=0.15)
    assert np.mean(n_fit) == pytest.approx(2.0, abs=3 * np.std(n_fit) / math.sqrt(400))


def test_power_law_fit_drops_non_positive_points():
    law = power_law_fit([0.1, 0.2, 0.4, 0.8], [-1.0, 0.04, 0.16, 0.64])
    assert law.n_points == 3
    assert law.exponent == pytest.approx(2.0, abs=1e-12)


@pytest.mark.parametrize("dimension", [2, 3])
def test_boson_peak_of_a_known_reduced_density(dimension):
    # D(ω) ∝ ω^(D−1) · ω e^{−ω²/2}: the reduced DOS D/ω^(D−1) ∝ ω e^{−ω²/2} peaks at ω = 1 exactly.
    # D(ω) is then the chi distribution with D + 1 degrees of freedom; its 20 000 quantiles are a
    # noise-free "spectrum".  With 12 bins per decade (bin width 21 %) the 3-point parabola in
    # log-log locates the maximum of a smooth peak to a few % of a bin: tolerance 3 %.
    n = 20000
    w = stats.chi(dimension + 1).ppf((np.arange(n) + 0.5) / n)
    peak = boson_peak_frequency(w, dimension)
    assert peak.omega_star == pytest.approx(1.0, rel=0.03)
    # a Debye solid (D ∝ ω^(D−1) up to a cut-off) has a flat reduced DOS: its maximum sits at
    # no particular frequency, but the reduced DOS varies by < 10 % across the bins
    debye = stats.powerlaw(dimension).ppf((np.arange(n) + 0.5) / n)  # D(ω) ∝ ω^(D−1) on [0, 1]
    flat = boson_peak_frequency(debye, dimension, omega_min=0.3)  # ≥ 500 modes per bin
    inner = flat.reduced[1:-1]
    assert inner.max() / inner.min() < 1.1


def test_excess_coordination_of_crystals():
    # triangular crystal: Z = 6 exactly, ΔZ = 2; a chain with periodic images removed: Z = 2 per
    # bulk grain, but its end grains make it a 1D check of the counting (2(N−1)/N)
    pos, box, _, _, mass = triangular_crystal()
    crystal = LinearSystem.from_arrays(pos, np.ones(len(pos)), np.full(len(pos), mass), np.zeros(len(pos), int),
                                       box, [True, True])
    z, dz = excess_coordination(crystal)
    assert z == pytest.approx(6.0, abs=1e-12)
    assert dz == pytest.approx(2.0, abs=1e-12)


def test_slab_profile_and_ensemble_fit_of_plane_waves():
    # three "packings" carrying the same decaying plane wave plus incoherent parts that cancel in
    # the ensemble mean (+noise, −noise, 0): the ensemble fit recovers q exactly (round-off), while
    # each noisy one alone does not.
    rng = np.random.default_rng(1)
    q = 0.3 + 0.01j
    edges = np.arange(0.0, 100.0 + 1e-9, 0.5)
    x = np.sort(rng.uniform(0, 100, 4000))
    clean = np.exp(1j * q * x)
    noise = 0.3 * (rng.standard_normal(len(x)) + 1j * rng.standard_normal(len(x)))
    mask = np.ones(len(x), bool)
    profiles = [slab_profile(x, clean + s * noise, mask, edges) for s in (1.0, -1.0, 0.0)]
    fit = ensemble_fit(profiles, 0.5, 0.5)
    # the slab mean of e^{iqx} over randomly placed grains is e^{iq x̄} only to second order in the
    # spread: a relative amplitude error ~ (q·0.5)²/24 ≈ 1e-3 that varies from slab to slab, i.e. a
    # slope error ~ 1e-3·√12/(100·√200) ≈ 2.5e-6 absolute (2.5e-4 of α̂): tolerance 1e-3 of α̂
    assert fit.k_hat == pytest.approx(q.real, rel=1e-4)
    assert fit.alpha_hat == pytest.approx(q.imag, rel=1e-3)
    full, a_err, k_err = jackknife_ensemble_fit(profiles, 0.5, 0.5)
    assert full.alpha_hat == fit.alpha_hat
    # leaving one out breaks the cancellation: the jackknife error must see the noise
    assert a_err > 1e-4 and k_err > 1e-4


def test_ensemble_fit_on_the_chain_is_the_lattice_wavenumber():
    # one chain, one grain per slab: the lattice q̂/a (continuous time) to the fit's round-off
    system = chain_system(600, 0.1, dimension=2)
    omega, gamma = 0.4, 0.3
    response = driven_response(system, omega, gamma)
    x = system.positions[:, 0]
    a = 0.9
    edges = np.arange(0.5 * a, 100 * a, a)  # grains 1..99, 500 grains from the fixed end
    fit = ensemble_fit([slab_profile(x, response.x_amplitude, system.walls == 0, edges)], omega, a)
    q = complex(q_hat_lattice(omega, gamma)) / a
    # reflection from the fixed end: |e^{2iq̂(N−j)}| ≤ e^{−2·0.024·500} ~ 4e-11 (α̂ ≈ 0.024 per grain)
    assert fit.k_hat == pytest.approx(q.real, rel=1e-10)
    assert fit.alpha_hat == pytest.approx(q.imag, rel=1e-10)


def test_copies_for_length():
    assert copies_for_length(197.0, 10.0) == 1
    assert copies_for_length(197.0, 197.0) == 1
    assert copies_for_length(197.0, 197.1) == 2
    assert copies_for_length(100.0, 1000.0) == 10


def test_physical_case_table_2_1_scales():
    # γ̂ of Table 2.1: case 1 ≈ 39, case 2 ≈ 552 (≈ 40 and ≈ 550 in round numbers);
    # a wave ĉ = 1 at ω̂ maps to c = c₀ = d√(κ/m) and α̂ per d to α/d per metre.
    chain, curves = physical_case("case 1", [0.01], [0.01], [1e-3])
    assert chain.gamma_hat == pytest.approx(39.09, rel=1e-3)
    assert curves.speed_m_s[0] == pytest.approx(chain.c0, rel=1e-12)
    assert curves.alpha_np_per_m[0] == pytest.approx(1e-3 / 1e-4, rel=1e-12)
    chain2, _ = physical_case("case 2", [0.01], [0.01], [1e-3])
    assert chain2.gamma_hat == pytest.approx(552, rel=2e-3)
    assert TABLE_2_1["case 2"]["rho_fluid"] == 1000.0


def test_lammps_cost_estimate_counts_steps():
    # ω̂ = 1, γ̂ = 0.01: the uncorrected plan_timestep gives 128 steps per period (docs/timestep.md
    # table; the corrected dashpot's 32 would count the same way);
    # a channel with L/ĉ = 9 periods plus 3 + 2 + 4 periods lasts 18 periods = 2304 steps.
    period = 2 * math.pi
    from grainsound.common.timestep import plan_timestep

    step = plan_timestep(1.0, 0.01, 1e-3, corrected=False)
    cost = lammps_cost_estimate(1.0, step.dt_hat, 1000, 9 * period * 0.5, 0.5, 1e7, limited_by=step.limited_by)
    assert cost.n_steps == pytest.approx(18 * 128, abs=1)
    assert cost.atom_steps == pytest.approx(1000 * cost.n_steps)
    assert cost.seconds == pytest.approx(cost.atom_steps / 1e7)


def test_boson_peak_counting_error_is_the_spread_of_poisson_realisations():
    """Synthetic spectrum: a reduced DOS with a log-parabolic maximum at ω̂* = 0.05, its bin counts
    Poisson around their means (2·10⁴ in the top bin).  The spread of ω̂* over 300 independent
    realisations is the truth; the redraw of one realisation's counts estimates it, and over 20
    realisations its median must be within 20 % of the truth (measured: 1.04; a single realisation's
    estimate scatters by 0.9–1.3×, and by 0.5–1.8× at a tenth of the counts, where the largest bin
    changes between neighbours: one packing's error bar is itself uncertain by that much)."""
    import numpy as np

    from analysis.lr_physics import boson_peak_counting_error, boson_peak_from_counts

    edges = np.geomspace(0.01, 0.3, 13)
    centres = np.sqrt(edges[1:] * edges[:-1])
    mean = 2.0e4 * np.exp(-0.8 * np.log(centres / 0.05) ** 2) * centres * np.diff(edges) / (centres * np.diff(edges))[5]
    rng = np.random.default_rng(3)

    def star(count):
        return boson_peak_from_counts(edges, np.concatenate([[0.0], np.cumsum(count)]), 10**6, 2).omega_star

    truth = np.std([star(rng.poisson(mean)) for _ in range(300)], ddof=1)
    estimates = [boson_peak_counting_error(edges, np.concatenate([[0], np.cumsum(rng.poisson(mean))]), 10**6, 2,
                                           n_resamples=300, seed=i)[0] for i in range(20)]
    assert np.median(estimates) == pytest.approx(truth, rel=0.2)
    assert abs(star(rng.poisson(mean)) - 0.05) < 4 * truth  # the estimator itself is centred on ω̂*
