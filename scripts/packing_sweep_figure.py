"""Snakemake script (rule ``packing_sweep_figure``): φ, Z and P̂ across a packing sweep."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.packing.jobs import plot_packing_table  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
plot_packing_table(Path(snakemake.input.table), Path(snakemake.output.png), Path(snakemake.output.pdf),  # noqa: F821
                   snakemake.params.name)  # noqa: F821
