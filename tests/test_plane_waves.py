"""Plane-wave lines Ω(k), Γ(k) of periodic systems (analysis.plane_waves) against exact references:
the Bloch dispersion and the damped-oscillator width of a triangular crystal, the crystal's exact
eigenvalues in the reduced DOS, and, on a jammed packing, the modal sum, the f-sum rule and the
ε-independence of the scattering width."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from analysis.linear_response import LinearSystem, forced_response, mode_counts, normal_modes
from analysis.lr_physics import boson_peak_frequency, boson_peak_from_counts
from analysis.plane_waves import (ModalResolvent, Resolvent, affine_frequency, ioffe_regel_frequency, linewidth_model,
                                  linewidth_model_of,
                                  modal_susceptibility,
                                  periodic_backbone, plane_wave, plane_wave_line, susceptibility)
from tests.test_linear_response import triangular_crystal

MASS = 1.3


def crystal(network: str, columns: int = 12, row_pairs: int = 6):
    """The triangular crystal of tests/test_linear_response.py (a = 0.95 < 1: every neighbour in contact,
    pre-stress f/r = (1 − a)/a with network="contacts", none with "bonds"), fully periodic, and its
    neighbour vectors."""
    pos, box, neighbours, q_grid, mass = triangular_crystal(spacing=0.95, columns=columns, row_pairs=row_pairs,
                                                            mass=MASS)
    n = len(pos)
    system = LinearSystem.from_arrays(pos, np.ones(n), np.full(n, mass), np.zeros(n, int), box, [True, True],
                                      network=network)
    return periodic_backbone(system), neighbours, q_grid


def bloch_matrices(neighbours: np.ndarray, q: np.ndarray, prestress: bool):
    """Dynamical matrices of K and of the unit dashpot C at q: Σ_b (1 − cos q·b) B_b / m with
    B_b = b̂b̂ᵀ − (f/r)(I − b̂b̂ᵀ) (K; f/r = (1 − r)/r for unit discs at distance r) and b̂b̂ᵀ (C)."""
    r = float(np.linalg.norm(neighbours[0]))
    bhat = neighbours / r
    nn = bhat[:, :, None] * bhat[:, None, :]
    weight = 1.0 - np.cos(neighbours @ q)
    tension = (1.0 - r) / r if prestress else 0.0
    stiff = np.einsum("b,bij->ij", weight, nn - tension * (np.eye(2) - nn)) / MASS
    dash = np.einsum("b,bij->ij", weight, nn) / MASS
    return stiff, dash


@pytest.mark.parametrize("network", ["bonds", "contacts"])
@pytest.mark.parametrize("mode_number", [1, 3])
def test_crystal_lines_are_the_bloch_dispersion_and_the_dashpot_width(network, mode_number):
    """Along a lattice row (k ∥ x) the x and y polarisations diagonalise both Bloch matrices, so the
    plane wave is one mode: χ = 1/(ω̂_0² − ω̂² − iω̂Γ) with ω̂_0² = D^K_aa and, the dashpot per unit mass
    being γ̂ D^C_aa, Γ = γ̂ D^C_aa (+ ε).  Without pre-stress D^C = D^K (C = (γ/κ)K), so Γ = γ̂ ω̂_0²:
    the mode's amplitude obeys m ä + γ ω_0² (m/κ) ȧ + m ω_0² a, a DHO of rate γ̂ω̂_0² in units κ = m = 1.
    The half-power points are roots of a smooth function found to 1e-13; Ω = √(ω̂_+ω̂_−) and
    Γ = ω̂_+ − ω̂_− are exact for a DHO, so both agree to round-off: Ω to 1e-8 relative, Γ to 1e-6
    relative (measured ≤ 5e-13 for both), at γ̂ = 0.1 and, with the regulariser alone, Γ = ε."""
    system, neighbours, _ = crystal(network, columns=8, row_pairs=3)
    q = np.array([2 * math.pi * mode_number / system.box_lengths[0], 0.0])
    stiff, dash = bloch_matrices(neighbours, q, prestress=network == "contacts")
    assert abs(stiff[0, 1]) < 1e-15 and abs(dash[0, 1]) < 1e-15
    for axis_index, polarisation in enumerate(["longitudinal", "transverse"]):
        wave = plane_wave(system, mode_number, polarisation)
        omega_exact = math.sqrt(stiff[axis_index, axis_index])
        assert affine_frequency(system, wave) == pytest.approx(omega_exact, rel=1e-12)
        for gamma, epsilon in [(0.1, 0.0), (0.0, 1e-3), (0.1, 1e-3)]:
            line = plane_wave_line(system, wave, gamma, epsilon)
            width_exact = gamma * dash[axis_index, axis_index] + epsilon
            if network == "bonds":
                assert width_exact == pytest.approx(gamma * omega_exact**2 + epsilon, rel=1e-13)
            assert line.center == pytest.approx(omega_exact, rel=1e-8), (polarisation, gamma, epsilon)
            assert line.width == pytest.approx(width_exact, rel=1e-6), (polarisation, gamma, epsilon)
            # one DHO: the fit is exact and its covariance vanishes with the residual
            assert line.fit_width == pytest.approx(width_exact, rel=1e-6)
            assert line.fit_relative_residual < 1e-10


def test_resolvent_is_the_engine_solve():
    """The pattern-aligned resolvent and linear_response.forced_response build the same operator:
    χ agrees to round-off (tolerance 1e-12, cond(A) ~ 1e3 here)."""
    system, _, _ = crystal("contacts", columns=8, row_pairs=4)
    wave = plane_wave(system, 2, "transverse")
    resolvent = Resolvent(system, 0.3, 0.01)
    for omega in [0.1, 0.77, 1.9]:
        direct = susceptibility(system, wave, omega, 0.3, 0.01)
        assert resolvent.susceptibility([wave], omega)[0] == pytest.approx(direct, rel=1e-12)
    response = forced_response(system, system.masses[:, None] * wave.field, 0.77, 0.3, eta=0.01 * system.masses)
    assert response.residual < 1e-12


def test_crystal_reduced_dos_counts_the_exact_eigenvalues():
    """The modes of the crystal are its Bloch eigenvalues on the box's q grid (2 per q, the q = 0
    pair being the zero modes); normal_modes reproduces all 2N of them to 1e-12 (round-off of a
    dense eigh), and the reduced DOS D(ω̂)/ω̂ of boson_peak_frequency counts them bin by bin exactly
    (bin edges placed between distinct exact frequencies)."""
    system, neighbours, q_grid = crystal("contacts", columns=8, row_pairs=4)
    exact = np.sort(np.concatenate([np.linalg.eigvalsh(bloch_matrices(neighbours, q, True)[0]) for q in q_grid]))
    modes = normal_modes(system)
    assert modes.n_zero == 2 and modes.n_negative == 0
    np.testing.assert_allclose(modes.eigenvalues, exact, rtol=0, atol=1e-12 * exact.max())
    values_only = normal_modes(system, vectors=False)
    assert values_only.vectors.shape[1] == 0
    np.testing.assert_allclose(values_only.eigenvalues, exact, rtol=0, atol=1e-12 * exact.max())
    # shift-invert, the low end of a large packing.  The window ends in a gap of the spectrum (after the
    # two zero modes and two doubly degenerate pairs): Lanczos is not guaranteed every copy of an exactly
    # degenerate eigenvalue when the window cuts into a cluster (the crystal's fourfold 0.3368 came back
    # threefold once); a disordered packing has no degeneracy beyond its D zero modes.
    assert exact[6] - exact[5] > 0.1 * exact[6]
    lowest = normal_modes(system, n_modes=6, vectors=False)
    np.testing.assert_allclose(lowest.eigenvalues, exact[:6], rtol=0, atol=1e-12 * exact.max())
    omega_exact = np.sqrt(exact[2:])
    peak = boson_peak_frequency(modes.omega_hat, 2, bins_per_decade=6)
    # the bins' edges, from the geometric centres: e_i = √(c_{i−1} c_i) inside, extrapolated at the ends
    inner = np.sqrt(peak.bin_centres[1:] * peak.bin_centres[:-1])
    ratio = peak.bin_centres[1] / peak.bin_centres[0]
    edges = np.concatenate([[peak.bin_centres[0] / math.sqrt(ratio)], inner, [peak.bin_centres[-1] * math.sqrt(ratio)]])
    gaps = np.min(np.abs(omega_exact[:, None] - edges[None, 1:-1]))
    assert gaps > 1e-9  # no exact frequency on an inner edge: the count is unambiguous
    counts = np.histogram(omega_exact, bins=edges)[0]
    counts[0] += np.sum(omega_exact < edges[0])  # the lowest edge is the lowest mode itself
    counts[-1] += np.sum(omega_exact >= edges[-1])
    expected = counts / (len(omega_exact) * np.diff(edges)) / peak.bin_centres
    np.testing.assert_allclose(peak.reduced, expected, rtol=1e-9)


def test_mode_counts_are_the_crystals_exact_eigenvalue_counts():
    """The inertia of K − ω̂²M counts the crystal's exact Bloch eigenvalues below ω̂ (an integer: no
    tolerance), at frequencies between and beside its degenerate shells, and the reduced DOS built from
    those counts is boson_peak_frequency's from the eigenvalues themselves."""
    system, neighbours, q_grid = crystal("contacts", columns=8, row_pairs=4)
    exact = np.sort(np.concatenate([np.linalg.eigvalsh(bloch_matrices(neighbours, q, True)[0]) for q in q_grid]))
    omega_exact = np.sqrt(exact[2:])
    distinct = np.unique(np.round(omega_exact, 9))
    probes = np.concatenate([0.5 * (distinct[1:] + distinct[:-1]), [0.5 * distinct[0], 1.01 * distinct[-1]]])
    counts = mode_counts(system, probes)
    assert counts.n_zero == 2 and counts.n_modes == len(exact)
    np.testing.assert_array_equal(counts.below, np.searchsorted(omega_exact, counts.omega_hat))
    assert counts.below[-1] == counts.n_nonzero
    peak = boson_peak_frequency(omega_exact, 2, bins_per_decade=6)
    ratio = peak.bin_centres[1] / peak.bin_centres[0]
    edges = np.concatenate([[omega_exact[0]], np.sqrt(peak.bin_centres[1:] * peak.bin_centres[:-1]),
                            [omega_exact[-1] * (1 + 1e-12)]])
    np.testing.assert_allclose(edges[-2] / edges[-3], ratio, rtol=1e-9)
    # the lowest edge sits on the lowest (degenerate) shell: count there just below it, as the histogram does
    at = mode_counts(system, np.concatenate([[omega_exact[0] * (1 - 1e-9)], edges[1:]]))
    from_counts = boson_peak_from_counts(edges, at.below, at.n_nonzero, 2)
    np.testing.assert_allclose(from_counts.reduced, peak.reduced, rtol=1e-12)
    assert from_counts.omega_star == pytest.approx(peak.omega_star, rel=1e-12)


def test_ioffe_regel_frequency_interpolates_the_crossing():
    """Γ = Ω^3/π crosses Γ = Ω/π at Ω = 1; a log-linear interpolation of πΓ/Ω (a power law here) is exact."""
    omega = np.array([0.25, 0.5, 2.0, 4.0])
    assert ioffe_regel_frequency(omega, omega**3 / math.pi) == pytest.approx(1.0, rel=1e-12)
    assert math.isnan(ioffe_regel_frequency(omega, 0.01 * omega))


# ------------------------------------------------------------------------------------------
# A jammed, fully periodic packing (LAMMPS protocol, 256 discs, square box)
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def packing_backbone(tmp_path_factory):
    """256 discs at P̂ = 1e-2 jammed in a square periodic box (W = 13.6 ⇒ L_x ≈ L_y ≈ 18.5 d; ~10 s)."""
    from analysis.results import load_packing
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from tests.conftest import PACKING_TEMPLATES

    folder = Path(tmp_path_factory.mktemp("plane_wave_packing"))
    run = PackingRun(name="test", dimension=2, n_grains=256, pressure_target=1e-2, seed=1, width_factor=13.6)
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    packing = load_packing(folder / "packing.h5")
    return periodic_backbone(LinearSystem.from_packing(packing, periodic=[True, True]))


def _modal_weights(system, modes, wave):
    e = wave.field.ravel()
    return np.abs(modes.vectors.T @ (system.mass_dofs * e)) ** 2 / np.vdot(e, system.mass_dofs * e).real


@pytest.mark.lammps
def test_packing_line_is_the_modal_sum_and_obeys_the_f_sum_rule(packing_backbone):
    """χ from the sparse solves equals Σ_n w_n/(ω̂_n² − ω̂² − iω̂ε) from a dense eigen-decomposition
    (two independent routes; 1e-10 relative, measured ~1e-14; Σ w_n = 1 to 1e-12), and
    (2/π)∫_0^∞ ω̂ Im χ dω̂ = 1 (the f-sum rule, from χ → −1/ω̂² and causality; it holds at any ε).
    The integral: trapezoid on a grid of step ε/10 up to 1.3 ω̂_max (error of the trapezoid rule on
    Lorentzians of width ε: exponentially small in ε/step), log grid beyond to W = 30 ω̂_max, plus the
    tail ε/W (ω̂ Im χ → ε/ω̂²; the next order is ε ω̂_max²/W³ ~ 1e-6).  Tolerance 1e-3 on 1 (measured
    deviation 2e-5)."""
    system = packing_backbone
    modes = normal_modes(system, exclude_rattlers=False)
    assert modes.n_negative == 0 and modes.n_zero == 2
    frequencies = np.sqrt(np.clip(modes.eigenvalues, 0.0, None))
    epsilon = 0.1
    wave = plane_wave(system, 2, "longitudinal")
    weights = _modal_weights(system, modes, wave)
    assert weights.sum() == pytest.approx(1.0, abs=1e-12)
    resolvent = Resolvent(system, 0.0, epsilon)
    top = frequencies.max()
    grid = np.concatenate([np.arange(epsilon / 10, 1.3 * top, epsilon / 10), np.geomspace(1.3 * top, 30 * top, 120)[1:]])
    driven = np.array([resolvent.susceptibility([wave], w)[0] for w in grid])
    modal = modal_susceptibility(frequencies, weights, grid, epsilon)
    assert np.max(np.abs(driven - modal) / np.abs(modal)) < 1e-10
    integral = np.trapezoid(grid * driven.imag, grid) + epsilon / grid[-1]
    integral += grid[0] * grid[0] * driven[0].imag  # the strip [0, ε/10]: ω̂ Im χ varies by O(ε/10 / ε) there
    print(f"f-sum rule: (2/π)∫ω̂ Im χ dω̂ − 1 = {2 / math.pi * integral - 1:.2e}")
    assert 2 / math.pi * integral == pytest.approx(1.0, abs=1e-3)


@pytest.mark.lammps
def test_packing_scattering_width_is_positive_and_epsilon_independent(packing_backbone):
    """At γ̂ = 0 the longest longitudinal plane wave (k = 2π/L ≈ 0.34, Ω ≈ 0.25) is not a mode of the
    disordered packing: its weight spreads over N_eff = 1/Σ w_n² ≈ 27 modes, and ε M broadens every
    one by exactly ε, so for a Lorentzian envelope Γ(ε) − ε is the scattering width at every ε that
    exceeds the mode spacing.  Checks: Γ(ε) − ε > 0.3 Γ(ε) (not ε-limited, measured 0.31–0.66) and the
    ε ladder 0.04, 0.08, 0.16 agrees on Γ − ε within 1/√N_eff ≈ 0.19 relative (the granularity of a
    width carried by N_eff discrete modes; measured spread 0.11)."""
    system = packing_backbone
    modes = normal_modes(system, exclude_rattlers=False)
    wave = plane_wave(system, 1, "longitudinal")
    weights = _modal_weights(system, modes, wave)
    n_effective = 1.0 / np.sum(weights**2)
    assert 10 < n_effective < 100
    widths = []
    for epsilon in [0.04, 0.08, 0.16]:
        line = plane_wave_line(system, wave, 0.0, epsilon)
        assert line.width - epsilon > 0.3 * line.width, (epsilon, line.width)
        widths.append(line.width - epsilon)
    widths = np.array(widths)
    assert np.ptp(widths) / widths.mean() < 1.0 / math.sqrt(n_effective), widths


@pytest.mark.lammps
def test_modal_resolvent_is_the_sparse_resolvent(packing_backbone):
    """The modal route (all modes, dense eigh) and the sparse solve give the same χ (1e-10 relative,
    measured ~1e-14) and hence the same line; the lowest 150 modes by shift-invert capture the
    longest wave's weight to ≥ 0.98 (measured 0.990) and, the line lying inside their range, its width to
    1e-3 (measured 1.5e-5: the missing weight sits far above the line)."""
    system = packing_backbone
    wave = plane_wave(system, 1, "longitudinal")
    epsilon = 0.08
    modal = ModalResolvent(system, normal_modes(system, exclude_rattlers=False), 0.0, epsilon)
    sparse = Resolvent(system, 0.0, epsilon)
    assert modal.captured_weight(wave) == pytest.approx(1.0, abs=1e-12)
    for omega in [0.1, 0.25, 0.6]:
        assert modal.susceptibility([wave], omega)[0] == pytest.approx(sparse.susceptibility([wave], omega)[0], rel=1e-10)
    full = plane_wave_line(system, wave, 0.0, epsilon, resolvent=modal)
    lowest = ModalResolvent(system, normal_modes(system, n_modes=150, exclude_rattlers=False), 0.0, epsilon)
    assert lowest.captured_weight(wave) > 0.98
    assert lowest.frequencies.max() > 2 * full.omega_plus
    truncated = plane_wave_line(system, wave, 0.0, epsilon, resolvent=lowest)
    print(f"captured {lowest.captured_weight(wave):.4f}, width {truncated.width / full.width - 1:.2e}, "
          f"centre {truncated.center / full.center - 1:.2e}")
    assert truncated.width == pytest.approx(full.width, rel=1e-3)


@pytest.mark.lammps
def test_mode_counts_of_a_jammed_packing_are_its_dense_spectrum(packing_backbone):
    """On a disordered packing (no degeneracy beyond the zero modes) the counts at 40 frequencies
    across the band equal the dense eigenvalues' counts exactly."""
    modes = normal_modes(packing_backbone, vectors=False)
    w = modes.omega_hat
    probes = np.geomspace(0.5 * w[0], 1.01 * w[-1], 40)
    counts = mode_counts(packing_backbone, probes)
    assert counts.n_zero == modes.n_zero + modes.n_negative
    np.testing.assert_array_equal(counts.below, np.searchsorted(w, probes))


def test_linewidth_model_recovers_a_known_law_and_its_spatial_attenuation():
    """Lines with Γ = 0.3 Ω^1.7 exactly on a dispersion Ω = 0.7k + 0.05k³: the model returns the exponent and
    prefactor (1e-12), the group speed dΩ/dk = 0.7 + 0.15k² at Ω(k) = ω̂ (1e-12), α̂_s = Γ/(2ĉ_g), NaN outside
    the resolved lines' range, and refuses fewer than two resolved lines."""
    k = np.linspace(0.1, 0.6, 8)
    center = 0.7 * k + 0.05 * k**3
    width = 0.3 * center**1.7
    resolved = np.ones(8, bool)
    resolved[-1] = False  # an unresolved line joins the dispersion fit only
    model = linewidth_model(center, np.where(resolved, width, 5 * width), k, resolved)
    assert model.exponent == pytest.approx(1.7, rel=1e-12)
    assert model.log_prefactor == pytest.approx(math.log(0.3), rel=1e-12)
    assert (model.c0, model.c1) == (pytest.approx(0.7, rel=1e-12), pytest.approx(0.05, rel=1e-10))
    w = float(center[3])
    assert model.group_speed(w) == pytest.approx(0.7 + 0.15 * k[3] ** 2, rel=1e-12)
    assert model.attenuation(w) == pytest.approx(0.3 * w**1.7 / (2 * (0.7 + 0.15 * k[3] ** 2)), rel=1e-12)
    assert math.isnan(model.attenuation(float(center[-1])))  # above the last resolved line
    table = {"center": center, "width": np.where(resolved, width, 5 * width), "k_hat": k, "resolved": resolved}
    assert linewidth_model_of(table) == model
    with pytest.raises(ValueError, match="at least 2 resolved"):
        linewidth_model(center, width, k, np.eye(8, dtype=bool)[0])
    # a softening dispersion Ω = k − 0.5k³ peaks at k = √(2/3), Ω = 0.544: no group speed above it
    soft = linewidth_model(k - 0.5 * k**3, width, k, resolved)
    k_03 = 0.315738043647  # the root of k − 0.5k³ = 0.3 below the maximum
    assert soft.group_speed(0.3) == pytest.approx(1 - 1.5 * k_03**2, rel=1e-9) and math.isnan(soft.group_speed(0.6))
