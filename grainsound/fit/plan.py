"""System ``fit``: the one-parameter granular model (c₀, f*) fitted to measured sediment data.

No simulation: the job (``scripts/fit_sediment_data.py``, rules in ``workflow/rules/fit.smk``)
calls :func:`analysis.fitting.fit_csv` and draws the data against the fit and the
continuum models (:mod:`analysis.model_comparison`).
"""

from __future__ import annotations

from pathlib import PurePath

from analysis import layout
from grainsound.common.specs import ConfigError

__all__ = ["SYSTEM", "CONSUMES", "expand", "check_config", "targets", "result_files"]

SYSTEM = "fit"
#: Systems this one consumes (none).
CONSUMES: tuple[str, ...] = ()


def expand(config: dict) -> list:
    """A fit has no per-run specs: the whole sweep is one job."""
    return []


def check_config(config: dict) -> None:
    """The ``fit`` block's checks the schema cannot express."""
    if config.get("system") != SYSTEM:
        return
    fit = config["fit"]
    if ".." in PurePath(fit["data"]).parts:
        raise ConfigError(f"fit.data = {fit['data']!r} is invalid. Allowed: a .csv path without '..'")
    if fit["c0_m_s"] is not None and fit["f_star_hz"] is not None:
        raise ConfigError("fit.c0_m_s and fit.f_star_hz are both fixed: nothing left to fit. "
                          "Allowed: at most one of them non-null")


def targets(config: dict) -> list[str]:
    """Everything ``rule all`` builds for a fit."""
    name = config["name"]
    return [layout.FIT_JSON.format(name=name), layout.figure(layout.FIT_FIGURE).format(name=name),
            layout.figure(layout.MODELS_FIGURE).format(name=name)]


def result_files(config: dict) -> list[str]:
    """No HDF5 results to guard."""
    return []
