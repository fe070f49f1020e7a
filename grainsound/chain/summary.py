"""The summary of system ``chain``: ``summary.csv`` and ``timings.csv`` from its run results.

Rule ``aggregate`` (``workflow/rules/aggregate.smk``) declares :data:`SUMMARY_OUTPUTS` as its
outputs and :func:`summary_inputs` as its inputs, and calls :func:`aggregate` with them by name.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis import layout
from analysis.atomic import atomic_write_csv
from analysis.results import SUMMARY_COLUMNS, TIMING_COLUMNS, load_run, summary_row, timing_row
from grainsound.chain.plan import result_files

__all__ = ["SUMMARY_OUTPUTS", "summary_inputs", "aggregate"]

#: The files rule aggregate writes for a chain sweep, by the name :func:`aggregate` takes them.
SUMMARY_OUTPUTS = {"summary": layout.SUMMARY, "timings": layout.TIMINGS}


def summary_inputs(config: dict) -> list[str]:
    """The run results the summary is built from (of the sweep's engine)."""
    return result_files(config)


def aggregate(results: list[Path], summary: Path, timings: Path) -> pd.DataFrame:
    """Collect run results into ``summary`` (one row per run, stable order, deterministic).

    Wall-clock numbers differ from run to run, so they go to ``timings``, never into the summary.
    """
    loaded = [load_run(path) for path in results]
    order = ["mode", "omega_hat", "gamma_hat"]
    frame = pd.DataFrame([summary_row(r) for r in loaded], columns=SUMMARY_COLUMNS).sort_values(order)
    frame = frame.reset_index(drop=True)
    atomic_write_csv(frame, Path(summary))
    times = pd.DataFrame([timing_row(r) for r in loaded], columns=TIMING_COLUMNS).sort_values(order)
    atomic_write_csv(times, Path(timings))
    return frame
