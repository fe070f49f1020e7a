"""What an ensemble-coherent campaign shows (analysis.coherent_campaign, analysis.theory): the
Kelvin–Voigt and lattice crossovers of the attenuation slope against brute-force roots, the crossover
estimator on exact curves, the halves test of the jackknife errors on synthetic ensembles of known
spread (and its negative control), and the crossover's jackknife error against a Monte Carlo spread."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from analysis.coherent import Realisation, coherent_table, ensemble_fit, slab_profile
from analysis.coherent_campaign import (agreement_fraction, crossover_table, expected_agreement, halves_agreement,
                                        point_ensembles, seeds_needed, slope_crossover)
from analysis.theory import (CROSSOVER_SLOPE, attenuation_slope_continuum, attenuation_slope_lattice,
                             q_hat_continuum, q_hat_lattice, slope_crossover_continuum, slope_crossover_lattice)


def _numerical_slope(q_of_omega, omega, rel=1e-5):
    """Central difference of ln Im q̂ in ln ω̂ (truncation ~rel², round-off ~1e-16/rel: ~1e-10)."""
    up, down = np.imag(q_of_omega(omega * (1 + rel))), np.imag(q_of_omega(omega * (1 - rel)))
    return (np.log(up) - np.log(down)) / (np.log1p(rel) - np.log1p(-rel))


@pytest.mark.parametrize("gamma_hat", [0.1, 1.0, 7.0])
def test_kelvin_voigt_crossover_is_a_pure_number_in_omega_gamma(gamma_hat):
    """The slope of α̂ = Im ω̂/√(1 − iω̂γ̂) at fixed γ̂ is ½ + 1/(2s) + 1/s² (s = √(1 + ω̂²γ̂²)); it falls
    through 5/4 at ω̂γ̂ = √(5 + 2√13)/3 whatever γ̂.  Brute force: a finite-difference slope of the
    complex square root itself, its root found by Brent to 1e-13; the two agree to 1e-6 (the finite
    difference's own error is ~1e-10)."""
    def slope(omega):
        return _numerical_slope(lambda w: q_hat_continuum(w, gamma_hat), omega)

    x = np.geomspace(1e-3, 1e3, 25)
    np.testing.assert_allclose(attenuation_slope_continuum(x), slope(x / gamma_hat), rtol=1e-8)
    brute = brentq(lambda w: slope(w) - CROSSOVER_SLOPE, 0.1 / gamma_hat, 10.0 / gamma_hat, xtol=1e-15, rtol=1e-13)
    assert brute * gamma_hat == pytest.approx(slope_crossover_continuum(), rel=1e-6)
    assert slope_crossover_continuum() == pytest.approx(math.sqrt(5 + 2 * math.sqrt(13)) / 3, rel=1e-14)
    assert attenuation_slope_continuum(0.0) == 2.0 and attenuation_slope_continuum(1e8) == pytest.approx(0.5)


def test_lattice_slope_and_crossover():
    """The exact lattice's analytic slope against a finite difference of q̂_lattice (1e-8: the
    difference's error ~1e-10); its crossover is a root of the slope; at strong damping (γ̂ = 100,
    |q̂| ≈ 0.012 at the crossover, lattice corrections ~|q̂|²/24 ≈ 6e-6) it is the continuum's within
    1e-4; at weak damping the band edge first steepens α̂ (slope > 2 at ω̂ = 1.9) and the crossing lies
    above ω̂ = 2, in the evanescent zone."""
    for g in (0.1, 0.3, 1.0, 5.0):
        w = np.geomspace(0.01, 10.0, 31)
        np.testing.assert_allclose(attenuation_slope_lattice(w, g),
                                   _numerical_slope(lambda o: q_hat_lattice(o, g), w), rtol=1e-8)
    for g in (0.1, 0.3, 1.0):
        w_star = slope_crossover_lattice(g)
        assert float(attenuation_slope_lattice(w_star, g)) == pytest.approx(CROSSOVER_SLOPE, abs=1e-10)
    assert slope_crossover_lattice(100.0) * 100.0 == pytest.approx(slope_crossover_continuum(), rel=1e-4)
    assert float(attenuation_slope_lattice(1.9, 0.1)) > 2.0 and slope_crossover_lattice(0.1) > 2.0
    print({g: slope_crossover_lattice(g) * g for g in (0.1, 0.3, 1.0)})


def test_crossover_estimator_on_exact_curves():
    """The secant estimator on the exact Kelvin–Voigt α̂(ω̂): on a 1 % grid it must find the analytic
    crossover within 1e-4 (its error is O(h²), h = 0.01); on the campaign's nine frequencies at
    γ̂ = 1 (h = ln 1.4 … ln 2) its bias (6e-4 measured: the secant's and the interpolation's O(h²)
    errors partly cancel) must stay below 0.5 %, ten times below the 5 % jackknife errors a campaign
    reaches, so that the grid never matters.  A pure ω̂² law crosses above the range, a ω̂^½ law below."""
    dense = np.geomspace(0.05, 20.0, 600)
    found = slope_crossover(dense, np.imag(q_hat_continuum(dense, 1.0)))
    assert found.status == "ok" and found.omega_star == pytest.approx(slope_crossover_continuum(), rel=1e-4)
    campaign = np.array([0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0])
    coarse = slope_crossover(campaign, np.imag(q_hat_continuum(campaign, 1.0)))
    print(f"campaign grid: ω̂γ̂* = {coarse.omega_star:.4f} against {slope_crossover_continuum():.4f}")
    assert coarse.omega_star == pytest.approx(slope_crossover_continuum(), rel=5e-3)
    assert "higher" in slope_crossover(campaign, campaign ** 2).status
    assert "lower" in slope_crossover(campaign, campaign ** 0.5).status
    # secant slopes 2, 1, 2, 2, 1, ½, ½, ½ by construction: two falls through 1.25, the last between the
    # midpoints √(0.3·0.5) and √(0.5·0.7), three quarters of the way in ln ω̂ ((2 − 1.25)/(2 − 1))
    slopes = np.array([2.0, 1.0, 2.0, 2.0, 1.0, 0.5, 0.5, 0.5])
    wiggle = np.exp(np.r_[0.0, np.cumsum(slopes * np.diff(np.log(campaign)))])
    dip = slope_crossover(campaign, wiggle)
    assert dip.status == "ok, the last of 2 crossings"
    np.testing.assert_allclose(dip.slopes, slopes, rtol=1e-12)
    lo, hi = math.log(math.sqrt(0.3 * 0.5)), math.log(math.sqrt(0.5 * 0.7))
    assert dip.omega_star == pytest.approx(math.exp(lo + 0.75 * (hi - lo)), rel=1e-12)
    assert math.isnan(slope_crossover(campaign[:2], campaign[:2]).omega_star)


# ------------------------------------------------------------------------------ synthetic ensembles
def _realisations(point, alphas, k, slabs=30):
    """Packings with plane waves e^{(ik − α_s)x}, one "grain" per 1 d slab (the slab means are the field)."""
    x = np.arange(slabs) + 0.5
    ones = np.ones(slabs, bool)
    return [Realisation(point=point, seed=s + 1, x=x, amplitude=np.exp((1j * k - a) * x), mask=ones,
                        x_start=0.0, x_end=float(slabs), slab_width=1.0) for s, a in enumerate(alphas)]


def test_halves_agree_at_the_rate_correct_errors_give():
    """200 points, 12 packings each whose coherent α̂ scatters as a Gaussian of known spread: the two
    halves (6 seeds each) must agree within two combined jackknife errors at the pooled-t rate
    P(|t₁₀| ≤ 2) = 0.927 (not 0.954: the errors are estimated from 6 seeds), within three binomial
    standard deviations √(p(1 − p)/200) = 1.8 %.  Negative control: the same points with the second
    half's α̂ shifted by three combined errors agree at far less than 90 %."""
    rng = np.random.default_rng(7)
    alpha, sigma, k, n = 0.08, 0.004, 0.5, 12
    runs, shifted = [], []
    shift = 3.0 * math.sqrt(2.0) * sigma / math.sqrt(n / 2)
    for i in range(200):
        point = (2, "linear", 0.01, 0.5, float(i))
        alphas = alpha + sigma * rng.standard_normal(n)
        runs += _realisations(point, alphas, k)
        shifted += _realisations(point, alphas + shift * (np.arange(n) % 2), k)
    halves = halves_agreement(point_ensembles(runs))
    agree, compared, fraction = agreement_fraction(halves)
    expected = expected_agreement(n // 2)
    print(f"agree {agree}/{compared} = {fraction:.3f}, expected {expected:.3f}")
    assert compared == 200 and expected == pytest.approx(0.9266, abs=1e-3)
    assert abs(fraction - expected) <= 3 * math.sqrt(expected * (1 - expected) / compared)
    assert expected_agreement(10 ** 6) == pytest.approx(0.9545, abs=1e-4)
    # no incoherent floor here, so every window is every slab: a common window changes nothing
    common = halves_agreement(point_ensembles(runs[:12 * 20]), window="common")
    np.testing.assert_allclose(common[["alpha_a", "alpha_b", "alpha_a_err", "alpha_b_err"]].to_numpy(float),
                               halves.iloc[:20][["alpha_a", "alpha_b", "alpha_a_err", "alpha_b_err"]].to_numpy(float),
                               rtol=1e-12)
    control = agreement_fraction(halves_agreement(point_ensembles(shifted)))[2]
    print(f"negative control (second half shifted by 3σ): {control:.3f}")
    assert control < 0.6


def test_crossover_jackknife_error_matches_the_spread_over_draws():
    """A Kelvin–Voigt curve (γ̂ = 1, c = 1.5) at six frequencies, 12 packings per point whose α̂ carry a
    per-packing factor f = 1 + 0.05ξ (ξ Gaussian, the same packing at every ω̂, as real packings are):
    over 40 independent draws the crossover ω̂γ̂* scatters by σ_MC; the mean jackknife error must
    match σ_MC within 3 × its own sampling error (1/√(2·39) = 11 %, so 35 %).  The mean ω̂γ̂* must be
    the infinite ensemble's within 3σ_MC/√40: its coherent field is ⟨e^{−αfx}⟩ = e^{−αx + α²σ²x²/2}
    exactly (the Gaussian's generating function), whose fitted decay is not α — averaging packings
    that decay at different rates bends ln|⟨Z⟩| (a real property of the coherent wave, which moves
    ω̂γ̂* from the noiseless 1.165 to 1.09 here).  The chain columns are the theory functions' values."""
    rng = np.random.default_rng(3)
    omegas, gamma, c, n, spread_f, slabs = np.array([0.3, 0.5, 0.7, 1.0, 1.4, 2.0]), 1.0, 1.5, 12, 0.05, 40
    q = q_hat_continuum(omegas, gamma) / c
    x = np.arange(slabs) + 0.5
    infinite = [ensemble_fit([slab_profile(x, np.exp((1j * qq.real - qq.imag) * x + (qq.imag * spread_f * x) ** 2 / 2),
                                           np.ones(slabs, bool), np.arange(slabs + 1.0))], float(w), 1.0).alpha_hat
                for w, qq in zip(omegas, q)]
    reference = slope_crossover(omegas, infinite).omega_star * gamma
    stars, errors, windows = [], [], []
    for _ in range(40):
        factors = 1.0 + spread_f * rng.standard_normal(n)
        runs = []
        for w, qq in zip(omegas, q):
            # 40 slabs: one wavelength at ω̂ = 0.3 (2π/k̂ = 32 d), as the window criterion needs
            runs += _realisations((2, "linear", 0.01, float(w), gamma), qq.imag * factors, qq.real, slabs=slabs)
        row = crossover_table(point_ensembles(runs)).iloc[0]
        windows.append(int(row["coherent_slabs_min"]))
        assert row["n_points"] == len(omegas), "every synthetic point must be reliable"
        stars.append(row["omega_gamma_star"])
        errors.append(row["omega_gamma_star_err"])
    spread = float(np.std(stars, ddof=1))
    print(f"shortest coherent window per draw: {sorted(windows)}")
    # the reference is fitted over every slab: the coherent window must (nearly always) reach the end
    assert np.mean(np.array(windows) == slabs) >= 0.9
    print(f"ω̂γ̂* = {np.mean(stars):.4f} (infinite ensemble {reference:.4f}, noiseless "
          f"{slope_crossover(omegas, q.imag).omega_star:.4f}), σ_MC = {spread:.4f}, "
          f"mean jackknife {np.mean(errors):.4f}")
    assert np.mean(errors) == pytest.approx(spread, rel=0.35)
    assert abs(np.mean(stars) - reference) < 3 * spread / math.sqrt(40)
    assert row["continuum_omega_gamma_star"] == pytest.approx(slope_crossover_continuum())
    assert row["chain_omega_gamma_star"] == pytest.approx(slope_crossover_lattice(gamma) * gamma)


def test_seeds_needed_scale_as_the_squared_relative_error():
    """A point reliable but for α̂ at 20 % error needs (20/10)² = 4 times its seeds; a window failure
    gets no estimate; a reliable point needs no more than it has.  The table is coherent_table's."""
    rng = np.random.default_rng(1)
    runs = _realisations((2, "linear", 0.01, 0.5, 1.0), 0.08 + 0.004 * rng.standard_normal(8), 0.5)
    table, _ = coherent_table(runs)
    row = table.iloc[0]
    assert row["reliable"], row["reason"]
    assert seeds_needed(table)[0] == 8
    fake = table.assign(alpha_hat_err=0.2 * table["alpha_hat"], reliable=False, reason="α̂ = 0.08 ± 0.016: …")
    assert seeds_needed(fake)[0] == 32
    assert math.isnan(seeds_needed(fake.assign(reason="window 3 d holds less …"))[0])


def test_campaign_figures_draw_the_data_and_the_crossover():
    """The notebook-callable panels: reliable points drawn with their errors, the crossover as a
    vertical line at ω̂*, ĉ/c_L scaled by the given c_L, and the coherent fraction |⟨Z⟩|²/⟨|Z|²⟩."""
    import pandas as pd

    from analysis.figures import coherent_campaign_figure, plot_coherent_attenuation, plot_coherent_fraction

    rng = np.random.default_rng(2)
    runs = []
    for w in (0.3, 0.5, 0.7, 1.0):
        q = q_hat_continuum(w, 1.0) / 1.5
        runs += _realisations((2, "linear", 0.01, w, 1.0), q.imag * (1 + 0.03 * rng.standard_normal(6)), q.real,
                              slabs=40)
    table, profiles = coherent_table(runs)
    assert table["reliable"].all()
    crossover = pd.DataFrame([{"pressure": 0.01, "gamma_hat": 1.0, "omega_star": 0.8, "omega_star_err": 0.05,
                               "omega_gamma_star": 0.8, "omega_gamma_star_err": 0.05}])
    ax = plot_coherent_attenuation(table, 0.01, crossover)
    x, y = ax.lines[0].get_data()
    np.testing.assert_allclose(np.asarray(y, float), table.sort_values("omega_hat")["alpha_hat"], rtol=1e-12)
    assert any(len(line.get_xdata()) == 2 and np.allclose(np.asarray(line.get_xdata(), float), 0.8)
               for line in ax.lines)
    fig = coherent_campaign_figure(table, c_l={0.01: 0.5}, quantity="speed")
    x, y = fig.axes[0].lines[0].get_data()
    np.testing.assert_allclose(np.asarray(y, float), table.sort_values("omega_hat")["c_hat"] / 0.5, rtol=1e-12)
    ax = plot_coherent_fraction(profiles, {"pressure": 0.01, "omega_hat": 0.5, "gamma_hat": 1.0})
    x, y = ax.lines[0].get_data()
    point = profiles[profiles["omega_hat"] == 0.5]
    np.testing.assert_allclose(np.asarray(y, float), point["coherent_intensity"] / point["total_intensity"], rtol=1e-12)


def test_point_reflection_is_measured_only_where_an_echo_could_reach_the_window():
    """Packings with a layer 10 d past the window (x_e = 40 d, window [0, 30)): totally reflected, a
    wave decaying at α̂ = 0.3 would return e^{−2·0.3·10} = 2.5e-3 of itself to the window's end
    (above 1e-3: measured), at α̂ = 0.5 e^{−10} = 4.5e-5 (not measured).  No reflection in the fields:
    the measured coherent reflection is zero to round-off; the runs' own estimate is carried (the largest)."""
    point = (2, "linear", 0.01, 0.5, 0.3)
    for alpha, measured in ((0.3, True), (0.5, False)):
        runs = [replace(r, x=np.arange(40) + 0.5, amplitude=np.exp((1j * 0.4 - alpha) * (np.arange(40) + 0.5)),
                        mask=np.ones(40, bool), x_end=30.0, x_entrance=40.0, layer_reflection=1e-3 * r.seed)
                for r in _realisations(point, [alpha] * 6, 0.4, slabs=40)]
        table, _ = coherent_table(runs)
        row = table.iloc[0]
        assert row["reflection_layer"] == pytest.approx(6e-3)
        if measured:
            assert row["reflection_status"] == "ok" and row["reflection_coherent"] < 1e-10
        else:
            assert row["reflection_status"].startswith("not measured") and math.isnan(row["reflection_coherent"])
