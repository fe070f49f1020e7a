"""The spec of one jammed packing: every parameter of its build.

Units are the project's dimensionless ones (κ = m_small = d_small = 1); see
:mod:`grainsound.common.specs` for what a spec holds and what it leaves out.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from analysis.packing import periodic_axes

__all__ = ["PackingRun"]


@dataclass(frozen=True)
class PackingRun:
    """One packing of a sweep: every parameter, validated (see the config schema).

    Attributes
    ----------
    name : str
        Sweep name.
    dimension : int
        D = 2 (discs) or 3 (spheres).
    n_grains : int
        N.
    pressure_target : float
        Target P̂ = P d^(D-2)/κ.
    seed : int
        Seed of the initial placement and of the species assignment.
    diameter_ratio, fraction_large : float
        Large/small diameter ratio (thesis 1.4) and number fraction of large grains (0.5).
    polydispersity : float
        Relative standard deviation σ of the diameter within each species (0: none).
    size_bins : int
        Number of discrete diameters per species when σ > 0 (each is one LAMMPS type).
    width_factor : float
        W of eq. 3.2: the final channel length is about N d / W^(D-1) (``channel`` only).
    wall_thickness : float
        Thickness of each frozen wall slab at the x faces, in d_small (``channel`` only).
    phi_init : float or None
        Packing fraction of the random initial state (None: φ_J + 0.03).
    pressure_tolerance : float
        Allowed relative deviation of every diagonal stress component from the target.
    max_cycles : int
        Minimise-and-rescale cycles before the protocol gives up.
    check_time : float
        Duration t̂ of the free static check under ``pair granular``.
    kappa : float
        Contact stiffness κ (1 in the project's units).
    geometry : str
        ``channel`` (long in x, wall slabs at the x faces, y and z periodic) or ``periodic`` (a
        square or cubic box periodic in every direction, no walls); see
        :data:`analysis.packing.GEOMETRIES`.
    start_pressure : float or None
        None: the build starts from the seeded random state.  A P̂: it starts from the packing of
        the same spec at that target pressure (:attr:`start_id`), which it decompresses (config key
        ``packing.decompress_from``).
    """

    name: str
    dimension: int
    n_grains: int
    pressure_target: float
    seed: int
    diameter_ratio: float = 1.4
    fraction_large: float = 0.5
    polydispersity: float = 0.0
    size_bins: int = 1
    width_factor: float = 10.0
    wall_thickness: float = 3.0
    phi_init: float | None = None
    pressure_tolerance: float = 2.0e-3
    max_cycles: int = 120
    check_time: float = 20.0
    kappa: float = 1.0
    geometry: str = "channel"
    start_pressure: float | None = None

    #: Keys of :meth:`as_dict` derived from the fields (ignored by ``spec_from_dict``).
    DERIVED_KEYS = ("start_id",)

    @property
    def run_id(self) -> str:
        """Stable folder name, e.g. ``d2_p0.01_s1``."""
        return f"d{self.dimension}_p{self.pressure_target:.6g}_s{self.seed}"

    @property
    def start(self) -> "PackingRun | None":
        """The spec of the packing this build starts from (None: the seeded random state)."""
        if self.start_pressure is None:
            return None
        return replace(self, pressure_target=float(self.start_pressure), start_pressure=None)

    @property
    def start_id(self) -> str | None:
        """Folder name of :attr:`start` in the same sweep, or None."""
        return None if self.start is None else self.start.run_id

    @property
    def n_species_types(self) -> int:
        """LAMMPS types of the bulk grains: two species, each split into size bins if polydisperse."""
        return 2 * (self.size_bins if self.polydispersity > 0 else 1)

    @property
    def periodic(self) -> np.ndarray:
        """(D,) bool: the directions periodic where the packing is used (:func:`analysis.packing.periodic_axes`)."""
        return periodic_axes(self.geometry, self.dimension)

    @property
    def has_walls(self) -> bool:
        """True if the grains at the x faces become walls (a channel), False for a fully periodic box."""
        return not bool(self.periodic[0])

    def as_dict(self) -> dict:
        out = asdict(self)
        if out["geometry"] == "channel":
            # the default is left out, so that packings made before the key existed keep their params
            # (and their files' parameters); a reader takes an absent geometry as a channel
            del out["geometry"]
        if out["start_pressure"] is None:
            del out["start_pressure"]  # likewise: a packing built from random keeps its params
        else:
            out["start_id"] = self.start_id
        out["run_id"] = self.run_id
        return out
