"""LAMMPS cross-check of the plane-wave damping (lammps_inputs/plane_wave.lmp, grainsound.waves.plane_wave):
a plane-wave initial velocity decays in LAMMPS as the linear equations predict.

* A triangular crystal with a bond at every neighbour: the plane wave along a lattice row is one normal
  mode, so its velocity projection is exactly a damped cosine of the time-discrete oscillator LAMMPS
  integrates (no linear-engine code involved in the reference).
* A jammed 256-disc periodic packing (bonded network): LAMMPS's V(t) against the linear equations
  integrated step for step (analysis.plane_wave_decay.linear_time_series), and its Γ against the
  linear engine's linewidth (analysis.plane_waves.plane_wave_line).

Each would fail if the deck's dashpot (value or sign), masses, initial velocity or projection were wrong.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from analysis.linear_response import LinearSystem
from analysis.plane_wave_decay import damped_cosine_fit, linear_time_series, series_line, stability_frequency
from analysis.plane_waves import periodic_backbone, plane_wave, plane_wave_line
from grainsound.waves.plane_wave import run_plane_wave
from tests.test_linear_response import triangular_crystal

pytestmark = pytest.mark.lammps

#: Velocity amplitude A: displacements ~A/Ω ≲ 1e-5 d, so the bonds' geometric nonlinearity (relative
#: O(u/r)) stays ≲ 1e-5 of the signal.
AMPLITUDE = 1.0e-6
#: Max |V_LAMMPS − V_linear| (V(0) = 1): the nonlinearity above plus round-off; measured 2e-7 on 1981 and
#: on 256 discs.  A 1 % error of γ̂ alone would move V by ~1e-3 at t = 1/Γ, a mass or projection error by O(1).
SERIES_TOLERANCE = 2.0e-5


def discrete_mode(omega0: float, width: float, dt: float) -> tuple[float, float]:
    """(Γ_eff, ω̂_d,eff) of one mode (ω̂_0² = μ, Γ = γ̂μ) under velocity Verlet with the half-step dashpot.

    u_{n+1} − 2u_n + u_{n−1} = −μΔt² u_n − ΓΔt (u_n − u_{n−1}) has roots λ of
    λ² + (μΔt² + ΓΔt − 2)λ + (1 − ΓΔt) = 0 (grainsound.common.timestep), so the records are exactly
    a e^{−Γ_eff t/2} cos(ω̂_d t + φ) with |λ|² = 1 − ΓΔt, i.e. Γ_eff = −ln(1 − ΓΔt)/Δt (= Γ(1 + ΓΔt/2 + …)),
    and cos(ω̂_d Δt) = (2 − μΔt² − ΓΔt)/(2|λ|).
    """
    modulus = math.sqrt(1.0 - width * dt)
    return -math.log(1.0 - width * dt) / dt, math.acos((2.0 - omega0**2 * dt**2 - width * dt) / (2.0 * modulus)) / dt


@pytest.mark.parametrize("polarisation", ["longitudinal", "transverse"])
def test_crystal_mode_decays_at_the_discrete_dashpot_rate(tmp_path, polarisation):
    """Triangular crystal (a = 0.95, unit discs, m = d² = 1), a bond at every neighbour (no pre-stress):
    k = 2π/L_x along a row is one mode (tests/test_plane_waves.py), ω̂_0² its Bloch eigenvalue and, C = K,
    Γ = γ̂ω̂_0².  The LAMMPS record is fitted by a damped cosine over 4/Γ and must give the discrete
    oscillator's Γ_eff and ω̂_d to 1e-5 (the fit of an exact damped cosine is exact to round-off; the
    residual is the O(A) nonlinearity), and Re V(0) = 1 (masses, initial velocity, projection).
    Γ_eff − Γ = ΓΔt/2 relative (here 1.6e-3), so the test also tells γ̂ from a dashpot off by 0.1 %."""
    pos, box, _, _, _ = triangular_crystal(spacing=0.95, columns=8, row_pairs=3)
    n = len(pos)
    system = periodic_backbone(LinearSystem.from_arrays(pos, np.ones(n), np.ones(n), np.zeros(n, int), box,
                                                        [True, True], network="bonds"))
    assert system.n_grains == n and len(system.network.pairs) == 3 * n
    wave = plane_wave(system, 1, polarisation)
    gamma, dt = 0.5, 0.05
    e = wave.field.ravel()
    omega0 = math.sqrt(np.vdot(e, system.stiffness @ e).real / np.vdot(e, system.mass_dofs * e).real)
    width = gamma * omega0**2
    n_steps = int(round(4.0 / width / dt / 10)) * 10
    run = run_plane_wave(system, np.zeros(2), wave, gamma, tmp_path, amplitude=AMPLITUDE, dt=dt, n_steps=n_steps,
                         sample_every=10)
    series = run.series
    assert series.velocity[0] == pytest.approx(1.0, abs=1e-12)
    assert run.touching_grains == 0 and run.n_bonds == 3 * n
    width_eff, omega_d = discrete_mode(omega0, width, dt)
    # from the first record after t = 0: the setup force uses v(0), not a half-step velocity, so the
    # record at t = 0 is off the two-root recurrence that every later record obeys
    fit = damped_cosine_fit(series, series.times[-1], omega0, width, t_start=series.times[1])
    print(f"{polarisation}: ω̂_0 = {omega0:.6f}, Γ = {width:.6f}, Γ_eff = {width_eff:.6f}, fit {fit.width:.6f}, "
          f"residual {fit.relative_residual:.1e}")
    assert fit.width == pytest.approx(width_eff, rel=1e-5)
    assert fit.damped_frequency == pytest.approx(omega_d, rel=1e-5)
    assert abs(width_eff / width - 1.0) > 1e-3  # the discrete rate is resolved from the continuous one


@pytest.fixture(scope="module")
def packing_backbone(tmp_path_factory):
    """256 discs at P̂ = 1e-2 jammed in a square fully periodic box (packing.geometry: periodic; ~10 s),
    its bonded backbone and its lower box corner."""
    from analysis.results import load_packing
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from tests.conftest import PACKING_TEMPLATES

    folder = Path(tmp_path_factory.mktemp("plane_wave_lammps_packing"))
    run = PackingRun(name="test", dimension=2, n_grains=256, pressure_target=1e-2, seed=1, geometry="periodic")
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    packing = load_packing(folder / "packing.h5")
    system = periodic_backbone(LinearSystem.from_packing(packing, periodic=[True, True], network="bonds"))
    return system, np.asarray(packing.box_lo, float)


def test_packing_decay_is_the_linear_time_series_and_its_linewidth(packing_backbone, tmp_path):
    """Bonded network (exact modal damping C = (γ/κ)K), longest longitudinal wave, γ̂ = 2, Δt̂ = 0.02.

    1. LAMMPS's V(t) equals the linear equations integrated with the same velocity Verlet to
       SERIES_TOLERANCE over 24/Γ (grain-level dynamics through their projection).
    2. Γ of the Fourier transform of LAMMPS's X(t) (the line measured exactly as the engine's) equals
       plane_wave_line's within 1 %: the record ends at 24/Γ (the slower, low-frequency modes of a
       non-Lorentzian line outlast e^{−ΓT/2}: at 12/Γ the truncation cost ~1 % at γ̂ = 1), and the
       discrete dashpot raises each mode's rate by ΓΔt/2 = 0.2 % (discrete_mode).
    3. A damped-cosine fit over 0…4/Γ gives the same Γ on LAMMPS's record as on the linear series
       (1e-4).  It is not held to the linewidth: the two coincide only for a Lorentzian line, and how far
       this line is from one depends on the realisation (measured on one packing: FT −5e-4, damped
       cosine −4.6 %; at γ̂ = 1 the damped cosine is 11 % below the FWHM while the FT stays exact).
    """
    system, box_lo = packing_backbone
    gamma, dt, every = 2.0, 0.02, 10
    assert stability_frequency(system) * dt < 0.5
    wave = plane_wave(system, 1, "longitudinal")
    line = plane_wave_line(system, wave, gamma)
    n_steps = int(math.ceil(24.0 / line.width / dt / every)) * every
    run = run_plane_wave(system, box_lo, wave, gamma, tmp_path, amplitude=AMPLITUDE, dt=dt, n_steps=n_steps,
                         sample_every=every)
    linear = linear_time_series(system, wave, gamma, dt, n_steps, every)
    difference = np.max(np.abs(run.series.velocity - linear.velocity))
    assert run.touching_grains == 0
    assert difference < SERIES_TOLERANCE, difference
    lammps_line = series_line(system, wave, gamma, run.series)
    fit = damped_cosine_fit(run.series, 4.0 / line.width, line.center, line.width)
    linear_fit = damped_cosine_fit(linear, 4.0 / line.width, line.center, line.width)
    print(f"Ω = {line.center:.5f}, Γ = {line.width:.5f}; LAMMPS − linear {difference:.1e}; FT line Γ "
          f"{lammps_line.width / line.width - 1:+.2e}, damped cosine {fit.width / line.width - 1:+.3f} "
          f"(linear series {linear_fit.width / line.width - 1:+.3f})")
    assert fit.width == pytest.approx(linear_fit.width, rel=1e-4)
    assert lammps_line.width == pytest.approx(line.width, rel=1e-2)
    assert lammps_line.center == pytest.approx(line.center, rel=1e-2)


def test_contact_network_decay_is_the_prestressed_linear_time_series(packing_backbone, tmp_path):
    """The contact network (pair granular, Hookean κ + damping velocity): the linear operators now have the
    pre-stress term −(f/r)(I − n̂n̂ᵀ) in K and a dashpot C that is not diagonal in the modes.  The backbone's
    contacts are the bonded network's pairs (smallest overlap ~1e-5 d against relative displacements
    ~A/c ≲ 5e-6 d at A = 1e-7: no contact opens), so LAMMPS integrates M ü = −K u − γ̂ C u̇ to the
    nonlinearity, and its V(t) equals the linear series to SERIES_TOLERANCE; dropping the pre-stress in the
    reference (network = "bonds") would change V by far more (checked).  The line of LAMMPS's record equals
    the sparse resolvent's (exact for any damping) within 1 %, as for the bonds."""
    bonded, box_lo = packing_backbone
    system = LinearSystem.from_arrays(bonded.positions, bonded.diameters, bonded.masses, bonded.walls,
                                      bonded.box_lengths, bonded.periodic, network="contacts")
    assert np.array_equal(system.network.pairs, bonded.network.pairs) and not system.rattler.any()
    gamma, dt, every = 2.0, 0.02, 10
    wave = plane_wave(system, 1, "longitudinal")
    line = plane_wave_line(system, wave, gamma)
    n_steps = int(math.ceil(24.0 / line.width / dt / every)) * every
    run = run_plane_wave(system, box_lo, wave, gamma, tmp_path, network="contacts", amplitude=1.0e-7, dt=dt,
                         n_steps=n_steps, sample_every=every)
    linear = linear_time_series(system, wave, gamma, dt, n_steps, every)
    difference = np.max(np.abs(run.series.velocity - linear.velocity))
    without_prestress = np.max(np.abs(run.series.velocity - linear_time_series(bonded, wave, gamma, dt, n_steps,
                                                                                every).velocity))
    lammps_line = series_line(system, wave, gamma, run.series)
    print(f"contacts: Ω = {line.center:.5f}, Γ = {line.width:.5f}; LAMMPS − linear {difference:.1e} "
          f"(− bonded linear {without_prestress:.1e}); FT line Γ {lammps_line.width / line.width - 1:+.2e}")
    assert difference < SERIES_TOLERANCE, difference
    assert without_prestress > 100 * difference
    assert lammps_line.width == pytest.approx(line.width, rel=1e-2)
