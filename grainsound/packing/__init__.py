"""System ``packing``: frictionless jammed 2D/3D packings at target pressures.

``plan`` (expand, checks, targets, initial configurations), ``spec`` (:class:`PackingRun`),
``protocol`` (the LAMMPS compression driver), ``pressure_control``, ``data`` (LAMMPS data files and
the linear system of a packing), ``lattice`` (ordered reference packings), ``jobs`` (build, figures)
and ``summary`` (``packings.csv``).  The package exposes the system interface the registry needs.
"""

from grainsound.packing.plan import (CONSUMES, SYSTEM, check_config, complete_config, cost_jobs, expand,
                                     result_files, targets)
from grainsound.packing.summary import SUMMARY_OUTPUTS, aggregate, summary_inputs

__all__ = ["CONSUMES", "SUMMARY_OUTPUTS", "SYSTEM", "aggregate", "check_config", "complete_config", "cost_jobs",
           "expand", "result_files", "summary_inputs", "targets"]
