"""The repository holds sources, not runs, machines or tracker numbers; checked on the tracked files.

``git ls-files`` lists what a clone receives.  On those files:

* **No run artefacts**: LAMMPS logs and dumps, anything under ``results/``, ``.snakemake/``,
  ``__pycache__``, and HDF5 outside ``data/`` and ``tests/fixtures/``.  A reference log committed on
  purpose sits beside its deck as ``log.<case>.reference`` (none today); ``.gitignore`` keeps the rest out.
* **No absolute machine path**: a workspace (``/work``), a home folder (``/root``, ``/home/<user>``,
  ``/Users/<user>``), a file under ``/tmp``, a Windows drive.  Commands are written from the repository
  root (``.venv/bin/python``), scratch defaults are a ``results/`` folder or a temporary directory.
  System paths that are the same on every machine (``#!/usr/bin/env``, ``/proc/meminfo``, ``/etc/slurm``,
  ``/bin/sh``) are not machine paths and are not matched.
* **No tracker numbers**: a reader cannot open the tracker, so text cites the doc section that holds
  the decision instead, e.g. "(docs/performance.md, 'Engine')".

Each pattern is also run against planted examples, built at run time so that this file stays clean
under its own checks, and against allowed look-alikes, so that a pattern that matches nothing or
everything fails.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path, PurePosixPath

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: File names that only a run writes.
ARTEFACT_NAMES = {"log.lammps", "log.cite"}
#: Suffixes of run output (LAMMPS dumps, trajectories, restarts; compiled Python).
ARTEFACT_SUFFIXES = {".dump", ".lammpstrj", ".restart", ".pyc"}
#: Folders that hold only run or tool output, wherever they are.
ARTEFACT_FOLDERS = {".snakemake", "__pycache__", ".pytest_cache"}
#: Where an HDF5 file may be committed (data sets and test fixtures).
HDF5_FOLDERS = {("data",), ("tests", "fixtures")}

#: An absolute path that names one machine: a workspace, a home folder, a file under /tmp, a drive.
#: The look-behind keeps relative paths that merely contain the word (``results/tmp/x``) out.
MACHINE_PATH = re.compile(
    r"(?<![\w.~$-])(?:/(?:work|root)/|/(?:home|Users)/\w|/tmp/\w)"
    r"|(?<![\w\\])[A-Z]:\\[\w.]")

#: A reference into the issue tracker: "issue N", "issues N and M", "item N", "#N", "must-show N".
#: ``#`` followed by six hex digits (a colour) or inside a word or entity is not a reference.
TRACKER_NUMBER = re.compile(
    r"\bissues? ?#?\d|\bitems? \d|(?<![\w&#/])#\d{1,5}\b|\bmust-show \d", re.IGNORECASE)


def is_run_artefact(path: str) -> bool:
    """Whether a tracked path is output of a run or a tool rather than a source.

    Parameters
    ----------
    path : str
        Path relative to the repository root, ``/``-separated (as ``git ls-files`` prints it).
    """
    pure = PurePosixPath(path)
    name = pure.name
    if name in ARTEFACT_NAMES or pure.suffix in ARTEFACT_SUFFIXES:
        return True
    if name.startswith("log.") and not name.endswith(".reference"):
        return True
    if pure.parts[0] == "results" or ARTEFACT_FOLDERS.intersection(pure.parts[:-1]):
        return True
    if pure.suffix == ".h5":
        return not any(pure.parts[:len(folder)] == folder for folder in HDF5_FOLDERS)
    return False


def tracked_files(root: Path = ROOT) -> list[str]:
    """``git ls-files`` of the checkout at ``root``; skips the test where there is no git checkout."""
    git = shutil.which("git")
    if git is None:
        pytest.skip("git is not installed, so the tracked files cannot be listed")
    listing = subprocess.run([git, "-C", str(root), "ls-files", "-z"], capture_output=True, text=True)
    if listing.returncode != 0:
        pytest.skip(f"not a git checkout, so there are no tracked files to check: {listing.stderr.strip()}")
    return [path for path in listing.stdout.split("\0") if path]


def tracked_text(root: Path = ROOT) -> dict[str, str]:
    """The tracked files at ``root`` that are text (UTF-8 without NUL bytes), by path; binaries are left out."""
    texts = {}
    for path in tracked_files(root):
        file = root / path
        if not file.is_file():  # deleted in the working tree, not yet staged
            continue
        data = file.read_bytes()
        if b"\0" in data:
            continue
        try:
            texts[path] = data.decode("utf-8")
        except UnicodeDecodeError:
            continue
    return texts


@pytest.fixture(scope="module")
def texts() -> dict[str, str]:
    return tracked_text()


def offending_lines(texts: dict[str, str], pattern: re.Pattern) -> list[str]:
    """``path:line: text`` of every line the pattern matches."""
    return [f"{path}:{number}: {line.strip()[:160]}"
            for path, text in sorted(texts.items())
            for number, line in enumerate(text.splitlines(), start=1)
            if pattern.search(line)]


def test_no_run_artefacts_are_tracked():
    artefacts = [path for path in tracked_files() if is_run_artefact(path)]
    assert not artefacts, f"run artefacts are tracked (git rm them; .gitignore covers them): {artefacts}"


def test_no_absolute_machine_paths_in_tracked_files(texts):
    assert texts, "no tracked text file was read"
    found = offending_lines(texts, MACHINE_PATH)
    assert not found, ("absolute machine paths (write commands from the repository root, e.g. "
                       ".venv/bin/python; scratch defaults under results/):\n" + "\n".join(found))


def test_no_tracker_numbers_in_tracked_files(texts):
    assert texts, "no tracked text file was read"
    found = offending_lines(texts, TRACKER_NUMBER)
    assert not found, ("tracker numbers (cite the doc section that holds the decision instead, "
                       "e.g. \"(docs/performance.md, 'Engine')\"):\n" + "\n".join(found))


# ---- negative controls: each check catches a planted example and passes its allowed look-alikes.
# The planted strings are joined at run time so that this file passes its own checks.

def _planted(*parts: str) -> str:
    return "".join(parts)


@pytest.mark.parametrize("path, artefact", [
    (_planted("log", ".lammps"), True),
    (_planted("results/demo/packings/p1/log", ".lammps"), True),
    (_planted("log", ".cite"), True),
    (_planted("log.8Apr21.chain", ".g++.1"), True),
    (_planted("results", "/demo/summary.csv"), True),
    (_planted("tests/", "__pycache__", "/conftest.cpython-312.pyc"), True),
    (_planted(".snakemake", "/metadata/x"), True),
    (_planted("lammps_inputs/signal", ".dump"), True),
    (_planted("analysis/result", ".h5"), True),
    ("lammps_inputs/log.chain.reference", False),
    ("analysis/results.py", False),
    ("analysis/layout.py", False),
    ("scripts/_snakelog.py", False),
    ("data/sediment/measured.h5", False),
    ("tests/fixtures/packing/packing.h5", False),
])
def test_run_artefact_rule_catches_planted_paths(path, artefact):
    assert is_run_artefact(path) is artefact


@pytest.mark.parametrize("line", [
    _planted("PYTHONPATH=$PWD /", "work", "/main/.venv/bin/python -m pytest"),
    _planted("see /", "root", "/grainsound/results"),
    _planted("cd /", "home", "/alice/grainsound"),
    _planted("open /", "Users", "/alice/grainsound"),
    _planted('parser.add_argument("--workdir", default="/', 'tmp', '/grainsound-matrix")'),
    _planted("C:", "\\", "Users\\alice"),
])
def test_machine_path_pattern_catches_planted_paths(line):
    assert MACHINE_PATH.search(line), line


@pytest.mark.parametrize("line", [
    "#!/usr/bin/env bash",
    "for line in Path('/proc/meminfo').read_text().splitlines():",
    "mount --bind {etc} /etc/slurm && exec",
    "srun.write_text('#!/bin/sh\\nexit 0\\n')",
    "PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/perf.py",
    "../.venv/bin/lmp -in chain.lmp",
    "results/tmp/work/x.csv",
    "munged accepts a key under /tmp.",
    "a regex like (?:\\d+) or a:\\b in math",
])
def test_machine_path_pattern_passes_system_and_relative_paths(line):
    assert not MACHINE_PATH.search(line), line


@pytest.mark.parametrize("line", [
    _planted("(iss", "ue 12 it", "em 4)"),
    _planted("(iss", "ue 11, it", "em 7)"),
    _planted("Iss", "ue 12 benchmark: the sweep"),
    _planted("For iss", "ue 4 we looked again"),
    _planted("# Performance (iss", "ue 12)"),
    _planted("validate each other (iss", "ues 10 and 11)"),
    _planted("see iss", "ue #", "3"),
    _planted("fixed in #", "42"),
    _planted("## It", "em 2: the corrected dashpot"),
    _planted("(iss", "ue 11, must-sh", "ow 2)"),
])
def test_tracker_pattern_catches_planted_references(line):
    assert TRACKER_NUMBER.search(line), line


@pytest.mark.parametrize("line", [
    "so every rank issues the same commands",
    "color='#1f77b4'",
    "#: The fit window, in grains",
    "### 1. Per-point size",
    "https://example.org/page#section-2",
    "(docs/performance.md, 'Engine')",
    "each item of the list",
])
def test_tracker_pattern_passes_prose_without_numbers(line):
    assert not TRACKER_NUMBER.search(line), line


def test_checks_find_planted_files_in_a_git_checkout(tmp_path):
    """End to end: a checkout with a planted LAMMPS log, a machine path and a tracker number, staged
    (``git ls-files`` lists the index), is reported by the same functions as the repository is;
    a binary file with the same strings is not read as text."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed, so a checkout cannot be made")
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    (tmp_path / "docs").mkdir()
    (tmp_path / _planted("log", ".lammps")).write_text("LAMMPS\n")
    (tmp_path / "docs" / "notes.md").write_text(
        _planted("run /", "home", "/alice/.venv/bin/python\n", "as decided (iss", "ue 7)\n", "clean line\n"))
    (tmp_path / "docs" / "figure.png").write_bytes(_planted("\0/", "work", "/x iss", "ue 7").encode())
    subprocess.run(["git", "-C", str(tmp_path), "add", "."], check=True)
    assert [path for path in tracked_files(tmp_path) if is_run_artefact(path)] == [_planted("log", ".lammps")]
    texts = tracked_text(tmp_path)
    assert "docs/figure.png" not in texts
    assert offending_lines(texts, MACHINE_PATH) == [_planted("docs/notes.md:1: run /", "home", "/alice/.venv/bin/python")]
    assert offending_lines(texts, TRACKER_NUMBER) == [_planted("docs/notes.md:2: as decided (iss", "ue 7)")]
