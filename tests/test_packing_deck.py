"""The packing deck runs by hand (lammps_inputs/README.md): `lmp -in lammps_inputs/packing.lmp -var ...`
creates the seeded random state, compresses it with `fix deform` + FIRE to the target virial
pressure and writes compressed.data; an edited copy of the deck does what the edit says; and the
pipeline (build_packing: deck, then the Python refiner) lands where it did before and records
where the deck itself landed."""

from __future__ import annotations

import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

from grainsound.common.decks import DeckError, render_deck, template_variables
from tests.conftest import PACKING_TEMPLATES, TEMPLATES

DECK = PACKING_TEMPLATES["packing"]


def _hand_run(folder: Path, deck: Path, **variables) -> str:
    """Run ``deck`` with the wheel's lmp binary in ``folder``, as a user would; return its log."""
    from grainsound.common import lammps_shim

    binary, env = lammps_shim.lmp_binary()
    argv = [binary, "-in", str(deck), "-log", "log.lammps", "-screen", "none", "-nocite"]
    for name, value in variables.items():
        argv += ["-var", name, str(value)]
    folder.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(argv, cwd=folder, env=env, capture_output=True, text=True, timeout=300)
    log = (folder / "log.lammps").read_text()
    assert done.returncode == 0, log[-2000:] + done.stderr
    return log


def _reread_pressure(data: Path, dimension: int) -> tuple[float, np.ndarray, np.ndarray]:
    """Independent read: a fresh LAMMPS instance reads the data file (with its harmonic/cut Pair
    Coeffs) and evaluates `compute pressure NULL virial` once (`run 0`); returns P, the diagonal
    stress and the diameters."""
    from grainsound.common import lammps_shim

    lmp = lammps_shim.new_instance(["-screen", "none", "-log", "none", "-nocite"])
    try:
        for line in ("units lj", f"dimension {dimension}", "atom_style sphere", "atom_modify map array",
                     "boundary p p p", "pair_style harmonic/cut", "pair_modify mix arithmetic",
                     f"read_data {data}", "compute virial all pressure NULL virial",
                     "thermo_style custom step c_virial", "run 0"):
            lmp.command(line)
        vector = lmp.extract_compute("virial", 0, 1)
        diag = np.array([vector[i] for i in range(dimension)])
        diameters = 2.0 * lmp.numpy.extract_atom("radius")[: lmp.get_natoms()].copy()
    finally:
        lmp.close()
    return float(diag.mean()), diag, diameters


def test_the_deck_declares_every_documented_variable_and_refuses_bad_words():
    """Every index variable of packing.lmp is documented in lammps_inputs/README.md, and the
    word variables `initial` and `geometry` take only their allow-listed words."""
    names = template_variables(DECK.read_text())
    readme = (TEMPLATES / "README.md").read_text()
    assert {"initial", "geometry", "pressure", "n_grains", "seed", "tolerance", "compress_steps"} <= set(names)
    for name in names:
        assert f"`{name}`" in readme, name
    words = {"initial": "data", "geometry": "periodic"}
    values = {name: float(default) for name, default in names.items() if name not in words}
    values.update(words)
    render_deck(DECK.read_text(), values, "packing.lmp")
    for word in words:
        with pytest.raises(DeckError, match=word):
            render_deck(DECK.read_text(), dict(values, **{word: "include other.lmp"}), "packing.lmp")


@pytest.mark.lammps
@pytest.mark.parametrize("dimension", [2, 3])
def test_hand_run_lands_on_its_target_pressure(tmp_path, dimension):
    """A hand run, no Python in the loop: 200 grains at P̂ = 1e-2 (2D; 3D: φ_init 0.68 and a
    4-wide channel), well under a second each.  The data file, re-read in a fresh instance,
    is within 2 % of the target (the requirement).  Why 2 % holds with margin: the deck
    stops only when every diagonal component is within its `tolerance` (1 %) at a FIRE minimum,
    and write_data keeps 16 significant digits, so the re-read can differ from the deck's own
    last measurement by round-off only; the residual force (1e-5 P̂, the deck's ftol) moves P̂ by
    far less.  The exact species count (round(0.5 N) large) is checked too."""
    extra = {} if dimension == 2 else {"phi_init": 0.68, "width_factor": 4}
    log = _hand_run(tmp_path, DECK, dimension=dimension, n_grains=200, pressure=1e-2, seed=3, **extra)
    assert "grainsound-deck: landed" in log and "WARNING: not within" not in log
    assert "fix squeeze all deform" in log and "minimize" in log  # the compression is the deck's
    pressure, diag, diameters = _reread_pressure(tmp_path / "compressed.data", dimension)
    print(f"hand run {dimension}D: P/P_target - 1 = {pressure / 1e-2 - 1:+.2e}, diag {diag / 1e-2 - 1}")
    assert abs(pressure / 1e-2 - 1) < 0.02
    assert np.abs(diag / 1e-2 - 1).max() < 0.02
    assert len(diameters) == 200 and np.sum(np.isclose(diameters, 1.4)) == 100
    # same seed, same packing (create_atoms random and set type/subset are seeded)
    _hand_run(tmp_path / "again", DECK, dimension=dimension, n_grains=200, pressure=1e-2, seed=3, **extra)
    assert (tmp_path / "again" / "compressed.data").read_text().splitlines()[1:] == \
        (tmp_path / "compressed.data").read_text().splitlines()[1:]


@pytest.mark.lammps
def test_hand_run_of_a_periodic_geometry_builds_a_square_box(tmp_path):
    """`-var geometry periodic`: 200 discs created in a square box (the deck's own `initial random`
    path), landing within 2 % of the target as the channel hand run does (same stopping rule); the
    box stays square within the strains that balance the diagonal stress (< 10 % for 200 discs:
    measured 0.56 %).  A word outside the deck's two stops the deck before it creates anything."""
    log = _hand_run(tmp_path, DECK, dimension=2, n_grains=200, pressure=1e-2, seed=3, geometry="periodic")
    assert "grainsound-deck: landed" in log
    side = float(log.split("Created orthogonal box = (0 0 -0.5) to (")[1].split()[0])
    assert side == pytest.approx(float(log.split("Created orthogonal box = (0 0 -0.5) to (")[1].split()[1]))
    pressure, diag, _ = _reread_pressure(tmp_path / "compressed.data", 2)
    assert np.abs(diag / 1e-2 - 1).max() < 0.02
    lengths = [float(line.split()[1]) - float(line.split()[0])
               for line in (tmp_path / "compressed.data").read_text().splitlines() if line.endswith(("xhi", "yhi"))]
    print(f"periodic hand run: P/P_target - 1 = {pressure / 1e-2 - 1:+.2e}, L_x/L_y - 1 = {lengths[0] / lengths[1] - 1:+.2e}")
    assert abs(lengths[0] / lengths[1] - 1) < 0.1, lengths
    from grainsound.common import lammps_shim

    binary, env = lammps_shim.lmp_binary()
    bad = subprocess.run([binary, "-in", str(DECK), "-log", "none", "-nocite", "-var", "geometry", "slab"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert bad.returncode != 0 and "geometry must be channel or periodic, not slab" in bad.stdout
    assert "Created" not in bad.stdout


@pytest.mark.lammps
def test_a_hand_run_that_does_not_land_leaves_no_compressed_data(tmp_path):
    """Out of cycles (one cycle cannot reach P̂ = 1e-3 from the random state): the deck says so and
    writes not_converged.data, never a compressed.data that looks like a finished packing."""
    log = _hand_run(tmp_path, DECK, dimension=2, n_grains=200, pressure=1e-3, seed=3, max_cycles=1)
    assert "WARNING: not within" in log and "grainsound-deck: landed" not in log
    assert (tmp_path / "not_converged.data").exists() and not (tmp_path / "compressed.data").exists()


@pytest.mark.lammps
def test_an_edit_to_the_deck_takes_effect(tmp_path):
    """Copy the template, edit its target-pressure default and its compression run length, run
    the copy with no -var for them: it lands at the edited target (2 %, as above), far from the
    template's 1e-2, and its log shows the edited `run` length."""
    text = DECK.read_text()
    edited = text.replace("variable pressure       index 1.0e-2", "variable pressure       index 3.0e-2")
    edited = edited.replace("variable compress_steps index 200", "variable compress_steps index 321")
    assert edited.count("3.0e-2") == 1 and "index 321" in edited
    copy = tmp_path / "my_packing.lmp"
    copy.write_text(edited)
    log = _hand_run(tmp_path, copy, n_grains=200, seed=4)
    pressure, _, _ = _reread_pressure(tmp_path / "compressed.data", 2)
    print(f"edited deck: P = {pressure:.6g} (edited target 3e-2)")
    assert abs(pressure / 3e-2 - 1) < 0.02
    assert "run 321" in log or "run           321" in log
    assert "Loop time of" in log and "for 321 steps" in log


@pytest.mark.lammps
def test_pipeline_refines_the_deck_and_records_where_it_landed(tmp_path):
    """build_packing (through run_packing_job, as Snakemake runs it): the deck compresses the
    numpy-seeded initial.data to within its tolerance (5 × 0.2 % = 1 %) and the refiner takes it
    to the 0.2 % pressure_tolerance.  Checked: every diagonal component within 1 % (the
    requirement; it is within 0.2 % by construction of the stopping rule), and the deck's own
    landing pressure, stored as /protocol deck_pressure, within 2 % (it is within 1 % unless the
    deck ran out of cycles, which it does not here)."""
    from analysis.results import load_packing
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun

    run = PackingRun(name="t", dimension=2, n_grains=256, pressure_target=1e-2, seed=1)
    run_packing_job(run.as_dict(), tmp_path / "packing.h5", tmp_path / "packing.data", tmp_path / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    pk = load_packing(tmp_path / "packing.h5")
    diag = np.diag(pk.stress)
    deck_pressure = float(pk.protocol["deck_pressure"])
    print(f"pipeline: max |σ_aa/P_t - 1| = {np.abs(diag / 1e-2 - 1).max():.2e}, "
          f"deck P/P_t - 1 = {deck_pressure / 1e-2 - 1:+.2e}")
    assert np.abs(diag / 1e-2 - 1).max() < 0.01
    assert abs(deck_pressure / 1e-2 - 1) < 0.02
    log = (tmp_path / "log.lammps").read_text()
    assert "grainsound-deck: landed" in log and "read_data       initial.data" in log
    assert "WARNING: not within" not in log
    # the rendered deck recorded in packing.h5 is the concrete one that ran (initial = data)
    with h5py.File(tmp_path / "packing.h5", "r") as h5:
        deck = h5["protocol/packing.lmp"][()].decode()
    assert "variable initial        index data" in deck and "variable pressure       index 0.01" in deck

