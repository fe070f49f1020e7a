"""A run killed midway (SIGTERM or SIGKILL) leaves nothing that looks finished; the rerun is identical."""

from __future__ import annotations

import dataclasses
import filecmp
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from analysis.results import load_run
from grainsound.chain.jobs import DECK_WRITES, execute_run, extract_run, render_run
from tests.conftest import TEMPLATE, chain_files, make_run, run_point

pytestmark = pytest.mark.lammps

# 10-30 s of LAMMPS: long enough to interrupt midway.  Weakly damped, so the sized chain is the
# configured 2000 grains (a strongly damped run would now be sized down to a second or two).  The
# uncorrected dashpot's 128 steps per period (the corrected one takes 32) keep it that long.
RUN = dataclasses.replace(make_run(1.0, 0.02, n_grains=2000), dashpot_correction=False)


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
