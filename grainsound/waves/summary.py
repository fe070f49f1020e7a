"""The summary of system ``waves``: ``summary.csv``, ``timings.csv`` and the over-seed table
``waves_by_pressure.csv`` from its run results.

Rule ``aggregate`` (``workflow/rules/aggregate.smk``) declares :data:`SUMMARY_OUTPUTS` as its
outputs and :func:`summary_inputs` as its inputs, and calls :func:`aggregate` with them by name.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis import layout
from analysis.atomic import atomic_write_csv
from analysis.results import (WAVES_COLUMNS, WAVES_TIMING_COLUMNS, load_waves_run,
                              waves_by_pressure, waves_row, waves_timing_row)
from grainsound.waves.plan import run_results

__all__ = ["SUMMARY_OUTPUTS", "summary_inputs", "aggregate"]

#: The files rule aggregate writes for a waves sweep, by the name :func:`aggregate` takes them.
SUMMARY_OUTPUTS = {"summary": layout.SUMMARY, "timings": layout.TIMINGS, "by_pressure": layout.WAVES_BY_PRESSURE}


def summary_inputs(config: dict) -> list[str]:
    """The run results the summary is built from (of the sweep's engine; not the packings)."""
    return run_results(config)


def aggregate(results: list[Path], summary: Path, timings: Path, by_pressure: Path) -> pd.DataFrame:
    """Collect waves results into ``summary`` (deterministic), ``timings`` and the over-seed table
    ``by_pressure`` (:func:`analysis.results.waves_by_pressure`)."""
    loaded = [load_waves_run(path) for path in results]
    order = ["dimension", "pressure", "seed", "omega_hat", "gamma_hat"]
    frame = pd.DataFrame([waves_row(r) for r in loaded], columns=WAVES_COLUMNS)
    frame = frame.sort_values(order).reset_index(drop=True)
    atomic_write_csv(frame, Path(summary))
    times = pd.DataFrame([waves_timing_row(r) for r in loaded], columns=WAVES_TIMING_COLUMNS)
    times = times.sort_values(["pressure", "seed", "omega_hat", "gamma_hat"]).reset_index(drop=True)
    atomic_write_csv(times, Path(timings))
    atomic_write_csv(waves_by_pressure(frame), Path(by_pressure))
    return frame
