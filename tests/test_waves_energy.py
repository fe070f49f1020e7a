"""The waves energy balance (analysis.health.waves_energy_balance): wall power in = dashpot loss +
absorber loss + dE/dt over the recorded window, from frames sampled every k steps.

Exactness: the time-discrete steady state of a real packing (the linear solve with the run's Δt̂ and a
strong absorber, so that the layer carries a large share) is sampled at 32 frames per period, the wall
force is the one the deck records (the grains' force on the driven wall at the step's half-step
velocities); the balance must close to round-off.  Negative controls: leaving out the absorber, or
using the continuous-time loss factors instead of the time-discrete ones, must fail it.  A LAMMPS
run closes it to 2e-6–7e-5 (tests/test_waves_bonds.py holds it there), an opened contact breaks it.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.sparse as sp

from tests.conftest import PACKING_TEMPLATES

from analysis.health import WAVES_ENERGY_RTOL, waves_energy_balance
from analysis.linear_response import LinearSystem, driven_response, time_discrete_factors
from analysis.results import load_packing
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.spec import PackingRun
from grainsound.waves.spec import WavesRun
from grainsound.waves.plan import absorber_damping


@pytest.fixture(scope="module")
def steady(tmp_path_factory):
    spec = PackingRun(name="t", dimension=2, n_grains=300, pressure_target=1e-2, seed=2, width_factor=5.0)
    folder = tmp_path_factory.mktemp("energy") / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    pk = load_packing(folder / "packing.h5")
    omega, gamma, dt = 0.2, 0.02, 0.04
    walls = np.asarray(pk.grains["walls"])
    run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=1e-2, seed=2, omega_hat=omega,
                   gamma_hat=gamma, absorber_length=20.0, absorber_strength=2.0)
    eta = absorber_damping(run, pk.grains["positions"][:, 0], walls)
    touching = LinearSystem.from_packing(pk, network="bonds")  # every pair with δ > 0, no threshold
    c_tot = gamma * touching.dashpot + sp.diags(np.repeat(eta, 2))
    per_period, n_periods = 32, 4
    k = round(2 * math.pi / omega / dt / per_period)
    dt = 2 * math.pi / omega / (k * per_period)  # a whole number of steps per frame and period
    steps = np.arange(n_periods * per_period + 1) * k
    time = steps * dt
    phase = np.exp(-1j * omega * time)
    # the discrete steady state at this Δt̂ (wall u = A sin ω̂t̂ ⇒ Ẑ_wall = iA) and the grains' x force on
    # the driven wall with the dashpots on the half-step velocity, as the deck's wall_force.txt records it
    z = 1e-5j * driven_response(touching, omega, gamma, dt_hat=dt, eta=eta).displacement
    _, s = time_discrete_factors(omega, dt)
    force_dofs = -((touching.stiffness + s * c_tot) @ z.ravel()).reshape(z.shape)
    f_hat = complex(force_dofs[walls == -1, 0].sum())
    displacement = np.real(z[None] * phase[:, None, None])
    force = np.real(f_hat * phase) + 0.123  # plus a static preload, which does no work
    kw = dict(omega_hat=omega, dt_hat=dt, gamma_hat=gamma, masses=np.asarray(pk.grains["masses"], float),
              walls=walls, pairs=touching.network.pairs, normals=touching.network.normal, eta=eta,
              stiffness=touching.stiffness)
    return time, displacement, steps, force, kw


def test_the_discrete_steady_state_closes_to_round_off(steady):
    time, displacement, steps, force, kw = steady
    b = waves_energy_balance(time, displacement, steps, force, steps, **kw)
    print({key: b[key] for key in ("power_in", "dashpot_loss", "absorber_loss", "energy_rate", "energy_residual")})
    assert b["absorber_loss"] > 0.2 * b["power_in"] and b["dashpot_loss"] > 0.2 * b["power_in"]
    assert abs(b["energy_rate"]) < 1e-9 * b["power_in"]  # steady: the halves agree
    assert abs(b["energy_residual"]) < 1e-9 and b["energy_ok"]  # round-off of the solve and the lock-in


def test_missing_absorber_or_continuous_factors_fail(steady):
    time, displacement, steps, force, kw = steady
    no_layer = waves_energy_balance(time, displacement, steps, force, steps, **{**kw, "eta": 0 * kw["eta"]})
    assert not no_layer["energy_ok"] and no_layer["energy_residual"] > 0.2
    # the continuous-time losses (Δt̂ → 0) miss the O((ω̂Δt̂)²) of the integrator, here ~(0.2·0.04)²/4 ≈ 2e-5 …
    fine = waves_energy_balance(time, displacement, steps, force, steps, **{**kw, "dt_hat": kw["dt_hat"] * 1e-3})
    assert abs(fine["energy_residual"]) > 1e-5
    # … which the tolerance (1e-3, for LAMMPS runs' 2e-6–7e-5) would pass: it is not a test of Δt̂ at this size
    assert WAVES_ENERGY_RTOL == 1e-3
    # a 1 % error in the dashpot constant shows in proportion to the dashpot's share
    off = waves_energy_balance(time, displacement, steps, force, steps, **{**kw, "gamma_hat": kw["gamma_hat"] * 1.01})
    assert abs(off["energy_residual"]) > 2e-3 and not off["energy_ok"]


def test_unsampled_wall_force_is_an_error(steady):
    time, displacement, steps, force, kw = steady
    with pytest.raises(ValueError, match="wall force not sampled"):
        waves_energy_balance(time, displacement, steps[::2], force[::2], steps, **kw)


@pytest.fixture(scope="module")
def flagged_runs(tmp_path_factory):
    """One LAMMPS waves run with the corrected dashpot (its coarse step) as the pipeline renders it, and the same deck with its
    dashpot 1 % too strong (the plan still says the rendered γ̂'), both extracted by the pipeline's
    extraction.  ω̂ = γ̂ = 1 with a short absorber: most of the wall's power goes into the dashpots
    (α̂ ≈ 0.5 per d), so a 1 % γ̂ error moves the residual by ≈ 1 % of P_in, 10× the flag's 10⁻³."""
    from tests.conftest import TEMPLATES

    from analysis import layout
    from analysis.results import load_waves_run
    from grainsound.waves.jobs import DECK_WRITES, execute_run, extract_run, render_run

    spec = PackingRun(name="t", dimension=2, n_grains=300, pressure_target=1e-2, seed=2, width_factor=5.0)
    root = tmp_path_factory.mktemp("flag")
    packing = root / spec.run_id
    run_packing_job(spec.as_dict(), packing / "packing.h5", packing / "packing.data", packing / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=1e-2, seed=2, omega_hat=1.0,
                   gamma_hat=1.0, amplitude=1e-6, absorber_length=10.0, absorber_strength=1.0)
    out = {}
    for label, factor in (("correct", 1.0), ("gamma +1 %", 1.01)):
        folder = root / label.replace(" ", "_").replace("%", "pct")
        folder.mkdir()
        deck, params = folder / layout.deck_name("waves"), folder / layout.PARAMS_JSON
        render_run(run.as_dict(), TEMPLATES / "waves.lmp", packing / "packing.h5", deck, params)
        gamma_deck = json.loads(params.read_text())["plan"]["gamma_deck"]
        line = f"variable gamma             index {gamma_deck!r}"
        text = deck.read_text()
        assert line in text
        deck.write_text(text.replace(line, f"variable gamma             index {gamma_deck * factor!r}"))
        execute_run(deck, params, packing / "packing.data", {n: folder / n for n in DECK_WRITES},
                    folder / layout.RUN_JSON, folder / layout.LAMMPS_LOG)
        extract_run(params, folder / layout.RUN_JSON, deck, initial=folder / layout.INITIAL_DUMP,
                    signal=folder / layout.SIGNAL_DUMP, final=folder / layout.FINAL_DUMP,
                    wall_force=folder / layout.WALL_FORCE_TXT, packing_h5=packing / "packing.h5",
                    result=folder / layout.RESULT_H5)
        out[label] = load_waves_run(folder / layout.RESULT_H5)
    return out


@pytest.mark.lammps
def test_energy_flag_passes_a_correct_run_and_catches_a_one_percent_gamma_error(flagged_runs):
    good, bad = flagged_runs["correct"].health, flagged_runs["gamma +1 %"].health
    print({k: (good[k], bad[k]) for k in ("power_in", "dashpot_loss", "absorber_loss", "energy_residual")})
    assert flagged_runs["correct"].plan["dashpot_correction"]  # the corrected dashpot's coarse step
    assert good["dashpot_loss"] > 0.5 * good["power_in"]  # the premise: the dashpots take most of the power
    # the correct run closes far inside the flag (LAMMPS runs: 2e-6–7e-5, docs/waves.md)
    assert good["energy_ok"] and abs(good["energy_residual"]) < 0.1 * WAVES_ENERGY_RTOL
    # the 1 % stronger dashpot: LAMMPS dissipates 1 % more than the balance books, a residual of
    # +0.01·D/P_in (> 5e-3 here, D being booked at the rendered γ̂'); the flag must fire
    assert not bad["energy_ok"] and abs(bad["energy_residual"]) > 5 * WAVES_ENERGY_RTOL
    # and the residual is that book-keeping error (within 20 %: the clean residual and the change of
    # the field with γ̂ are both far smaller)
    assert bad["energy_residual"] == pytest.approx(0.01 * bad["dashpot_loss"] / bad["power_in"], rel=0.2)
