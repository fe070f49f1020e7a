"""Cropped waves runs (``waves.crop: auto``, :mod:`grainsound.waves.crop`): a LAMMPS run simulates only the
part of the channel its fit window and absorber need, and gives the same α̂ and k̂ as the whole channel
over the same window."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import PACKING_TEMPLATES, TEMPLATES

from analysis.linear_response import LinearSystem, driven_response
from analysis.packing import net_forces
from analysis.results import load_packing, load_waves_run
from analysis.waves import fit_slabs
from grainsound.common.config import validate_config
from grainsound.common.specs import ConfigError
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.spec import PackingRun
from grainsound.packing.data import write_cropped_data
from grainsound.waves.crop import CROP_AMPLITUDE_FLOOR, packing_for_run
from grainsound.waves.jobs import run_point
from grainsound.waves.plan import WALL_SKIP, absorber_damping, expand, plan_on_packing

WAVES_TEMPLATE = TEMPLATES / "waves.lmp"


def _channel(tmp_path_factory, name: str, dimension: int, n_grains: int, width_factor: float):
    """A P̂ = 1e-2 channel packing and its ω̂ = γ̂ = 1 LAMMPS run as a config expands it."""
    spec = PackingRun(name=name, dimension=dimension, n_grains=n_grains, pressure_target=1e-2, seed=1,
                      width_factor=width_factor)
    folder = tmp_path_factory.mktemp(name) / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    config = validate_config({"name": name, "system": "waves", "engine": "lammps", "dimension": dimension,
                              "n_grains": spec.n_grains, "packing": {"width_factor": spec.width_factor},
                              "timestep": {"tolerance": 1e-2},
                              "sweep": {"pressure": [spec.pressure_target], "seed": [spec.seed],
                                        "omega_hat": [1.0], "gamma_hat": [1.0]}})
    (run,) = expand(config)
    return run, folder


@pytest.fixture(scope="module")
def channel(tmp_path_factory):
    """1000 discs, W = 5 (a channel ≈ 194 d long), P̂ = 1e-2, and its ω̂ = γ̂ = 1 run as a config expands it."""
    return _channel(tmp_path_factory, "crop", 2, 1000, 5.0)


def _linear_fits(run, packing, window: float = 20.0):
    """The cropped and the whole channel's exact time-discrete steady states (the deck's Δt̂, κ̂′, γ̂′ and
    absorber), slab-fitted over the first ``window`` d of bulk: {"auto": SlabFit, "none": SlabFit}."""
    fields = {}
    for crop in ("auto", "none"):
        plan = plan_on_packing(replace(run, crop=crop), packing)
        pk = packing_for_run(packing, plan.as_dict())
        g = pk.grains
        x0, walls = np.asarray(g["positions"])[:, 0], np.asarray(g["walls"])
        system = LinearSystem.from_packing(pk, kappa=plan.timestep.kappa_deck)
        z = 1j * plan.run.amplitude * driven_response(system, run.omega_hat, plan.timestep.gamma_deck,
                                                      dt_hat=plan.timestep.dt_hat,
                                                      eta=absorber_damping(plan.run, x0, walls)).x_amplitude
        fields[crop] = (x0, z, (walls == 0) & ~np.asarray(g["rattler"], bool))
    lo = fields["none"][0][fields["none"][2]].min() + WALL_SKIP * 1.4
    return {crop: fit_slabs(*fields[crop], 1.0, lo, lo + window, omega_hat=run.omega_hat) for crop in fields}


def test_the_plan_crops_where_the_wave_has_decayed_and_records_it(channel):
    run, folder = channel
    packing = load_packing(folder / "packing.h5")
    plan = plan_on_packing(run, packing)
    whole = plan_on_packing(replace(run, crop="none"), packing)
    c = plan.crop
    assert c is not None and whole.crop is None
    # the wave at half its estimated α̂ has fallen to the floor before the absorber's entrance
    entrance = c.x_right - plan.run.absorber_length
    assert np.exp(-0.5 * c.alpha_estimate * (entrance - whole.bounds.x_left)) <= CROP_AMPLITUDE_FLOOR * (1 + 1e-9)
    assert plan.bounds.x_right == c.x_right < whole.bounds.x_right
    assert plan.run.absorber_length == whole.run.absorber_length  # the layer designed on the whole packing
    saving = (c.n_grains * whole.n_steps) / (c.n_kept * plan.n_steps)
    print(f"crop at x = {c.x_cut:.1f} d: {c.n_kept} of {c.n_grains} grains, {plan.n_steps} against "
          f"{whole.n_steps} steps: {saving:.2f}× fewer atom-steps")
    assert saving > 3
    assert plan.as_dict()["crop_x_cut"] == c.x_cut and "crop_x_cut" not in whole.as_dict()
    # no crop where it does not apply
    for other in (replace(run, crop="none"), replace(run, network="bonds"), replace(run, engine="linear"),
                  replace(run, omega_hat=0.05)):
        assert plan_on_packing(other, packing).crop is None, other


def test_the_cropped_packing_keeps_every_kept_grain_in_its_static_equilibrium(channel, tmp_path):
    run, folder = channel
    packing = load_packing(folder / "packing.h5")
    plan = plan_on_packing(run, packing).as_dict()
    cropped = packing_for_run(packing, plan)
    g, gc = packing.grains, cropped.grains
    x = np.asarray(g["positions"])[:, 0]
    kept = x < plan["crop_x_cut"]
    assert np.array_equal(gc["ids"], np.flatnonzero(kept) + 1)
    bulk = np.asarray(gc["walls"]) == 0
    # no kept bulk grain touches a grain left out: its contacts, and so its net force, are the full packing's
    full_net = net_forces(len(x), _network(packing))[kept]
    cropped_net = net_forces(len(gc["ids"]), _network(cropped))
    np.testing.assert_array_equal(cropped_net[bulk], full_net[bulk])
    new_wall = (np.asarray(gc["walls"]) == 1)
    assert new_wall.sum() > 5 and np.asarray(gc["positions"])[new_wall, 0].min() == plan["crop_x_right"]
    # the data file: the kept atoms, the new wall retyped to the right wall's types, the numbers unchanged
    out = tmp_path / "cropped.data"
    write_cropped_data(folder / "packing.data", cropped, out)
    text = out.read_text()
    assert f"\n{len(gc['ids'])} atoms\n" in text
    atoms = {int(line.split()[0]): line.split() for line in text.split("Atoms # sphere")[1].split("Velocities")[0]
             .strip().splitlines()}
    assert set(atoms) == set(int(i) for i in gc["ids"])
    original = {int(line.split()[0]): line.split() for line in (folder / "packing.data").read_text()
                .split("Atoms # sphere")[1].split("Velocities")[0].strip().splitlines()}
    n_species = 2
    for grain, atom in enumerate(gc["ids"]):
        want = int(original[int(atom)][1]) + (2 * n_species if new_wall[grain] else 0)
        assert int(atoms[int(atom)][1]) == want and atoms[int(atom)][2:] == original[int(atom)][2:]


def _network(packing):
    from analysis.packing import ContactNetwork

    c = packing.contacts
    pairs = np.asarray(c["pairs"], int)
    return ContactNetwork(pairs, np.asarray(c["overlap"]), np.asarray(c["normal"]), np.zeros_like(c["normal"]),
                          np.asarray(c["force"]))


def test_the_cropped_channel_has_the_whole_channels_linear_response(channel):
    """The exact time-discrete steady states of the cropped and the whole channel (same Δt̂, κ̂', γ̂',
    absorber at its own channel's end) fitted over the first 20 d: α̂ and k̂ within 1e-8.  What differs
    is the cut's echo: at most the floor 1e-6 at the absorber's entrance, times the layer's reflection,
    decayed again on the way back (≈ e^(−36) here; measured: equal to round-off).  The bound 1e-8 is
    round-off with room (the slab fit's logs and phases of amplitudes ≥ 1e-4 of the wall's); a cut inside
    the window, or a wrong wall, would show at 1e-2."""
    run, folder = channel
    # over the first 20 d the wave falls to ~1e-4 of its wall amplitude (α̂ ≈ 0.47)
    fits = _linear_fits(run, load_packing(folder / "packing.h5"))
    a, b = fits["auto"], fits["none"]
    print(f"linear: cropped against whole channel k̂ {a.k_hat / b.k_hat - 1:+.1e}, α̂ {a.alpha_hat / b.alpha_hat - 1:+.1e}")
    assert abs(a.k_hat / b.k_hat - 1) < 1e-8 and abs(a.alpha_hat / b.alpha_hat - 1) < 1e-8


@pytest.mark.lammps
@pytest.mark.parametrize("start", ["linear", "rest"])
def test_cropped_lammps_run_matches_the_whole_channel_on_the_same_window(channel, tmp_path, start):
    """The cropped and the whole-channel LAMMPS runs of the same point, fitted over the windows they share:
    α̂ and k̂ within 0.1 %.  Measured 4.9e-6 and 1.4e-5 from the linear start (both windows 5.5–25.5 d),
    4.5e-6 and 7.0e-5 from rest; from rest the cropped run is shorter (its transit follows its window),
    so less of the ramp's transient has decayed and its window ends earlier (14.5 against 18.5 d)."""
    run, folder = channel
    results = {}
    for crop in ("auto", "none"):
        r = replace(run, crop=crop, start=start)
        results[crop] = load_waves_run(run_point(r, tmp_path / crop, WAVES_TEMPLATE, folder / "packing.h5",
                                                 folder / "packing.data"))
    cropped, whole = results["auto"], results["none"]
    assert np.isfinite(cropped.plan["crop_x_cut"]) and "crop_x_cut" not in whole.plan
    assert cropped.health["valid"] and whole.health["valid"]
    lo = max(cropped.fit["fit_x_min"], whole.fit["fit_x_min"])
    hi = min(cropped.fit["fit_x_max"], whole.fit["fit_x_max"])
    assert hi - lo >= 8.0
    fits = []
    for result in (cropped, whole):
        g = result.grains()
        z = g["amplitude_real"] + 1j * g["amplitude_imag"]
        fits.append(fit_slabs(g["x0"], z, (g["walls"] == 0) & ~g["rattler"].astype(bool), 1.0, lo, hi,
                              omega_hat=run.omega_hat))
    dk, da = fits[0].k_hat / fits[1].k_hat - 1, fits[0].alpha_hat / fits[1].alpha_hat - 1
    atom_steps = (len(whole.grains()["x0"]) * whole.plan["n_steps"]) / (len(cropped.grains()["x0"])
                                                                       * cropped.plan["n_steps"])
    print(f"start {start}: cropped against whole over [{lo:.1f}, {hi:.1f}): k̂ {dk:+.1e}, α̂ {da:+.1e}; "
          f"{atom_steps:.1f}× fewer atom-steps")
    assert abs(dk) < 1e-3 and abs(da) < 1e-3


@pytest.fixture(scope="module")
def channel_3d(tmp_path_factory):
    """1600 spheres, W = 4 (a channel ≈ 98 d long, 4.9 d square), P̂ = 1e-2, and its ω̂ = γ̂ = 1 run."""
    return _channel(tmp_path_factory, "crop3", 3, 1600, 4.0)


def test_a_3d_channel_is_cropped_with_the_same_equilibrium_and_linear_response(channel_3d):
    """3D: the plan crops (the wave has decayed within 0.8 of the channel), the kept bulk spheres keep the whole
    packing's net forces exactly, and the exact time-discrete steady states of the cropped and whole channel
    agree over the first 20 d to 1e-8 in α̂ and k̂ (the same bound and reasons as the 2D test above)."""
    run, folder = channel_3d
    packing = load_packing(folder / "packing.h5")
    plans = {crop: plan_on_packing(replace(run, crop=crop), packing) for crop in ("auto", "none")}
    c = plans["auto"].crop
    assert c is not None and plans["none"].crop is None and c.n_kept < 0.8 * c.n_grains
    cropped = packing_for_run(packing, plans["auto"].as_dict())
    x = np.asarray(packing.grains["positions"])[:, 0]
    kept = x < c.x_cut
    bulk = np.asarray(cropped.grains["walls"]) == 0
    np.testing.assert_array_equal(net_forces(len(cropped.grains["ids"]), _network(cropped))[bulk],
                                  net_forces(len(x), _network(packing))[kept][bulk])
    fits = _linear_fits(run, packing)
    a, b = fits["auto"], fits["none"]
    print(f"3D: {c.n_kept} of {c.n_grains} spheres kept; cropped against whole k̂ {a.k_hat / b.k_hat - 1:+.1e}, "
          f"α̂ {a.alpha_hat / b.alpha_hat - 1:+.1e}")
    assert abs(a.k_hat / b.k_hat - 1) < 1e-8 and abs(a.alpha_hat / b.alpha_hat - 1) < 1e-8


def test_crop_config_key():
    base = {"name": "w", "system": "waves", "n_grains": 200, "sweep": {"pressure": [0.01], "seed": [1]}}
    assert validate_config(base)["waves"]["crop"] == "auto"
    assert validate_config({**base, "waves": {"crop": "none"}})["waves"]["crop"] == "none"
    with pytest.raises(ConfigError, match=r"waves\.crop"):
        validate_config({**base, "waves": {"crop": "half"}})
