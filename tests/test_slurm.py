"""The slurm profile against a real scheduler (docs/cluster.md): a one-node SLURM cluster on localhost
(``tests/slurm_cluster.py``: munged, slurmctld, slurmd as root, every file in a scratch folder)
runs the tiny sweep through ``snakemake --profile workflow/profiles/slurm``; its ``summary.csv`` is
byte-identical to a local run of the same config.  A second test runs a chain on 2 MPI ranks as one
2-task SLURM job, the ranks started by ``srun`` (``lammps_shim.lmp_argv``), against ``mpiexec``.

Skipped, with the reason, where the cluster cannot be started (not root, or Debian's slurm-wlm
and munge not installed; ``.ci/run`` installs them)."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import SNAKEMAKE, TINY
from tests.slurm_cluster import LocalCluster, missing_programs

from grainsound.common import lammps_shim

PROJECT = Path(__file__).resolve().parent.parent
WORKFLOW_PARTS = ("Snakefile", "workflow", "scripts", "lammps_inputs", "config", "data")
#: One chain run on 2 MPI ranks, short enough for a busy 2-core machine.
TWO_RANKS = """
name: ranks
n_grains: 40
sweep:
  omega_hat: [1.5]
  gamma_hat: [10.0]
resources:
  mpi_ranks: 2
"""
#: Options a cluster without accounting (no slurmdbd) needs; a site's profile sets its own.
SLURM_OPTIONS = ("--slurm-no-account",                       # no associations without slurmdbd
                 "--slurm-status-command", "squeue",         # sacct: "accounting storage is disabled"
                 "--slurm-init-seconds-before-status-checks", "2",
                 "--slurm-keep-successful-logs")
#: Every snakemake here, and the SLURM jobs (sbatch --export=ALL), import this checkout's package
#: (a relative PYTHONPATH would resolve in the job's working folder, and an editable install
#: elsewhere would win).
PYTHONPATH = os.pathsep.join([str(PROJECT), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))])
#: Measured durations, printed at the end of the module (seconds).
TIMINGS: dict[str, float] = {}


# ---- lmp_argv: srun inside a SLURM allocation, mpiexec elsewhere, serial unchanged (no cluster)


@pytest.fixture
def fake_srun(tmp_path) -> Path:
    srun = tmp_path / "bin" / "srun"
    srun.parent.mkdir()
    srun.write_text("#!/bin/sh\nexit 0\n")
    srun.chmod(srun.stat().st_mode | stat.S_IXUSR)
    return srun


def test_lmp_argv_uses_srun_inside_a_slurm_allocation(fake_srun):
    exe, _ = lammps_shim.lmp_binary()
    inside = {"SLURM_JOB_ID": "42", "PATH": str(fake_srun.parent)}
    assert lammps_shim.lmp_argv(2, inside) == [str(fake_srun), "-n", "2", "--mpi=pmi2", "--exact", exe]
    assert lammps_shim.lmp_argv(4, {**inside, "GRAINSOUND_SRUN_MPI": "pmix"})[:4] == \
        [str(fake_srun), "-n", "4", "--mpi=pmix"]
    # serial: the binary alone, inside an allocation or not
    assert lammps_shim.lmp_argv(1, inside) == [exe]
    assert lammps_shim.lmp_argv(1, {"PATH": str(fake_srun.parent)}) == [exe]
    # outside an allocation (srun installed or not): the mpich wheel's mpiexec
    outside = lammps_shim.lmp_argv(2, {"PATH": str(fake_srun.parent)})
    assert outside == [os.path.join(os.path.dirname(sys.executable), "mpiexec"), "-n", "2", exe]
    # an allocation without srun on the PATH falls back to mpiexec as well
    assert lammps_shim.lmp_argv(2, {"SLURM_JOB_ID": "42", "PATH": "/nonexistent"}) == outside
    # the packing protocol's Python driver takes the same path (mpi_argv): one launcher for both
    driver = [sys.executable, "-m", "grainsound.packing.protocol", "job.json"]
    assert lammps_shim.mpi_argv(driver, 2, inside) == [str(fake_srun), "-n", "2", "--mpi=pmi2", "--exact", *driver]
    assert lammps_shim.mpi_argv(driver, 2, {"PATH": str(fake_srun.parent)}) == outside[:3] + driver
    assert lammps_shim.mpi_argv(driver, 1, inside) == driver


# ---- a real cluster


def _why_no_cluster() -> str | None:
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return "the test cluster runs its daemons as root (SlurmUser=root); not root here"
    missing = missing_programs()
    if missing:
        return (f"SLURM/munge not installed (missing {', '.join(missing)}); "
                "install Debian's slurm-wlm and munge as .ci/run does")
    return None


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    reason = _why_no_cluster()
    if reason:
        pytest.skip(reason)
    # a short path: slurmd's spool and munge's socket live here
    root = Path(tmp_path_factory.mktemp("slurm"))
    local = LocalCluster(root)
    try:
        local.env["PYTHONPATH"] = PYTHONPATH
        local.start()
        TIMINGS["cluster start"] = local.start_seconds
        yield local
    finally:
        local.stop()
        assert not [name for name, proc in local.processes.items() if proc.poll() is None], local.processes


@pytest.fixture(scope="module", autouse=True)
def _report_timings(request):
    yield
    if TIMINGS:
        line = ", ".join(f"{name} {seconds:.1f} s" for name, seconds in TIMINGS.items())
        capture = request.config.pluginmanager.get_plugin("capturemanager")
        reporter = request.config.pluginmanager.get_plugin("terminalreporter")
        if capture is not None and reporter is not None:
            with capture.global_and_fixture_disabled():
                reporter.write_line(f"\ntest_slurm timings: {line}")


def _workdir(base: Path, name: str, config: str) -> Path:
    work = base / name
    work.mkdir()
    for part in WORKFLOW_PARTS:
        src = PROJECT / part
        (shutil.copytree if src.is_dir() else shutil.copy)(src, work / part)
    (work / "sweep.yaml").write_text(config)
    return work


def _snakemake(work: Path, *args: str, env: dict | None = None, timeout: float = 600):
    began = time.monotonic()
    env = env or {**os.environ, "PYTHONPATH": PYTHONPATH}
    proc = subprocess.run(SNAKEMAKE + ["--configfile", "sweep.yaml", *args], cwd=work, capture_output=True,
                          text=True, timeout=timeout, env=env)
    return proc, time.monotonic() - began


def _slurm_argv(*targets: str) -> list[str]:
    return SNAKEMAKE + ["--configfile", "sweep.yaml", "--profile", "workflow/profiles/slurm", "--jobs", "2",
                        *SLURM_OPTIONS, *targets]


@pytest.fixture(scope="module")
def slurm_sweeps(cluster, tmp_path_factory) -> dict[str, Path]:
    """Both sweeps through the slurm profile at once (most of a job's wall time is the plugin's
    polling, not CPU; the scheduler shares the node's 2 CPUs between them)."""
    base = Path(tmp_path_factory.mktemp("through-slurm"))
    sweeps = {"tiny": (_workdir(base, "tiny", TINY), ()),
              "ranks": (_workdir(base, "ranks", TWO_RANKS), ("results/ranks/summary.csv",))}
    began = time.monotonic()
    procs = {name: subprocess.Popen(_slurm_argv(*targets), cwd=work, env=cluster.env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
             for name, (work, targets) in sweeps.items()}
    try:
        outputs = {name: proc.communicate(timeout=600)[0] for name, proc in procs.items()}
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    TIMINGS["slurm sweeps (tiny: 3 jobs, 2-rank: 2 jobs, concurrent)"] = time.monotonic() - began
    for name, proc in procs.items():
        assert proc.returncode == 0, f"{name}:\n{outputs[name][-4000:]}\n{cluster.logs()}"
    return {name: work for name, (work, _) in sweeps.items()}


#: The workflow's job groups (``group:`` in workflow/rules/chain.smk and waves.smk).
GROUPS = ("chain_run", "waves_run")


def _slurm_logs(work: Path) -> dict[str, list[Path]]:
    """The SLURM job logs by rule or group (.snakemake/slurm_logs/{rule,group}_<name>/[<wildcards>/]<job id>.log)."""
    logs: dict[str, list[Path]] = {}
    root = work / ".snakemake" / "slurm_logs"
    for path in root.rglob("*.log"):
        kind = path.relative_to(root).parts[0]
        if kind.startswith("group_"):  # group_<group id>_<its rules>, e.g. group_chain_run_extract_chain_...
            kind = next(group for group in GROUPS if kind.removeprefix("group_").startswith(group))
        logs.setdefault(kind.removeprefix("rule_"), []).append(path)
    return logs


@pytest.mark.lammps
@pytest.mark.slurm
def test_tiny_sweep_through_the_slurm_profile_equals_a_local_run(cluster, slurm_sweeps, tmp_path):
    slurm = slurm_sweeps["tiny"]
    # every job of the sweep was a SLURM job: one log per job, named by its SLURM job id. Batching:
    # each run's render/run/extract are one group (`group: chain_run`), and the profile's
    # group-components chain_run=20 puts both runs' groups into one SLURM job (⌈2/20⌉ = 1).
    logs = _slurm_logs(slurm)
    assert {rule: len(paths) for rule, paths in logs.items()} == {
        "chain_run": 1, "aggregate": 1, "chain_figures": 1}
    assert all(path.stem.isdigit() for paths in logs.values() for path in paths)
    local = _workdir(tmp_path, "local", TINY)
    proc, seconds = _snakemake(local, "--profile", "workflow/profiles/local")
    TIMINGS["local sweep (tiny)"] = seconds
    assert proc.returncode == 0, proc.stderr[-3000:]
    # Same config, same seed, same rank count (1): the same bytes. summary.csv is deterministic (no
    # timings, no host names; its provenance is the version and the commit, the same checkout here).
    summary = "results/tiny/summary.csv"
    assert (slurm / summary).read_bytes() == (local / summary).read_bytes()
    # a second invocation finds nothing to do: the outputs the jobs wrote are complete
    dry, _ = _snakemake(slurm, "--profile", "workflow/profiles/slurm", "-n", *SLURM_OPTIONS, env=cluster.env)
    assert "Nothing to be done" in dry.stdout + dry.stderr, (dry.stdout + dry.stderr)[-3000:]


@pytest.mark.lammps
@pytest.mark.slurm
def test_a_two_rank_run_is_one_two_task_job_started_by_srun(cluster, slurm_sweeps, tmp_path):
    slurm = slurm_sweeps["ranks"]
    run = "results/ranks/runs/continuous_w1.5_g10"
    log = (slurm / run / "log.lammps").read_text()
    assert " on 2 procs for " in log, log[-2000:]   # one LAMMPS on 2 ranks, not 2 one-rank copies
    script_log = (slurm / "results/ranks/logs/run_chain/continuous_w1.5_g10.log").read_text()
    command = next(line for line in script_log.splitlines() if "LAMMPS command:" in line)
    assert "/srun -n 2 --mpi=pmi2 " in command, command
    # the run's group (render, run, extract) was one SLURM job of 2 tasks × 1 CPU, its memory the
    # config's resources.mem_mb (the largest of the group's steps, which run in series) and its time
    # limit their sum: render 30 + run 120 (resources.runtime_minutes) + extract 30 min = 3 h.
    # (the controller keeps a finished job MinJobAge seconds; the log is named by the job id)
    (job_log,) = _slurm_logs(slurm)["chain_run"]
    job = subprocess.run(["scontrol", "show", "job", job_log.stem], env=cluster.env, capture_output=True,
                         text=True, timeout=30).stdout
    for needle in ("JobState=COMPLETED", "NumTasks=2", "CPUs/Task=1", "mem=2000M", "TimeLimit=03:00:00"):
        assert needle in job, job
    local = _workdir(tmp_path, "local", TWO_RANKS)
    proc, seconds = _snakemake(local, "--profile", "workflow/profiles/local", "results/ranks/summary.csv")
    TIMINGS["local 2-rank run"] = seconds
    assert proc.returncode == 0, proc.stderr[-3000:]
    local_log = (local / "results/ranks/logs/run_chain/continuous_w1.5_g10.log").read_text()
    assert "/mpiexec -n 2 " in local_log and " on 2 procs for " in (local / run / "log.lammps").read_text()
    # 2 ranks under srun and 2 ranks under mpiexec: the same decomposition, the same bytes
    summary = "results/ranks/summary.csv"
    assert (slurm / summary).read_bytes() == (local / summary).read_bytes()
