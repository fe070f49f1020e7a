"""LAMMPS waves runs started on the packing's time-discrete linear steady state (``drive.start: linear``,
``lammps_inputs/waves.lmp``, :func:`grainsound.waves.jobs.linear_start_state`).

The start is exact when the deck integrates a linear system: the bonded network (no pre-stress, no
contact that opens) then stays on the linear trajectory u_n = Re(û e^{−iω̂nΔt̂}) frame by frame, up to
its geometric nonlinearity, which is O(A/d).  A departure from the linear model (weak contacts that
open) is still measured and still invalidates the run, and where a run from rest is steady both starts
give the same fit."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import PACKING_TEMPLATES, TEMPLATES, weak_contact_case

from analysis.health import MAX_LINEAR_DEPARTURE
from analysis.results import load_packing, load_waves_run
from analysis.signals import read_dump_positions
from grainsound.common.config import validate_config
from grainsound.common.specs import ConfigError
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.spec import PackingRun
from grainsound.waves.jobs import linear_start_state, render_run, run_point
from grainsound.waves.spec import WavesRun

WAVES_TEMPLATE = TEMPLATES / "waves.lmp"


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=1e-2, seed=3)
    folder = tmp_path_factory.mktemp("linstart") / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return spec, folder


def _run(spec, **kw) -> WavesRun:
    values = dict(name="t", packing_id=spec.run_id, dimension=2, pressure=spec.pressure_target, seed=spec.seed,
                  omega_hat=0.5, gamma_hat=1.0, amplitude=1e-6, absorber_length=20.0, absorber_strength=1.0)
    values.update(kw)
    return WavesRun(**values)


def _frame_departure(folder: Path, packing) -> float:
    """Largest |u − Re(û e^{−iω̂t̂})| over the bulk grains and every recorded frame, over max |û_x|."""
    payload = json.loads((folder / "params.json").read_text())
    _, _, amplitude = linear_start_state(payload, packing)
    steps, _, x = read_dump_positions(folder / "signal.dump")
    _, _, x_rest = read_dump_positions(folder / "initial.dump")
    t = steps * payload["plan"]["dt_hat"]
    linear = (amplitude[:, 0][None, :] * np.exp(-1j * payload["run"]["omega_hat"] * t)[:, None]).real
    bulk = np.asarray(packing.grains["walls"]) == 0
    return float(np.abs(x - x_rest[0] - linear)[:, bulk].max() / np.abs(amplitude[bulk, 0]).max())


@pytest.mark.lammps
def test_bonded_network_stays_on_its_linear_steady_state(packing, tmp_path):
    """Every frame of the whole run (record: run, from t̂ = 0) within 2e-5 of the linear trajectory.
    What is left is the bonds' geometric nonlinearity, ∝ A (measured on this packing at ω̂ = 0.5:
    3.1e-7 at A = 1e-7, 2.9e-5 at A = 1e-5, 4.5e-6 at the A = 1e-6 here); a kick at the start (the
    step-0 dashpot on the wrong velocity) would be linear in A and would not shrink with it.  The
    bound leaves a factor 4.5."""
    spec, folder = packing
    pk = load_packing(folder / "packing.h5")
    run = _run(spec, network="bonds", start="linear", record="run")
    result = load_waves_run(run_point(run, tmp_path / "bonds", WAVES_TEMPLATE, folder / "packing.h5",
                                      folder / "packing.data"))
    departure = _frame_departure(tmp_path / "bonds", pk)
    print(f"bonds from the linear start: largest frame departure {departure:.2e} of max |û|; "
          f"lock-in departure {result.health['linear_departure']:.2e}")
    assert departure < 2e-5
    assert result.health["valid"] and result.fit["status"] == "ok"
    assert result.health["linear_departure"] < 1e-4


@pytest.mark.lammps
def test_both_starts_agree_where_the_run_from_rest_is_steady(packing, tmp_path):
    """Contacts network, ω̂ = 1, γ̂ = 0.3, A = 1e-5 (the run from rest is steady over its window here,
    tests/test_waves_vs_linear.py).  Over the rest run's window the two starts' α̂ and k̂ agree within
    2e-3: each departs from the time-discrete solve by ≤ 1e-3 (the ramp's transient the extraction
    admits in the rest run, the contacts' O(A/δ̄) ≈ 1e-3 nonlinearity in both).  The linear start needs
    no ramp: fewer steps for the same window target."""
    from analysis.waves import fit_slabs

    spec, folder = packing
    results = {}
    for start in ("rest", "linear"):
        run = _run(spec, omega_hat=1.0, gamma_hat=0.3, amplitude=1e-5, start=start)
        results[start] = load_waves_run(run_point(run, tmp_path / start, WAVES_TEMPLATE, folder / "packing.h5",
                                                  folder / "packing.data"))
    rest, linear = results["rest"], results["linear"]
    assert rest.fit["status"] == "ok" and linear.fit["status"] == "ok"
    assert linear.plan["n_steps"] < rest.plan["n_steps"]
    assert linear.fit["fit_x_max"] >= rest.fit["fit_x_max"] - 1.0
    g = linear.grains()
    z = g["amplitude_real"] + 1j * g["amplitude_imag"]
    same = fit_slabs(g["x0"], z, (g["walls"] == 0) & ~g["rattler"].astype(bool), 1.0, rest.fit["fit_x_min"],
                     rest.fit["fit_x_max"], omega_hat=1.0)
    dk = same.k_hat / rest.fit["k_hat"] - 1
    da = same.alpha_hat / rest.fit["alpha_hat"] - 1
    print(f"linear start against rest start over the rest window: k̂ {dk:+.2e}, α̂ {da:+.2e}; steps "
          f"{linear.plan['n_steps']} against {rest.plan['n_steps']}; departures {linear.health['linear_departure']:.2e}"
          f" and {rest.health['linear_departure']:.2e}")
    assert abs(dk) < 2e-3 and abs(da) < 2e-3
    assert linear.health["linear_departure"] <= rest.health["linear_departure"]


@pytest.mark.lammps
def test_a_departure_from_the_linear_model_still_invalidates_the_run(tmp_path):
    """The weak-contact case of tests/test_waves.py (400 discs, P̂ = 1e-3, ω̂ = 0.5, γ̂ = 1, A = 5e-5,
    contacts that open): started on the linear steady state the field still departs from it by more
    than twice the tolerance, and the run is invalid with the reason naming both."""
    auto, folder = weak_contact_case(tmp_path, {"start": "linear"})
    assert auto.start == "linear" and auto.run_id.endswith("_linstart")
    result = load_waves_run(run_point(replace(auto, amplitude=5e-5), tmp_path / "run", WAVES_TEMPLATE,
                                      folder / "packing.h5", folder / "packing.data"))
    h = result.health
    print(f"linear start, A = 5e-5: {h['contacts_changed_backbone']} backbone grains changed, departure "
          f"{h['linear_departure']:.2g}, valid {h['valid']}")
    assert h["contacts_changed_backbone"] > 0 and not h["valid"]
    assert h["linear_departure"] > 2 * MAX_LINEAR_DEPARTURE and "departs" in h["reason"]


def test_linear_start_config_checks_name_the_key():
    base = {"name": "w", "system": "waves", "n_grains": 200, "sweep": {"pressure": [0.01], "seed": [1]}}
    with pytest.raises(ConfigError, match="drive.start = 'linear' with drive.mode = 'pulse'"):
        validate_config({**base, "drive": {"mode": "pulse", "pulse_cycles": 1, "pulse_peak_factor": 3,
                                           "start": "linear"}})
    with pytest.raises(ConfigError, match="drive.start = 'linear' with drive.mode = 'continuous' and engine = 'linear'"):
        validate_config({**base, "engine": "linear", "drive": {"start": "linear"}})
    with pytest.raises(ConfigError, match="drive.start = 'linear' with waves.absorber_length = 0"):
        validate_config({**base, "drive": {"start": "linear"}, "waves": {"absorber_length": 0.0}})
    with pytest.raises(ConfigError, match=r"drive\.start"):
        validate_config({**base, "drive": {"start": "steady"}})
    assert validate_config({**base, "drive": {"start": "linear"}})["drive"]["start"] == "linear"
    assert validate_config(base)["drive"]["start"] == "rest"


def test_linear_start_renders_no_ramp_and_the_state_is_on_the_discrete_trajectory(packing, tmp_path):
    """The rendered deck: start = linear with no ramp (in the run record too).  The start state, checked
    against the time-discrete equations themselves rather than the formula that made it: one velocity-Verlet
    step of the linear model the deck integrates (K with κ̂', γ̂' C + the absorber's η, the half-step
    dashpot velocity) from (u⁰, v^(−1/2)) must land on Re(û e^{−iω̂Δt̂}), to round-off (1e-12 of max |û|:
    the solve's residual is 1e-15 and the step sums ~10 neighbours' terms); x⁰ is x_rest + u⁰ to the last
    bit of |x|; the walls at rest with the drive's backward-difference velocity A sin(ω̂Δt̂)/Δt̂."""
    from analysis.linear_response import LinearSystem
    from grainsound.waves.plan import absorber_damping

    spec, folder = packing
    run = _run(spec, start="linear")
    deck, params = tmp_path / "in.waves.lmp", tmp_path / "params.json"
    render_run(run.as_dict(), WAVES_TEMPLATE, folder / "packing.h5", deck, params)
    text = deck.read_text()
    assert "variable start             index linear" in text
    assert "variable ramp_periods      index 0" in text
    payload = json.loads(params.read_text())
    assert payload["run"]["ramp_periods"] == 0 and payload["requested"]["ramp_periods"] == run.ramp_periods
    pk = load_packing(folder / "packing.h5")
    positions, velocities, amplitude = linear_start_state(payload, pk)
    walls = np.asarray(pk.grains["walls"])
    rest = np.asarray(pk.grains["positions"], float)
    plan = payload["plan"]
    dt, w, a = plan["dt_hat"], run.omega_hat, run.amplitude
    assert np.array_equal(positions[walls != 0], rest[walls != 0])
    np.testing.assert_allclose(velocities[walls == -1, 0], a * np.sin(w * dt) / dt, rtol=1e-12)
    assert np.all(velocities[walls == 1] == 0) and np.all(velocities[walls == -1, 1:] == 0)
    # one step of the discrete linear model: v^(1/2) = v^(−1/2) + Δt̂ M⁻¹ f⁰, f⁰ = −K u⁰ − C_tot v^(−1/2)
    system = LinearSystem.from_packing(pk, kappa=plan["kappa_deck"])
    dim = system.dimension
    resolved = replace(run, **{k: payload["run"][k] for k in ("absorber_length", "absorber_strength",
                                                               "absorber_slabs", "amplitude")})
    eta = np.repeat(absorber_damping(resolved, rest[:, 0], walls), dim)
    # x⁰ holds u⁰ to the positions' last bit (|x| up to the channel's length)
    np.testing.assert_allclose(positions - rest, amplitude.real, rtol=0, atol=2 * np.finfo(float).eps * np.abs(rest).max())
    u0, v_back = amplitude.real.ravel(), velocities.ravel()
    force = -(system.stiffness @ u0) - plan["gamma_deck"] * (system.dashpot @ v_back) - eta * v_back
    u1 = u0 + dt * (v_back + dt * force / system.mass_dofs)
    bulk = np.repeat((walls == 0) & ~system.isolated, dim)
    target = (amplitude.ravel() * np.exp(-1j * w * dt)).real
    scale = np.abs(amplitude[walls == 0]).max()
    error = np.abs(u1 - target)[bulk].max() / scale
    print(f"one Verlet step from the start state: {error:.1e} of max |û| off the steady trajectory "
          f"({resolved.absorber_length:.3g} d absorber)")
    assert error < 1e-12
    assert scale > 0.1 * a


@pytest.mark.lammps
def test_three_dimensional_bonded_network_stays_on_its_linear_steady_state(tmp_path):
    """The 3D path of the deck (read_dump with z, the vz update): 800 spheres, bonds, A = 1e-6, every frame
    within 2e-5 of the linear trajectory (the bonds' geometric nonlinearity, ∝ A, as in 2D; measured 2.0e-6)."""
    spec = PackingRun(name="t3", dimension=3, n_grains=800, pressure_target=1e-2, seed=1, width_factor=4.0)
    folder = tmp_path / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    pk = load_packing(folder / "packing.h5")
    run = WavesRun(name="t3", packing_id=spec.run_id, dimension=3, pressure=spec.pressure_target, seed=spec.seed,
                   omega_hat=0.5, gamma_hat=1.0, amplitude=1e-6, absorber_length=10.0, absorber_strength=1.0,
                   network="bonds", start="linear", record="run")
    result = load_waves_run(run_point(run, tmp_path / "run", WAVES_TEMPLATE, folder / "packing.h5",
                                      folder / "packing.data"))
    departure = _frame_departure(tmp_path / "run", pk)
    print(f"3D bonds from the linear start: largest frame departure {departure:.2e} of max |û|")
    assert departure < 2e-5 and result.health["valid"]
