"""Snakemake script: run one rendered deck with LAMMPS (progress in the LAMMPS log).

The MPI rank count is the job's ``threads`` (the cores Snakemake reserved for it), never a
param, so changing ``resources.mpi_ranks`` reruns nothing.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.chain.jobs import execute_run  # noqa: E402
from grainsound.common.runner import RunFailed  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
try:
    execute_run(Path(snakemake.input.deck), Path(snakemake.input.params),  # noqa: F821
                Path(snakemake.output.run_json), Path(snakemake.log.lammps),  # noqa: F821
                mpi_ranks=snakemake.threads)  # noqa: F821
except RunFailed as exc:
    print(f"[grainsound] {exc}", file=sys.stderr)
    sys.exit(1)
