"""What a sweep leaves behind: reproducible summary, provenance, relocatable folder, report, notebook,
corrupted results rebuilt, and a failing job under --keep-going."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import SNAKEMAKE, TINY

from analysis.figures import figure_provenance
from analysis.results import SUMMARY_COLUMNS, is_complete, load_run
from analysis.sweep import PACKING_COLUMNS, Sweep

pytestmark = pytest.mark.lammps

PROJECT = Path(__file__).resolve().parent.parent
RUN_IDS = ["continuous_w1_g1", "continuous_w1_g10"]


def _copy_project(work: Path) -> Path:
    for part in ("Snakefile", "workflow", "scripts", "lammps_inputs", "config", "data"):
        src = PROJECT / part
        (shutil.copytree if src.is_dir() else shutil.copy)(src, work / part)
    (work / "tiny.yaml").write_text(TINY)
    return work


def snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(SNAKEMAKE + ["--cores", "2", "--configfile", "tiny.yaml", *args], cwd=workdir,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def first(tmp_path_factory) -> Path:
    work = _copy_project(tmp_path_factory.mktemp("first"))
    proc = snakemake(work)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return work


@pytest.fixture(scope="module")
def second(tmp_path_factory) -> Path:
    work = _copy_project(tmp_path_factory.mktemp("second"))
    proc = snakemake(work)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return work


def test_summary_is_byte_identical_in_a_fresh_directory(first, second):
    a = (first / "results/tiny/summary.csv").read_bytes()
    b = (second / "results/tiny/summary.csv").read_bytes()
    assert a == b
    summary = pd.read_csv(first / "results/tiny/summary.csv")
    assert list(summary.columns) == SUMMARY_COLUMNS
    assert not {"wall_seconds", "atom_steps_per_second"} & set(summary.columns)  # timings live elsewhere
    timings = pd.read_csv(first / "results/tiny/timings.csv")
    assert sorted(timings["run_id"]) == RUN_IDS and (timings["wall_seconds"] > 0).all()
    assert summary["valid"].all() and summary["energy_ok"].all() and summary["finite_ok"].all()
    assert (summary["contacts_opened"] == 0).all() and (summary["energy_residual"] < 1e-6).all()


def test_every_result_file_carries_provenance(first):
    out = first / "results/tiny"
    summary = pd.read_csv(out / "summary.csv")
    run = load_run(out / "runs" / RUN_IDS[0] / "result.h5")
    assert (summary["git_commit"] == run.provenance["git_commit"]).all()
    assert summary["lammps_version"].str.startswith("LAMMPS (").all()
    for fig in ("dispersion", "snapshot", "profile"):
        prov = figure_provenance(out / "figures" / f"{fig}.png")
        assert prov["git_commit"] == run.provenance["git_commit"], fig
        assert prov["lammps_version"] == run.provenance["lammps_version"] and prov["sweep"] == "tiny"
        assert b"git_commit" in (out / "figures" / f"{fig}.pdf").read_bytes()


def test_moved_results_folder_loads_through_the_api(first, tmp_path):
    original = first / "results/tiny"
    moved = tmp_path / "elsewhere" / "tiny"
    shutil.copytree(original, moved)
    hidden = original.with_name("tiny-hidden")
    original.rename(hidden)  # nothing may still point at the old place
    try:
        sweep = Sweep.load(moved)
        assert sorted(sweep.table["run_id"]) == RUN_IDS
        run = sweep.run(RUN_IDS[1])
        assert run.folder == moved.resolve() / "runs" / RUN_IDS[1]
        assert run.signal.displacement.shape[1] == 120 and run.fit["status"] == "ok"
        assert run.health["valid"] and run.provenance["git_commit"]
        assert sweep.trajectory(RUN_IDS[1]).atoms.n_atoms == 120
        assert list(sweep.packings.columns) == PACKING_COLUMNS and sweep.packings.empty
        with pytest.raises(KeyError):
            sweep.run("no_such_run")
    finally:
        hidden.rename(original)


def test_report_builds(first):
    proc = snakemake(first, "--report", "report.html")
    assert proc.returncode == 0, proc.stderr[-3000:]
    html = (first / "report.html").read_text(errors="replace")
    for needle in ("dispersion.png", "snapshot.png", "profile.png", "grainsound sweep"):
        assert needle in html, needle


def test_notebook_runs_against_the_sweep(first, monkeypatch):
    import nbclient
    import nbformat

    packing_config = first / "packing.yaml"
    packing_config.write_text("name: tinypack\nsystem: packing\nn_grains: 200\n"
                              "sweep: {pressure: [0.01], seed: [1]}\n")
    subprocess.run(SNAKEMAKE + ["--cores", "1", "--snakefile", str(PROJECT / "Snakefile"), "--directory",
                                str(first), "--configfile", str(packing_config), "-q"], check=True,
                   capture_output=True)
    packs = pd.read_csv(first / "results/tinypack/packings.csv")
    required = ["dimension", "n_grains", "pressure_target", "pressure", "seed", "phi", "z", "z_no_rattlers",
                "rattler_fraction", "max_force_residual"]
    assert set(required) <= set(packs.columns) and len(packs) == 1
    assert (first / "results/tinypack/figures/packings_sweep.png").exists()
    monkeypatch.setenv("GRAINSOUND_RESULTS", str(first / "results/tiny"))
    monkeypatch.setenv("GRAINSOUND_PACKINGS", str(first / "results/tinypack"))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(PROJECT), os.environ.get("PYTHONPATH"))
                                                     if p))
    nb = nbformat.read(PROJECT / "notebooks" / "explore_demo.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(PROJECT / "notebooks")}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "largest |k̂/k̂_lattice - 1|" in text and "120 grains" in text
    assert "packing d2_p0.01_s1: 200 grains in MDAnalysis" in text


def test_corrupted_result_is_rebuilt_not_read(first):
    out = first / "results/tiny"
    before = (out / "summary.csv").read_bytes()
    target = out / "runs" / RUN_IDS[0] / "result.h5"
    data = target.read_bytes()
    target.write_bytes(data[: len(data) // 2])  # truncated, e.g. by a full disk or a bad copy
    assert not is_complete(target)
    proc = snakemake(first)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text[-3000:]
    assert "incomplete or corrupted" in text
    assert (target.parent / "result.h5.corrupt").exists()
    jobs = [line.split()[0] for line in text.splitlines() if line.strip().startswith(("extract_chain", "run_chain"))]
    assert "run_chain" not in jobs, "the LAMMPS run itself was intact and must not rerun"
    assert is_complete(target)
    assert (out / "summary.csv").read_bytes() == before


def test_failing_job_under_keep_going(tmp_path):
    work = _copy_project(tmp_path)
    template = work / "lammps_inputs" / "chain.lmp"
    text = template.read_text()
    # Test-only hook: the γ̂ = 10 run gets a timestep far above the stability limit.
    hook = 'timestep        ${dt}\nif "${gamma} > 5" then "timestep 2.5"'
    assert "timestep        ${dt}" in text
    template.write_text(text.replace("timestep        ${dt}", hook))
    proc = snakemake(work, "--keep-going", "--show-failed-logs")
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "ERROR: Lost atoms" in out  # the LAMMPS error line, from the job's script log ...
    failed = work / "results/tiny/runs/continuous_w1_g10"
    assert str(failed / "log.lammps") in out  # ... and where its LAMMPS log is
    script_log = (work / "results/tiny/logs/run_chain/continuous_w1_g10.log").read_text()
    assert "ERROR: Lost atoms" in script_log and str(failed / "log.lammps") in script_log
    assert "ERROR: Lost atoms" in (failed / "log.lammps").read_text()
    good = work / "results/tiny/runs/continuous_w1_g1"
    assert is_complete(good / "result.h5") and load_run(good / "result.h5").health["valid"]
    for name in ("run.json", "signal.dump", "result.h5"):
        assert not (failed / name).exists(), name
    assert not (work / "results/tiny/summary.csv").exists()  # no summary that hides the failed run
