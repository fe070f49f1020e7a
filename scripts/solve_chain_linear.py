"""Snakemake script (rule ``solve_chain_linear``): the linear engine's steady-state solve of one chain run (grainsound.chain.jobs)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.chain.jobs import solve_linear_run  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
solve_linear_run(snakemake.params.run, Path(snakemake.output.result))  # noqa: F821
