"""Snakemake script: collect waves results into summary.csv, timings.csv and waves_by_pressure.csv."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.waves.jobs import aggregate  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
aggregate([Path(p) for p in snakemake.input.results], Path(snakemake.output.summary),  # noqa: F821
          Path(snakemake.output.timings), Path(snakemake.output.by_pressure))  # noqa: F821
