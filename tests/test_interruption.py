"""A run killed midway (SIGTERM or SIGKILL) leaves nothing that looks finished; the rerun is identical.

The same for a whole sweep: the bare ``snakemake --cores 2 --configfile X`` killed while a job runs
resumes with the same bare command (the workflow profile profiles/default sets rerun-incomplete)."""

from __future__ import annotations

import dataclasses
import filecmp
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from analysis.results import load_run
from grainsound.chain.jobs import DECK_WRITES, execute_run, extract_run, render_run
from tests.conftest import PROJECT, SNAKEMAKE, TEMPLATE, chain_files, make_run, run_point

pytestmark = pytest.mark.lammps

# 10-30 s of LAMMPS: long enough to interrupt midway.  Weakly damped, so the sized chain is the
# configured 2000 grains (a strongly damped run would now be sized down to a second or two).  The
# uncorrected dashpot's 128 steps per period (the corrected one takes 32) keep it that long.
RUN = dataclasses.replace(make_run(1.0, 0.02, n_grains=2000), dashpot_correction=False)
#: RUN as a two-run sweep (the second run short): the bare command is killed while RUN's job runs.
SWEEP = """
name: resume
n_grains: 2000
timestep:
  dashpot_correction: false
sweep:
  omega_hat: [1.0]
  gamma_hat: [0.02, 1.0]
"""
#: What a copy of the project needs to run the workflow as the README's bare command does.
WORKFLOW_PARTS = ("Snakefile", "workflow", "profiles", "scripts", "lammps_inputs", "config", "data")


def _start(folder: Path) -> subprocess.Popen:
    code = ("import sys; from pathlib import Path; from grainsound.chain.jobs import DECK_WRITES, execute_run; "
            f"f = Path({str(folder)!r}); "
            "execute_run(f / 'in.chain.lmp', f / 'params.json', {n: f / n for n in DECK_WRITES}, f / 'run.json', "
            "f / 'log.lammps')")
    return subprocess.Popen([sys.executable, "-c", code])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ref") / RUN.run_id
    run_point(RUN, folder)
    return folder


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL])
def test_killed_run_reruns_to_the_same_result(reference, tmp_path, signum):
    folder = tmp_path / RUN.run_id
    folder.mkdir()
    render_run(RUN.as_dict(), TEMPLATE, folder / "in.chain.lmp", folder / "params.json")
    proc = _start(folder)
    log = folder / "log.lammps"
    for _ in range(1200):  # poll (at most ~60 s) until LAMMPS has started
        if log.exists() and any(folder.glob(".scratch-*")):  # LAMMPS has started (its log is buffered)
            break
        time.sleep(0.05)
    time.sleep(2.0)  # the run takes 15-30 s: interrupt it early, well before the end
    proc.send_signal(signum)
    proc.wait(timeout=60)
    assert proc.returncode != 0
    for name in ("run.json", "signal.dump", "initial.dump", "result.h5"):
        assert not (folder / name).exists(), f"{name} left behind after {signum!r}"
    time.sleep(0.5)
    leftovers = subprocess.run(["pgrep", "-f", str(folder)], capture_output=True, text=True).stdout.split()
    assert not leftovers, "LAMMPS kept running after its job was killed"
    execute_run(folder / "in.chain.lmp", folder / "params.json", {n: folder / n for n in DECK_WRITES},
                folder / "run.json", log)
    extract_run(folder / "params.json", folder / "run.json", folder / "in.chain.lmp", **chain_files(folder),
                result=folder / "result.h5")
    assert filecmp.cmp(folder / "signal.dump", reference / "signal.dump", shallow=False)
    again, ref = load_run(folder / "result.h5").fit, load_run(reference / "result.h5").fit
    assert (again["k_hat"], again["alpha_hat"], again["n_fit"]) == (ref["k_hat"], ref["alpha_hat"], ref["n_fit"])


def _project_copy(base: Path) -> Path:
    base.mkdir()
    for part in WORKFLOW_PARTS:
        src = PROJECT / part
        (shutil.copytree if src.is_dir() else shutil.copy)(src, base / part)
    (base / "sweep.yaml").write_text(SWEEP)
    return base


def _bare(workdir: Path, *extra: str) -> subprocess.CompletedProcess:
    """The README's bare command (no --profile), in ``workdir``."""
    return subprocess.run(SNAKEMAKE + ["--cores", "2", "--configfile", "sweep.yaml", *extra], cwd=workdir,
                          capture_output=True, text=True, timeout=900)


def _leftovers(workdir: Path) -> list[str]:
    return subprocess.run(["pgrep", "-f", str(workdir)], capture_output=True, text=True).stdout.split()


@pytest.fixture(scope="module")
def clean_sweep(tmp_path_factory) -> Path:
    clean = _project_copy(tmp_path_factory.mktemp("sweep") / "clean")
    proc = _bare(clean)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return clean


# "snakemake": SIGKILL to the Snakemake process alone: its running jobs finish as orphans and leave
# complete outputs still marked incomplete (the state a plain rerun refuses with IncompleteFilesException).
# "group": SIGKILL to Snakemake and every job it started (its process group), as a lost node.
@pytest.mark.parametrize("victim", ["snakemake", "group"])
def test_bare_command_resumes_a_sweep_killed_mid_run(clean_sweep, tmp_path, victim):
    work = _project_copy(tmp_path / "killed")
    run_dir = work / "results" / "resume" / "runs" / RUN.run_id
    sweep = subprocess.Popen(SNAKEMAKE + ["--cores", "2", "--configfile", "sweep.yaml"], cwd=work,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        for _ in range(2400):  # poll (at most ~120 s) until RUN's LAMMPS job has started
            if any(run_dir.glob(".scratch-*")):
                break
            time.sleep(0.05)
        else:
            raise AssertionError("RUN's job never started")
        time.sleep(2.0)  # the run takes 10-30 s: kill the sweep while it runs
        if victim == "snakemake":
            sweep.kill()
        else:
            os.killpg(sweep.pid, signal.SIGKILL)
        sweep.wait(timeout=60)
    finally:
        if sweep.poll() is None:
            os.killpg(sweep.pid, signal.SIGKILL)
    for _ in range(1200):  # orphaned jobs finish (at most ~120 s)
        if not _leftovers(work):
            break
        time.sleep(0.1)
    assert not _leftovers(work), "a job of the killed sweep is still running"
    assert not (work / "results" / "resume" / "summary.csv").exists()
    refused = _bare(work, "-n", "--workflow-profile", "none")
    if victim == "snakemake":
        # the state the workflow profile exists for: RUN's outputs are complete, its job never reported
        assert (run_dir / "signal.dump").exists()
        assert refused.returncode != 0 and "IncompleteFilesException" in refused.stdout + refused.stderr, \
            (refused.stdout + refused.stderr)[-3000:]
    else:
        assert not (run_dir / "signal.dump").exists()  # a killed LAMMPS run leaves no output
    resumed = _bare(work)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert "workflow specific profile profiles/default" in resumed.stderr  # found by Snakemake itself
    summary = "results/resume/summary.csv"
    assert (work / summary).read_bytes() == (clean_sweep / summary).read_bytes()
    reference = clean_sweep / "results" / "resume" / "runs" / RUN.run_id / "signal.dump"
    assert filecmp.cmp(run_dir / "signal.dump", reference, shallow=False)
