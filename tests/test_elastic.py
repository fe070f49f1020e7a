"""The quasi-static longitudinal modulus M and speed c_L (analysis.elastic; docs/waves.md, 'Independent speed c_L')."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.elastic import longitudinal_modulus
from analysis.linear_response import LinearSystem

from tests.conftest import PACKING_TEMPLATES


def _square_lattice(n_columns=60, n_rows=4, a=0.9, mass=1.0):
    col, row = np.meshgrid(np.arange(n_columns), np.arange(n_rows), indexing="ij")
    pos = np.column_stack([(col.ravel() + 0.5) * a, (row.ravel() + 0.5) * a])
    walls = np.where(col.ravel() == 0, -1, np.where(col.ravel() == n_columns - 1, 1, 0))
    n = len(pos)
    return LinearSystem.from_arrays(pos, np.ones(n), np.full(n, mass), walls, [n_columns * a, n_rows * a],
                                    [False, True])


@pytest.mark.parametrize("a,mass", [(0.9, 1.0), (0.8, 2.5)])
def test_square_lattice_is_exact(a, mass):
    """Each row is a chain: σ_xx = κε (force κaε per row, rows a apart), ρ = m/a², so M = κ and
    c_L = a√(κ/m).  Exact up to the sparse solve's round-off (1e-15 relative; 1e-10 allowed)."""
    r = longitudinal_modulus(_square_lattice(a=a, mass=mass))
    assert r.modulus == pytest.approx(1.0, rel=1e-10)
    assert r.density == pytest.approx(mass / a**2, rel=1e-12)
    assert r.c_longitudinal == pytest.approx(a / math.sqrt(mass), rel=1e-10)
    # the relaxed field is affine here: no wall layer, no non-affine part
    assert r.strain == pytest.approx(r.end_to_end_strain, rel=1e-10)
    assert r.strain_residual < 1e-10 and r.force_balance < 1e-10


def test_chain_is_exact():
    """1D chain of spacing a: M = κa (force per unit strain), ρ = m/a, c_L = a√(κ/m)."""
    a, n, mass = 0.9, 50, 2.0
    pos = (a * (np.arange(n) + 0.5))[:, None]
    walls = np.zeros(n, int)
    walls[0], walls[-1] = -1, 1
    r = longitudinal_modulus(LinearSystem.from_arrays(pos, np.ones(n), np.full(n, mass), walls, [a * n], [False]))
    assert r.modulus == pytest.approx(a, rel=1e-10)
    assert r.c_longitudinal == pytest.approx(a * math.sqrt(1.0 / mass), rel=1e-10)


def test_needs_walls_and_an_open_x():
    s = _square_lattice()
    periodic = LinearSystem.from_arrays(s.positions, s.diameters, s.masses, s.walls, s.box_lengths, [True, True])
    with pytest.raises(ValueError, match="open"):
        longitudinal_modulus(periodic)


@pytest.mark.lammps
def test_disordered_packing_relaxes_below_affine_and_matches_the_plane_wave(tmp_path):
    """A 600-disc packing at P̂ = 1e-2: the non-affine relaxation lowers c_L below the affine
    estimate, and c_L agrees with the independent dynamic estimate, the frequency of the fully
    periodic packing's longest longitudinal plane wave (normal modes): the two differ by the
    finite-q dispersion and the walls (within 1 % on the 3000-disc campaign packings at this
    pressure, 2.3 % at P̂ = 0.1; 5 % allowed for this small one)."""
    from analysis.linear_response import normal_modes, plane_wave_speeds
    from analysis.results import load_packing
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from grainsound.waves.plan import packing_bounds

    spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=1e-2, seed=3)
    folder = tmp_path / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    packing = load_packing(folder / "packing.h5")
    r = longitudinal_modulus(LinearSystem.from_packing(packing))
    assert r.force_balance < 1e-8 and r.residual < 1e-8
    assert r.strain_residual > 1e-4  # the relaxed field is not affine
    assert r.c_longitudinal < packing_bounds(packing).c_affine
    periodic = LinearSystem.from_packing(packing, periodic=[True, True])
    c_modes = plane_wave_speeds(periodic, normal_modes(periodic, n_modes=30), axis=0)[0]
    assert r.c_longitudinal == pytest.approx(c_modes, rel=0.05)


@pytest.mark.lammps
def test_c_L_reaches_summary_csv(tmp_path):
    """The linear engine's job stores the packing's c_L, and waves_row (summary.csv) carries it."""
    from analysis.results import load_packing, load_waves_run, waves_row
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from grainsound.waves.spec import WavesRun
    from grainsound.waves.jobs import solve_linear_run

    spec = PackingRun(name="t", dimension=2, n_grains=300, pressure_target=1e-2, seed=1, width_factor=4.0)
    folder = tmp_path / "packings" / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=1e-2, seed=1, omega_hat=0.5, gamma_hat=1.0,
                   amplitude=1e-6, absorber_length=10.0, absorber_strength=1.0, engine="linear")
    out = tmp_path / "waves" / run.run_id / "linear.h5"
    out.parent.mkdir(parents=True)
    solve_linear_run(run.as_dict(), folder / "packing.h5", out)
    row = waves_row(load_waves_run(out))
    expected = longitudinal_modulus(LinearSystem.from_packing(load_packing(folder / "packing.h5"))).c_longitudinal
    assert row["c_L_hat"] == pytest.approx(expected, rel=1e-12) and 0.3 < row["c_L_hat"] < 1.5


@pytest.mark.lammps
def test_low_frequency_phase_speed_reaches_c_L(tmp_path):
    """The low-frequency must-show on a small packing (docs/waves.md): the linear engine's phase speed at ω̂ = 0.02 (γ̂ = 0.1,
    the packing replicated along x so that the fit window holds ≥ 4 wavelengths before a designed
    absorbing layer; the pipeline's window and slab fit) equals the static c_L of the relaxed uniaxial
    strain within 5 % (the required bound), and the fit is flagged reliable.  The two are independent
    routes to the same modulus: a static strain line-fit and a dynamic phase slope."""
    import math

    from analysis.elastic import longitudinal_modulus
    from analysis.linear_response import AbsorbingLayer, LinearSystem, driven_response
    from analysis.results import load_packing
    from analysis.waves import fit_field
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from tests.conftest import PACKING_TEMPLATES

    spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=0.1, seed=1)
    run_packing_job(spec.as_dict(), tmp_path / "packing.h5", tmp_path / "packing.data", tmp_path / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    packing = load_packing(tmp_path / "packing.h5")
    c_l = longitudinal_modulus(LinearSystem.from_packing(packing)).c_longitudinal
    omega = 0.02
    wavelength = 2 * math.pi * c_l / omega
    copies = math.ceil((7 * wavelength + 10.0) / float(packing.box_lengths[0]))
    system = LinearSystem.from_packing(packing, copies=copies)
    layer = AbsorbingLayer.designed(system, omega, 2 * math.pi / wavelength, 3.0)
    response = driven_response(system, omega, 0.1, layer=layer)
    x0, walls = system.positions[:, 0], system.walls
    x_right = float(x0[walls == 1].min())
    fit = fit_field(response.x_amplitude, x0, walls == 0, system.rattler, omega, x_left=float(x0[walls == -1].max()),
                    x_right=x_right, d_max=float(system.diameters.max()), slab_width=1.0,
                    absorber_length=x_right - layer.start_x)
    print(f"c_L = {c_l:.4f}, ĉ = {fit.fit.c_hat:.4f}, ratio {fit.fit.c_hat / c_l:.4f}, {copies} copies")
    assert fit.reliable, fit.reason
    assert fit.fit.c_hat / c_l == pytest.approx(1.0, abs=0.05)
