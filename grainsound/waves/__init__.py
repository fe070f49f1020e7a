"""System ``waves``: sound through jammed packings driven by a wall (consumes ``packing``).

``plan`` (expand, checks against the packing, the per-run plan), ``spec`` (:class:`WavesRun`),
``jobs`` (render, run, extract, solve, figures) and ``summary`` (``summary.csv``, ``timings.csv``,
``waves_by_pressure.csv``).  The package exposes the system interface the registry needs.
"""

from grainsound.waves.plan import (CONSUMES, SYSTEM, check_config, consumed_runs, cost_jobs, estimate_inputs, expand,
                                   figure_runs, linear_batch_outputs, linear_batches, packing_sweep, result_files,
                                   run_results, targets)
from grainsound.waves.summary import SUMMARY_OUTPUTS, aggregate, summary_inputs

__all__ = ["CONSUMES", "SUMMARY_OUTPUTS", "SYSTEM", "aggregate", "check_config", "consumed_runs", "cost_jobs",
           "estimate_inputs", "expand", "figure_runs", "linear_batch_outputs", "linear_batches", "packing_sweep",
           "result_files", "run_results", "summary_inputs", "targets"]
