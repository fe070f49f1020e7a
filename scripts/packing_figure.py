"""Snakemake script (rule ``packing_figure``): the force-network figure of one packing."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.packing.jobs import plot_packing_file  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
plot_packing_file(Path(snakemake.input.h5), Path(snakemake.output.png), Path(snakemake.output.pdf))  # noqa: F821
