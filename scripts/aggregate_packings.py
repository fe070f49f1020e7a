"""Snakemake script: packings.csv from every packing.h5 of the sweep."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.packing.jobs import aggregate_packings  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
aggregate_packings([Path(p) for p in snakemake.input], Path(snakemake.output[0]))  # noqa: F821
