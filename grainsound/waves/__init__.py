"""System ``waves``: sound through jammed packings driven by a wall (consumes ``packing``).

``plan`` (expand, checks against the packing, the per-run plan), ``spec`` (:class:`WavesRun`) and
``jobs`` (render, run, extract, solve, aggregate, figures).  The package exposes the system
interface the registry needs.
"""

from grainsound.waves.plan import (CONSUMES, SYSTEM, check_config, complete_config, consumed_runs, cost_jobs, estimate_inputs, expand, figure_runs, linear_batch_outputs, linear_batches, packing_sweep, result_files, run_results, targets)

__all__ = ["CONSUMES", "SYSTEM", "check_config", "complete_config", "consumed_runs", "cost_jobs", "estimate_inputs", "expand", "figure_runs", "linear_batch_outputs", "linear_batches", "packing_sweep", "result_files", "run_results", "targets"]
