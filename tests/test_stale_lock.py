"""The directory lock of a killed Snakemake is released only when no Snakemake runs there any more.

The end-to-end case (the bare command killed with SIGKILL and rerun) is in tests/test_interruption.py;
these cases need no Snakemake run.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from grainsound.common.results_guard import LOCK_HOST, LOCKS, release_stale_lock

pytestmark = pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs Linux /proc")


def _lock(workdir: Path, host: str | None) -> None:
    (workdir / LOCKS).mkdir(parents=True)
    (workdir / LOCKS / "0.output.lock").write_text(f"{workdir}/results/x/summary.csv\n")
    if host is not None:
        (workdir / LOCK_HOST).write_text(host + "\n")


def test_a_lock_of_this_host_with_no_snakemake_running_is_released(tmp_path):
    _lock(tmp_path, socket.gethostname())
    assert release_stale_lock(tmp_path)
    assert not list((tmp_path / LOCKS).glob("*.lock"))
    assert (tmp_path / LOCK_HOST).read_text().strip() == socket.gethostname()  # marked for this run


@pytest.mark.parametrize("host", ["another-host.example", None])
def test_a_lock_taken_elsewhere_or_by_an_unknown_host_stays(tmp_path, host):
    _lock(tmp_path, host)
    assert not release_stale_lock(tmp_path)
    assert (tmp_path / LOCKS / "0.output.lock").exists()
    assert ((tmp_path / LOCK_HOST).read_text().strip() if host else None) == host  # not overwritten


def test_a_lock_stays_while_a_snakemake_process_runs_in_the_folder(tmp_path):
    _lock(tmp_path, socket.gethostname())
    # a process whose command line names snakemake, in the folder: a live sweep or a job of a killed one
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)", "snakemake"], cwd=tmp_path)
    try:
        time.sleep(0.2)
        assert not release_stale_lock(tmp_path)
        assert (tmp_path / LOCKS / "0.output.lock").exists()
    finally:
        proc.kill()
        proc.wait()
    assert release_stale_lock(tmp_path)  # gone: now the lock is stale


def test_no_lock_marks_the_host_only(tmp_path):
    assert not release_stale_lock(tmp_path)
    assert (tmp_path / LOCK_HOST).read_text().strip() == socket.gethostname()
    assert not list((tmp_path / LOCKS).glob("*.lock"))
