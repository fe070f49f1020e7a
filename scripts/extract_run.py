"""Snakemake script: extract α̂, k̂ of one run into its HDF5 result."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.chain.jobs import extract_run  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
extract_run(Path(snakemake.input.params), Path(snakemake.input.run_json), Path(snakemake.input.deck),  # noqa: F821
            Path(snakemake.output.result))  # noqa: F821
