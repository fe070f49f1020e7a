"""System waves: the slab fit, the checks before LAMMPS, the square-lattice validation against the
exact time-discrete chain, contact-change detection, and a small disordered packing through the
whole Snakemake pipeline."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.conftest import PACKING_TEMPLATES, SNAKEMAKE, TEMPLATES

from analysis.results import load_packing, load_waves_run
from analysis.theory import q_hat_lattice_verlet
from analysis.waves import fit_slabs
from grainsound.common.config import validate_config
from grainsound.packing.lattice import write_square_lattice
from grainsound.common.lammps_shim import lmp_binary
from grainsound.packing.jobs import run_packing_job
from grainsound.common.specs import ConfigError
from grainsound.packing.spec import PackingRun
from grainsound.waves.spec import WavesRun
from grainsound.waves.plan import packing_bounds
from grainsound.waves.jobs import render_run, run_point

PROJECT = Path(__file__).resolve().parent.parent
WAVES_TEMPLATE = TEMPLATES / "waves.lmp"
SPACING = 0.9


def _lattice_run(omega_hat, gamma_hat, **kw) -> WavesRun:
    opts = dict(amplitude=1e-4, tolerance=1e-2, slab_width=SPACING)
    opts.update(kw)
    return WavesRun(name="validation", packing_id="lattice", dimension=2, pressure=0.1, seed=0,
                    omega_hat=omega_hat, gamma_hat=gamma_hat, **opts)


# ------------------------------------------------------------------------------------------- fit
def test_fit_slabs_recovers_a_damped_wave_despite_outliers_and_rattlers():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 40, 4000)
    k, alpha = 0.7, 0.05
    z = 1e-5 * np.exp((1j * k - alpha) * x) * (1 + 0.01 * rng.standard_normal(len(x)))
    mask = np.ones(len(x), bool)
    bad = rng.random(len(x)) < 0.05  # rattler-like grains with wild amplitudes and phases ...
    z[bad] *= 30 * np.exp(1j * rng.uniform(-np.pi, np.pi, bad.sum()))
    fit = fit_slabs(x, z, mask, slab_width=1.0, omega_hat=0.5)  # ... the slab medians ignore them
    assert fit.status == "ok" and fit.n_slabs == 40
    assert abs(fit.k_hat - k) < 5 * fit.k_hat_err + 1e-3
    assert abs(fit.alpha_hat - alpha) < 5 * fit.alpha_hat_err + 1e-3
    assert fit.c_hat == pytest.approx(0.5 / fit.k_hat)
    masked = fit_slabs(x, z, mask & ~bad, slab_width=1.0)  # excluding them (the rattler mask) is better still
    assert abs(masked.k_hat - k) < 2e-3 and abs(masked.alpha_hat - alpha) < 2e-3


def test_fit_slabs_reports_too_few_slabs():
    x = np.array([0.1, 0.2, 1.5])
    assert fit_slabs(x, np.ones(3, complex), np.ones(3, bool), 1.0).status.startswith("only 2 slabs")


# ----------------------------------------------------------------------------- checks before LAMMPS
def test_amplitude_against_the_mean_overlap_is_refused_before_lammps(tmp_path):
    data, h5 = write_square_lattice(tmp_path / "packing", 40, 4, SPACING)
    run = _lattice_run(1.0, 1.0, amplitude=0.006)  # 2A = 0.012 > 10 % of the overlap 0.1
    with pytest.raises(ConfigError, match="drive.amplitude"):
        render_run(run.as_dict(), WAVES_TEMPLATE, h5, tmp_path / "in.lmp", tmp_path / "params.json")
    assert not (tmp_path / "in.lmp").exists()


def test_too_short_a_channel_is_refused_with_the_remedies(tmp_path):
    _, h5 = write_square_lattice(tmp_path / "packing", 20, 4, SPACING)
    with pytest.raises(ConfigError, match="too short"):
        render_run(_lattice_run(0.5, 1.0).as_dict(), WAVES_TEMPLATE, h5, tmp_path / "in.lmp", tmp_path / "p.json")


def test_config_checks_name_the_key():
    base = {"name": "w", "system": "waves", "n_grains": 200, "sweep": {"pressure": [0.01], "seed": [1]}}
    layer = {"absorber_length": 5.0, "absorber_strength": 1.0}
    with pytest.raises(ConfigError, match="drive.mode = 'pulse' with engine = 'linear'"):
        validate_config({**base, "engine": "linear", "waves": layer, "drive": {"mode": "pulse"}})
    with pytest.raises(ConfigError, match="drive.pulse_peak_factor"):
        validate_config({**base, "drive": {"mode": "pulse", "pulse_cycles": 1, "pulse_peak_factor": 8}})
    with pytest.raises(ConfigError, match="drive.pulse_cycles"):
        validate_config({**base, "drive": {"mode": "pulse", "pulse_cycles": 20}})
    pulse = validate_config({**base, "drive": {"mode": "pulse", "pulse_cycles": 1, "pulse_peak_factor": 3}})
    assert pulse["drive"]["mode"] == "pulse"
    with pytest.raises(ConfigError, match="absorber_strength"):
        validate_config({**base, "waves": {"absorber_length": 5.0, "absorber_strength": 0.0}})
    with pytest.raises(ConfigError, match="engine"):
        validate_config({**base, "engine": "spectral"})  # lammps or linear only
    # the defaults work for both engines: an auto absorber and an auto amplitude, resolved on the packing
    for engine in ("linear", "lammps"):
        defaults = validate_config({**base, "engine": engine})
        assert defaults["waves"]["absorber_length"] == "auto" and defaults["drive"]["amplitude"] == "auto"
    # an explicit closed cavity is still refused for the linear engine, naming the key
    with pytest.raises(ConfigError, match="engine = 'linear' with waves.absorber_length = 0"):
        validate_config({**base, "engine": "linear", "waves": {"absorber_length": 0.0}})
    for bad, key in (({"waves": {"absorber_length": "automatic"}}, "waves.absorber_length"),
                     ({"waves": {"absorber_length": -1.0}}, "waves.absorber_length"),
                     ({"waves": {"absorber_strength": -1.0}}, "waves.absorber_strength"),
                     ({"waves": {"absorber_slabs": 0}}, "waves.absorber_slabs"),
                     ({"drive": {"amplitude": 0.5}}, "drive.amplitude"),
                     ({"drive": {"amplitude": "big"}}, "drive.amplitude"),
                     ({"waves": {"absorber_length": 1e4}}, "waves.absorber_length = 10000.0 d is more than half")):
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            validate_config({**base, **bad})
    with_layer = {**base, "engine": "linear", "waves": {"absorber_length": 5.0, "absorber_strength": 1.0}}
    assert validate_config(with_layer)["engine"] == "linear"


def test_lattice_bounds_are_those_of_the_chain(tmp_path):
    _, h5 = write_square_lattice(tmp_path / "packing", 30, 4, SPACING)
    b = packing_bounds(load_packing(h5))
    assert b.c_affine == pytest.approx(SPACING)  # the chain's c0 = a per time unit
    assert b.mean_overlap == pytest.approx(1 - SPACING)
    # 4 contacts of unit mass, each (1 + δ/ℓ)(1 + 1): Gershgorin 8(1 + 0.1/0.9) ≥ the true top μ = 4(1 + …)
    assert b.mu_max == pytest.approx(8 * (1 + 0.1 / 0.9))
    assert b.n_species == 2 and b.length == pytest.approx(29 * SPACING)  # between the wall columns' centres


# ------------------------------------------------------------------- validation: the square lattice
@pytest.mark.lammps
@pytest.mark.parametrize("omega_hat,gamma_hat", [(1.0, 1.0), (1.2, 0.3)])
def test_square_lattice_is_the_time_discrete_chain(tmp_path, omega_hat, gamma_hat):
    """Uniform x-drive of a y-periodic square lattice: every row is the 1D chain, so the slab fit
    and the column-to-column amplitude ratio must be exp(i q̂_Verlet(ω̂, γ̂, Δt̂)) per spacing a,
    the exact dispersion of what LAMMPS integrates.  Tolerance 1e-5: observed ≤ 2e-7 (the
    record is steady to 1e-3 per slab but the transient is far smaller in the window); it is 20×
    stricter than the chain's 2e-4 validation, and any slip of the deck (drive velocity not the
    half-step one, a wall sliding in y, masses not d^D, a dashpot missing at the wall contact)
    shows at 1e-3 or more."""
    data, h5 = write_square_lattice(tmp_path / "packing", 100, 4, SPACING)
    run = _lattice_run(omega_hat, gamma_hat)
    result = load_waves_run(run_point(run, tmp_path / "run", WAVES_TEMPLATE, h5, data))
    f, th, h = result.fit, result.theory, result.health
    assert h["valid"] and h["contacts_changed"] == 0
    assert f["reliable"], f["reliability"]
    assert f["n_slabs"] >= 10
    assert f["k_hat"] == pytest.approx(th["k_hat_verlet"], rel=1e-5)
    assert f["alpha_hat"] == pytest.approx(th["alpha_hat_verlet"], rel=1e-5)
    assert f["k_hat_err"] < 1e-5 * f["k_hat"] and f["alpha_hat_err"] < 1e-5 * f["alpha_hat"]
    # column by column, inside the fit window
    g = result.grains()
    cols = np.round(g["x0"] / SPACING - 0.5).astype(int)
    inside = g["used"]
    z_col = {c: g["amplitude"][inside & (cols == c)] for c in np.unique(cols[inside])}
    for zc in z_col.values():  # the rows move identically (bitwise symmetric problem)
        assert np.ptp(np.abs(zc)) <= 1e-12 * np.abs(zc).max()
    plan = result.plan  # the deck's coefficients (corrected dashpot: κ̂', γ̂')
    q = complex(q_hat_lattice_verlet(omega_hat, plan["gamma_deck"], plan["dt_hat"], plan["kappa_deck"]))
    c = sorted(z_col)
    ratios = np.array([z_col[b][0] / z_col[a][0] for a, b in zip(c[:-1], c[1:])])
    np.testing.assert_allclose(np.log(ratios), 1j * q, rtol=0, atol=1e-5 * abs(q))


@pytest.mark.lammps
def test_absorber_lets_the_window_reach_it(tmp_path):
    """With the graded absorber the run is not cut short for the reflection; the layer's own
    reflection is weak, so the fit still matches the chain (1e-3: the gradient reflects a little)."""
    data, h5 = write_square_lattice(tmp_path / "packing", 80, 4, SPACING)
    run = _lattice_run(1.0, 1.0, absorber_length=20.0, absorber_strength=1.0)
    result = load_waves_run(run_point(run, tmp_path / "run", WAVES_TEMPLATE, h5, data))
    f, th = result.fit, result.theory
    assert math.isinf(result.plan["reflection_free_length"])
    assert f["k_hat"] == pytest.approx(th["k_hat_verlet"], rel=1e-3)
    assert f["alpha_hat"] == pytest.approx(th["alpha_hat_verlet"], rel=1e-3)
    assert "absorber slab 8" in (tmp_path / "run" / "log.lammps").read_text()


@pytest.mark.lammps
def test_contacts_that_open_are_counted(tmp_path):
    """Negative control of the contact-change count: the deck by hand with A = 2 × the overlap."""
    write_square_lattice(tmp_path, 20, 4, SPACING)
    shutil.copy(WAVES_TEMPLATE, tmp_path / "waves.lmp")
    binary, env = lmp_binary()
    args = [binary, "-in", "waves.lmp", "-screen", "none", "-nocite", "-var", "n_species", "2",
            "-var", "amplitude", "0.2", "-var", "omega", "1.0", "-var", "ramp_periods", "0",
            "-var", "n_steps", "600", "-var", "sample_start", "0", "-var", "sample_every", "20"]
    subprocess.run(args, cwd=tmp_path, env=env, check=True, capture_output=True, timeout=60)
    text = (tmp_path / "contacts.txt").read_text()
    assert int(text.split("grains_contacts_changed")[1].split()[0]) > 0


# ------------------------------------------------------------ a disordered packing through Snakemake
TINY_WAVES = """
name: tinywaves
system: waves
dimension: 2
n_grains: 240
packing:
  width_factor: 4
drive:
  amplitude: 1.0e-6
  ramp_periods: 2
  lockin_periods: 4
timestep:
  tolerance: 1.0e-2
waves:
  absorber_length: 10.0
  absorber_strength: 1.0
sweep:
  pressure: [0.01]
  seed: [1]
  omega_hat: [0.5]
  gamma_hat: [1.0]
"""


@pytest.mark.lammps
def test_disordered_packing_through_the_pipeline(tmp_path):
    work = tmp_path / "wf"
    work.mkdir()
    for part in ("Snakefile", "workflow", "scripts", "lammps_inputs", "config", "data"):
        src = PROJECT / part
        (shutil.copytree if src.is_dir() else shutil.copy)(src, work / part)
    (work / "tiny.yaml").write_text(TINY_WAVES)
    env = {**os.environ, "PYTHONPATH": str(PROJECT)}
    cmd = SNAKEMAKE + ["--cores", "2", "--configfile", "tiny.yaml"]
    proc = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = pd.read_csv(work / "results" / "tinywaves" / "summary.csv")
    assert len(summary) == 1
    row = summary.iloc[0]
    for key in ("dimension", "engine", "mode", "omega_hat", "gamma_hat", "pressure", "seed", "packing_h5",
                "k_hat", "k_hat_err", "alpha_hat", "alpha_hat_err", "c_hat", "fit_x_min", "fit_x_max", "n_fit",
                "reliable", "contacts_ok", "valid"):
        assert key in summary.columns, key
    for key in ("k_hat", "k_hat_err", "alpha_hat", "alpha_hat_err", "c_hat"):
        assert np.isfinite(row[key]) and row[key] > 0, (key, row[key])
    assert row["engine"] == "lammps" and row["packing_h5"] == "packings/d2_p0.01_s1/packing.h5"
    assert (work / "results" / "tinywaves" / row["packing_h5"]).exists()
    assert row["valid"] and row["n_fit"] > 0
    # nothing to do the second time; a new ω̂ reuses the packing (built once for every run)
    again = subprocess.run(cmd + ["-n"], cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert "Nothing to be done" in again.stdout + again.stderr
    (work / "tiny.yaml").write_text(TINY_WAVES.replace("omega_hat: [0.5]", "omega_hat: [0.5, 1.0]"))
    dry = subprocess.run(cmd + ["-n"], cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert "build_packing" not in dry.stdout and "run_waves" in dry.stdout


@pytest.mark.lammps
def test_prebuilt_packing_runs_through_the_real_job(tmp_path):
    """A packing built by run_packing_job (as tests/test_packing.py does) and one run on it."""
    packing = PackingRun(name="t", dimension=2, n_grains=200, pressure_target=0.1, seed=2, width_factor=4.0)
    folder = tmp_path / "packings" / packing.run_id
    run_packing_job(packing.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    run = WavesRun(name="t", packing_id=packing.run_id, dimension=2, pressure=0.1, seed=2, omega_hat=1.0,
                   gamma_hat=1.0, amplitude=1e-6, tolerance=1e-2, ramp_periods=2, absorber_length=8.0,
                   absorber_strength=1.0)
    result = load_waves_run(run_point(run, tmp_path / "waves" / run.run_id, WAVES_TEMPLATE, folder / "packing.h5",
                                      folder / "packing.data"))
    f = result.fit
    assert result.health["valid"] and result.health["contacts_changed_backbone"] == 0
    assert np.isfinite([f["k_hat"], f["alpha_hat"], f["k_hat_err"], f["alpha_hat_err"]]).all()
    assert f["k_hat"] > 0 and f["alpha_hat"] > 0
    assert result.packing["packing_h5"] == f"packings/{packing.run_id}/packing.h5"


@pytest.mark.lammps
def test_record_run_keeps_every_frame_and_the_same_fit(tmp_path):
    """``waves.record: run`` (the grain-motion figure, thesis Fig. 5.1) records from t̂ = 0; the
    dynamics and the lock-in frames are those of the default record, so the fit is identical
    (bitwise: the same deck but for the dump's delay), and the figure draws from either."""
    from analysis.figures import waves_grain_motion_figure

    data, h5 = write_square_lattice(tmp_path / "packing", 60, 4, SPACING)
    results = {}
    for record in ("lockin", "run"):
        run = _lattice_run(1.0, 1.0, record=record)
        results[record] = load_waves_run(run_point(run, tmp_path / record, WAVES_TEMPLATE, h5, data))
    short, full = results["lockin"], results["run"]
    assert full.fit["k_hat"] == short.fit["k_hat"] and full.fit["alpha_hat"] == short.fit["alpha_hat"]
    t_short, u_short = short.signal()
    t_full, u_full = full.signal()
    plan = full.plan
    assert t_full[0] == 0.0 and len(t_full) == plan["n_steps"] // plan["sample_every"] + 1
    assert len(t_short) < len(t_full) and np.array_equal(u_full[-len(t_short):], u_short)
    assert "record" not in short.parameters and full.parameters["record"] == "run"
    fig = waves_grain_motion_figure([short, full])
    assert len(fig.axes) == 8
def test_square_lattice_pulse_is_the_time_discrete_chain_over_its_band(tmp_path):
    """drive.mode: pulse through the waves deck, plan and extraction (analysis.spectral.fit_pulse_waves) on
    the y-periodic square lattice, whose rows are the 1D chain: the spectral ratios of the slab means give
    q̂_Verlet(ω̂, γ̂, Δt̂)/a.  At the carrier (the summary values): 1e-5 (observed 1e-7, as the continuous
    drive's 2e-7 above).  Over the band (observed ω̂ 0.016–2.23, two decades from one run): k̂ within 1e-3
    and α̂ within 1e-2 (observed 6e-5 and 5.8e-3 at the band's edges, where the packing default admits a
    5 % standard error: PACKING_MAX_REL_ERR)."""
    data, h5 = write_square_lattice(tmp_path / "packing", 100, 4, SPACING)
    run = _lattice_run(1.0, 1.0, mode="pulse", pulse_cycles=1.0, pulse_peak_factor=3.0)
    result = load_waves_run(run_point(run, tmp_path / "run", WAVES_TEMPLATE, h5, data))
    f, th = result.fit, result.theory
    assert result.health["valid"] and f["reliable"], f["reliability"]
    assert result.plan["sample_start"] == 0 and f["n_slabs"] >= 10
    assert f["k_hat"] == pytest.approx(th["k_hat_verlet"], rel=1e-5)
    assert f["alpha_hat"] == pytest.approx(th["alpha_hat_verlet"], rel=1e-5)
    slabs = result.slabs()
    band = np.asarray(slabs["spectral_band"], bool)
    w = slabs["spectral_omega_hat"][band]
    assert w.max() / w.min() > 50
    q = q_hat_lattice_verlet(w, 1.0, result.plan["dt_hat"]) / SPACING
    assert np.abs(slabs["spectral_k_hat"][band] / q.real - 1).max() < 1e-3
    assert np.abs(slabs["spectral_alpha_hat"][band] / q.imag - 1).max() < 1e-2


@pytest.mark.lammps
def test_weak_contact_changes_keep_a_run_valid_while_its_field_stays_linear(tmp_path):
    """P̂ = 1e-3, 400 discs, ω̂ = 0.5, γ̂ = 1.  At A = 2e-5 two backbone grains change their contact count
    (weak contacts, 0.5 % of the contact force) but the field stays within 8e-4 of the time-discrete
    linear solve per slab of the window (measured): valid, as its fit is the linear model's.  At
    A = 5e-5 the same two grains change and the field departs 0.06 (measured): invalid, the reason
    naming both.  The tolerance (``MAX_LINEAR_DEPARTURE`` = 5e-3) sits between them by a factor 6 and
    12 (docs/waves.md, 'Checks')."""
    from dataclasses import replace

    from analysis.health import MAX_LINEAR_DEPARTURE
    from tests.conftest import weak_contact_case

    auto, folder = weak_contact_case(tmp_path, {"ramp_periods": 2})
    health = {}
    for amplitude in (2e-5, 5e-5):
        run = replace(auto, amplitude=amplitude)
        result = load_waves_run(run_point(run, tmp_path / f"A{amplitude:g}", TEMPLATES / "waves.lmp",
                                          folder / "packing.h5", folder / "packing.data"))
        health[amplitude] = h = result.health
        print(f"A = {amplitude:g}: {h['contacts_changed_backbone']} backbone grains changed (force share "
              f"{h['changed_force_share']:.2g}), departure {h['linear_departure']:.2g}, valid {h['valid']}")
        assert h["contacts_changed_backbone"] > 0 and not h["contacts_ok"] and 0 < h["changed_force_share"] < 0.05
    assert health[2e-5]["valid"] and health[2e-5]["linear_departure"] < MAX_LINEAR_DEPARTURE / 2
    assert not health[5e-5]["valid"] and health[5e-5]["linear_departure"] > 2 * MAX_LINEAR_DEPARTURE
    assert "departs" in health[5e-5]["reason"] and "contact count" in health[5e-5]["reason"]
