"""The notebook API on every system: ``Sweep.load`` of tiny chain (linear engine), packing, waves
(linear and LAMMPS engines) and fit folders made by the workflow, their tables and per-run objects
against the files they come from, and the waves notebook executed on both waves sweeps."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.conftest import PROJECT, SNAKEMAKE, TINY
from tests.test_waves import TINY_WAVES

from analysis import layout
from analysis.fitting import load_sediment_csv
from analysis.results import (PACKING_COLUMNS, SUMMARY_COLUMNS, WAVES_COLUMNS, load_packing, load_run,
                              load_waves_run)
from analysis.sweep import FitData, PackingData, Run, Sweep, WavesRunData

pytestmark = pytest.mark.lammps

CHAIN = TINY.replace("name: tiny", "name: tinychain") + "engine: linear\n"
PACKING = """
name: tinypack
system: packing
dimension: 2
n_grains: 200
sweep:
  pressure: [0.01]
  seed: [1]
"""
#: test_waves's tiny sweep, linear engine, two frequencies; it builds its own packing
WAVES_LINEAR = (TINY_WAVES.replace("system: waves", "system: waves\nengine: linear")
                .replace("omega_hat: [0.5]", "omega_hat: [0.5, 1.0]"))
#: the same sweep through LAMMPS, on the linear sweep's packing (packings_from: ../tinywaves/packings/...)
WAVES_LAMMPS = TINY_WAVES.replace("name: tinywaves", "name: tinywaves_lammps\npackings_from: tinywaves")
FIT = "config/fit_demo.yaml"
FIT_DATA = PROJECT / "data" / "sediment" / "zhou2009_sandy_lf.csv"  # the data fit_demo.yaml names


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """The results folder of a project copy holding one tiny sweep of every system."""
    work = tmp_path_factory.mktemp("sweeps")
    for part in ("Snakefile", "workflow", "scripts", "lammps_inputs", "config", "data"):
        src = PROJECT / part
        (shutil.copytree if src.is_dir() else shutil.copy)(src, work / part)
    env = {**os.environ, "PYTHONPATH": str(PROJECT)}
    for name, text in (("chain", CHAIN), ("packing", PACKING), ("waves", WAVES_LINEAR), ("waves_lammps", WAVES_LAMMPS),
                       ("fit", None)):
        configfile = FIT if text is None else f"{name}.yaml"
        if text is not None:
            (work / configfile).write_text(text)
        proc = subprocess.run(SNAKEMAKE + ["--cores", "2", "--configfile", configfile], cwd=work, env=env,
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, (name, proc.stderr[-3000:])
    return work / "results"


def _summary(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / Path(layout.SUMMARY).name)


def test_waves_sweep_gives_the_table_and_a_runs_field(results):
    folder = results / "tinywaves"
    sweep = Sweep.load(folder)
    assert sweep.system == "waves" and sweep.name == "tinywaves"
    pd.testing.assert_frame_equal(sweep.table, _summary(folder))
    assert list(sweep.table.columns) == WAVES_COLUMNS and len(sweep.table) == 2
    assert set(sweep.table["engine"]) == {"linear"}
    pd.testing.assert_frame_equal(sweep.by_pressure, pd.read_csv(folder / "waves_by_pressure.csv"))
    for row in sweep.table.itertuples():
        run = sweep.run(row.run_id)
        assert isinstance(run, WavesRunData) and run.folder == folder.resolve() / "waves" / row.run_id
        stored = load_waves_run(run.folder / "linear.h5")
        grains = stored.grains()
        np.testing.assert_array_equal(run.field.x0, grains["x0"])
        np.testing.assert_array_equal(run.field.amplitude, grains["amplitude"])
        np.testing.assert_array_equal(run.field.used, grains["used"])
        # the linear solve drives the left wall rigidly: A sin ω̂t̂ has the lock-in amplitude Z = iA
        np.testing.assert_allclose(run.field.amplitude[run.field.walls == -1], 1j * row.amplitude, rtol=1e-12)
        for key, values in stored.slabs().items():
            np.testing.assert_array_equal(run.slabs[key], values)
        assert (run.window.x_min, run.window.x_max) == (row.fit_x_min, row.fit_x_max)
        inside = run.field.x0[run.field.used]
        assert inside.min() >= run.window.x_min and inside.max() < run.window.x_max
        assert run.window.x_max <= min(run.window.limits.values())
        assert (run.fit["k_hat"], run.fit["alpha_hat"]) == (row.k_hat, row.alpha_hat)
        # its packing: this sweep's own, stored relative to the sweep folder
        assert run.packing_file == folder.resolve() / row.packing_h5
        packing = load_packing(folder / row.packing_h5)
        np.testing.assert_array_equal(run.packing.grains["positions"], packing.grains["positions"])
        np.testing.assert_array_equal(run.packing.contacts["force"], packing.contacts["force"])
        assert run.packing.stats["pressure"] == pytest.approx(row.pressure_measured, rel=1e-15)
        with pytest.raises(ValueError, match="linear-engine run has no time signal"):
            run.signal
    run = sweep.run(sweep.run_ids[0])
    assert sweep.run(sweep.run_ids[0]) is run  # opened once
    fig = run.plot()
    assert fig.axes[0].get_yscale() == "log" and len(fig.axes[0].patches) == 1  # |Z| with the window band
    assert len(sweep.plot().axes) == 4  # α̂, ĉ, ĉ/c_L and the pressure colour bar
    assert len(run.packing.plot().axes[0].collections) == 2  # grains and the force network
    with pytest.raises(ValueError, match="kind"):
        run.plot(kind="phase")
    with pytest.raises(KeyError, match="no_such_run"):
        sweep.run("no_such_run")
    with pytest.raises(AttributeError, match="chain sweep"):
        sweep.trajectory(sweep.run_ids[0])


def test_lammps_waves_run_on_another_sweeps_packing(results):
    folder = results / "tinywaves_lammps"
    sweep = Sweep.load(folder)
    assert sweep.system == "waves" and set(sweep.table["engine"]) == {"lammps"}
    pd.testing.assert_frame_equal(sweep.table, _summary(folder))
    row = sweep.table.iloc[0]
    run = sweep.run(row["run_id"])
    stored = load_waves_run(folder / "waves" / row["run_id"] / "result.h5")
    np.testing.assert_array_equal(run.field.amplitude, stored.grains()["amplitude"])
    time, displacement = run.signal
    np.testing.assert_array_equal(displacement, stored.signal()[1])
    assert displacement.shape == (len(time), len(run.field.x0)) and len(time) > 10
    # packings_from: the packing lives in the other sweep's folder, beside this one
    assert row["packing_h5"].startswith("../tinywaves/")
    assert run.packing_file == (results / "tinywaves" / "packings" / row["packing_id"] / "packing.h5").resolve()
    assert run.packing.parameters["run_id"] == row["packing_id"]


def test_moved_waves_folder_loads_with_its_packing(results, tmp_path):
    moved = tmp_path / "elsewhere" / "tinywaves"
    shutil.copytree(results / "tinywaves", moved)
    sweep = Sweep.load(moved)
    run = sweep.run(sweep.run_ids[1])
    assert run.packing.path == moved.resolve() / sweep.table["packing_h5"].iloc[1]
    assert len(run.packing.grains["diameters"]) == sweep.table["n_grains"].iloc[1]


def test_chain_linear_sweep(results):
    folder = results / "tinychain"
    sweep = Sweep.load(folder)
    assert sweep.system == "chain"
    pd.testing.assert_frame_equal(sweep.table, _summary(folder))
    assert list(sweep.table.columns) == SUMMARY_COLUMNS and set(sweep.table["engine"]) == {"linear"}
    assert sweep.packings.empty and list(sweep.packings.columns) == PACKING_COLUMNS
    for row in sweep.table.itertuples():
        run = sweep.run(row.run_id)
        assert isinstance(run, Run) and run.engine == "linear"
        stored = load_run(folder / "runs" / row.run_id / "linear.h5")
        for got, want in zip(run.snapshot, stored.snapshot()):
            np.testing.assert_array_equal(got, want)
        assert run.fit["k_hat"] == row.k_hat and run.theory["k_hat_lattice"] == row.k_hat_theory
        assert run.theory["alpha_hat_lattice"] == row.alpha_hat_theory
        assert run.health["valid"] and run.provenance["git_commit"] == row.git_commit
        with pytest.raises(ValueError, match="no time signal"):
            run.signal
    assert len(sweep.plot().axes) == 3  # α̂, ĉ and the γ̂ colour bar
    assert len(sweep.run(sweep.run_ids[0]).plot().axes) == 1


def test_packing_sweep(results):
    folder = results / "tinypack"
    sweep = Sweep.load(folder)
    assert sweep.system == "packing"
    pd.testing.assert_frame_equal(sweep.table, pd.read_csv(folder / "packings.csv"))
    assert list(sweep.table.columns) == PACKING_COLUMNS and sweep.run_ids == ["d2_p0.01_s1"]
    packing = sweep.run("d2_p0.01_s1")
    assert isinstance(packing, PackingData)
    stored = load_packing(folder / "packings" / "d2_p0.01_s1" / "packing.h5")
    np.testing.assert_array_equal(packing.grains["positions"], stored.grains["positions"])
    np.testing.assert_array_equal(packing.contacts["pairs"], stored.contacts["pairs"])
    assert packing.stats["phi"] == sweep.table["phi"].iloc[0]
    assert packing.universe().atoms.n_atoms == 200
    assert sweep.packing_universe("d2_p0.01_s1").atoms.n_atoms == 200
    assert len(packing.plot().axes[0].collections) == 2
    assert len(sweep.plot().axes) == 3


def test_fit_sweep(results):
    import json

    folder = results / "fit_demo"
    sweep = Sweep.load(folder)
    assert sweep.system == "fit" and sweep.run_ids == ["fit"]
    stored = json.loads((folder / "fit.json").read_text())
    row = sweep.table.iloc[0]
    for key in ("c0_m_s", "c0_m_s_err", "f_star_hz", "f_star_hz_err", "chi2", "n_points", "dof"):
        assert row[key] == stored[key], key
    assert not row["fixed_c0_m_s"] and not row["fixed_f_star_hz"]
    fit = sweep.run("fit")
    assert isinstance(fit, FitData) and fit.fit["c0_m_s"] == stored["c0_m_s"] and "data" not in fit.fit
    # the fitted data travel in fit.json: the same table as the CSV the config names
    pd.testing.assert_frame_equal(fit.data.reset_index(drop=True), load_sediment_csv(FIT_DATA).reset_index(drop=True))
    assert fit.result.c0_m_s == stored["c0_m_s"] and fit.result.reduced_chi2 == pytest.approx(stored["reduced_chi2"])
    assert len(sweep.plot().axes) == 2


def test_a_folder_without_results_is_refused(tmp_path):
    (tmp_path / "runs").mkdir()
    with pytest.raises(FileNotFoundError, match="summary.csv.*packings.csv.*fit.json"):
        Sweep.load(tmp_path)


@pytest.mark.parametrize("name", ["tinywaves", "tinywaves_lammps"])
def test_waves_notebook_runs_against_the_sweep(results, name, monkeypatch):
    import nbclient
    import nbformat

    monkeypatch.setenv("GRAINSOUND_WAVES", str(results / name))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(PROJECT), os.environ.get("PYTHONPATH")) if p))
    nb = nbformat.read(PROJECT / "notebooks" / "explore_waves.ipynb", as_version=4)
    assert not any(cell.get("outputs") for cell in nb.cells if cell.cell_type == "code")  # committed clean
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(PROJECT / "notebooks")}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    text = "".join(o.get("text", "") for o in outputs)
    assert "240 grains" in text and "in the fit window" in text and "phase slope" in text
    assert "packing d2_p0.01_s1: 240 grains" in text
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 3  # the dispersion, the field, the force network (inline, not lost to Agg)
