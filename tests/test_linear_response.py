"""The exact linear response (analysis.linear_response) against exact solutions and LAMMPS.

Pure numpy/scipy checks (fast): the driven chain against the exact finite-chain lattice solution
(continuous time and velocity Verlet), K of compressed crystals against their Bloch spectra, the
energy balance, the absorbing layer against its WKB estimate, the slab extraction and its standard
errors, and the normal modes of the chain.  LAMMPS checks (``-m lammps``): K and C against
``pair granular`` forces on small real 2D and 3D packings, stability and modes of those packings.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from analysis.waves import fit_slabs
from analysis.linear_response import (AbsorbingLayer, LinearSystem, chain_system, debye_departure_frequency,
                                      debye_prefactor, density_of_states, driven_response, energy_balance,
                                      find_contacts, layer_reflection, layer_reflection_estimate,
                                      normal_modes, plane_wave_speeds, power_beyond, standing_wave_fit,
                                      time_discrete_factors)
from analysis.theory import q_hat_lattice, q_hat_lattice_verlet

OVERLAP = 0.1
SPACING = 1.0 - OVERLAP
N_CHAIN = 200

#: (ω̂, γ̂) of the chain checks: the thesis's physical cases (ω̂ = 1e-3 with γ̂ = 40 and 550),
#: undamped standing waves below the band edge, evanescent waves above it (ω̂ > 2), and
#: under- to over-damped points in between (14 points; at least 12 are required).
CHAIN_POINTS = [(1e-3, 550.0), (1e-3, 40.0), (0.01, 0.0), (0.05, 1.0), (0.3, 0.0), (0.3, 10.0), (0.7, 3.0),
                (1.0, 0.01), (1.0, 1.0), (1.9, 0.0), (1.9, 0.1), (2.5, 0.0), (2.5, 1.0), (4.0, 0.3)]
#: Velocity-Verlet timestep of the time-discrete checks (ω̂Δt̂ ≤ 0.2 over CHAIN_POINTS).
DT_HAT = 0.05


def exact_chain_field(q: complex, n_grains: int) -> np.ndarray:
    """û_j = sin(q̂(L−j))/sin(q̂L), L = N−1: unit drive at j = 0, fixed grain at j = L.

    Written as e^{iq̂j}(1 − e^{2iq̂(L−j)})/(1 − e^{2iq̂L}), which stays finite for Im q̂ > 0.
    """
    j = np.arange(n_grains)
    last = n_grains - 1
    return np.exp(1j * q * j) * (1 - np.exp(2j * q * (last - j))) / (1 - np.exp(2j * q * last))


def chain_q(omega, gamma, dt):
    return complex(q_hat_lattice(omega, gamma) if dt is None else q_hat_lattice_verlet(omega, gamma, dt))


# ------------------------------------------------------------------------------------------
# The chain: exact lattice theory
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def chain_2d():
    return chain_system(N_CHAIN, OVERLAP, dimension=2)


@pytest.mark.parametrize("dt", [None, DT_HAT], ids=["continuous", "verlet"])
@pytest.mark.parametrize("omega,gamma", CHAIN_POINTS)
def test_chain_solve_is_the_exact_lattice_solution(chain_2d, omega, gamma, dt):
    """The 2D solve of the chain equals the exact finite-chain solution built from
    q_hat_lattice (continuous time) or q_hat_lattice_verlet (Δt̂ = 0.05), grain by grain.

    Tolerance 1e-10 relative per grain (the target is 1e-9).  Round-off of a backward-stable
    solve is ε × cond(A); at low ω̂ the condition number is that of K, 4/(π/N)² ≈ 1.6e4 for
    N = 200, i.e. ~4e-12; the largest error measured over these points is 4.2e-12 (continuous)
    and 1.4e-11 (Verlet).  Grains whose exact amplitude is below 1e-250 (deep evanescent tails)
    are left out: there the absolute error is at the level of the underflow, not of the solve."""
    response = driven_response(chain_2d, omega, gamma, dt_hat=dt)
    exact = exact_chain_field(chain_q(omega, gamma, dt), N_CHAIN)
    u = response.x_amplitude
    resolved = np.abs(exact) > 1e-250
    rel = np.abs(u - exact)[resolved] / np.abs(exact)[resolved]
    assert rel.max() < 1e-10, rel.max()
    # the chain along x: its transverse dofs decouple exactly (the pre-stress term only acts on y)
    assert np.abs(response.displacement[:, 1]).max() == 0.0


@pytest.mark.parametrize("dt", [None, DT_HAT], ids=["continuous", "verlet"])
@pytest.mark.parametrize("omega,gamma", [(0.05, 1.0), (0.3, 10.0), (0.7, 3.0), (1.0, 1.0), (2.5, 1.0),
                                         (4.0, 0.3), (1e-3, 550.0)])
def test_chain_ratio_deep_inside_is_exp_iq(omega, gamma, dt):
    """u_{j+1}/u_j = exp(iq̂) to 1e-10 where the fixed-end reflection, e^{−2α̂(L−j)} relative,
    is below 1e-13 (a long chain: at least 40 grains and 30/α̂ + 40 grains)."""
    q = chain_q(omega, gamma, dt)
    n = int(max(40, 30 / q.imag + 40))
    chain = chain_system(n, OVERLAP, dimension=1)
    u = driven_response(chain, omega, gamma, dt_hat=dt).x_amplitude
    j = np.arange(n - 1)
    clean = (np.exp(-2 * q.imag * (n - 1 - j)) < 1e-13) & (np.abs(u[:-1]) > 1e-250) & (j >= 1)
    assert clean.sum() >= 10
    ratio = u[1:][clean] / u[:-1][clean]
    np.testing.assert_allclose(ratio, np.exp(1j * q), rtol=1e-10, atol=0)


def test_time_discrete_factors_tend_to_continuous_time():
    """Ω̂² → ω̂² and ŝ → −iω̂ as Δt̂ → 0, with the leading errors of the Verlet docstring:
    Ω̂²/ω̂² − 1 ≈ −(ω̂Δt̂)²/12 and ŝ/(−iω̂) − 1 ≈ +iω̂Δt̂/2 (first order)."""
    omega = 0.8
    assert time_discrete_factors(omega, None) == (omega**2, -1j * omega)
    for dt in (1e-2, 1e-3):
        big2, s = time_discrete_factors(omega, dt)
        assert big2 / omega**2 - 1 == pytest.approx(-(omega * dt) ** 2 / 12, rel=1e-3)
        assert abs(s / (-1j * omega) - 1 - 0.5j * omega * dt) < (omega * dt) ** 2 / 5  # next term −(ω̂Δt̂)²/6
    with pytest.raises(ValueError):
        time_discrete_factors(omega, 0.0)


def test_chain_in_one_two_and_three_dimensions_agree():
    """The same chain assembled with D = 1, 2, 3 (periodic y, z) gives the same x response."""
    fields = [driven_response(chain_system(60, OVERLAP, dimension=d), 0.9, 0.4).x_amplitude for d in (1, 2, 3)]
    np.testing.assert_allclose(fields[1], fields[0], rtol=1e-13)
    np.testing.assert_allclose(fields[2], fields[0], rtol=1e-13)


# ------------------------------------------------------------------------------------------
# K of compressed crystals: the Bloch spectrum (pre-stress term and periodic images)
# ------------------------------------------------------------------------------------------


def triangular_crystal(spacing=0.95, columns=6, row_pairs=3, mass=1.3):
    """Triangular lattice of unit discs at spacing a < 1 in a rectangular periodic box."""
    rows = 2 * row_pairs
    i, j = np.meshgrid(np.arange(columns), np.arange(rows), indexing="ij")
    pos = np.column_stack([(i + 0.5 * (j % 2)).ravel() * spacing, j.ravel() * spacing * math.sqrt(3) / 2])
    box = np.array([columns * spacing, row_pairs * spacing * math.sqrt(3)])
    angles = np.arange(6) * math.pi / 3
    neighbours = spacing * np.column_stack([np.cos(angles), np.sin(angles)])
    q_grid = [2 * math.pi * np.array([a / box[0], b / box[1]]) for a in range(columns) for b in range(rows)]
    return pos, box, neighbours, q_grid, mass


def fcc_crystal(distance=0.97, cells=3, mass=0.8):
    """Face-centred cubic lattice of unit spheres at nearest-neighbour distance r < 1 (12 contacts)."""
    side = distance * math.sqrt(2)
    basis = np.array([[0, 0, 0], [0, 0.5, 0.5], [0.5, 0, 0.5], [0.5, 0.5, 0]])
    cell = np.stack(np.meshgrid(*[np.arange(cells)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pos = ((cell[:, None, :] + basis[None]) * side).reshape(-1, 3)
    box = np.full(3, cells * side)
    neighbours = np.array([[s1, s2, 0] for s1 in (1, -1) for s2 in (1, -1)]
                          + [[s1, 0, s2] for s1 in (1, -1) for s2 in (1, -1)]
                          + [[0, s1, s2] for s1 in (1, -1) for s2 in (1, -1)]) * side / 2
    steps = range(2 * cells)  # covers the Brillouin zone (twice: redundant q are harmless)
    q_grid = [2 * math.pi * np.array(v) / box[0] for v in np.ndindex(*(len(steps),) * 3)]
    return pos, box, neighbours, q_grid, mass


@pytest.mark.parametrize("crystal", [triangular_crystal, fcc_crystal], ids=["triangular-2d", "fcc-3d"])
def test_stiffness_reproduces_the_bloch_spectrum(crystal):
    """Every Bloch wave u_j = e^{iq·R_j} e_s allowed by the periodic box is an eigenvector of
    K with M ω̂_s(q)², where D(q) = Σ_b B_b (1 − cos q·b)/m over the neighbour vectors b and
    B_b = κ b̂b̂ᵀ − (f/r)(I − b̂b̂ᵀ), f = κ(1 − r).  The Bloch waves span the displacement space,
    so this fixes all of K: the sign of the pre-stress term, the minimum image, the assembly.
    Residuals are round-off (~1e-16 of ω̂²_max); the tolerance is 1e-12 of ω̂²_max.  A flipped
    pre-stress sign would give a residual of 2f/r ≈ 0.06–0.1 of ω̂²_max."""
    pos, box, neighbours, q_grid, mass = crystal()
    n, dim = pos.shape
    system = LinearSystem.from_arrays(pos, np.ones(n), np.full(n, mass), np.zeros(n, int), box, [True] * dim)
    r = np.linalg.norm(neighbours[0])
    assert system.network.n_contacts == n * len(neighbours) // 2
    bhat = neighbours / r
    nn = bhat[:, :, None] * bhat[:, None, :]
    blocks = nn - (1.0 - r) / r * (np.eye(dim) - nn)
    lam_max = 0.0
    worst = 0.0
    for q in q_grid:
        dyn = np.einsum("b,bij->ij", 1 - np.cos(neighbours @ q), blocks) / mass
        lam, vec = np.linalg.eigh(dyn)
        assert lam.min() > -1e-14  # the compressed crystals are stable
        lam_max = max(lam_max, lam.max())
        phase = np.exp(1j * pos @ q)
        for value, polar in zip(lam, vec.T):
            u = (phase[:, None] * polar[None, :]).ravel()
            resid = system.stiffness @ u - value * system.mass_dofs * u
            worst = max(worst, np.linalg.norm(resid) / np.linalg.norm(u))
    assert worst < 1e-12 * lam_max, worst / lam_max


def test_plane_wave_speeds_of_the_triangular_crystal():
    """In a crystal the longest plane wave along x is a mode: its speeds are ω̂_{L,T}(q)/q of the
    Bloch dynamical matrix at q = 2π/L_x (to round-off), and the Debye prefactor follows from them
    (2D: B = A(1/c_L² + 1/c_T²)/(4π))."""
    pos, box, neighbours, _, mass = triangular_crystal(columns=8, row_pairs=4)
    n = len(pos)
    system = LinearSystem.from_arrays(pos, np.ones(n), np.full(n, mass), np.zeros(n, int), box, [True, True])
    modes = normal_modes(system)
    assert modes.n_zero == 2 and modes.n_negative == 0
    r = np.linalg.norm(neighbours[0])
    bhat = neighbours / r
    nn = bhat[:, :, None] * bhat[:, None, :]
    blocks = nn - (1.0 - r) / r * (np.eye(2) - nn)
    q = 2 * math.pi / box[0]
    dyn = np.einsum("b,bij->ij", 1 - np.cos(neighbours @ np.array([q, 0.0])), blocks) / mass
    c_exact = np.sqrt(np.diag(dyn)) / q  # along a lattice row x and y are the polarisations
    assert abs(dyn[0, 1]) < 1e-15
    c_l, c_t = plane_wave_speeds(system, modes, axis=0)
    np.testing.assert_allclose([c_l, c_t], c_exact, rtol=1e-10)
    area = float(np.prod(box))
    assert debye_prefactor(area, 2, c_l, c_t) == pytest.approx(area * (c_l**-2 + c_t**-2) / (4 * math.pi))


# ------------------------------------------------------------------------------------------
# Energy balance
# ------------------------------------------------------------------------------------------


def disordered_lattice_channel(columns=60, row_pairs=4, seed=3):
    """A triangular-lattice channel (x open, y periodic) with random masses 0.5–2 (a scattering
    medium without LAMMPS), the first and last two columns as walls."""
    pos, box, *_ = triangular_crystal(spacing=0.95, columns=columns, row_pairs=row_pairs)
    pos = pos + np.array([0.3, 0.0])
    n = len(pos)
    masses = np.random.default_rng(seed).uniform(0.5, 2.0, n)
    x = pos[:, 0]
    walls = np.where(x < 2 * 0.95, -1, np.where(x > x.max() - 1.5 * 0.95, 1, 0))
    box = np.array([box[0] + 5.0, box[1]])
    return LinearSystem.from_arrays(pos, np.ones(n), masses, walls, box, [False, True])


@pytest.mark.parametrize("omega,gamma", [(0.2, 1.0), (1.0, 0.1), (2.2, 0.5), (0.5, 0.0)])
def test_energy_balance_of_the_solve(omega, gamma):
    """Power put in by the driven wall = dashpot loss over every contact + absorbing-layer loss.
    The two sides are computed independently (wall-dof force × velocity; contact-by-contact and
    grain-by-grain sums) and agree only if the bulk equations hold; each is a sum of O(N)
    positive terms, so round-off is ~N ε ≈ 1e-13 and the tolerance 1e-12.  γ̂ = 0 leaves the
    layer as the only loss."""
    system = disordered_lattice_channel()
    layer = AbsorbingLayer.designed(system, omega, k_hat=omega / 1.0, n_wavelengths=1.0)
    response = driven_response(system, omega, gamma, layer)
    balance = energy_balance(system, response)
    assert balance.power_in > 0 and balance.layer_loss > 0
    assert abs(balance.relative_residual) < 1e-12, balance
    if gamma == 0:
        assert balance.dashpot_loss == 0
    # the power crossing a plane left of everything is all of it
    assert power_beyond(system, response, -1e9) == pytest.approx(balance.power_in, rel=1e-12)


def test_energy_balance_refuses_the_time_discrete_solve(chain_2d):
    with pytest.raises(ValueError, match="continuous-time"):
        energy_balance(chain_2d, driven_response(chain_2d, 0.5, 1.0, dt_hat=0.05))


# ------------------------------------------------------------------------------------------
# Absorbing layer
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_wavelengths", [2.0, 3.0, 4.0, 6.0])
def test_absorbing_layer_reflection_on_the_undamped_chain(n_wavelengths):
    """γ̂ = 0 (the hardest case: nothing but the layer absorbs), ω̂ = 0.5, a designed quadratic
    layer of 2–6 wavelengths.  The reflection |R| is measured by a free fit of incident plus
    reflected waves (q̂ free) to the field in front of the layer; it must lie between the
    difference and the sum (±30 % for the WKB approximation) of the two estimated reflections of
    :func:`layer_reflection_estimate` (through the layer and back; off the gradient), and for the
    default 3 wavelengths below 1e-3 (a reflection R biases a fitted α̂ by ≲ R relative).
    Without the layer the fixed wall reflects everything: |R| = 1."""
    omega = 0.5
    q = chain_q(omega, 0.0, None)
    k = q.real / SPACING
    n_layer = int(n_wavelengths * 2 * math.pi / k / SPACING) + 1
    chain = chain_system(150 + n_layer + 2, OVERLAP)
    layer = AbsorbingLayer.designed(chain, omega, k, n_wavelengths)
    x = chain.positions[:, 0]
    front = (x > 10) & (x < layer.start_x)
    u = driven_response(chain, omega, 0.0, layer).x_amplitude
    fit = standing_wave_fit(x[front], u[front], 1.02 * k, layer.start_x)
    assert fit.q == pytest.approx(k, rel=1e-9)  # the bulk is the exact lattice
    through, gradient = layer_reflection_estimate(k * (layer.end_x - layer.start_x), layer.rate_max / omega)
    assert 0.7 * abs(through - gradient) <= fit.reflection <= 1.3 * (through + gradient), (fit.reflection,
                                                                                           through, gradient)
    if n_wavelengths == 3.0:
        assert fit.reflection < 1e-3
    bare = driven_response(chain, omega, 0.0).x_amplitude
    assert standing_wave_fit(x[front], bare[front], 1.02 * k, layer.start_x).reflection == pytest.approx(1, rel=1e-9)


@pytest.mark.parametrize("n_wavelengths", [3.0, 4.0])
def test_layer_reflection_against_a_smoother_reference(n_wavelengths):
    """The model-free measure used in 2D (difference to a cubic, 1.5× stronger reference layer in
    the half wavelength in front of the layer) reads 1–2 × the standing-wave |R| on the undamped
    chain (a reflected wave of amplitude R on a unit incident one changes the rms field by
    ≈ √2 R; measured 1.4–1.5 for 3–4 wavelengths)."""
    omega = 0.5
    k = chain_q(omega, 0.0, None).real / SPACING
    n_layer = int(n_wavelengths * 2 * math.pi / k / SPACING) + 1
    chain = chain_system(150 + n_layer + 2, OVERLAP)
    layer = AbsorbingLayer.designed(chain, omega, k, n_wavelengths)
    x = chain.positions[:, 0]
    front = (x > 10) & (x < layer.start_x)
    u = driven_response(chain, omega, 0.0, layer).x_amplitude
    standing = standing_wave_fit(x[front], u[front], 1.02 * k, layer.start_x).reflection
    measured = layer_reflection(chain, omega, 0.0, layer, k)
    assert measured.n_grains >= 6
    assert standing <= measured.reflection <= 2 * standing, (measured.reflection, standing)


def test_power_beyond_a_plane_decays_as_the_travelling_wave():
    """In a damped chain without reflection (e^{−2α̂L} < 1e-16) every term of the power beyond a
    cut midway between grains j and j+1 scales as e^{−2α̂j}: the ratio of two cuts is exact to
    round-off (1e-10), and the cut left of everything holds all the input power."""
    omega, gamma = 0.8, 0.5
    q = chain_q(omega, gamma, None)
    n = int(20 / q.imag) + 10
    chain = chain_system(n, OVERLAP)
    response = driven_response(chain, omega, gamma)
    x = chain.positions[:, 0]
    first, second = 5, 5 + int(3 / q.imag)
    ratio = (power_beyond(chain, response, x[second] + SPACING / 2)
             / power_beyond(chain, response, x[first] + SPACING / 2))
    assert ratio == pytest.approx(math.exp(-2 * q.imag * (second - first)), rel=1e-10)
    total = energy_balance(chain, response).power_in
    assert power_beyond(chain, response, -1.0) == pytest.approx(total, rel=1e-12)


def test_absorbing_layer_is_validated(chain_2d):
    with pytest.raises(ValueError):
        AbsorbingLayer(start_x=5.0, end_x=2.0, rate_max=1.0)
    with pytest.raises(ValueError):
        AbsorbingLayer(start_x=float("nan"), end_x=2.0, rate_max=1.0)
    layer = AbsorbingLayer.before_right_wall(chain_2d, 10.0, 0.7)
    assert layer.end_x == pytest.approx(chain_2d.positions[-1, 0])
    np.testing.assert_allclose(layer.rate(np.array([layer.start_x - 1, layer.start_x + 5, layer.end_x + 3])),
                               [0.0, 0.7 * 0.25, 0.7])


# ------------------------------------------------------------------------------------------
# Extraction
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("dt", [None, DT_HAT], ids=["continuous", "verlet"])
def test_slab_fit_of_the_chain_recovers_the_lattice_wavenumber(dt):
    """One grain per slab and no reflection in the window: the fitted k̂ + iα̂ per d_small is
    q̂/a exactly (residuals at round-off), and ĉ = ω̂/k̂."""
    omega, gamma = 0.7, 3.0
    q = chain_q(omega, gamma, dt)
    chain = chain_system(int(40 / q.imag) + 20, OVERLAP)
    u = driven_response(chain, omega, gamma, dt_hat=dt).x_amplitude
    x = chain.positions[:, 0]
    window = (2.0, x.max() - 20 / q.imag * SPACING)  # reflection there < e^{-40}
    fit = fit_slabs(x, u, chain.walls == 0, slab_width=0.5 * SPACING, x_min=window[0], x_max=window[1],
                    omega_hat=omega, average="coherent")
    assert fit.status == "ok" and fit.n_slabs == fit.n_fit
    assert fit.k_hat == pytest.approx(q.real / SPACING, rel=1e-10)
    assert fit.alpha_hat == pytest.approx(q.imag / SPACING, rel=1e-10)
    assert fit.c_hat == pytest.approx(omega * SPACING / q.real, rel=1e-10)
    assert fit.k_residual < 1e-9 and fit.alpha_residual < 1e-9


def test_slab_fit_standard_errors_match_the_scatter():
    """Grains at random x with a plane wave plus 3 % complex noise, 300 realisations: the
    reported standard errors of k̂ and α̂ equal the scatter of the estimates (within ±20 %, 5
    times the 4 % sampling error of a standard deviation from 300 samples), the estimates are
    unbiased (within 4 standard errors of the mean), and masked grains are ignored."""
    rng = np.random.default_rng(11)
    q = 0.4 + 0.01j
    estimates, errors = [], []
    for _ in range(300):
        x = rng.uniform(0, 80, 800)
        noise = 0.03 * (rng.standard_normal(800) + 1j * rng.standard_normal(800)) / math.sqrt(2)
        u = np.exp(1j * q * x) * (1 + noise)
        mask = np.ones(800, bool)
        mask[:20] = False
        u[:20] = 1e6  # garbage on masked grains must not matter
        fit = fit_slabs(x, u, mask, slab_width=1.0, omega_hat=0.4, clip=0.0, average="coherent")
        estimates.append((fit.k_hat, fit.alpha_hat))
        errors.append((fit.k_hat_err, fit.alpha_hat_err))
    estimates, errors = np.array(estimates), np.array(errors)
    scatter = estimates.std(axis=0, ddof=1)
    np.testing.assert_allclose(np.median(errors, axis=0) / scatter, 1.0, atol=0.2)
    bias = estimates.mean(axis=0) - [q.real, q.imag]
    assert np.all(np.abs(bias) < 4 * scatter / math.sqrt(300)), bias


def test_slab_fit_reports_too_few_slabs():
    fit = fit_slabs(np.array([0.1, 0.2]), np.array([1.0, 0.9]), np.ones(2, bool), slab_width=1.0,
                    omega_hat=1.0, average="coherent")
    assert fit.status.startswith("only 1 slabs") and math.isnan(fit.k_hat)


# ------------------------------------------------------------------------------------------
# Normal modes, density of states, ω*
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_modes", [None, 12], ids=["dense", "shift-invert"])
def test_chain_normal_modes_are_exact(n_modes):
    """Fixed–fixed chain of N free grains of mass m: ω̂_n = 2 sin(nπ/(2(N+1)))/√m, to round-off
    (1e-11 relative; dense eigh and eigsh shift-invert both reach ~1e-14)."""
    n_free, mass = 150, 1.7
    chain = chain_system(n_free + 2, OVERLAP, mass=mass)
    modes = normal_modes(chain, n_modes=n_modes, clamp_walls=True)
    assert modes.n_zero == 0 and modes.n_negative == 0
    n = np.arange(1, len(modes.eigenvalues) + 1)
    exact = 2 * np.sin(n * math.pi / (2 * (n_free + 1))) / math.sqrt(mass)
    np.testing.assert_allclose(modes.omega_hat, exact, rtol=1e-11)
    # the eigenvectors are M-orthonormal standing waves
    vec = modes.vectors
    np.testing.assert_allclose(vec.T @ (mass * vec), np.eye(vec.shape[1]), atol=1e-10)


def test_chain_density_of_states_and_debye_departure():
    """Fixed–fixed chain, N = 600: the histogram DOS holds in each bin the exact number of modes,
    (2(N+1)/π)(arcsin(ω̂_b/2) − arcsin(ω̂_a/2)), within 1.5 (the floor of a mode count, and the
    normalisation by N rather than N+1).  Its Debye law is D = const (D = 1), and the count
    leaves it as N(ω)/N_D(ω) = arcsin(ω̂/2)/(ω̂/2): ω̂* for a 10 % excess is the root of
    arcsin(z)/z = 1.1, z = ω̂/2, within 0.02 (mode spacing π/(N+1) ≈ 0.005, and the Debye
    prefactor fitted on the 8 lowest modes is high by (ω̂₈/2)²/6 ≈ 1e-4)."""
    n_free = 600
    chain = chain_system(n_free + 2, OVERLAP)
    omega = normal_modes(chain, clamp_walls=True).omega_hat
    dos = density_of_states(omega, bins=np.linspace(0, 2, 21))
    counts = dos.density * np.diff(dos.bin_edges) * dos.n_modes
    expected = 2 * (n_free + 1) / math.pi * np.diff(np.arcsin(dos.bin_edges / 2))
    np.testing.assert_allclose(counts, expected, atol=1.5)
    assert np.sum(dos.density * np.diff(dos.bin_edges)) == pytest.approx(1.0)
    z_star = brentq(lambda z: math.asin(z) / z - 1.1, 1e-3, 1.0)
    assert debye_departure_frequency(omega, 1, excess=0.1) == pytest.approx(2 * z_star, abs=0.02)
    assert math.isnan(debye_departure_frequency(omega, 1, excess=1.0))  # the chain never doubles Debye


# ------------------------------------------------------------------------------------------
# LAMMPS: K and C against pair granular forces on real packings
# ------------------------------------------------------------------------------------------


def _build_packing(folder: Path, dimension: int, pressure: float):
    from analysis.results import load_packing
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from tests.conftest import PACKING_TEMPLATES

    run = PackingRun(name="test", dimension=dimension, n_grains=256, pressure_target=pressure, seed=1,
                     width_factor=10.0 if dimension == 2 else 4.0)
    folder.mkdir(parents=True, exist_ok=True)
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return load_packing(folder / "packing.h5"), folder / "packing.data"


@pytest.fixture(scope="module")
def packings(tmp_path_factory):
    """256-grain packings: 2D at P̂ = 1e-2 and 1e-1, 3D at 1e-2 (about 1 s each)."""
    base = tmp_path_factory.mktemp("lr_packings")
    return {(d, p): _build_packing(base / f"d{d}_p{p:g}", d, p) for d, p in [(2, 1e-2), (2, 1e-1), (3, 1e-2)]}


class _LammpsForces:
    """One LAMMPS instance on a packing's data file, in the wave runs' geometry (x open) and
    contact law; forces in id order (= the packing's grain order)."""

    def __init__(self, data_file: Path, dimension: int, gamma: float):
        from grainsound.common import lammps_shim

        self.lmp = lammps_shim.new_instance(["-screen", "none", "-log", "none", "-nocite"])
        for line in ("units lj", f"dimension {dimension}", "atom_style sphere", "atom_modify map array",
                     "boundary f p p", "comm_modify vel yes", f"read_data {data_file}",
                     "pair_style granular",
                     f"pair_coeff * * hooke 1.0 {gamma!r} damping velocity tangential linear_nohistory 0.0 0.0",
                     # the data file carries the minimiser's leftover velocities (~1e-10): at rest
                     "velocity all set 0.0 0.0 0.0"):
            self.lmp.command(line)
        self.n = self.lmp.get_natoms()
        self.dim = dimension

    def forces(self) -> np.ndarray:
        self.lmp.command("run 0 post no")
        f = self.lmp.numpy.extract_atom("f")[: self.n, : self.dim].copy()
        ids = self.lmp.numpy.extract_atom("id")[: self.n].copy()
        return f[np.argsort(ids)].ravel()

    def set(self, grain: int, name: str, value: float) -> None:
        self.lmp.command(f"set atom {grain + 1} {name} {value!r}")

    def close(self):
        self.lmp.close()


def _probe_grains(system: LinearSystem, step: float, count: int = 6) -> list[int]:
    """Bulk non-rattler grains whose contacts all overlap by > 100 h and whose non-contact
    neighbours are all > 100 h away (the contact set is the same at ±h), spread along x, plus
    the one next to the driven wall and one with a contact through the periodic y boundary."""
    net = system.network
    pos = system.positions
    ok = (system.walls == 0) & ~system.rattler & ~system.isolated
    ok[net.pairs[net.overlap < 100 * step].ravel()] = False
    loose = find_contacts(pos, system.diameters + 200 * step, system.box_lengths, system.periodic,
                          overlap_fraction=0.0)
    touching = set(map(tuple, net.pairs.tolist()))
    for pair in loose.pairs.tolist():
        if tuple(pair) not in touching:
            ok[pair] = False
    candidates = np.flatnonzero(ok)
    wall_side = [int(candidates[np.argmin(pos[candidates, 0])])]
    raw_dy = pos[net.pairs[:, 1], 1] - pos[net.pairs[:, 0], 1]
    image = net.pairs[np.abs(net.branch[:, 1] - raw_dy) > 1e-9].ravel()
    through_y = [int(g) for g in image if ok[g]][:1]
    assert through_y, "no probe grain with a contact through the periodic y boundary"
    spread = candidates[np.linspace(0, len(candidates) - 1, count).astype(int)].tolist()
    return list(dict.fromkeys(wall_side + through_y + spread))


@pytest.mark.lammps
@pytest.mark.parametrize("dimension", [2, 3])
def test_stiffness_and_dashpot_match_lammps_forces(packings, dimension):
    """Columns of K are −∂F/∂u by central differences of LAMMPS's pair granular forces (±h along
    each axis for 8 grains), and columns of C are −∂F/∂v from a velocity given to the grain at
    ``run 0`` (at setup the dashpot sees the current v, no half-step).

    K tolerance, h = 1e-5 d: truncation h²/6 |∂³F| with |∂³F| ~ κ Z/r² ~ 10 κ/d² → 2e-10 κ;
    round-off: positions carry ε|x| ≤ 2.2e-16 × 25 d, a force noise κ ε|x| per contact, over 2h
    → 3e-10 κ × √Z; 1e-8 κ covers both with margin.  C is linear in v exactly: with v = 1 the
    difference of two forces of size ~κδ + γ is exact to a few ε, tolerance 1e-12 γ."""
    packing, data_file = packings[(dimension, 1e-2)]
    system = LinearSystem.from_packing(packing)
    step, gamma = 1e-5, 0.7
    grains = _probe_grains(system, step)
    assert len(grains) >= 6
    k = system.stiffness.toarray()
    c = gamma * system.dashpot.toarray()
    lmp = _LammpsForces(data_file, dimension, gamma)
    try:
        base = lmp.forces()
        # the static packing: the bulk is force-balanced in LAMMPS too (the same contacts)
        bulk_dofs = np.repeat((system.walls == 0) & ~system.rattler, dimension)
        assert np.abs(base[bulk_dofs]).max() < 1e-6 * packing.stats["mean_contact_force"]
        worst_k = worst_c = 0.0
        for g in grains:
            for a, name in enumerate("xyz"[:dimension]):
                x0 = float(packing.grains["positions"][g, a])
                lmp.set(g, name, x0 + step)
                plus = lmp.forces()
                lmp.set(g, name, x0 - step)
                minus = lmp.forces()
                lmp.set(g, name, x0)
                column = -(plus - minus) / (2 * step)
                worst_k = max(worst_k, np.abs(column - k[:, g * dimension + a]).max())
                lmp.set(g, "v" + name, 1.0)
                moving = lmp.forces()
                lmp.set(g, "v" + name, 0.0)
                worst_c = max(worst_c, np.abs(-(moving - base) - c[:, g * dimension + a]).max())
        np.testing.assert_allclose(lmp.forces(), base, rtol=0, atol=1e-15)  # restored exactly
    finally:
        lmp.close()
    assert worst_k < 1e-8, worst_k
    assert worst_c < 1e-12, worst_c


@pytest.mark.lammps
@pytest.mark.parametrize("key", [(2, 1e-2), (2, 1e-1), (3, 1e-2)], ids=["2d-p0.01", "2d-p0.1", "3d-p0.01"])
def test_packing_is_stable_and_its_modes_converge(packings, key):
    """The fully periodic backbone (rattlers removed) of a jammed packing is a stable minimum:
    no eigenvalue of M^{-1/2}KM^{-1/2} below −1e-10 of its largest diagonal element, and exactly D
    zero modes (the rigid translations).  The 12 lowest eigenvalues from eigsh in shift-invert
    mode equal the dense ones to 1e-12 (both are round-off accurate, ~1e-15 measured)."""
    packing, _ = packings[key]
    dim = key[0]
    system = LinearSystem.from_packing(packing, periodic=[True] * dim)
    dense = normal_modes(system)
    assert dense.n_negative == 0 and dense.n_zero == dim
    lowest = normal_modes(system, n_modes=12)
    np.testing.assert_allclose(lowest.eigenvalues, dense.eigenvalues[:12], rtol=0, atol=1e-12)
    dos = density_of_states(dense.omega_hat, bins=30)
    assert dos.n_modes == len(dense.grains) * dim - dim


@pytest.mark.lammps
@pytest.mark.parametrize("omega,gamma", [(0.5, 1.0), (1.0, 0.1), (0.2, 0.0)])
def test_energy_balance_on_a_packing(packings, omega, gamma):
    """The energy balance on a real 2D packing with walls and a layer, to the same 1e-12."""
    packing, _ = packings[(2, 1e-2)]
    system = LinearSystem.from_packing(packing)
    layer = AbsorbingLayer.designed(system, omega, k_hat=omega / 0.8, n_wavelengths=1.0)
    balance = energy_balance(system, driven_response(system, omega, gamma, layer))
    assert abs(balance.relative_residual) < 1e-12, balance


@pytest.mark.lammps
def test_replicated_packing_is_a_force_balanced_long_channel(packings):
    """Three copies of a packing along x: the contacts across the periodic x face reappear
    between the copies (contacts = 3 × open + 2 × the face contacts), the bulk stays force
    balanced to the packing's own 1e-6 criterion, only the outer walls remain, and the driven
    solve of the long channel still balances its energy."""
    packing, _ = packings[(2, 1e-2)]
    single = LinearSystem.from_packing(packing)
    periodic = LinearSystem.from_packing(packing, periodic=[True, True])
    long = LinearSystem.from_packing(packing, copies=3)
    across = periodic.network.n_contacts - single.network.n_contacts
    assert across > 0
    assert long.network.n_contacts == 3 * single.network.n_contacts + 2 * across
    from analysis.packing import net_forces

    bulk = (long.walls == 0) & ~long.rattler
    residual = np.abs(net_forces(long.n_grains, long.network)[bulk]).max() / long.network.force.mean()
    assert residual < 1e-6
    assert (long.walls == -1).sum() == (single.walls == -1).sum()
    assert (long.walls == 1).sum() == (single.walls == 1).sum()
    assert long.positions[long.walls == 1, 0].min() > 2 * packing.box_lengths[0]
    response = driven_response(long, 0.5, 1.0)
    assert abs(energy_balance(long, response).relative_residual) < 1e-12


# ------------------------------------------------------------------------------------------
# The channel sweep against SuperLU
# ------------------------------------------------------------------------------------------

#: (ω̂, γ̂, Δt̂, layer) of the solver comparisons: damped, over-damped, time-discrete, and the
#: undamped channel whose only loss is the layer.
SOLVER_POINTS = [(0.5, 1.0, None, False), (0.05, 1.0, None, True), (2.0, 40.0, None, False),
                 (1.0, 0.1, 0.05, True), (1.5, 0.0, None, True)]


def _solvers_agree(system, omega, gamma, dt, with_layer):
    """max over the grains of |û_channel − û_SuperLU| / max |û|, and the sweep's residual."""
    layer = (AbsorbingLayer.before_right_wall(system, 0.3 * np.ptp(system.positions[:, 0]), 0.5 * omega)
             if with_layer else None)
    sweep = driven_response(system, omega, gamma, layer, dt, solver="channel")
    superlu = driven_response(system, omega, gamma, layer, dt, solver="sparse")
    scale = np.abs(superlu.displacement).max()
    return np.abs(sweep.displacement - superlu.displacement).max() / scale, sweep.residual


@pytest.mark.parametrize("omega,gamma,dt,with_layer", SOLVER_POINTS)
def test_channel_sweep_is_the_sparse_solve_on_a_lattice_channel(omega, gamma, dt, with_layer):
    """The checkpointed block sweep and SuperLU solve the same equations: they agree to round-off
    times the condition number (measured ≤ 2.2e-12 here, the undamped channel; its residual 1.8e-12);
    the tolerance is the engine's 1e-10 for both."""
    difference, residual = _solvers_agree(disordered_lattice_channel(), omega, gamma, dt, with_layer)
    assert difference < 1e-10 and residual < 1e-10


def test_channel_sweep_on_the_chain_is_the_exact_lattice_solution():
    """In 1D and 3D the sweep (blocks of several grains) reproduces the exact finite chain."""
    for dimension in (1, 3):
        system = chain_system(N_CHAIN, OVERLAP, dimension=dimension)
        response = driven_response(system, 0.7, 3.0, solver="channel")
        exact = exact_chain_field(chain_q(0.7, 3.0, None), N_CHAIN)
        assert np.abs(response.x_amplitude - exact).max() / np.abs(exact).max() < 1e-10


def test_solver_choice_is_validated(chain_2d):
    with pytest.raises(ValueError, match="solver must be one of"):
        driven_response(chain_2d, 0.5, 1.0, solver="gmres")
    pos, box, *_ = triangular_crystal(spacing=0.95, columns=6, row_pairs=3)
    periodic = LinearSystem.from_arrays(pos, np.ones(len(pos)), np.ones(len(pos)), np.zeros(len(pos), int),
                                        box, [True, True])
    with pytest.raises(ValueError, match="solver='channel' needs a channel"):
        driven_response(periodic, 0.5, 1.0, solver="channel")


@pytest.mark.lammps
@pytest.mark.parametrize("key", [(2, 1e-2), (2, 1e-1), (3, 1e-2)])
@pytest.mark.parametrize("copies", [1, 3])
def test_channel_sweep_is_the_sparse_solve_on_packings(packings, key, copies):
    """Real 2D and 3D packings (rattlers, walls, isolated grains), single and replicated along x:
    the sweep equals SuperLU to 1e-10 at every solver point."""
    system = LinearSystem.from_packing(packings[key][0], copies=copies)
    for omega, gamma, dt, with_layer in SOLVER_POINTS:
        difference, residual = _solvers_agree(system, omega, gamma, dt, with_layer)
        assert difference < 1e-10, (omega, gamma, dt, with_layer, difference)
        assert residual < 1e-10
