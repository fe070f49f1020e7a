"""Snakemake script: collect per-run results into summary.csv."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.chain.jobs import aggregate  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
aggregate([Path(p) for p in snakemake.input.results], Path(snakemake.output.summary),  # noqa: F821
          Path(snakemake.output.timings))  # noqa: F821
