"""How a run is executed is not what it is (docs/architecture.md): execution settings, logs, templates as inputs,
a non-editable install, and --directory elsewhere.  Each test drives real Snakemake."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import SNAKEMAKE, TINY

pytestmark = pytest.mark.lammps

PROJECT = Path(__file__).resolve().parent.parent
#: What a user copies to run the workflow: no grainsound/ or analysis/ source next to it.
WORKFLOW_PARTS = ("Snakefile", "workflow", "scripts", "lammps_inputs", "config", "data")
#: One 2D packing that builds in a few seconds.
TINY_PACKING = "name: tinypack\nsystem: packing\nn_grains: 150\nsweep: {pressure: [0.01], seed: [1]}\n"


def _copy_workflow(work: Path) -> Path:
    for part in WORKFLOW_PARTS:
        src = PROJECT / part
        (shutil.copytree if src.is_dir() else shutil.copy)(src, work / part)
    (work / "tiny.yaml").write_text(TINY)
    return work


def _snakemake(work: Path, *args: str, python: str | None = None, env: dict | None = None):
    command = ([python, "-m", "snakemake"] if python else SNAKEMAKE) + list(args)
    return subprocess.run(command, cwd=work, capture_output=True, text=True, timeout=900, env=env)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    work = _copy_workflow(tmp_path_factory.mktemp("exec"))
    proc = _snakemake(work, "--cores", "2", "--configfile", "tiny.yaml")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return work


def _with_resources(work: Path, name: str, **resources) -> str:
    lines = "".join(f"  {key}: {value}\n" for key, value in resources.items())
    (work / name).write_text(TINY + "resources:\n" + lines)
    return name


# ---- execution settings reach threads:/resources:, never params or the run identity


def test_changing_execution_settings_reruns_nothing(tiny):
    config = _with_resources(tiny, "ranks.yaml", mpi_ranks=2, runtime_minutes=30, mem_mb=500)
    proc = _snakemake(tiny, "-n", "--cores", "2", "--configfile", config)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text[-3000:]
    assert "Nothing to be done" in text, text[-3000:]
    # and the run's identity files do not carry them
    params = json.loads((tiny / "results/tiny/runs/continuous_w1_g1/params.json").read_text())
    assert "mpi_ranks" not in params["run"] and "mpi_ranks" not in json.dumps(params)


def test_a_run_on_n_ranks_reserves_n_cores_and_runs_on_n_ranks(tiny, tmp_path):
    work = _copy_workflow(tmp_path)
    config = _with_resources(work, "ranks.yaml", mpi_ranks=2)
    dry = _snakemake(work, "-n", "--cores", "4", "--configfile", config, "--forcerun", "run_chain",
                     "--printshellcmds")
    text = dry.stdout + dry.stderr
    assert dry.returncode == 0, text[-3000:]
    # Snakemake's job description lists the job's threads and resources
    blocks = [block for block in text.split("\n\n") if "rule run_chain:" in block or "localrule run_chain" in block]
    assert blocks, text[-3000:]
    for block in blocks:
        assert "threads: 2" in block, block
        assert "mpi_ranks=2" in block, block
    # A real run: LAMMPS runs on 2 ranks; --cores 2 leaves room for one such job at a time.
    proc = _snakemake(work, "--cores", "2", "--configfile", config)
    assert proc.returncode == 0, proc.stderr[-3000:]
    log = (work / "results/tiny/runs/continuous_w1_g1/log.lammps").read_text()
    assert "using 1 OpenMP thread(s) per MPI task" in log and " on 2 procs for " in log  # 2 ranks × 1 thread
    one = pd.read_csv(tiny / "results/tiny/summary.csv")
    two = pd.read_csv(work / "results/tiny/summary.csv")
    # The same run on 1 and 2 ranks: the fit agrees far inside its tolerances (domain decomposition
    # only reorders force sums, a round-off-level change in a linear, damped system).
    for column in ("k_hat", "alpha_hat"):
        assert ((two[column] / one[column] - 1).abs() < 1e-6).all(), (one[column], two[column])


# ---- each rule's script log is its own file and gets stderr; LAMMPS's log is untouched


def test_script_log_and_lammps_log_are_separate(tiny):
    run = tiny / "results/tiny/runs/continuous_w1_g1"
    lammps_log = (run / "log.lammps").read_text()
    assert lammps_log.startswith("LAMMPS ("), lammps_log[:200]   # the header LAMMPS writes first
    assert "grainsound" not in lammps_log.splitlines()[0]
    script_log = (tiny / "results/tiny/logs/run_chain/continuous_w1_g1.log").read_text()
    assert "run continuous_w1_g1:" in script_log and "atom-steps/s" in script_log
    assert "LAMMPS (" not in script_log
    assert (tiny / "results/tiny/logs/render_chain_deck/continuous_w1_g1.log").exists()  # its own file (render logs nothing)
    assert "k̂=" in (tiny / "results/tiny/logs/extract_chain/continuous_w1_g1.log").read_text()


def test_script_log_receives_stderr_from_python_and_from_c(tmp_path):
    """The helper every script uses: Python's stderr, file descriptor 2 (what C code such as an
    in-process LAMMPS writes) and an uncaught traceback all land in the script log."""
    log = tmp_path / "job.log"
    code = textwrap.dedent(f"""
        import os, sys, types
        sys.path.insert(0, {str(PROJECT / 'scripts')!r})
        import _snakelog
        class Log(list):
            script = {str(log)!r}
        _snakelog.setup(types.SimpleNamespace(log=Log([{str(tmp_path / 'log.lammps')!r}, {str(log)!r}])))
        import logging
        logging.getLogger("grainsound").info("from the logger")
        print("from python stderr", file=sys.stderr)
        os.write(2, b"from file descriptor 2\\n")
        raise RuntimeError("an uncaught error")
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0
    text = log.read_text()
    for needle in ("from the logger", "from python stderr", "from file descriptor 2",
                   "RuntimeError: an uncaught error"):
        assert needle in text, text
    assert not (tmp_path / "log.lammps").exists()  # the LAMMPS log is not the script log


# ---- every rule reads the template it declares; non-editable install; --directory


def test_an_edited_packing_template_takes_effect(tmp_path):
    """build_packing reads the templates it declares as inputs: an edited copy (an extra thermo
    keyword in the static check) shows up in the run's LAMMPS log and in packing.h5's decks."""
    work = _copy_workflow(tmp_path)
    (work / "pack.yaml").write_text(TINY_PACKING)
    check = work / "lammps_inputs" / "packing_check.lmp"
    text = check.read_text()
    marker = "# edited-by-the-user: marker 4242"
    check.write_text(text.replace("thermo          500", "thermo          500\n" + marker))
    proc = _snakemake(work, "--cores", "1", "--configfile", "pack.yaml")
    assert proc.returncode == 0, proc.stderr[-3000:]
    import h5py

    with h5py.File(work / "results/tinypack/packings/d2_p0.01_s1/packing.h5", "r") as h5:
        assert marker in h5["protocol/packing_check.lmp"][()].decode()
    assert marker in (work / "results/tinypack/packings/d2_p0.01_s1/log.lammps").read_text()
    script_log = (work / "results/tinypack/logs/build_packing/d2_p0.01_s1.log").read_text()
    assert "cycle" in script_log and "static check" in script_log


def test_directory_elsewhere(tmp_path):
    """snakemake --snakefile <checkout>/Snakefile --directory <elsewhere>: results land there."""
    work = tmp_path / "elsewhere"
    work.mkdir()
    (work / "tiny.yaml").write_text(TINY.replace("gamma_hat: [1.0, 10.0]", "gamma_hat: [10.0]"))
    proc = _snakemake(PROJECT, "--cores", "2", "--snakefile", str(PROJECT / "Snakefile"), "--directory",
                      str(work), "--configfile", str(work / "tiny.yaml"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (work / "results/tiny/summary.csv").exists()
    assert not (PROJECT / "results" / "tiny").exists()


def test_non_editable_install_runs_the_workflow(tmp_path):
    """`pip install .` (not editable): the installed package, not a source checkout, runs the jobs.

    A bare venv gets the pinned dependencies from the test environment's site-packages (a path
    in a .pth file; that directory's own .pth files, among them the editable grainsound, are not
    processed), then a regular, non-editable install of this project."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = next((venv / "lib").glob("python3*/site-packages"))
    deps = next(p for p in map(Path, sys.path) if p.name == "site-packages" and (p / "snakemake").is_dir())
    (site / "test-deps.pth").write_text(str(deps) + "\n")
    source = tmp_path / "source"  # a copy, so the build leaves no build/ folder in the checkout
    source.mkdir()
    for part in ("pyproject.toml", "README.md", "grainsound", "analysis"):
        (shutil.copytree if (PROJECT / part).is_dir() else shutil.copy)(PROJECT / part, source / part)
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                           "--target", str(site), str(source)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    python = str(venv / "bin" / "python")
    where = subprocess.run([python, "-c", "import grainsound, analysis; print(grainsound.__file__); "
                            "print(analysis.__file__)"], capture_output=True, text=True, cwd=tmp_path, check=True)
    for line in where.stdout.split():
        assert Path(line).is_relative_to(site), where.stdout  # not the source checkout
    (tmp_path / "work").mkdir()
    work = _copy_workflow(tmp_path / "work")
    (work / "tiny.yaml").write_text(TINY.replace("gamma_hat: [1.0, 10.0]", "gamma_hat: [10.0]"))
    env = {**os.environ, "PATH": f"{venv / 'bin'}{os.pathsep}{os.environ['PATH']}"}
    env.pop("PYTHONPATH", None)
    proc = _snakemake(work, "--cores", "2", "--configfile", "tiny.yaml", python=python, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = pd.read_csv(work / "results/tiny/summary.csv")
    assert (summary["fit_status"] == "ok").all()
