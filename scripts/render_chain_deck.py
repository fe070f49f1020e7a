"""Snakemake script (rule ``render_chain_deck``): render one chain run's deck and parameter file."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.chain.jobs import render_run  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
render_run(snakemake.params.run, Path(snakemake.input.template), Path(snakemake.output.deck),  # noqa: F821
           Path(snakemake.output.params))  # noqa: F821
