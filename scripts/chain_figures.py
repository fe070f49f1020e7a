"""Snakemake script (rule ``chain_figures``): the figures of a chain sweep (PNG and PDF)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.chain.jobs import make_figures  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
out = snakemake.output  # noqa: F821
make_figures(Path(snakemake.input.summary), [Path(p) for p in snakemake.input.results],  # noqa: F821
             snakemake.params.name, dispersion=(out.dispersion, out.dispersion_pdf),  # noqa: F821
             snapshot=(out.snapshot, out.snapshot_pdf), profile=(out.profile, out.profile_pdf))
