"""The summary of system ``packing``: ``packings.csv``, one row per packing.

A packing sweep keeps ``packings.csv`` (not ``summary.csv``) as its summary: a waves sweep builds
its packings in its own folder and writes its own ``summary.csv`` there, so the two tables must not
share a name.  Rule ``aggregate`` (``workflow/rules/aggregate.smk``) declares
:data:`SUMMARY_OUTPUTS` as its outputs and :func:`summary_inputs` as its inputs, and calls
:func:`aggregate` with them by name.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from analysis import layout
from analysis.atomic import atomic_write_csv
from analysis.results import PACKING_COLUMNS, load_packing, packing_row
from grainsound.packing.plan import result_files

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SUMMARY_OUTPUTS", "summary_inputs", "aggregate"]

#: The file rule aggregate writes for a packing sweep, by the name :func:`aggregate` takes it.
SUMMARY_OUTPUTS = {"summary": layout.PACKINGS_TABLE}


def summary_inputs(config: dict) -> list[str]:
    """The packing files the table is built from."""
    return result_files(config)


def aggregate(results: list[Path], summary: Path) -> pd.DataFrame:
    """Load every packing file and write the table ``summary`` (sorted, deterministic)."""
    rows = [packing_row(load_packing(path)) for path in results]
    import pandas as pd  # here, not at import: the registry imports this module into every job

    table = pd.DataFrame(rows, columns=PACKING_COLUMNS)
    table = table.sort_values(["dimension", "pressure_target", "seed"]).reset_index(drop=True)
    atomic_write_csv(table, Path(summary))
    return table
