"""Physical-unit mapping of the granular chain against thesis §2.2 and Table 2.1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.nondim import ChainScales
from analysis.physical import (
    DB_PER_NEPER,
    PhysicalChain,
    curves_from_wavenumber,
    default_frequencies,
    dem_to_physical,
    granular_curves,
    granular_wavenumber,
    grain_mass,
    hertz_kappa,
    hertz_prefactor,
    kappa_from_c0,
    mixture_density,
    overburden_pressure,
)
from analysis.theory import q_hat_continuum

CASE1 = dict(kappa=5e3, gamma=0.1, diameter=1e-4, rho_grain=2500.0)
CASE2 = dict(kappa=3.3e5, gamma=10.0, diameter=1e-4, rho_grain=2500.0, rho_fluid=1000.0, porosity=0.4)


def _sig(x: float, digits: int) -> float:
    """Round x to `digits` significant digits (how the thesis quotes its numbers)."""
    return float(f"{x:.{digits - 1}e}")


# --- Table 2.1 -------------------------------------------------------------


def test_table_2_1_crossover_frequencies():
    # Table 2.1 prints f* = 8 and 5.2 kHz; the expected values are 7.96 and 5.25 kHz
    # (3 significant digits), so we compare at 3 significant digits.
    assert _sig(PhysicalChain(**CASE1).f_star_hz / 1e3, 3) == 7.96
    assert _sig(PhysicalChain(**CASE2).f_star_hz / 1e3, 3) == 5.25
    # ... and with the table's own 1 and 2 digits.
    assert _sig(PhysicalChain(**CASE1).f_star_hz / 1e3, 1) == 8.0
    # Table 2.1's 5.2 kHz is 5.252 truncated, not rounded, to 2 digits.
    assert 5.2e3 <= PhysicalChain(**CASE2).f_star_hz < 5.3e3


def test_case1_c0_about_200_m_s():
    # Thesis: "c0 ≈ d sqrt(κ/m) ≈ 200 m/s", one significant digit, so the
    # allowed band is [150, 250) m/s; we get 195.4 m/s.
    chain = PhysicalChain(**CASE1)
    assert chain.a == chain.diameter  # default spacing a = d, as in the thesis
    assert 150.0 <= chain.c0 < 250.0
    assert _sig(chain.c0, 1) == 200.0
    # c0 = a sqrt(κ/m) scales with the spacing; the LAMMPS chain has a = 0.9 d.
    overlapped = PhysicalChain(**CASE1, spacing=0.9e-4)
    assert overlapped.c0 == pytest.approx(0.9 * chain.c0, rel=1e-12)  # exact algebra, rounding only
    assert overlapped.f_star_hz == chain.f_star_hz


def test_case2_mixture_density_and_mass():
    # Thesis: ρ ≈ φ ρ_s + (1−φ) ρ_l ≈ 1900 kg/m³ with φ = 0.6 (porosity 0.4) and
    # m ≈ (π/6) ρ d³ ≈ 1×10⁻⁹ kg (one significant digit).
    assert mixture_density(2500.0, 1000.0, 0.4) == pytest.approx(1900.0, rel=1e-12)  # exact arithmetic
    chain = PhysicalChain(**CASE2)
    assert chain.density == pytest.approx(1900.0, rel=1e-12)
    assert _sig(chain.mass, 1) == 1e-9
    assert chain.mass == pytest.approx(math.pi / 6 * 1900.0 * 1e-12, rel=1e-12)


def test_case2_kappa_from_c0_1600():
    # Thesis: κ ≈ m (c0/d)² ≈ 3.3×10⁵ N/m for c0 ≈ 1600 m/s (2 significant
    # digits).  That number follows from the *grain* density 2500 kg/m³
    # (3.35e5); the mixture density 1900 kg/m³ would give 2.5e5.
    m_grain = grain_mass(1e-4, 2500.0)
    kappa = kappa_from_c0(1600.0, m_grain, 1e-4)  # 3.351e5
    # The thesis truncates to 2 digits (as Table 2.1's 5.2 kHz for 5.252 kHz),
    # so its 3.3e5 means 3.3e5 <= κ < 3.4e5.
    assert 3.3e5 <= kappa < 3.4e5
    # The mixture density would give 2.5e5, outside that band.
    assert not 3.3e5 <= kappa_from_c0(1600.0, grain_mass(1e-4, 1900.0), 1e-4) < 3.4e5
    # Round trip: a chain with that κ has c0 = 1600 m/s exactly.
    chain = PhysicalChain(kappa=kappa_from_c0(1600.0, m_grain, 1e-4), gamma=10.0, diameter=1e-4, rho_grain=2500.0)
    assert chain.c0 == pytest.approx(1600.0, rel=1e-12)


def test_hat_quantities_use_nondim_scales():
    chain = PhysicalChain(**CASE1)
    scales = ChainScales(kappa=5e3, mass=chain.mass, spacing=1e-4)
    assert chain.gamma_hat == pytest.approx(0.1 / math.sqrt(5e3 * chain.mass), rel=1e-12)
    # ω̂γ̂ = f / f* for every f (definition of the crossover).
    f = np.array([10.0, 1e3, chain.f_star_hz, 1e6])
    np.testing.assert_allclose(chain.omega_hat(f) * chain.gamma_hat, f / chain.f_star_hz, rtol=1e-12)
    assert chain.scales == scales


def test_mixture_needs_both_fluid_and_porosity():
    with pytest.raises(ValueError, match="both"):
        PhysicalChain(**CASE1, rho_fluid=1000.0)
    with pytest.raises(ValueError, match="porosity"):
        mixture_density(2500.0, 1000.0, 1.2)


# --- Hertz stiffness (eq. 2.10) -------------------------------------------


def test_hertz_prefactor_reduces_to_0_72():
    # ν → 0 is the thesis's E* ≈ E/2; the exact prefactor is (3/8)^(1/3).
    assert hertz_prefactor(0.0) == pytest.approx((3 / 8) ** (1 / 3), rel=1e-14)
    assert round(hertz_prefactor(0.0), 2) == 0.72  # eq. 2.10 quotes 2 digits
    # With ν the exact prefactor grows as (1−ν²)^(−2/3): 0.7528 at ν = 0.25.
    assert hertz_prefactor(0.25) / hertz_prefactor(0.0) == pytest.approx(0.9375 ** (-2 / 3), rel=1e-14)


def test_hertz_kappa_matches_direct_hertz_force_law():
    # Independent check: differentiate F = (4/3) E* √R_eff δ^(3/2) numerically at
    # the δ0 where F = P0 d², with the exact E* = E/(2(1−ν²)), R_eff = d/4.
    E, nu, d, p0 = 5e10, 0.25, 1e-4, 150.0
    e_star = E / (2 * (1 - nu**2))
    r_eff = d / 4
    force = lambda delta: 4 / 3 * e_star * math.sqrt(r_eff) * delta**1.5  # noqa: E731
    delta0 = (p0 * d**2 / (4 / 3 * e_star * math.sqrt(r_eff))) ** (2 / 3)
    h = delta0 * 1e-5
    kappa_numeric = (force(delta0 + h) - force(delta0 - h)) / (2 * h)
    # central difference error ~ (h/δ0)² ≈ 1e-10 relative
    assert hertz_kappa(E, d, p0, nu) == pytest.approx(kappa_numeric, rel=1e-8)


def test_hertz_case1_kappa_estimate():
    # Thesis inputs: E = 5×10¹⁰ Pa, d = 10⁻⁴ m, P0 ≈ 150 Pa, E* ≈ E/2 (ν = 0).
    kappa = hertz_kappa(5e10, 1e-4, 150.0)
    # Eq. 2.10 with these inputs gives 5.2×10³ N/m, which is Table 2.1's case-1
    # κ = 5×10³ at the table's one significant digit.
    assert _sig(kappa, 1) == 5e3
    # The text's "κ ≈ 6×10³ N/m" is the printed arithmetic
    # 5e10 × 1e-4 × (1e2/5e10)^(1/3) = 6.3e3: it uses P0 = 10² Pa and drops the
    # 0.72 prefactor.  Reproduce that number from our function by removing the
    # prefactor (one significant digit).
    assert _sig(hertz_kappa(5e10, 1e-4, 100.0) / hertz_prefactor(0.0), 1) == 6e3
    # "increasing the depth by an order of magnitude ... only increases κ by a
    # factor of 2": exactly 10^(1/3) = 2.15.
    assert hertz_kappa(5e10, 1e-4, 1500.0) / kappa == pytest.approx(10 ** (1 / 3), rel=1e-12)
    # Dimensional-analysis estimate κ ≈ E d ≈ 5×10⁶ N/m is ~10³ larger.
    assert 5e10 * 1e-4 / kappa > 500


def test_overburden_pressure():
    # P0 = Δρ g h.  Note: the thesis's "Δρ ≈ 1500, h ≈ 10 cm → P0 ≈ 150 Pa" is
    # off by 10: 1500 × 9.8 × 0.1 = 1.47×10³ Pa (150 Pa is h ≈ 1 cm).
    assert overburden_pressure(1500.0, 0.1, g=9.8) == pytest.approx(1470.0, rel=1e-12)
    assert _sig(overburden_pressure(1500.0, 0.01, g=9.8), 2) == 150.0


# --- Physical curves ------------------------------------------------------


def _loglog_slope(f, y):
    return np.gradient(np.log(y), np.log(f))


def test_default_range_10hz_to_1mhz():
    f = default_frequencies()
    assert f[0] == pytest.approx(10.0) and f[-1] == pytest.approx(1e6)


def test_attenuation_slopes_low_and_high_frequency():
    chain = PhysicalChain(**CASE1)
    f = np.array([10.0, 10.0 * 1.001, 1e6 / 1.001, 1e6])
    cur = chain.curves(f)
    x_lo = f[0] / chain.f_star_hz  # 1.26e-3
    x_hi = f[-1] / chain.f_star_hz  # 125.7
    s_lo = math.log(cur.attenuation_db_per_m[1] / cur.attenuation_db_per_m[0]) / math.log(1.001)
    s_hi = math.log(cur.attenuation_db_per_m[3] / cur.attenuation_db_per_m[2]) / math.log(1.001)
    # From eq. 2.4, d ln α / d ln f = 2 − (5/4) x² + O(x⁴) at small x = f/f*
    # and 1/2 + 1/(2x) + O(x⁻²) at large x: the tolerances are twice those
    # next-order terms (2e-6 and 8e-3).
    assert s_lo == pytest.approx(2.0, abs=2 * 1.25 * x_lo**2)
    assert s_hi == pytest.approx(0.5, abs=2 * 0.5 / x_hi)
    assert abs(s_hi - 0.5) > 0.1 / x_hi  # the correction is really there (not exactly 1/2)
    # Speed: constant c0 at low f (ĉ = 1 + (3/8)x² + ...), ∝ f^(1/2) at high f.
    assert cur.speed_m_s[0] == pytest.approx(chain.c0, rel=x_lo**2)
    s_c = math.log(cur.speed_m_s[3] / cur.speed_m_s[2]) / math.log(1.001)
    assert s_c == pytest.approx(0.5, abs=2 * 0.5 / x_hi)


def test_units_relations_between_columns():
    chain = PhysicalChain(**CASE1)
    cur = chain.curves(c_water=1500.0)
    f = cur.frequency_hz
    # exact unit relations (floating rounding only)
    np.testing.assert_allclose(cur.speed_ratio, cur.speed_m_s / 1500.0, rtol=1e-14)
    np.testing.assert_allclose(cur.attenuation_db_per_m, 8.685889638 * cur.alpha_np_per_m, rtol=1e-9)
    np.testing.assert_allclose(cur.attenuation_db_per_wavelength, cur.attenuation_db_per_m * cur.speed_m_s / f, rtol=1e-14)
    np.testing.assert_allclose(cur.k_db_per_m_per_khz, cur.attenuation_db_per_m / (f / 1e3), rtol=1e-14)
    assert DB_PER_NEPER == pytest.approx(8.686, abs=5e-4)  # 4 significant digits as quoted


def test_curves_against_closed_form_eqs_2_4_2_5():
    # The physical curve must equal thesis eqs. 2.4/2.5 written in SI units.
    chain = PhysicalChain(**CASE1)
    f = default_frequencies(51)
    cur = chain.curves(f)
    x = f / chain.f_star_hz
    bracket = (1 + x**2) * (1 + np.sqrt(1 + x**2))
    omega = 2 * np.pi * f
    k = omega / chain.c0 / math.sqrt(2) * np.sqrt(bracket) / (1 + x**2)
    alpha = omega / chain.c0 * x / math.sqrt(2) / np.sqrt(bracket)
    np.testing.assert_allclose(cur.speed_m_s, omega / k, rtol=1e-12)
    np.testing.assert_allclose(cur.alpha_np_per_m, alpha, rtol=1e-12)


def test_granular_wavenumber_is_independent_of_chain_details():
    # q = (ω/c0)/sqrt(1 − i f/f*) depends only on (c0, f*): any (κ, γ, m, a)
    # with the same c0 and f* gives the same physical curves.
    a = PhysicalChain(**CASE1)
    b = PhysicalChain(kappa=2e4, gamma=0.4, diameter=2e-4, rho_grain=1250.0, spacing=1.8e-4)
    f = default_frequencies(31)
    q = granular_wavenumber(f, a.c0, a.f_star_hz)
    ca = a.curves(f)
    np.testing.assert_allclose(np.imag(q), ca.alpha_np_per_m, rtol=1e-12)
    cb = b.curves(f)
    gb = granular_curves(f, b.c0, b.f_star_hz)
    np.testing.assert_allclose(gb.speed_m_s, cb.speed_m_s, rtol=1e-12)
    np.testing.assert_allclose(gb.attenuation_db_per_m, cb.attenuation_db_per_m, rtol=1e-12)
    omega = 2 * np.pi * f
    np.testing.assert_allclose(q, omega / a.c0 / np.sqrt(1 - 1j * f / a.f_star_hz), rtol=1e-12)


def test_dem_sweep_conversion_round_trip():
    # A DEM sweep reports (ω̂, k̂, α̂); converting with the chain's scales must
    # give the same curves as the theory in physical units.
    chain = PhysicalChain(**CASE1, spacing=0.9e-4)
    w_hat = np.array([0.01, 0.05, 0.2])
    q_hat = q_hat_continuum(w_hat, chain.gamma_hat)
    cur = dem_to_physical(w_hat, q_hat.real, q_hat.imag, chain.scales)
    direct = chain.curves(cur.frequency_hz)
    np.testing.assert_allclose(cur.speed_m_s, direct.speed_m_s, rtol=1e-12)
    np.testing.assert_allclose(cur.attenuation_db_per_m, direct.attenuation_db_per_m, rtol=1e-12)
    np.testing.assert_allclose(cur.frequency_hz, w_hat / (2 * np.pi * chain.scales.time), rtol=1e-12)


def test_lattice_model_differs_only_near_cutoff():
    chain = PhysicalChain(**CASE1)
    f = np.array([10.0, 1e3, 1e4])  # ω̂ ≤ 0.032, far below the cut-off ω̂ = 2
    cont = chain.curves(f, model="continuum")
    latt = chain.curves(f, model="lattice")
    # lattice correction to k is ~ ω̂²/24 relative: < 5e-5 here
    np.testing.assert_allclose(latt.speed_m_s, cont.speed_m_s, rtol=5e-5)
    with pytest.raises(ValueError, match="model"):
        chain.curves(f, model="biot")


def test_curves_from_wavenumber_basic():
    cur = curves_from_wavenumber([1e3], [2 * np.pi * 1e3 / 1650.0], [1.0], c_water=1500.0)
    assert cur.speed_ratio[0] == pytest.approx(1.1, rel=1e-12)
    assert cur.k_db_per_m_per_khz[0] == pytest.approx(DB_PER_NEPER, rel=1e-12)
