"""Snakemake script (rule ``extract_waves``): extract α̂, k̂ (with uncertainties) of one waves run into its HDF5 result."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.waves.jobs import extract_run  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
i = snakemake.input  # noqa: F821
extract_run(Path(i.params), Path(i.run_json), Path(i.deck), initial=Path(i.initial), signal=Path(i.signal),
            final=Path(i.final), wall_force=Path(i.wall_force), packing_h5=Path(i.packing_h5),
            result=Path(snakemake.output.result))  # noqa: F821
