"""LAMMPS data files of packings: the seeded initial state (read by ``lammps_inputs/packing.lmp``) and the
variants of a packing's own data file that a waves run reads (bonded, cropped)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.linear_response import LinearSystem, bonded_pairs
from analysis.results import PackingResult, load_packing
from grainsound.packing.plan import species_diameters
from grainsound.common.specs import spec_from_dict
from grainsound.packing.spec import PackingRun

__all__ = ["write_initial_data", "write_bonded_data", "write_cropped_data"]


def _data_lines(packing_data: Path):
    """``(section, words, line)`` for every line of a ``write_data`` file; ``section`` is the header
    word of the section the line is in (``Atoms``, ``Velocities``, …; a header line is its own)."""
    section = None
    for line in Path(packing_data).read_text().splitlines():
        words = line.split()
        if words and words[0][0].isalpha():
            section = words[0]
        yield section, words, line


def write_cropped_data(packing_data: Path, cropped: PackingResult, out: Path) -> None:
    """The packing's data file (``write_data``, atom_style sphere) with only a cropped run's atoms
    (:func:`grainsound.waves.crop.crop_packing`), the new right-wall atoms retyped from bulk type t to
    the right wall's t + 2S and the box's x range ending one largest diameter beyond the cut (so that
    MPI ranks split the grains, not empty space); every other number is the file's own, bit for bit.

    Parameters
    ----------
    packing_data : Path
        The whole packing's data file (``packing.data``).
    cropped : PackingResult
        The cropped packing (its ``grains["ids"]`` are the LAMMPS ids it keeps, ``walls`` the new wall).
    out : Path
        Where the cropped data file goes.
    """
    walls = {int(i): int(w) for i, w in zip(cropped.grains["ids"], cropped.grains["walls"])}
    n_species = spec_from_dict(PackingRun, cropped.parameters).n_species_types
    x_hi = float(cropped.box_lo[0]) + float(cropped.box_lengths[0]) + float(np.max(cropped.grains["diameters"]))
    out_lines = []
    for section, words, line in _data_lines(packing_data):
        if words and words[0][0].isalpha():
            pass
        elif section in ("Atoms", "Velocities") and words:
            if int(words[0]) not in walls:
                continue
            if section == "Atoms" and walls[int(words[0])] == 1 and int(words[1]) <= n_species:
                words[1] = str(int(words[1]) + 2 * n_species)
                line = " ".join(words)
        elif len(words) == 2 and words[1] == "atoms":
            line = f"{len(walls)} atoms"
        elif words[-2:] == ["xlo", "xhi"]:
            line = f"{words[0]} {x_hi!r} xlo xhi"
        out_lines.append(line)
    Path(out).write_text("\n".join(out_lines) + "\n")


def write_initial_data(path: Path, run: PackingRun, config: dict) -> None:
    """LAMMPS data file (atom_style sphere) of the initial state; a channel's declares the wall types too."""
    n_types = (3 if run.has_walls else 1) * run.n_species_types  # bulk, left wall, right wall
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


def write_bonded_data(packing_h5: Path, packing_data: Path, out: Path) -> int:
    """The packing's data file with a bond at every contact, for ``waves.lmp`` with ``network = bonds``.

    The atoms are those of ``packing_data`` (the packing's own ``write_data`` file, atom_style sphere:
    ``id type diameter density x y z [ix iy iz]``) rewritten for ``atom_style hybrid sphere bond``
    (``id type x y z diameter density molecule [ix iy iz]``, molecule 0), bit for bit the same numbers.
    The bonds (one bond type) are the pairs of the linear model's bonded network,
    :func:`analysis.linear_response.bonded_pairs` (every pair with a positive overlap, minimum image
    in y and z), so the LAMMPS run and the linear solve share one network.  Ids are 1-based packing
    indices (grain i of ``packing.h5`` is atom i + 1).  Returns the number of bonds.
    """
    pairs = bonded_pairs(LinearSystem.from_packing(load_packing(packing_h5), network="bonds")) + 1
    out_lines = []
    for section, words, line in _data_lines(packing_data):
        if words and words[0][0].isalpha():
            if section == "Atoms":
                line = "Atoms # hybrid sphere bond"
            if section == "Velocities":  # the deck starts from rest; drop them
                continue
        elif section == "Velocities":
            continue
        elif section == "Atoms" and words:
            atom, kind, diameter, density, *rest = words
            x, y, z, *image = rest
            line = " ".join([atom, kind, x, y, z, diameter, density, "0", *image])
        elif words[-2:] == ["atom", "types"]:
            out_lines.append(line)
            line = "1 bond types"
        elif len(words) == 2 and words[1] == "atoms":
            out_lines.append(line)
            line = f"{len(pairs)} bonds"
        out_lines.append(line)
    out_lines += ["", "Bonds", ""] + [f"{n + 1} 1 {i} {j}" for n, (i, j) in enumerate(pairs)]
    Path(out).write_text("\n".join(out_lines) + "\n")
    return len(pairs)
