"""Snakemake script (rule ``waves_figures``): the figures of a waves sweep (PNG and PDF; grainsound.waves.jobs.make_figures)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.waves.jobs import make_figures  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
out = snakemake.output  # noqa: F821
make_figures(Path(snakemake.input.summary), Path(snakemake.input.by_pressure),  # noqa: F821
             [Path(p) for p in snakemake.input.field_results], snakemake.params.name,  # noqa: F821
             dispersion=(out.dispersion, out.dispersion_pdf), displacement=(out.displacement, out.displacement_pdf),
             amplitude=(out.amplitude, out.amplitude_pdf), grain_motion=(out.grain_motion, out.grain_motion_pdf))
