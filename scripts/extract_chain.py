"""Snakemake script (rule ``extract_chain``): extract α̂, k̂ of one chain run into its HDF5 result."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.chain.jobs import extract_run  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
i = snakemake.input  # noqa: F821
extract_run(Path(i.params), Path(i.run_json), Path(i.deck), initial=Path(i.initial), signal=Path(i.signal),
            final=Path(i.final), energy=Path(i.energy), health=Path(i.health),
            result=Path(snakemake.output.result))  # noqa: F821
