"""Machinery every system shares: config validation, the registry of systems, execution settings,
the runner, deck rendering, the one LAMMPS import (``lammps_shim``), the timestep rule, the cost
model and the architecture checks.  Nothing here is specific to one system; the registry is the
one place that names them all (``docs/architecture.md``)."""
