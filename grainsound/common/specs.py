"""What every system's run spec shares: the configuration error and the rebuild from a dict.

This is a leaf module: it imports nothing of the project, so every other module can import it and
no import circle can form through it.  Each system defines its own spec (a frozen dataclass) in
``grainsound/<system>/spec.py``.  A spec holds every value that defines *what* a run is (and so its
identity, ``run_id``, and its rendered deck); *how* it is executed (MPI ranks, threads, runtime,
memory) is not part of it, so changing those reruns nothing (see ``workflow/rules/common.smk``).

Units are the project's dimensionless ones (κ = m_small = d_small = 1):
ω̂ = ω√(m/κ), γ̂ = γ/√(κm), t̂ = t√(κ/m), lengths in d_small.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Iterable, TypeVar

__all__ = ["ConfigError", "spec_from_dict", "unique_runs"]

Run = TypeVar("Run")


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type or out of range."""


def spec_from_dict(cls, params: dict):
    """Rebuild a spec from its :meth:`as_dict` (e.g. Snakemake params); unknown keys are an error."""
    known = {f.name for f in fields(cls)}
    # ids derived from the fields (run_id; a spec's DERIVED_KEYS, e.g. a packing's start_id)
    extra = sorted(set(params) - known - {"run_id", *getattr(cls, "DERIVED_KEYS", ())})
    if extra:
        raise ConfigError(f"{cls.__name__}: unknown parameter(s) {extra}")
    return cls(**{k: v for k, v in params.items() if k in known})


def unique_runs(points: Iterable[tuple[str, Run]], noun: str = "run") -> list[Run]:
    """The runs of a sweep in order, refusing two sweep points that define the same run.

    Parameters
    ----------
    points : iterable of (str, run)
        Each sweep point as the config spells it (``"ω̂=0.5, γ̂=1"``) with the run it defines
        (anything with a ``run_id``).
    noun : str
        What the message calls a run (``run``, ``packing``).

    Raises
    ------
    ConfigError
        ``sweep: <point> appears twice (<noun> <run_id>)``, naming the sweep values that repeat.
    """
    runs, seen = [], set()
    for point, run in points:
        if run.run_id in seen:
            raise ConfigError(f"sweep: {point} appears twice ({noun} {run.run_id})")
        seen.add(run.run_id)
        runs.append(run)
    return runs
