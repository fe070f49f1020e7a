"""Snakemake script: the force-network figure of one packing, or the φ/Z/P̂ sweep figure."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.packing.jobs import plot_packing_file, plot_packing_table  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
stem = snakemake.output.png[: -len(".png")]  # noqa: F821
if snakemake.rule == "packing_figure":  # noqa: F821
    plot_packing_file(Path(snakemake.input[0]), stem)  # noqa: F821
else:
    plot_packing_table(Path(snakemake.input.table), stem, snakemake.params.name)  # noqa: F821
