"""The summary of system ``waves``: ``summary.csv``, ``timings.csv``, the over-seed table
``waves_by_pressure.csv`` and the ensemble-coherent wave ``waves_coherent.csv`` (with its slab
profiles, ``waves_coherent_profiles.csv``) from its run results.

Rule ``aggregate`` (``workflow/rules/aggregate.smk``) declares :data:`SUMMARY_OUTPUTS` as its
outputs and :func:`summary_inputs` as its inputs, and calls :func:`aggregate` with them by name.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from analysis import layout
from analysis.atomic import atomic_write_csv
from analysis.coherent import Realisation, coherent_table
from analysis.results import (WAVES_COLUMNS, WAVES_TIMING_COLUMNS, WavesResult, load_waves_run,
                              waves_by_pressure, waves_row, waves_timing_row)
from grainsound.waves.plan import WALL_SKIP, run_results

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SUMMARY_OUTPUTS", "summary_inputs", "aggregate", "realisation"]

#: The files rule aggregate writes for a waves sweep, by the name :func:`aggregate` takes them.
SUMMARY_OUTPUTS = {"summary": layout.SUMMARY, "timings": layout.TIMINGS, "by_pressure": layout.WAVES_BY_PRESSURE,
                   "coherent": layout.WAVES_COHERENT, "coherent_profiles": layout.WAVES_COHERENT_PROFILES}
#: The window limits a run's fit records (``limit_*`` of its fit) that are positions along x.
WINDOW_LIMITS = ("right_wall", "absorber", "reflection", "steady")


def summary_inputs(config: dict) -> list[str]:
    """The run results the summary is built from (of the sweep's engine; not the packings)."""
    return run_results(config)


def aggregate(results: list[Path], summary: Path, timings: Path, by_pressure: Path, coherent: Path,
              coherent_profiles: Path) -> pd.DataFrame:
    """Collect waves results into ``summary`` (deterministic), ``timings``, the over-seed table
    ``by_pressure`` (:func:`analysis.results.waves_by_pressure`) and the ensemble-coherent wave
    ``coherent`` with its slab profiles ``coherent_profiles`` (:func:`analysis.coherent.coherent_table`)."""
    loaded = [load_waves_run(path) for path in results]
    order = ["dimension", "pressure", "seed", "omega_hat", "gamma_hat"]
    import pandas as pd  # here, not at import: the registry imports this module into every job

    frame = pd.DataFrame([waves_row(r) for r in loaded], columns=WAVES_COLUMNS)
    frame = frame.sort_values(order).reset_index(drop=True)
    atomic_write_csv(frame, Path(summary))
    times = pd.DataFrame([waves_timing_row(r) for r in loaded], columns=WAVES_TIMING_COLUMNS)
    times = times.sort_values(["pressure", "seed", "omega_hat", "gamma_hat"]).reset_index(drop=True)
    atomic_write_csv(times, Path(timings))
    atomic_write_csv(waves_by_pressure(frame), Path(by_pressure))
    table, profiles = coherent_table([realisation(r) for r in loaded])
    atomic_write_csv(table, Path(coherent))
    atomic_write_csv(profiles, Path(coherent_profiles))
    return frame


def realisation(result: WavesResult) -> Realisation:
    """A run's field for the ensemble average, x from its driven wall's inner face.

    The window is the run's own: from ``WALL_SKIP`` d_max off the driven face (as
    :func:`analysis.waves.fit_field` starts it) to the first of its recorded limits (right wall,
    absorber, reflection, steady and above the noise floor); a run that is not finite gives no grains.
    """
    p, plan, fit = result.parameters, result.plan, result.fit
    grains = result.grains()
    x_left, d_max = float(plan["packing_x_left"]), float(plan["packing_d_max"])
    z = np.asarray(grains["amplitude"], complex)
    mask = (np.asarray(grains["walls"]) == 0) & ~np.asarray(grains["rattler"], bool) & np.isfinite(z)
    end = min(float(fit.get(f"limit_{name}", math.inf)) for name in WINDOW_LIMITS)
    return Realisation(point=(int(p["dimension"]), p["engine"], float(p["pressure"]), float(p["omega_hat"]),
                              float(p["gamma_hat"])),
                       seed=int(p["seed"]), x=np.asarray(grains["x0"], float) - x_left, amplitude=z,
                       mask=mask if result.health.get("finite_ok", False) else np.zeros(len(z), bool),
                       x_start=WALL_SKIP * d_max, x_end=end - x_left, slab_width=float(p["slab_width"]),
                       x_entrance=(float(plan["packing_x_right"]) - float(p["absorber_length"]) - x_left
                                   if float(p.get("absorber_length", 0.0)) > 0 else math.nan),
                       layer_reflection=float(fit.get("absorber_reflection_layer", math.nan)))
