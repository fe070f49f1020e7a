"""Snakemake script (rule ``render_waves_deck``): check one waves run against its packing, plan it, render its deck and params."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.waves.jobs import render_run  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
render_run(snakemake.params.run, Path(snakemake.input.template), Path(snakemake.input.packing_h5),  # noqa: F821
           Path(snakemake.output.deck), Path(snakemake.output.params))  # noqa: F821
