"""Run a rendered deck with LAMMPS so that a failed or interrupted run never looks finished.

The deck runs in a scratch folder next to its final place; only when LAMMPS
exits cleanly *and* the log holds the deck's completion line are the outputs
moved into place, with ``run.json`` (timings, versions) written last.  On
failure :class:`RunFailed` carries the LAMMPS error line and the log path.
"""

from __future__ import annotations

import json
import logging
import os
import shlex
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from analysis.atomic import atomic_write_text
from grainsound.common.lammps_shim import lmp_argv, lmp_binary

__all__ = ["RunFailed", "RunInfo", "run_program", "first_error", "run_deck", "run_and_record", "COMPLETE_MARKER"]

COMPLETE_MARKER = "GRAINSOUND_RUN_COMPLETE"


class RunFailed(RuntimeError):
    """LAMMPS stopped with an error, was killed, or did not reach the end of the deck."""


@dataclass
class RunInfo:
    """What a finished run reports."""

    wall_seconds: float
    n_steps: int
    n_atoms: int
    loop_seconds: float

    @property
    def atom_steps_per_second(self) -> float:
        return self.n_atoms * self.n_steps / self.loop_seconds if self.loop_seconds > 0 else float("nan")


def _die_with_parent() -> None:
    """In the child: ask Linux to SIGKILL LAMMPS if this Python process dies (even by SIGKILL)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: SIGTERM is still forwarded by _forward
        pass


def first_error(text: str) -> str | None:
    """The first LAMMPS ``ERROR`` line of a log or of a program's output (a Python traceback's
    ``Exception: ERROR ...`` line included), or None."""
    for line in text.splitlines():
        if line.startswith("ERROR") or line.startswith("Exception: ERROR"):
            return line.strip().removeprefix("Exception: ")
    return None


def _loop_stats(log_text: str) -> tuple[float, int, int]:
    loop_seconds, steps, atoms = 0.0, 0, 0
    for line in log_text.splitlines():
        if line.startswith("Loop time of"):
            parts = line.split()
            loop_seconds += float(parts[3])
            steps += int(parts[8])
            atoms = int(parts[11])
    return loop_seconds, steps, atoms


def run_program(argv: list[str], cwd: Path, env: dict, log_path: Path, on_line=None) -> tuple[int, str]:
    """Run ``argv`` (serial, ``srun`` or ``mpiexec``) in ``cwd`` so that it dies with this process.

    The program runs in its own session; SIGTERM/SIGINT received here are forwarded to its whole
    process group (every MPI rank) and raise :class:`RunFailed`, and Linux kills it if this
    process dies.  Returns the exit code and the combined stdout/stderr; each output line is
    also passed to ``on_line`` as it arrives, if given.
    """
    logging.getLogger("grainsound").info("LAMMPS command: %s", shlex.join(argv))  # serial, srun or mpiexec
    proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True, preexec_fn=_die_with_parent, text=True, errors="replace")

    def _forward(signum, _frame):  # a killed job must also stop its LAMMPS
        os.killpg(proc.pid, signum)
        raise RunFailed(f"interrupted by signal {signum}; log: {log_path}")

    old = {sig: signal.signal(sig, _forward) for sig in (signal.SIGTERM, signal.SIGINT)}
    lines = []
    try:
        for line in proc.stdout:
            lines.append(line)
            if on_line is not None:
                on_line(line.rstrip("\n"))
        proc.wait()
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    return proc.returncode, "".join(lines)


def run_deck(deck: Path, outputs: dict[str, Path], log_path: Path, mpi_ranks: int = 1,
             inputs: dict[str, Path] | None = None) -> RunInfo:
    """Run ``deck`` in a scratch folder and move each of its ``outputs`` to its declared path.

    Parameters
    ----------
    deck : Path
        Rendered deck (copied into the scratch folder as ``in.lmp``).
    outputs : dict
        ``{file name the deck writes: declared path}`` (the names are :mod:`analysis.layout`'s,
        :data:`analysis.layout.DECK_WRITES`).  The scratch folder sits next to the first path,
        so that moving the outputs into place is a rename.
    log_path : Path
        Where the LAMMPS log (with progress lines) is kept.
    mpi_ranks : int
        MPI ranks; 1 runs serial.
    inputs : dict, optional
        ``{name: path}`` of files the deck reads, copied into the scratch folder under ``name``
        (decks take fixed file names, never paths).

    Raises
    ------
    RunFailed
        If LAMMPS fails, is killed, or the deck does not complete.
    """
    if not outputs:
        raise ValueError("run_deck needs the deck's outputs ({file name: declared path})")
    targets = {name: Path(path) for name, path in outputs.items()}
    for path in targets.values():
        path.parent.mkdir(parents=True, exist_ok=True)
    scratch = next(iter(targets.values())).parent / f".scratch-{os.getpid()}"
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir()
    shutil.copyfile(deck, scratch / "in.lmp")
    for name, source in (inputs or {}).items():
        shutil.copyfile(source, scratch / name)
    log_path = Path(log_path).resolve()
    log_path.parent.mkdir(parents=True, exist_ok=True)
    argv = lmp_argv(mpi_ranks) + ["-in", "in.lmp", "-log", str(log_path), "-screen", "none", "-nocite"]
    start = time.perf_counter()
    returncode, stdout = run_program(argv, scratch, lmp_binary()[1], log_path)
    wall = time.perf_counter() - start
    log_text = log_path.read_text(encoding="utf-8", errors="replace") if log_path.exists() else ""
    if returncode != 0 or COMPLETE_MARKER not in log_text:
        error = first_error(log_text) or first_error(stdout) or (
            f"LAMMPS exited with code {returncode} before the end of the deck")
        raise RunFailed(f"LAMMPS run failed: {error}\n  log: {log_path}\n  scratch kept: {scratch}")
    for name in targets:
        if not (scratch / name).exists():
            raise RunFailed(f"deck completed but did not write {name}; log: {log_path}")
    for name, path in targets.items():
        os.replace(scratch / name, path)
    shutil.rmtree(scratch, ignore_errors=True)
    loop_seconds, steps, atoms = _loop_stats(log_text)
    return RunInfo(wall_seconds=wall, n_steps=steps, n_atoms=atoms, loop_seconds=loop_seconds)


def write_run_json(path: Path, info: RunInfo, extra: dict) -> None:
    """Record a completed run (written last: its presence means the run finished)."""
    payload = {"wall_seconds": info.wall_seconds, "loop_seconds": info.loop_seconds,
               "n_steps": info.n_steps, "n_atoms": info.n_atoms,
               "atom_steps_per_second": info.atom_steps_per_second, **extra}
    atomic_write_text(path, json.dumps(payload, indent=2, sort_keys=True))


def run_and_record(deck: Path, outputs: dict[str, Path], run_json: Path, log_path: Path, mpi_ranks: int = 1,
                   inputs: dict[str, Path] | None = None) -> RunInfo:
    """:func:`run_deck` (``outputs``: ``{file name: declared path}``), then ``run_json`` (with the
    LAMMPS version), last.

    The one way a system's run job executes its deck; the caller logs what it wants from the
    returned :class:`RunInfo`.
    """
    info = run_deck(Path(deck), outputs, Path(log_path), mpi_ranks=mpi_ranks, inputs=inputs)
    version = ""
    for line in Path(log_path).read_text(errors="replace").splitlines()[:3]:
        if line.startswith("LAMMPS ("):
            version = line.strip()
    write_run_json(Path(run_json), info, {"lammps_version": version})
    return info
