"""The one place where grainsound imports LAMMPS.

The PyPI ``lammps`` wheel links against ``libmpi.so.12`` from the ``mpich``
wheel but does not tell the dynamic loader where that library is, so a bare
``import lammps`` followed by ``lammps.lammps()`` fails with
``OSError: libmpi.so.12: cannot open shared object file``.  We preload the
library from the installed ``mpich`` distribution with ``RTLD_GLOBAL`` before
creating any LAMMPS instance.  Nothing else in the project may import
``lammps`` directly.
"""

from __future__ import annotations

import ctypes
import functools
import os
from importlib import metadata

__all__ = ["LammpsUnavailable", "load_lammps", "new_instance", "lammps_version", "lmp_executable",
           "lmp_binary", "mpi_argv", "lmp_argv"]

REQUIRED_PACKAGES = ("GRANULAR", "EXTRA-PAIR")


class LammpsUnavailable(RuntimeError):
    """LAMMPS, its MPI library or a required LAMMPS package is missing."""


def _preload_mpi() -> str | None:
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        return None
    for entry in files:
        if entry.name == "libmpi.so.12":
            path = str(entry.locate())
            if os.path.exists(path):
                ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
                return path
    return None


@functools.cache
def load_lammps():
    """Import and return the ``lammps`` Python module, MPI preloaded.

    Raises
    ------
    LammpsUnavailable
        If the module cannot be imported or a LAMMPS instance cannot start.
    """
    _preload_mpi()
    try:
        import lammps  # noqa: PLC0415  (the one sanctioned import)
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise LammpsUnavailable(
            "The LAMMPS Python module is not installed. Install the pinned environment with "
            "`pip install -r requirements.txt` (it provides the PyPI wheel lammps[mpi])."
        ) from exc
    return lammps


def new_instance(cmdargs: list[str] | None = None):
    """Create a LAMMPS instance and check that the required packages are compiled in.

    Parameters
    ----------
    cmdargs : list of str, optional
        LAMMPS command-line arguments; ``-screen none -nocite`` is the default.
    """
    lammps = load_lammps()
    args = ["-screen", "none", "-nocite"] if cmdargs is None else list(cmdargs)
    try:
        lmp = lammps.lammps(cmdargs=args)
    except OSError as exc:
        raise LammpsUnavailable(
            f"LAMMPS could not start ({exc}). The shared MPI library from the `mpich` wheel "
            "was not found; reinstall the environment from requirements.txt."
        ) from exc
    missing = [pkg for pkg in REQUIRED_PACKAGES if not lmp.has_package(pkg)]
    if missing:
        lmp.close()
        raise LammpsUnavailable(
            f"This LAMMPS build lacks the package(s) {', '.join(missing)}; "
            "grainsound needs pair_style granular from the GRANULAR package."
        )
    return lmp


@functools.cache
def lammps_version() -> str:
    """LAMMPS version string of the installed library, e.g. ``'22 Jul 2025 (20250722)'``."""
    lmp = new_instance(["-screen", "none", "-log", "none", "-nocite"])
    try:
        number = lmp.version()
        return f"{number}"
    finally:
        lmp.close()


def lmp_binary() -> tuple[str, dict]:
    """The wheel's real ``lmp`` binary and an environment whose loader path finds libmpi.so.12.

    The ``lmp`` console script is a Python wrapper that starts this binary as a
    grandchild; running the binary directly lets the runner stop it when its job
    dies (the wrapper would leave it orphaned).
    """
    lammps = load_lammps()
    binary = os.path.join(os.path.dirname(lammps.__file__), "lmp")
    mpi = _preload_mpi()
    env = dict(os.environ)
    # One thread per rank: Snakemake exports OMP_NUM_THREADS = the job's threads (= its MPI
    # ranks), and LAMMPS would start that many OpenMP threads in every rank, oversubscribing
    # the cores the job reserved (pair granular gains nothing from OpenMP anyway).
    env["OMP_NUM_THREADS"] = "1"
    if mpi:
        env["LD_LIBRARY_PATH"] = os.pathsep.join(
            p for p in (os.path.dirname(mpi), env.get("LD_LIBRARY_PATH", "")) if p)
    if not os.path.exists(binary):
        raise LammpsUnavailable(f"the lammps wheel has no lmp binary at {binary}")
    return binary, env


def lmp_executable() -> str:
    """Path of the ``lmp`` console script installed with the wheel (runs a deck by hand)."""
    import shutil
    import sys

    candidate = os.path.join(os.path.dirname(sys.executable), "lmp")
    if os.path.exists(candidate):
        return candidate
    found = shutil.which("lmp")
    if not found:
        raise LammpsUnavailable("No `lmp` executable found next to the Python interpreter or on PATH.")
    return found


#: The ``srun --mpi`` plugin for the wheel's MPICH (its built-in PMI client speaks PMI-2); a site
#: whose MPICH talks another interface sets ``GRAINSOUND_SRUN_MPI`` (e.g. ``pmix``).
SRUN_MPI = "pmi2"


def mpi_argv(program: list[str], mpi_ranks: int = 1, environ: dict | None = None) -> list[str]:
    """Command line that starts ``program`` on ``mpi_ranks`` ranks: serial, under ``srun`` or ``mpiexec``.

    The one launch path of every MPI program grainsound starts: the wheel's ``lmp`` (:func:`lmp_argv`)
    and the packing protocol's Python driver (``grainsound.packing.protocol``).

    - ``mpi_ranks`` <= 1: ``program`` alone (serial; unchanged wherever it runs).
    - inside a SLURM allocation (``SLURM_JOB_ID`` set, ``srun`` on the PATH): ``srun -n <ranks>
      --mpi=pmi2`` starts the ranks as one job step, so SLURM places, accounts for and cleans up
      every rank (the job was submitted with ``--ntasks=<ranks>``, see ``workflow/rules/chain.smk``).
      Without ``--mpi=pmi2`` each rank would start as its own one-rank program.  ``--exact`` gives
      the step only the CPUs it asks for, so the runs of one group job (batching) can start their
      steps side by side in the job's allocation instead of waiting for each other's CPUs.
    - otherwise: the ``mpiexec`` (Hydra) the ``mpich`` wheel installs next to Python.

    ``environ`` is the environment to decide from (default: ``os.environ``).
    """
    import shutil
    import sys

    environ = os.environ if environ is None else environ
    if mpi_ranks <= 1:
        return list(program)
    ranks = str(int(mpi_ranks))
    srun = shutil.which("srun", path=environ.get("PATH")) if environ.get("SLURM_JOB_ID") else None
    if srun:
        return [srun, "-n", ranks, f"--mpi={environ.get('GRAINSOUND_SRUN_MPI') or SRUN_MPI}", "--exact", *program]
    mpiexec = os.path.join(os.path.dirname(sys.executable), "mpiexec")
    if not os.path.exists(mpiexec):
        raise LammpsUnavailable("mpi_ranks > 1 needs `mpiexec` from the mpich wheel next to Python.")
    return [mpiexec, "-n", ranks, *program]


def lmp_argv(mpi_ranks: int = 1, environ: dict | None = None) -> list[str]:
    """Command line that starts the wheel's ``lmp`` binary on ``mpi_ranks`` ranks (:func:`mpi_argv`)."""
    return mpi_argv([lmp_binary()[0]], mpi_ranks, environ)
