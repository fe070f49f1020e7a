"""Snakemake script (rule ``run_chain``): run one rendered chain deck with LAMMPS (progress in the LAMMPS log).

Each file the deck writes is moved to the rule's declared output of that name.  The MPI rank
count is the job's ``threads`` (the cores Snakemake reserved for it), never a param, so changing
``resources.mpi_ranks`` reruns nothing.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from analysis import layout  # noqa: E402
from grainsound.chain.jobs import execute_run  # noqa: E402
from grainsound.common.runner import RunFailed  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
out = snakemake.output  # noqa: F821
deck_outputs = {layout.INITIAL_DUMP: out.initial, layout.SIGNAL_DUMP: out.signal, layout.DRIVE_TXT: out.drive,
                layout.FINAL_DUMP: out.final, layout.ENERGY_TXT: out.energy, layout.HEALTH_TXT: out.health}
try:
    execute_run(Path(snakemake.input.deck), Path(snakemake.input.params),  # noqa: F821
                {name: Path(path) for name, path in deck_outputs.items()}, Path(out.run_json),
                Path(snakemake.log.lammps), mpi_ranks=snakemake.threads)  # noqa: F821
except RunFailed as exc:
    print(f"[grainsound] {exc}", file=sys.stderr)
    sys.exit(1)
