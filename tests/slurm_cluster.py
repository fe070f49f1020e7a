"""A single-node SLURM cluster on localhost, started as root in a scratch folder (tests only).

Debian's ``slurm-wlm`` and ``munge`` provide the daemons; nothing of the system's own
configuration is used or changed: every file (slurm.conf, the munge key and socket, the state and
spool folders, the daemons' logs) lives under ``root``, and the clients find the cluster through
``SLURM_CONF`` in :attr:`LocalCluster.env`.  There is no ``slurmdbd``: accounting is
``accounting_storage/none``, so ``sacct`` has nothing to report, and job states come from
``squeue --states=all``, which keeps a finished job for ``MinJobAge`` seconds (see
``docs/cluster.md``).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

#: The daemons and clients the cluster needs (Debian packages slurm-wlm, munge).
PROGRAMS = ("munged", "mungekey", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "srun")
#: Memory left to the rest of the machine when the node's RealMemory is set (MB).
MEMORY_MARGIN_MB = 1024


def missing_programs() -> list[str]:
    return [name for name in PROGRAMS if shutil.which(name) is None]


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _memory_mb() -> int:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemTotal:"):
            return int(line.split()[1]) // 1024
    raise RuntimeError("no MemTotal in /proc/meminfo")


def node_memory_mb() -> int:
    """RealMemory of the node: the machine's memory minus a margin (at least 512 MB)."""
    return max(512, _memory_mb() - MEMORY_MARGIN_MB)


SLURM_CONF = """\
# A one-node test cluster (tests/slurm_cluster.py); every path is under {root}.
ClusterName=grainsound
SlurmctldHost=localhost
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={munge_socket}
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/slurmctld.log
SlurmdLogFile={root}/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
ReturnToService=2
# No slurmdbd: sacct has nothing to read; squeue --states=all keeps a finished job MinJobAge seconds.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc={root}/jobcomp.txt
MinJobAge=600
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2
InactiveLimit=0
KillWait=5
NodeName=localhost NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={memory} State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
"""


class LocalCluster:
    """munged, slurmctld and slurmd for one node, each in its own process group."""

    def __init__(self, root: Path, cpus: int | None = None):
        self.root = Path(root)
        self.cpus = cpus or os.cpu_count() or 1
        self.conf = self.root / "slurm.conf"
        self.munge_socket = self.root / "munge" / "munge.socket"
        self.env = {**os.environ, "SLURM_CONF": str(self.conf)}
        self.processes: dict[str, subprocess.Popen] = {}
        self.start_seconds: float | None = None

    # ---- start

    def _spawn(self, name: str, argv: list[str]) -> None:
        log = open(self.root / f"{name}.out", "wb")
        self.processes[name] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=self.env,
                                                start_new_session=True, cwd=self.root)

    def start(self, timeout: float = 60.0) -> None:
        began = time.monotonic()
        for sub in ("state", "spool", "munge"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)
        os.chmod(self.root / "munge", 0o700)
        key = self.root / "munge" / "munge.key"
        subprocess.run(["mungekey", "--create", "--keyfile", str(key)], check=True, capture_output=True)
        os.chmod(key, 0o600)
        self.conf.write_text(SLURM_CONF.format(root=self.root, ctld_port=_free_port(), slurmd_port=_free_port(),
                                               munge_socket=self.munge_socket, cpus=self.cpus,
                                               memory=node_memory_mb()))
        munge = self.root / "munge"
        # --foreground: the process stays the one we started (its group is ours to stop);
        # --force: munged runs as root and accepts a key under /tmp.
        self._spawn("munged", ["munged", "--foreground", "--force", f"--key-file={key}",
                               f"--socket={self.munge_socket}", f"--pid-file={munge / 'munged.pid'}",
                               f"--log-file={munge / 'munged.log'}", f"--seed-file={munge / 'munged.seed'}"])
        self._wait(lambda: self.munge_socket.exists(), timeout, "munged did not create its socket")
        self._spawn("slurmctld", ["slurmctld", "-D", "-i", "-f", str(self.conf)])
        self._spawn("slurmd", self._node_namespace(["slurmd", "-D", "-f", str(self.conf), "-N", "localhost"]))
        self._wait(self.node_idle, timeout, "the node did not become idle")
        self.start_seconds = time.monotonic() - began

    def _node_namespace(self, argv: list[str]) -> list[str]:
        """Run the node daemon where its jobs find our slurm.conf at the default path.

        The slurm plugin's job step drops every ``SLURM_*`` variable but the job's identity before
        it starts ``srun`` (snakemake_executor_plugin_slurm_jobstep), ``SLURM_CONF`` with them, so
        ``srun`` inside a job reads ``/etc/slurm/slurm.conf`` as on a real node. slurmd therefore
        runs in a private mount namespace in which our config folder is bound over /etc/slurm:
        slurmd, slurmstepd and the jobs see it, nothing outside does, and nothing on disk changes.
        Where namespaces are not allowed (a container without CAP_SYS_ADMIN), a ``srun`` shim first
        on the jobs' PATH sets SLURM_CONF and runs the real one (``self.shim``)."""
        etc = self.root / "etc"
        etc.mkdir(exist_ok=True)
        shutil.copy(self.conf, etc / "slurm.conf")
        probe = subprocess.run(["unshare", "--mount", "--propagation", "private", "sh", "-c",
                                f"mount --bind {etc} /etc/slurm && test -f /etc/slurm/slurm.conf"],
                               capture_output=True) if shutil.which("unshare") and Path("/etc/slurm").is_dir() \
            else None
        if probe is not None and probe.returncode == 0 and os.environ.get("GRAINSOUND_TEST_SLURM_SHIM") != "1":
            self.shim = None
            return ["unshare", "--mount", "--propagation", "private", "sh", "-c",
                    f'mount --bind "$0" /etc/slurm && exec "$@"', str(etc), *argv]
        self.shim = self.root / "bin"
        self.shim.mkdir(exist_ok=True)
        srun = self.shim / "srun"
        srun.write_text(f'#!/bin/sh\nSLURM_CONF={self.conf} exec {shutil.which("srun")} "$@"\n')
        srun.chmod(0o755)
        self.env["PATH"] = f"{self.shim}{os.pathsep}{self.env.get('PATH', '')}"
        return argv

    def node_idle(self) -> bool:
        for name, proc in self.processes.items():
            if proc.poll() is not None:
                raise RuntimeError(f"{name} exited with {proc.returncode}:\n{self.logs()}")
        proc = subprocess.run(["sinfo", "--noheader", "--format=%t", "--nodes=localhost"], env=self.env,
                              capture_output=True, text=True, timeout=30)
        return proc.returncode == 0 and proc.stdout.strip() == "idle"

    def _wait(self, ready, timeout: float, message: str) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if ready():
                return
            time.sleep(0.5)
        raise RuntimeError(f"{message} within {timeout:.0f} s:\n{self.logs()}")

    # ---- inspect

    def logs(self, tail: int = 40) -> str:
        parts = []
        for path in sorted(self.root.glob("*.log")) + sorted(self.root.glob("*.out")) + \
                sorted((self.root / "munge").glob("*.log")):
            lines = path.read_text(errors="replace").splitlines()[-tail:]
            parts.append(f"--- {path.name}\n" + "\n".join(lines))
        return "\n".join(parts)

    # ---- stop

    def stop(self, timeout: float = 15.0) -> None:
        """Stop every daemon's process group: slurmd first (and the job steps it started), then the
        controller, then munged.  SIGTERM, then SIGKILL for what is still there after ``timeout``."""
        for name in ("slurmd", "slurmctld", "munged"):
            proc = self.processes.get(name)
            if proc is None or proc.poll() is not None:
                continue
            try:
                os.killpg(proc.pid, signal.SIGTERM)
            except ProcessLookupError:
                continue
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                proc.wait(timeout)
        self._kill_leftover_steps()

    def _kill_leftover_steps(self) -> None:
        """slurmstepd daemonizes into its own session: stop those whose command line names our config."""
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                cmdline = (entry / "cmdline").read_bytes().split(b"\0")
                environ = (entry / "environ").read_bytes()
            except OSError:
                continue
            if cmdline and cmdline[0].endswith(b"slurmstepd") and str(self.conf).encode() in environ:
                try:
                    os.kill(int(entry.name), signal.SIGKILL)
                except ProcessLookupError:
                    pass
