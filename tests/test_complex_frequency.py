"""The complex-frequency identity of the bonded network and the attenuation budget (docs/linear_response.md,
'The complex-frequency identity and the attenuation budget').

Without pre-stress C = (γ/κ) K, so K − iω̂C − ω̂²M = (1 − iω̂γ̂)(K − Ω̂²M) with Ω̂² = ω̂²/(1 − iω̂γ̂):
the damped bonded network at (ω̂, γ̂) is the undamped one at Ω̂, exactly.  The absorbing layer's
viscous term is not ∝ K; it carries over only as η' = η Ω̂/ω̂ (checked both ways: with the mapping the
identity holds, with the layer's own η it does not).  The contact network's pre-stress term breaks the
identity (checked: far above round-off at every pressure).

Tolerance of the identity: 1e-10 relative L2.  Both sides are backward-stable sparse LU solves of
matrices that differ only by the scalar factor (1 − iω̂γ̂) and its rounding, so they differ by
~ε·cond(A); cond(A) ≲ 1e4 for these 256-grain channels (K's cond ~ (L/d)² ~ 1e3–1e4, damped), i.e.
≲ 1e-12; the largest measured is ~1e-14.  The unmapped layer or the pre-stress term moves
the field by ≥ 4e-6 (measured), so 1e-10 separates the identity from any real deviation.
"""

from __future__ import annotations

import cmath
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from tests.conftest import PACKING_TEMPLATES

from analysis.budget import (attenuation_budget, budget_table, channel_fits, channel_profiles, closure_with_error,
                             kelvin_voigt_attenuation, prestress_damping_correction, prestress_deviation,
                             viscous_attenuation, zero_damping_limit)
from analysis.linear_response import (AbsorbingLayer, LinearSystem, chain_system, complex_frequency,
                                      driven_response, undamped_equivalent)
from analysis.results import load_packing
from analysis.theory import q_hat_lattice
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.spec import PackingRun

IDENTITY_RTOL = 1e-10
#: (ω̂, γ̂): weak and strong damping, below and above ω̂* of these packings, ω̂γ̂ from 0.003 to 3.
POINTS = [(0.03, 0.1), (0.2, 1.0), (0.5, 0.03), (1.0, 0.3), (1.5, 2.0)]
PRESSURES = (1e-3, 1e-2, 1e-1)


def _build(folder: Path, dimension: int, pressure: float):
    run = PackingRun(name="cf", dimension=dimension, n_grains=256, pressure_target=pressure, seed=2,
                     width_factor=10.0 if dimension == 2 else 4.0)
    folder.mkdir(parents=True, exist_ok=True)
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return load_packing(folder / "packing.h5")


@pytest.fixture(scope="module")
def packings(tmp_path_factory):
    """256-grain packings: 2D at the three pressures, 3D at P̂ = 1e-2 (about 1 s each)."""
    base = tmp_path_factory.mktemp("complex_frequency")
    built = {(2, p): _build(base / f"d2_p{p:g}", 2, p) for p in PRESSURES}
    built[(3, 1e-2)] = _build(base / "d3_p0.01", 3, 1e-2)
    return built


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _layer(system: LinearSystem) -> AbsorbingLayer:
    length = 0.3 * float(np.ptp(system.positions[:, 0]))
    return AbsorbingLayer.before_right_wall(system, length, 0.4)


def _undamped_by_hand(system: LinearSystem, big_omega: complex, eta: np.ndarray) -> np.ndarray:
    """(K − iΩ̂ diag(η) − Ω̂² M) û = f̂ assembled and solved here, independently of the engine."""
    dim = system.dimension
    a = (system.stiffness.astype(complex) - 1j * big_omega * sp.diags(np.repeat(eta, dim).astype(complex))
         - big_omega**2 * sp.diags(system.mass_dofs)).tocsr()
    free = np.flatnonzero(np.repeat((system.walls == 0) & ~system.isolated, dim))
    u = np.zeros(system.n_grains * dim, complex)
    u[np.flatnonzero(system.walls == -1) * dim] = 1.0
    fixed = np.flatnonzero(np.repeat(system.walls != 0, dim))
    u[free] = spla.spsolve(a[free][:, free].tocsc(), -(a[free][:, fixed] @ u[fixed]))
    return u.reshape(-1, dim)


def test_complex_frequency_is_the_principal_root_and_first_order_shift():
    """Ω̂² (1 − iω̂γ̂) = ω̂², Re Ω̂ > 0, 0 ≤ arg Ω̂ < π/4; Ω̂ = ω̂(1 + iω̂γ̂/2) to first order; γ̂ = 0 gives ω̂."""
    for w, g in POINTS + [(0.7, 0.0), (2.0, 50.0)]:
        big = complex_frequency(w, g)
        assert abs(big**2 * (1 - 1j * w * g) - w**2) <= 1e-14 * w**2
        assert big.real > 0 and 0.0 <= cmath.phase(big) < math.pi / 4
    assert complex_frequency(0.7, 0.0) == 0.7
    w, g = 0.1, 1e-4
    assert abs(complex_frequency(w, g) / (w * (1 + 0.5j * w * g)) - 1) < 1e-9  # second order: (ω̂γ̂)² = 1e-10
    assert complex_frequency(1.0, 1.0, kappa=2.0) == pytest.approx(complex_frequency(1.0, 0.5))


def test_chain_dispersion_at_the_complex_frequency():
    """The lattice's damped dispersion 4 sin²(q̂/2) = ω̂²/(1 − iω̂γ̂) is the undamped one at Ω̂ (1e-12)."""
    for w, g in POINTS:
        q = q_hat_lattice(w, g)
        assert abs(4 * cmath.sin(q / 2) ** 2 - complex_frequency(w, g) ** 2) < 1e-12 * w**2


@pytest.mark.parametrize("dimension", [2, 3])
@pytest.mark.parametrize("omega,gamma", POINTS)
def test_bonded_response_is_the_undamped_response_at_the_complex_frequency(packings, dimension, omega, gamma):
    """Bonded network: driven_response(ω̂, γ̂) = undamped_equivalent (Ω̂) grain by grain, without and with
    the absorbing layer, in continuous time and for velocity Verlet (Δt̂ = 0.05), to 1e-10."""
    system = LinearSystem.from_packing(packings[(dimension, 1e-2)], network="bonds")
    layer = _layer(system)
    for lay in (None, layer):
        for dt in (None, 0.05):
            damped = driven_response(system, omega, gamma, lay, dt_hat=dt).displacement
            equivalent = undamped_equivalent(system, omega, gamma, lay, dt_hat=dt)
            assert equivalent.gamma_hat == 0.0 and equivalent.residual < 1e-12
            assert _relative(equivalent.displacement, damped) < IDENTITY_RTOL, (lay is not None, dt)


@pytest.mark.parametrize("omega,gamma", POINTS)
def test_the_layer_holds_the_identity_only_with_its_coefficient_mapped(packings, omega, gamma):
    """η' = η Ω̂/ω̂ (assembled here by hand) reproduces the damped field to 1e-10; the layer's own η at Ω̂
    does not: the absorber's viscous term is not ∝ K and breaks the plain identity.  The break is
    measured 4.5e-6 to 1.4e-2 of the field (small where the wave barely reaches the layer: ω̂γ̂ = 3);
    required > 1e3 × the identity's tolerance."""
    system = LinearSystem.from_packing(packings[(2, 1e-2)], network="bonds")
    layer = _layer(system)
    damped = driven_response(system, omega, gamma, layer)
    big = complex_frequency(omega, gamma)
    mapped = _undamped_by_hand(system, big, damped.eta * big / omega)
    plain = _undamped_by_hand(system, big, damped.eta)
    assert _relative(mapped, damped.displacement) < IDENTITY_RTOL
    print(f"ω̂ = {omega}, γ̂ = {gamma}: mapped {_relative(mapped, damped.displacement):.1e}, "
          f"plain {_relative(plain, damped.displacement):.2e}")
    assert _relative(plain, damped.displacement) > 1e3 * IDENTITY_RTOL


@pytest.mark.parametrize("pressure", PRESSURES)
def test_prestress_breaks_the_identity_of_the_contact_network(packings, pressure):
    """Contact network: the identity fails by far more than round-off (≥ 1e-6) at every P̂, while its
    bonded twin on the same packing holds it; the deviation is reported by prestress_deviation."""
    pk = packings[(2, pressure)]
    contacts = LinearSystem.from_packing(pk)
    bonds = LinearSystem.from_packing(pk, network="bonds")
    x = contacts.positions[:, 0]
    x0 = float(x[contacts.walls == -1].max())
    layer = _layer(contacts)
    for omega, gamma in [(0.2, 1.0), (0.5, 0.3)]:
        dev = prestress_deviation(contacts, bonds, omega, gamma, x0 + 2.0, layer.start_x, layer)
        assert dev.identity_residual > 1e-6 and dev.field_difference > 1e-6
        assert math.isfinite(dev.alpha_contacts) and math.isfinite(dev.alpha_bonds)
        equivalent = undamped_equivalent(bonds, omega, gamma, layer).displacement
        assert _relative(equivalent, driven_response(bonds, omega, gamma, layer).displacement) < IDENTITY_RTOL
    with pytest.raises(ValueError, match="contact network first"):
        prestress_deviation(bonds, contacts, 0.2, 1.0, x0 + 2.0, layer.start_x)


@pytest.mark.parametrize("pressure", PRESSURES)
def test_the_damped_contact_network_is_the_undamped_one_at_the_complex_frequency_plus_its_geometric_term(
        packings, pressure):
    """K − iω̂γ̂C − ω̂²M = (1 − iω̂γ̂)(K − Ω̂²M) + iω̂γ̂K_g: the damped contact field is the undamped one at Ω̂
    plus the solve of that one term (prestress_damping_correction), to 1e-10 of the field, with and without
    the layer and at κ = 2; the term itself is ≥ 1e-6 of the field (the test can fail), and exactly 0 for bonds
    (K_g = 0)."""
    pk = packings[(2, pressure)]
    contacts = LinearSystem.from_packing(pk)
    layer = _layer(contacts)
    # κ = 2 too: the term is iω̂(γ̂/κ)K_g, and Ω̂ that of γ̂/κ
    for system, lay in ((contacts, None), (contacts, layer), (LinearSystem.from_packing(pk, kappa=2.0), layer)):
        for omega, gamma in POINTS:
            damped = driven_response(system, omega, gamma, lay).displacement
            at_omega = undamped_equivalent(system, omega, gamma, lay).displacement
            correction = prestress_damping_correction(system, omega, gamma, lay).displacement
            assert _relative(at_omega + correction, damped) < IDENTITY_RTOL, (system.kappa, lay is not None, omega,
                                                                              gamma)
            assert np.linalg.norm(correction) > 1e-6 * np.linalg.norm(damped)
    bonds = LinearSystem.from_packing(pk, network="bonds")
    assert sp.linalg.norm(bonds.stiffness - bonds.kappa * bonds.dashpot) <= 1e-14 * sp.linalg.norm(bonds.stiffness)
    assert np.abs(prestress_damping_correction(bonds, 0.2, 1.0, _layer(bonds)).displacement).max() <= 1e-14


def test_the_budget_solves_hold_the_identity_for_bonds_and_their_closure_has_an_error(packings):
    """channel_profiles: the undamped bonded solve at Ω̂ equals the damped bonded network slab by slab (1e-10 of
    the largest slab mean: its identity), every solve gives the same slabs; closure_with_error is 0 to 1e-9 for
    that pair (with a jackknife error as small) and non-zero for the contact network's prediction; an unknown
    solve is refused."""
    pks = [packings[(2, p)] for p in PRESSURES]
    systems: dict = {}
    omega, gamma = 0.5, 0.3
    profiles = {solve: channel_profiles(pks, omega, [gamma], solve, systems=systems)[gamma]
                for solve in ("damped_contacts", "undamped_contacts", "undamped_bonds", "damped_bonds")}
    for damped, undamped in zip(profiles["damped_bonds"], profiles["undamped_bonds"]):
        scale = np.abs(damped.u_sum).max()
        assert np.abs(damped.u_sum - undamped.u_sum).max() < 1e-10 * scale
    counts = {solve: [tuple(p.count) for p in prof] for solve, prof in profiles.items()}
    assert len({tuple(c) for c in counts.values()}) == 1
    closure, error = closure_with_error(profiles["damped_bonds"], profiles["undamped_bonds"], omega, 2.0)
    assert abs(closure) < 1e-9 and error < 1e-9
    closure, error = closure_with_error(profiles["damped_contacts"], profiles["undamped_contacts"], omega, 2.0)
    assert math.isfinite(closure) and abs(closure) > 1e-6 and math.isfinite(error) and error > 0
    with pytest.raises(ValueError, match="solve must be one of"):
        channel_fits(pks, omega, [gamma], "contacts")
    with pytest.raises(ValueError, match="profiles"):
        closure_with_error(profiles["damped_contacts"][:2], profiles["undamped_contacts"], omega, 2.0)


def test_budget_table_rows_add_up_and_carry_their_window_and_errors(packings):
    """budget_table on three small channels: one row per (ω̂, γ̂ > 0), α̂_meas = α̂_bonds + stiffness + damping
    shares exactly, the closure is α̂_pred/α̂_meas − 1 with a finite jackknife error, every row has its window and
    a reliability flag, and γ̂ = 0 gives the scattering rows only."""
    pks = [packings[(2, p)] for p in PRESSURES]
    rows, scattering = budget_table(pks, 1e-2, [0.3, 1.0], [0.0, 0.1, 0.3, 1.0])
    assert len(rows) == 6 and len(scattering) == 2 and {r["gamma_hat"] for r in rows} == {0.1, 0.3, 1.0}
    for r in rows:
        assert r["alpha_measured"] == pytest.approx(r["alpha_bonds"] + r["alpha_prestress_stiffness"]
                                                    + r["alpha_prestress_damping"], rel=1e-12)
        assert r["closure"] == pytest.approx(r["alpha_predicted"] / r["alpha_measured"] - 1, rel=1e-9, abs=1e-15)
        assert r["window"] > 0 and isinstance(r["reliable"], bool)
        assert math.isfinite(r["closure_err"]) and math.isfinite(r["alpha_measured_err"])


def test_viscous_attenuation_is_the_kelvin_voigt_medium_for_no_dispersion():
    """s = 1: α̂ = Im(ω̂/(ĉ√(1 − iω̂γ̂))), the exact 1D Kelvin–Voigt medium (1e-14); to first order in ω̂γ̂
    α̂_visc = s k̂ω̂γ̂/2 (relative 1e-3 at ω̂γ̂ = 1e-3, the second-order term)."""
    c = 0.7
    for w, g in POINTS:
        exact = (w / (c * cmath.sqrt(1 - 1j * w * g))).imag
        assert kelvin_voigt_attenuation(w / c, w, g) == pytest.approx(exact, rel=1e-14)
    w, g, k = 0.5, 2e-3, 0.6
    for s in (1.0, 1.3, 2.0):
        assert viscous_attenuation(k, s, w, g) == pytest.approx(s * k * w * g / 2, rel=1e-3)


def test_attenuation_budget_closes_on_an_additive_medium():
    """A synthetic medium whose bonded α̂ at γ̂ = 1 is exactly scattering + dispersive viscous (k̂ ∝ ω̂^1.2):
    additive closure 0 (1e-12), s = 1.2; a 10 % pre-stress excess of the measured α̂ over the bonds split as
    8 % stiffness (the undamped contacts at Ω̂) and the rest damping, the closure then the prediction's
    misfit; a 5 % excess of the bonded α̂ shows as the additive closure."""
    omegas = np.geomspace(0.05, 1.0, 6)
    gammas = np.array([0.0, 0.03, 0.1, 1.0])
    k0 = 1.4 * omegas**1.2
    scatt = 0.02 * omegas**2
    # at the two smallest γ̂ exactly linear in γ̂ (their γ̂ → 0 limit is the scattering part), at γ̂ = 1 additive
    alpha_b = np.column_stack([scatt, scatt + 0.03 * 0.5, scatt + 0.1 * 0.5,
                               scatt + [viscous_attenuation(k, 1.2, w, 1.0) for k, w in zip(k0, omegas)]])
    k_b = k0[:, None] * (1 + 0.1 * gammas[None, :])
    assert zero_damping_limit(gammas, k_b[2]) == pytest.approx(k0[2], rel=1e-12)
    points = attenuation_budget(1e-2, omegas, gammas, 1.1 * alpha_b, 1.08 * alpha_b, alpha_b, k_b)
    assert len(points) == len(omegas) * 3
    for p in points:
        assert p.dispersion_exponent == pytest.approx(1.2, rel=1e-9)
        assert p.alpha_scattering == pytest.approx(0.02 * p.omega_hat**2, rel=1e-9)
        assert p.alpha_prestress == pytest.approx(0.1 * p.alpha_bonds, rel=1e-12)
        assert p.alpha_prestress_stiffness == pytest.approx(0.08 * p.alpha_bonds, rel=1e-12)
        assert p.alpha_prestress_damping == pytest.approx(0.02 * p.alpha_bonds, rel=1e-9)
        assert p.closure == pytest.approx(1.08 / 1.1 - 1, rel=1e-12)
        assert p.alpha_dispersion > 0  # s > 1: phase faster than group speed adds attenuation
        if p.gamma_hat == 1.0:
            assert abs(p.additive_closure) < 1e-12
    excess = alpha_b * np.where(gammas == 1.0, 1.05, 1.0)
    for p in attenuation_budget(1e-2, omegas, gammas, excess, excess, excess, k_b):
        assert abs(p.closure) < 1e-15
        if p.gamma_hat == 1.0:
            assert p.additive_closure == pytest.approx(-0.05 / 1.05, rel=1e-9)
    with pytest.raises(ValueError, match="two positive"):
        zero_damping_limit(np.array([0.0, 1.0]), np.array([1.0, 2.0]))
