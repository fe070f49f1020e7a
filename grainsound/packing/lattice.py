"""A square lattice of equal discs written as a packing (``packing.data`` + ``packing.h5``).

The validation case of system ``waves`` (``docs/waves.md``): discs of diameter d = 1 on a
square lattice of spacing a < 1, periodic in y, every contact with overlap 1 − a.  The first
and last columns are the walls (types S+1 and 2S+1 of the packing format, S = 2 species
types).  Driven uniformly along x by the left wall, vertically adjacent grains share their
x-motion, so at linear order the vertical contacts carry no force change and each row is
exactly the driven 1D chain of ``analysis.theory``.  The files follow ``docs/packings.md``, so
the real waves job runs on them unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.packing import net_forces, packing_stats, virial_stress
from analysis.results import provenance, write_packing
from grainsound.packing.plan import wall_flags
from grainsound.packing.spec import PackingRun

__all__ = ["write_square_lattice"]


def write_square_lattice(folder: Path, n_columns: int, n_rows: int, spacing: float = 0.9,
                         name: str = "lattice") -> tuple[Path, Path]:
    """Write ``packing.data`` and ``packing.h5`` of an n_columns × n_rows square lattice.

    Returns the paths (data, h5).  Grain ids run column by column (id = col·n_rows + row + 1).
    """
    if not 0.75 < spacing < 1.0:  # below 1/√2·... diagonal neighbours (a√2 < 1) would touch
        raise ValueError(f"spacing must lie in (0.75, 1): contacts along the axes only, got {spacing}")
    if n_rows * spacing <= 2.0:
        raise ValueError("n_rows * spacing must exceed 2 (a periodic direction longer than two diameters)")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    a = float(spacing)
    col, row = np.meshgrid(np.arange(n_columns), np.arange(n_rows), indexing="ij")
    x = (col.ravel() + 0.5) * a
    y = (row.ravel() + 0.5) * a
    positions = np.column_stack([x, y])
    n = len(x)
    lengths = np.array([n_columns * a, n_rows * a])
    diameters = np.ones(n)
    walls = wall_flags(x, 0.0, lengths[0], a)
    stats, network, rattlers = packing_stats(positions, diameters, lengths)
    run = PackingRun(name=name, dimension=2, n_grains=n, pressure_target=float(stats.pressure), seed=0,
                     diameter_ratio=1.0, fraction_large=0.0, wall_thickness=a)
    s = run.n_species_types
    types = np.ones(n, int)
    data_types = types + np.where(walls == -1, s, np.where(walls == 1, 2 * s, 0))
    lines = [f"grainsound square lattice {n_columns} x {n_rows}, spacing {a!r} (grainsound.packing.lattice)", "",
             f"{n} atoms", f"{3 * s} atom types", "",
             f"0.0 {float(lengths[0])!r} xlo xhi", f"0.0 {float(lengths[1])!r} ylo yhi", "-0.5 0.5 zlo zhi", "",
             "Atoms # sphere", ""]
    # density is irrelevant: waves.lmp sets m = d^D per atom
    lines += [f"{i + 1} {int(data_types[i])} 1.0 1.0 {float(x[i])!r} {float(y[i])!r} 0.0" for i in range(n)]
    data = folder / "packing.data"
    data.write_text("\n".join(lines) + "\n")
    stress = virial_stress(network, float(np.prod(lengths)))
    voigt = [stress[0, 0], stress[1, 1], 0.0, stress[0, 1], 0.0, 0.0]
    h5 = write_packing(
        folder / "packing.h5", parameters=run.as_dict(), positions=positions, diameters=diameters,
        masses=np.ones(n), types=types, walls=walls, box_lo=np.zeros(2), box_lengths=lengths, stats=stats,
        network=network, rattlers=rattlers, net_force=net_forces(n, network), stress_lammps=voigt,
        stress_after_check=voigt, check={"lattice": True}, protocol={"cycles": "[]", "lattice": True, "spacing": a},
        decks={}, prov=provenance())
    return data, h5
