"""An interrupted sweep resumes safely: corrupted results are moved aside so that Snakemake rebuilds
them, and the directory lock a killed Snakemake left behind is released."""

from __future__ import annotations

import logging
import os
import shutil
import socket
from pathlib import Path

from analysis.results import is_complete

__all__ = ["quarantine_incomplete", "release_stale_lock", "LOCKS", "LOCK_HOST"]

log = logging.getLogger("grainsound")

#: Snakemake's directory lock: numbered lists of the locked input and output files (no process id).
LOCKS = Path(".snakemake") / "locks"
#: The host whose Snakemake took the lock (written here; Snakemake reads only its numbered files).
LOCK_HOST = LOCKS / "grainsound_host"


def quarantine_incomplete(results: list[Path]) -> list[Path]:
    """Move every existing but incomplete or corrupted result file aside, so it is rebuilt.

    Snakemake trusts an output that exists and is newer than its inputs; a
    truncated or corrupted ``result.h5`` (disk full, a bad copy) would be read by
    the aggregate step.  The workflow calls this once, in the main Snakemake
    process, before building its DAG: each such file is renamed
    ``<name>.corrupt`` (kept for inspection, never read), so Snakemake sees the
    result missing and reruns the job that makes it.  Returns the moved paths.
    """
    moved = []
    for path in map(Path, results):
        if path.exists() and not is_complete(path):
            target = path.with_name(path.name + ".corrupt")
            os.replace(path, target)
            log.warning("result %s is incomplete or corrupted: moved to %s, it will be rebuilt", path, target)
            moved.append(target)
    return moved


def _ancestors(pid: int) -> set[int]:
    """``pid`` and its parent processes (Linux ``/proc``)."""
    out = set()
    while pid > 1 and pid not in out:
        out.add(pid)
        try:
            pid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            break
    return out


def _snakemake_processes_in(workdir: Path, exclude: set[int]) -> list[int]:
    """Processes of this host, other than ``exclude``, that may belong to a Snakemake run in
    ``workdir``: their command line names snakemake and their working directory is ``workdir``
    or cannot be read (another user's: counted, to be safe)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) in exclude:
            continue
        try:
            if b"snakemake" not in (entry / "cmdline").read_bytes():
                continue
        except OSError:
            continue  # gone, or not readable at all
        try:
            if Path(os.readlink(entry / "cwd")) != workdir:
                continue
        except FileNotFoundError:
            continue
        except OSError:
            pass  # unreadable working directory: may be a run here
        found.append(int(entry.name))
    return found


def release_stale_lock(workdir: Path, *, mark: bool = True) -> bool:
    """Remove Snakemake's directory lock of ``workdir`` if the Snakemake that took it is gone.

    Snakemake locks a run's files (``.snakemake/locks``) and unlocks them when it exits; one killed
    with SIGKILL (or with its terminal's process group) cannot, and every later run on those files
    stops with a LockException until ``snakemake --unlock``.  The lock names no process, so it is
    taken to be stale only when it was taken on this host (:data:`LOCK_HOST`) and this host runs
    no other process in ``workdir`` whose command line names snakemake (a live sweep's main process,
    or a job of a killed one that still runs).  Without ``/proc`` (not Linux) nothing is released.
    The workflow calls this in the main Snakemake process while it reads the Snakefile, before
    Snakemake takes the lock; with ``mark`` it then records this host in :data:`LOCK_HOST` if no lock
    is held (a lock held from another host keeps that host's name).  Returns True if it removed a lock.
    """
    workdir = Path(workdir).resolve()
    locks, host_file = workdir / LOCKS, workdir / LOCK_HOST
    host = socket.gethostname()
    released = False
    if Path("/proc/self").exists() and any(locks.glob("*.lock")):
        taken_on = host_file.read_text().strip() if host_file.exists() else None
        if taken_on == host and not _snakemake_processes_in(workdir, _ancestors(os.getpid())):
            shutil.rmtree(locks)
            log.warning("released the lock of %s left by a Snakemake that no longer runs", workdir)
            released = True
    if mark and not any(locks.glob("*.lock")):
        locks.mkdir(parents=True, exist_ok=True)
        host_file.write_text(host + "\n")
    return released
