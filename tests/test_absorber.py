"""The graded absorber of the waves runs (analysis/absorber.py): its exact reflection against the
chain, the reflection estimator on cases where R is known exactly, and the auto defaults on a
small packing through both engines (docs/waves.md, 'The absorber')."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import PACKING_TEMPLATES, TEMPLATES
from analysis.absorber import (MAX_ECHO_AT_WINDOW, MAX_REFLECTION, REFERENCE_SLABS, absorber_reflection, design_absorber,
                               echo_at_window, ensemble_reflection, reflection_against_reference,
                               slab_damping, smooth_layer_damping, staircase_reflection)
from analysis.effective_medium import effective_q
from analysis.linear_response import LinearSystem, chain_system, driven_response, standing_wave_fit
from analysis.results import load_packing, load_waves_run, waves_row
from analysis.theory import q_hat_lattice
from grainsound.common.config import validate_config
from grainsound.common.specs import ConfigError
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.spec import PackingRun
from grainsound.waves.jobs import render_run, run_point, solve_linear_run
from grainsound.waves.plan import AUTO_AMPLITUDE_FRACTION, absorber_damping, expand, packing_bounds, resolve_run

SPACING = 0.9  # the chain's a = 1 − δ0 with δ0 = 0.1 (chain_system's default)


def _chain_with_layer(omega_hat: float, gamma_hat: float, length: float, strength: float, slabs: int,
                      front_wavelengths: float = 3.0):
    """The chain with the deck's staircase layer (per-grain η of its slab) in front of its fixed end."""
    q = complex(q_hat_lattice(omega_hat, gamma_hat)) / SPACING
    n = int(front_wavelengths * 2 * math.pi / q.real / SPACING) + int(length / SPACING) + 22
    chain = chain_system(n, 0.1)
    x = chain.positions[:, 0]
    start = x[-1] - length
    slab = np.floor((x - start) / (length / slabs)).astype(int)
    inside = (chain.walls == 0) & (x >= start) & (slab < slabs)
    eta = np.zeros(n)
    eta[inside] = slab_damping(strength, slabs)[slab[inside]]
    return chain, eta, q, x[inside].min() - SPACING / 2  # the entrance: midway to the first damped grain


# ------------------------------------------------------------------ the exact staircase reflection
def test_an_undamped_staircase_is_the_bare_wall():
    """No damping in the slabs: the layer is the medium up to the fixed wall, R = −e^{2iq₀L} exactly."""
    q0 = complex(effective_q(0.3, 0.8, 0.5))
    r = staircase_reflection(q0, 0.3, np.zeros(7), 2.5)
    assert r == pytest.approx(-np.exp(2j * q0 * 17.5), abs=1e-14)


@pytest.mark.parametrize("omega_hat,gamma_hat,length", [(0.05, 0.1, 60.0), (0.2, 0.3, 20.0)])
def test_staircase_reflection_is_the_chains_at_long_wavelength(omega_hat, gamma_hat, length):
    """The old fixed layers (8 slabs, strength 1) of the campaigns at their lowest frequencies: the
    continuum recursion against the exact lattice solve of the chain with the same per-grain η, its
    |R| read off by a two-wave fit (exact on the lattice: the bulk field is exactly A e^{iq̂n} +
    B e^{−iq̂n}).  They differ by the lattice: the continuum puts each step at the slab edge, the chain
    between two grains, a phase 2q̂δx ≤ q̂a of each step's reflection, and the lattice's own dispersion
    within a slab, O((q̂a)²): 5 % covers q̂a = 0.05 and 0.2 (measured 0.4 % and 3 %).  Both layers
    reflect far more than 1 % (the reason they are replaced)."""
    chain, eta, q, entrance = _chain_with_layer(omega_hat, gamma_hat, length, 1.0, 8)
    u = driven_response(chain, omega_hat, gamma_hat, eta=eta).x_amplitude
    x = chain.positions[:, 0]
    front = (x > 10) & (x < entrance)
    lattice = standing_wave_fit(x[front], u[front], 1.01 * q, entrance)
    assert lattice.q == pytest.approx(q, rel=1e-9)
    continuum = abs(staircase_reflection(q, omega_hat, slab_damping(1.0, 8), length / 8))
    assert continuum == pytest.approx(lattice.reflection, rel=0.05)
    assert lattice.reflection > 10 * MAX_REFLECTION


@pytest.mark.parametrize("omega_hat,gamma_hat", [(0.05, 0.1), (0.2, 0.3), (1.0, 0.1), (1.0, 1.0)])
def test_the_designed_layer_absorbs_on_the_chain(omega_hat, gamma_hat):
    """The design (two wavelengths, or the decay length; strength minimising the largest |R| over
    ±25 % in speed) on the exact chain: its lattice |R| below the 1 % flag, and within 3× of the
    continuum design value (the lattice sampling of the steps: measured 1.6–2.4×)."""
    design = design_absorber(omega_hat, gamma_hat, SPACING, 1.0, 1e9)
    assert design.reflection_band < 5e-3
    chain, eta, q, entrance = _chain_with_layer(omega_hat, gamma_hat, design.length, design.strength, design.slabs)
    u = driven_response(chain, omega_hat, gamma_hat, eta=eta).x_amplitude
    x = chain.positions[:, 0]
    front = (x > 10) & (x < entrance)
    measured = standing_wave_fit(x[front], u[front], 1.01 * q, entrance).reflection
    print(f"ω̂={omega_hat} γ̂={gamma_hat}: L={design.length:.4g} ({design.limited_by}), S={design.strength:.3g}, "
          f"n={design.slabs}: design |R| {design.reflection:.2e}, chain {measured:.2e}")
    assert measured < MAX_REFLECTION
    assert measured < 3 * design.reflection_band


# ------------------------------------------------------------------ the estimator on known reflections
def _damped_tail(chain: LinearSystem, omega_hat: float, gamma_hat: float, start: float, mass: float) -> np.ndarray:
    """A long smooth layer (15 wavelengths) from ``start`` to the end: |R| ~ 1e-7, nothing returns."""
    x = chain.positions[:, 0]
    q = complex(q_hat_lattice(omega_hat / math.sqrt(mass), gamma_hat / math.sqrt(mass))) / SPACING
    design = design_absorber(omega_hat, gamma_hat, SPACING / math.sqrt(mass), mass, 1e9, length=x[-1] - start,
                             slabs=REFERENCE_SLABS)
    assert design.length * q.real / (2 * math.pi) > 10
    return smooth_layer_damping(x, chain.walls == 0, start, x[-1] - start, design.strength)


def test_estimator_on_a_mass_step_of_the_chain():
    """A chain whose grains n ≥ 0 are twice as heavy: with u_n = e^{iq₁n} + R e^{−iq₁n} (n ≤ 0) and
    T e^{iq₂n} (n ≥ −1) both lattice equations hold at n = −1 and 0 if the two forms agree there, so
    R = (e^{−iq₂} − e^{−iq₁})/(e^{iq₁} − e^{−iq₂}) exactly, with m ω̂² = 4(κ − iω̂γ̂) sin²(q/2) on each side.
    Estimated against the uniform chain with the same absorbing tail, in slabs of one grain (a slab
    of two grains averages e^{iqx} over their spacing, an error O((q̂a)²/8) = 1e-4 here); tolerance
    1e-5 relative: the tails' own reflections (1e-7) and their passage through the step are the only
    departures (measured 8e-7)."""
    omega, gamma, heavy = 0.3, 0.05, 2.0
    q1 = complex(q_hat_lattice(omega, gamma))
    q2 = complex(2 * np.arcsin(np.sqrt(heavy * omega**2 / (4 * (1 - 1j * omega * gamma)))))
    exact = (np.exp(-1j * q2) - np.exp(-1j * q1)) / (np.exp(1j * q1) - np.exp(-1j * q2))
    n_front, n_back = 300, 1500
    step = chain_system(n_front + n_back, 0.1)
    masses = np.where(np.arange(n_front + n_back) >= n_front, heavy, 1.0)
    stepped = LinearSystem.from_arrays(step.positions, np.ones(len(masses)), masses, step.walls,
                                       np.array([SPACING * len(masses) + 2.0]), [False])
    x = step.positions[:, 0]
    x_step = x[n_front]
    start = x[n_front + 200]
    z = driven_response(stepped, omega, gamma, eta=_damped_tail(stepped, omega, gamma, start, heavy)).x_amplitude
    z_ref = driven_response(step, omega, gamma, eta=_damped_tail(step, omega, gamma, start, 1.0)).x_amplitude
    # R is referred to grain 0, the first heavy one
    estimate = reflection_against_reference(z, z_ref, x, step.walls == 0, x_step, 10.0, q1 / SPACING,
                                            slab_width=0.5)
    print(f"mass step 2: exact |R| {abs(exact):.6f}, estimated {estimate.reflection:.6f} over {estimate.n_slabs} slabs")
    assert estimate.status == "ok" and estimate.n_slabs >= 15
    assert estimate.reflection == pytest.approx(abs(exact), rel=1e-5)


def test_estimator_on_a_hard_wall():
    """The bare fixed wall reflects everything, |R| = 1 at the wall; estimated against the same
    chain extended by a long absorbing tail (the grains in front are the same), slabs of one grain.
    Tolerance 1e-5: the tail's own reflection (1e-7)."""
    omega, gamma, n = 0.3, 0.05, 300
    q = complex(q_hat_lattice(omega, gamma)) / SPACING
    bare = chain_system(n, 0.1)
    long = chain_system(n + 1500, 0.1)
    x_long = long.positions[:, 0]
    z = driven_response(bare, omega, gamma).x_amplitude
    z_ref = driven_response(long, omega, gamma, eta=_damped_tail(long, omega, gamma, x_long[n - 1], 1.0))
    x_wall = bare.positions[-1, 0]
    estimate = reflection_against_reference(z, z_ref.x_amplitude[:n], bare.positions[:, 0], bare.walls == 0,
                                            x_wall, 10.0, q, slab_width=0.5)
    assert estimate.reflection == pytest.approx(1.0, rel=1e-5)


# ------------------------------------------------------------------ the defaults on a small packing
@pytest.fixture(scope="module")
def demo_packing(tmp_path_factory):
    """A packing of the waves demo's size (400 discs, W = 5, about 67 d between the walls), P̂ = 0.1."""
    spec = PackingRun(name="absorb", dimension=2, n_grains=400, pressure_target=0.1, seed=1, width_factor=5.0)
    folder = tmp_path_factory.mktemp("absorb") / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return spec, folder


def _default_runs(spec: PackingRun, engine: str, omega_hat: float = 0.5, gamma_hat: float = 1.0):
    config = validate_config({"name": "absorb", "system": "waves", "engine": engine, "dimension": 2,
                              "n_grains": spec.n_grains, "packing": {"width_factor": spec.width_factor},
                              "timestep": {"tolerance": 1e-2}, "drive": {"ramp_periods": 2},
                              "sweep": {"pressure": [spec.pressure_target], "seed": [spec.seed],
                                        "omega_hat": [omega_hat], "gamma_hat": [gamma_hat]}})
    (run,) = expand(config)
    assert run.amplitude == "auto" and run.absorber_length == "auto"
    return run


@pytest.mark.lammps
def test_defaults_run_through_both_engines(demo_packing, tmp_path):
    """A waves config with no drive amplitude and no absorber keys: both engines resolve them on the
    packing (2A = 1e-3 δ̄; a designed layer), run, and report the layer's reflection, below 1 %; the
    two engines' runs share the resolved values and agree on k̂, α̂ within the LAMMPS window's
    known spread (docs/waves.md: 7 % k̂ and 18 % α̂ between the engines' own windows; here 10 %, 20 %)."""
    spec, folder = demo_packing
    packing = load_packing(folder / "packing.h5")
    bounds = packing_bounds(packing)
    rows = {}
    for engine in ("linear", "lammps"):
        requested = _default_runs(spec, engine)
        resolved = resolve_run(requested, bounds)
        assert resolved.amplitude == pytest.approx(0.5 * AUTO_AMPLITUDE_FRACTION * bounds.mean_overlap)
        assert 0 < resolved.absorber_length <= 0.5 * bounds.length and resolved.absorber_strength > 0
        if engine == "linear":
            out = tmp_path / resolved.run_id / "linear.h5"
            out.parent.mkdir(parents=True)
            solve_linear_run(requested.as_dict(), folder / "packing.h5", out)
        else:
            out = run_point(requested, tmp_path / resolved.run_id, TEMPLATES / "waves.lmp", folder / "packing.h5",
                            folder / "packing.data")
        result = load_waves_run(out)
        assert result.parameters["absorber_length"] == pytest.approx(resolved.absorber_length)
        assert result.parameters["amplitude"] == pytest.approx(resolved.amplitude)
        rows[engine] = waves_row(result)
        print(engine, {k: rows[engine][k] for k in ("amplitude", "absorber_length", "absorber_reflection", "k_hat",
                                                    "alpha_hat", "fit_x_max", "reliable", "reliability")})
        assert rows[engine]["absorber_reflection"] < MAX_REFLECTION
        assert rows[engine]["valid"]
    assert rows["lammps"]["k_hat"] == pytest.approx(rows["linear"]["k_hat"], rel=0.1)
    assert rows["lammps"]["alpha_hat"] == pytest.approx(rows["linear"]["alpha_hat"], rel=0.2)


def test_explicit_bad_values_are_refused_before_any_solve(demo_packing, tmp_path):
    """An explicit amplitude above the packing's limit and an explicit absorber that leaves no fit
    window are refused when the packing exists, naming the key, before LAMMPS or the solve."""
    spec, folder = demo_packing
    run = _default_runs(spec, "lammps")
    with pytest.raises(ConfigError, match="drive.amplitude"):
        render_run(replace(run, amplitude=5e-3).as_dict(), TEMPLATES / "waves.lmp", folder / "packing.h5",
                   tmp_path / "in.lmp", tmp_path / "params.json")
    with pytest.raises(ConfigError, match="waves.absorber_length"):
        solve_linear_run(replace(run, engine="linear", absorber_length=64.0).as_dict(), folder / "packing.h5",
                         tmp_path / "linear.h5")
    assert not (tmp_path / "in.lmp").exists() and not (tmp_path / "linear.h5").exists()


def _staircase_eta(run, x0, walls, length, strength, slabs):
    return absorber_damping(replace(run, amplitude=1e-6, absorber_length=length, absorber_strength=strength,
                                    absorber_slabs=slabs), x0, walls)


def test_auto_absorber_at_the_lowest_shipped_frequency(demo_packing):
    """ω̂ = 0.05 (config/thesis_2d.yaml's lowest) at γ̂ = 0.1 (the weakest damping: the layer does
    all the work), on the demo packing replicated 8 times along x (533 d: two wavelengths of
    λ ≈ 100 d fit in half of it).  The auto layer's own reflection (exact, effective medium) is below
    1 %; the campaigns' former 60 d layer reflects 26 % by the same formula, and the estimator on
    the packing reads it within 25 % (measured 0.30: where the layer dominates, the estimate is the
    layer's).  For the auto layer the estimate is the disorder's floor (what the 24-copy reference
    channel back-scatters from beyond the entrance, docs/waves.md 'The absorber'): measured 0.090,
    3.3× below the old layer's; required below half of it."""
    spec, folder = demo_packing
    packing = load_packing(folder / "packing.h5")
    copies = 8
    bounds = packing_bounds(packing)
    long = LinearSystem.from_packing(packing, copies=copies)
    x0 = long.positions[:, 0]
    x_left, x_right = float(x0[long.walls == -1].max()), float(x0[long.walls == 1].min())
    run = _default_runs(spec, "linear", omega_hat=0.05, gamma_hat=0.1)
    design = design_absorber(0.05, 0.1, bounds.c_longitudinal, bounds.mean_mass, 0.5 * (x_right - x_left))
    assert design.limited_by == "wavelengths" and design.reflection < MAX_REFLECTION
    old = design_absorber(0.05, 0.1, bounds.c_longitudinal, bounds.mean_mass, 1e9, length=60.0, strength=1.0, slabs=8)
    assert old.reflection > 20 * MAX_REFLECTION
    q = complex(design.q_estimate_real, design.q_estimate_imag)
    measured = {}
    for label, layer in (("auto", design), ("old 60 d", old)):
        eta = _staircase_eta(run, x0, long.walls, layer.length, layer.strength, layer.slabs)
        estimate = absorber_reflection(packing, 0.05, 0.1, eta, x_right - layer.length, q, bounds.c_longitudinal,
                                       bounds.mean_mass, x_left + 2 * bounds.d_max, copies=copies)
        assert estimate.status == "ok"
        measured[label] = estimate.reflection
        print(f"ω̂ = 0.05, γ̂ = 0.1, {label}: {layer.length:.4g} d ({layer.length / layer.wavelength:.2g} λ), "
              f"strength {layer.strength:.3g}, {layer.slabs} slabs; the layer's own |R| {layer.reflection:.2e}, "
              f"measured {estimate.reflection:.2e} (reference layer {estimate.reference_reflection:.1e})")
    assert measured["old 60 d"] == pytest.approx(old.reflection, rel=0.25)
    assert measured["auto"] < 0.5 * measured["old 60 d"]


def test_echo_bound_is_the_round_trip_decay():
    """e^{−2α̂(x_e − x_end)}: the wave's round trip from the window's end to the layer and back; no bound
    (1) for a wave that does not decay, or a window that reaches the layer."""
    assert echo_at_window(0.1, 130.0, 100.0) == pytest.approx(math.exp(-6.0), rel=1e-14)
    assert echo_at_window(math.nan, 130.0, 100.0) == 1.0
    assert echo_at_window(0.0, 130.0, 100.0) == 1.0
    assert echo_at_window(0.1, 90.0, 100.0) == 1.0


def test_reference_solve_is_skipped_only_where_no_echo_can_reach_the_window(demo_packing, tmp_path):
    """A strongly decaying run (ω̂ = 1.4, γ̂ = 0.3: bound 7e-6) reaches the layer so weak that its
    reference solve is skipped: the measured reflection is NaN with the bound as its status, the
    layer's own reflection still reported and below 1 %.  The bound is checked against the worst case
    it claims to cover: the same run with no layer at all (the right wall reflects totally) changes
    no slab mean of the window by more than the bound, relative to the field there (measured 5e-9;
    over 15 (ω̂, γ̂) of this packing the largest change is 0.53 of the bound).  A weakly decaying run
    (ω̂ = 0.5, γ̂ = 0.1: bound 0.7) is still measured."""
    spec, folder = demo_packing
    packing = load_packing(folder / "packing.h5")
    bounds = packing_bounds(packing)
    rows = {}
    for omega, gamma in ((1.4, 0.3), (0.5, 0.1)):
        requested = _default_runs(spec, "linear", omega_hat=omega, gamma_hat=gamma)
        out = tmp_path / f"w{omega}_g{gamma}" / "linear.h5"
        out.parent.mkdir(parents=True)
        solve_linear_run(requested.as_dict(), folder / "packing.h5", out)
        result = load_waves_run(out)
        rows[omega] = (requested, result)
    requested, strong = rows[1.4]
    fit = strong.fit
    x_entrance = bounds.x_right - float(strong.parameters["absorber_length"])
    echo = echo_at_window(fit["alpha_hat"], x_entrance, fit["fit_x_max"])
    assert echo < MAX_ECHO_AT_WINDOW
    assert math.isnan(fit["absorber_reflection"]) and fit["absorber_reflection_status"].startswith("not measured")
    assert fit["absorber_reflection_layer"] < MAX_REFLECTION
    weak = rows[0.5][1].fit
    assert weak["absorber_reflection_status"] == "ok" and math.isfinite(weak["absorber_reflection"])

    run = resolve_run(requested, bounds)
    system = LinearSystem.from_packing(packing)
    g = packing.grains
    x0, walls = np.asarray(g["positions"], float)[:, 0], np.asarray(g["walls"])
    with_layer = driven_response(system, run.omega_hat, run.gamma_hat, eta=absorber_damping(run, x0, walls))
    bare_wall = driven_response(system, run.omega_hat, run.gamma_hat, eta=np.zeros(len(x0)))
    inside = (walls == 0) & (x0 >= fit["fit_x_min"]) & (x0 < fit["fit_x_max"])
    edges = np.arange(fit["fit_x_min"], fit["fit_x_max"] + 1e-9, float(run.slab_width))
    worst = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        members = inside & (x0 >= lo) & (x0 < hi)
        if members.any():
            z = with_layer.x_amplitude[members].mean()
            worst = max(worst, abs(bare_wall.x_amplitude[members].mean() - z) / abs(z))
    print(f"ω̂ = 1.4, γ̂ = 0.3: echo bound {echo:.2e}; no layer changes the window's slab means by at most {worst:.2e}")
    assert 0.0 < worst <= echo


# ---------------------------------------------------------------- the ensemble's coherent reflection
def _fields_in_front(q, reflection, scatter, seeds, rng, grains_per_slab=12, length=60.0):
    """Packings as slabs of grains with the field A_s(e^{iqξ} + (R + r_s) e^{−iqξ}) in front of a layer
    at ξ = 0: a random A_s per packing (its own distance from the drive), the layer's R the same in
    all, r_s of random phase and modulus ``scatter`` (the disorder's back-scattering)."""
    fields = []
    for _ in range(seeds):
        xi = -length * rng.random(int(length) * grains_per_slab)
        a = rng.uniform(0.5, 2.0) * np.exp(2j * math.pi * rng.random())
        r_s = scatter * np.exp(2j * math.pi * rng.random())
        z = a * (np.exp(1j * q * xi) + (reflection + r_s) * np.exp(-1j * q * xi))
        fields.append((xi, z, np.ones(len(xi), bool)))
    return fields


def test_ensemble_reflection_of_identical_packings_is_each_ones():
    """No disorder: every packing reads the layer's R exactly (to the fit's round-off), the mean too,
    and the jackknife error is zero."""
    q, rng = complex(0.4, 0.01), np.random.default_rng(3)
    r = 0.02 * np.exp(0.7j)
    out = ensemble_reflection(_fields_in_front(q, r, 0.0, 6, rng), q)
    assert out.status == "ok" and out.n_seeds == 6
    assert out.reflection == pytest.approx(abs(r), rel=1e-10)
    assert out.per_seed_median == pytest.approx(abs(r), rel=1e-10)
    assert out.reflection_err < 1e-12


def test_ensemble_reflection_averages_the_disorder_out_at_the_jackknife_rate():
    """Each packing back-scatters 5 % at a random phase on top of a 0.5 % layer: one packing reads
    ≈ 5 %, the mean of 400 reads the layer within its jackknife error ×3 (a 3σ bound for a Gaussian
    mean), and that error is the spread's 0.05/√(2·400) = 1.8e-3 within 20 % (the jackknife of a mean
    of random-phase terms; 400 seeds make its own scatter 1/√(2·400) = 3.5 %, far inside 20 %)."""
    q, rng = complex(0.3, 0.02), np.random.default_rng(11)
    r = 0.005
    out = ensemble_reflection(_fields_in_front(q, r, 0.05, 400, rng), q)
    assert out.per_seed_median == pytest.approx(0.05, rel=0.2)
    assert abs(out.reflection - r) <= 3 * out.reflection_err
    assert out.reflection_err == pytest.approx(0.05 / math.sqrt(2 * 400), rel=0.2)
