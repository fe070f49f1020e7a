"""Snakemake script (rule ``solve_waves_linear``): the linear engine's steady-state solves of every run of one packing (grainsound.waves.jobs)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.waves.jobs import solve_linear_batch  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
solve_linear_batch(snakemake.params.batch, Path(snakemake.input.packing_h5), list(snakemake.output.results))  # noqa: F821
