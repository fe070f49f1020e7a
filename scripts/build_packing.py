"""Snakemake script (rule ``build_packing``): build one jammed packing (grainsound.packing.jobs.run_packing_job).

The deck templates are the rule's declared inputs, so an edited copy is the one used; the LAMMPS
driver runs on the rule's threads as MPI ranks.  A decompressed build (``packing.decompress_from``)
declares the packing it starts from as input ``start``.
"""
import logging
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.packing.jobs import run_packing_job  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
log = logging.getLogger("grainsound.packing")
templates = {"packing": Path(snakemake.input.deck), "check": Path(snakemake.input.check_deck)}  # noqa: F821
start = snakemake.input.start  # noqa: F821  (an empty list when the build starts from random)
run_packing_job(snakemake.params.packing, Path(snakemake.output.h5), Path(snakemake.output.data),  # noqa: F821
                Path(snakemake.log.lammps), templates, progress=log.info, mpi_ranks=snakemake.threads,  # noqa: F821
                start_h5=Path(start) if start else None)
