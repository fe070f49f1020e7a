"""The LAMMPS data file of a packing's seeded initial state (read by ``lammps_inputs/packing.lmp``)."""

from __future__ import annotations

from pathlib import Path

from grainsound.packing import species_diameters
from grainsound.specs import PackingRun

__all__ = ["write_initial_data"]


def write_initial_data(path: Path, run: PackingRun, config: dict) -> None:
    """LAMMPS data file (atom_style sphere) of the initial state, with wall types declared."""
    n_types = 3 * run.n_species_types  # bulk, left wall, right wall
    diam = species_diameters(run)
    box = config["box"]
    lines = [f"grainsound initial packing state, seed {run.seed} (written by grainsound.packing)", "",
             f"{run.n_grains} atoms", f"{n_types} atom types", ""]
    lines.append(f"0.0 {float(box[0])!r} xlo xhi")
    lines.append(f"0.0 {float(box[1])!r} ylo yhi")
    lines.append(f"0.0 {float(box[2])!r} zlo zhi" if run.dimension == 3 else "-0.5 0.5 zlo zhi")
    lines += ["", "Pair Coeffs # harmonic/cut", ""]
    for t in range(n_types):
        lines.append(f"{t + 1} {0.5 * run.kappa!r} {float(diam[t % len(diam)])!r}")
    lines += ["", "Atoms # sphere", ""]
    pos = config["positions"]
    for i in range(run.n_grains):
        z = pos[i, 2] if run.dimension == 3 else 0.0
        lines.append(f"{i + 1} {int(config['types'][i])} {float(config['diameters'][i])!r} 1.0 "
                     f"{float(pos[i, 0])!r} {float(pos[i, 1])!r} {float(z)!r}")
    path.write_text("\n".join(lines) + "\n")
