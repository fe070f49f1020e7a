"""System ``chain``: the driven 1D chain of grains against the exact lattice.

``plan`` (expand, checks, targets, the per-run plan), ``spec`` (:class:`ChainRun`), ``jobs``
(render, run, extract, solve, figures), ``summary`` (``summary.csv`` and ``timings.csv``),
``validation`` (the validation matrix) and ``broadband`` (pulse sweeps).  The package exposes
the system interface the registry needs.
"""

from grainsound.chain.plan import CONSUMES, SYSTEM, check_config, cost_jobs, expand, result_files, targets
from grainsound.chain.summary import SUMMARY_OUTPUTS, aggregate, summary_inputs

__all__ = ["CONSUMES", "SUMMARY_OUTPUTS", "SYSTEM", "aggregate", "check_config", "cost_jobs", "expand",
           "result_files", "summary_inputs", "targets"]
