"""Snakemake script (rule ``run_waves``): run one rendered waves deck on its packing's data file.

Each file the deck writes is moved to the rule's declared output of that name.  The MPI rank
count is the job's ``threads``, never a param (changing it reruns nothing).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from analysis import layout  # noqa: E402
from grainsound.common.runner import RunFailed  # noqa: E402
from grainsound.waves.jobs import execute_run  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
out = snakemake.output  # noqa: F821
deck_outputs = {layout.INITIAL_DUMP: out.initial, layout.SIGNAL_DUMP: out.signal, layout.FINAL_DUMP: out.final,
                layout.CONTACTS_TXT: out.contacts, layout.WALL_FORCE_TXT: out.wall_force}
try:
    execute_run(Path(snakemake.input.deck), Path(snakemake.input.params),  # noqa: F821
                Path(snakemake.input.packing_data), {name: Path(path) for name, path in deck_outputs.items()},  # noqa: F821
                Path(out.run_json), Path(snakemake.log.lammps), mpi_ranks=snakemake.threads,  # noqa: F821
                packing_h5=Path(snakemake.input.packing_h5))  # noqa: F821
except RunFailed as exc:
    print(f"[grainsound] {exc}", file=sys.stderr)
    sys.exit(1)
