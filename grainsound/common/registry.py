"""The registry of systems: adding a system is one line here (see ``docs/architecture.md``).

A system module provides

``SYSTEM``
    its name, the value of the config key ``system``;
``check_config(config)``
    the physics checks the schema cannot express, raising :class:`~grainsound.common.specs.ConfigError`
    naming the key and the allowed range (run before any LAMMPS time is spent);
``expand(config)``
    the run specs (frozen dataclasses of :mod:`grainsound.common.specs`) of the sweep;
``targets(config)``
    the files ``rule all`` builds;
``result_files(config)``
    the result files the corruption guard checks before the DAG is built;
``CONSUMES``
    the systems whose runs it needs (waves: ``("packing",)``), with ``consumed_runs(config)``
    returning those runs by system; a system never names its consumers;

``SUMMARY_OUTPUTS``, ``summary_inputs(config)`` and ``aggregate(results, **outputs)`` (a system with a
summary; its ``summary`` module)
    rule ``aggregate`` (``workflow/rules/aggregate.smk``) declares the system's summary inputs and
    outputs and passes them, by name, to its ``aggregate``: one aggregation path for every system;

and optionally ``complete_config(config)``, which fills defaults that depend on other keys
(for example on ``dimension``; it also runs when a consumer of the system is the active one), and
``cost_jobs(runs, config, results_root)`` (plus ``estimate_inputs(config)`` when the estimate
reads files), which the cost model (:mod:`grainsound.common.cost`) asks for the jobs of a system's
runs.  Its rules are ``workflow/rules/<system>.smk`` (the Snakefile includes one per registered
system); its config block and its ``system`` enum value are in
``workflow/schemas/config.schema.yaml``.  ``tests/test_toy_system.py`` adds a system this way.
"""

from __future__ import annotations

import re
from types import ModuleType

from grainsound.common.specs import ConfigError

# The systems: one import line each.  Importing a system package here registers it (SYSTEMS).
from grainsound import chain
from grainsound import fit
from grainsound import packing
from grainsound import waves

__all__ = ["SYSTEMS", "get_system", "systems_built", "runs_to_build", "SpecTable"]


def _imported_systems(namespace: dict) -> dict[str, ModuleType]:
    """The system packages among the names of ``namespace`` (modules with a ``SYSTEM``), by name."""
    found = [value for value in namespace.values() if isinstance(value, ModuleType) and hasattr(value, "SYSTEM")]
    return {module.SYSTEM: module for module in sorted(found, key=lambda module: module.SYSTEM)}


#: Every system, by the value of the config key ``system``: the packages imported above.
SYSTEMS: dict[str, ModuleType] = _imported_systems(dict(globals()))


def get_system(name: str) -> ModuleType:
    """The module of system ``name``; :class:`ConfigError` naming the allowed values otherwise."""
    try:
        return SYSTEMS[name]
    except KeyError:
        raise ConfigError(f"system = {name!r} is invalid. Allowed: one of {', '.join(sorted(SYSTEMS))}") from None


def systems_built(name: str) -> tuple[str, ...]:
    """The systems whose runs a sweep of system ``name`` builds: those it consumes, then itself (the
    order their configs are completed in and their jobs are listed by the cost model)."""
    return (*getattr(get_system(name), "CONSUMES", ()), name)


def runs_to_build(name: str, config: dict) -> list:
    """The runs of system ``name`` that the active sweep (``config["system"]``) builds: its own
    expansion if it is the active system, the runs the active system asks for if it consumes
    ``name`` (its ``consumed_runs``), else none.  Each system's rules file keys its table by this."""
    active = get_system(config["system"])
    if active.SYSTEM == name:
        return get_system(name).expand(config)
    if name in getattr(active, "CONSUMES", ()):
        return list(active.consumed_runs(config).get(name, []))
    return []


class SpecTable:
    """A system's run specs keyed by their id, in the shape Snakemake rules consume.

    The rules files hold rules only (``snakemake --lint``): their input and params
    functions are the bound methods of a table built from ``expand(config)``.

    Parameters
    ----------
    specs : list
        Frozen specs with a ``run_id`` and ``as_dict()``.
    wildcard : str
        The wildcard that names one spec in the rules' paths (``run_id``, ``packing_id``).
    """

    def __init__(self, specs: list, wildcard: str):
        self.wildcard = wildcard
        self.by_id = {spec.run_id: spec.as_dict() for spec in specs}

    @property
    def constraint(self) -> str:
        """A regular expression matching exactly the ids (the rules' wildcard constraint)."""
        return "|".join(map(re.escape, sorted(self.by_id))) or "no-such-id"

    def path_of(self, pattern: str, **fixed):
        """An input function: ``pattern`` filled from the job's wildcards and its spec's values
        (e.g. the packing files of a waves run, named by the spec's ``packing_id``); ``fixed``
        values override both (e.g. ``name=`` the sweep that built a reused packing)."""

        def path(wildcards) -> str:
            values = {**self.by_id[getattr(wildcards, self.wildcard)], **dict(wildcards.items()), **fixed}
            return pattern.format(**values)

        path.__name__ = f"path_of_{pattern.rsplit('/', 1)[-1].replace('.', '_')}"
        return path

    def optional_path_of(self, pattern: str, id_key: str, **fixed):
        """An input function for a file of another spec that a spec may name (e.g. the packing a build
        starts from, ``start_id``).

        Parameters
        ----------
        pattern : str
            Path pattern, filled as :meth:`path_of` does, with the table's wildcard set to the spec's
            ``id_key`` value.
        id_key : str
            Key of the spec's :meth:`as_dict` that holds the other spec's id; absent or None: no file.
        **fixed
            Values that override the spec's and the wildcards' (as in :meth:`path_of`).

        Returns
        -------
        callable
            ``wildcards -> str`` (the other spec's file) or ``[]`` (none).
        """

        def path(wildcards):
            spec = self.by_id[getattr(wildcards, self.wildcard)]
            if spec.get(id_key) is None:
                return []
            return pattern.format(**{**spec, **dict(wildcards.items()), **fixed, self.wildcard: spec[id_key]})

        path.__name__ = f"optional_{id_key}_{pattern.rsplit('/', 1)[-1].replace('.', '_')}"
        return path

    def params(self, wildcards) -> dict:
        """Every validated value of the spec the job's wildcard names (its identity)."""
        return self.by_id[getattr(wildcards, self.wildcard)]
