"""Snakemake script: figures of a sweep (PNG and PDF)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.chain.jobs import make_figures  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
make_figures(Path(snakemake.input.summary), [Path(p) for p in snakemake.input.results],  # noqa: F821
             Path(snakemake.output[0]).parent, snakemake.params.name)  # noqa: F821
