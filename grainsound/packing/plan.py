"""System ``packing``: jammed packings of frictionless bidisperse grains at a target pressure.

What this module owns (see ``docs/architecture.md``):

* the expansion of a validated config into :class:`~grainsound.common.specs.PackingRun`
  specs (:func:`expand`, pressure outer, seed inner), with the defaults that depend on
  the dimension (:func:`complete_config`);
* the geometric checks the schema cannot express (:func:`check`);
* the seeded initial state (:func:`initial_configuration`: a channel long in x, or a square/cubic
  box for ``packing.geometry: periodic``) and the grain species (:func:`species_diameters`), and
  which grains of a channel become walls (:func:`wall_flags`; a periodic packing has none);
* the sweep's targets (:func:`targets`) and guarded result files (:func:`result_files`).

The protocol that turns the initial state into a packing is
:mod:`grainsound.packing.protocol` (LAMMPS, ``lammps_inputs/packing.lmp``) with
:mod:`grainsound.packing.pressure_control`; the data-file writer is
:mod:`grainsound.packing.data`; the Snakemake jobs are :mod:`grainsound.packing.jobs`;
the rules are ``workflow/rules/packing.smk``.  The protocol is described in
``docs/packings.md``.

Units: κ = 1, m_small = 1, d_small = 1; P̂ = P d^(D-2)/κ; masses m ∝ d^D.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

# JAMMING_PHI sizes the initial box only; the protocol finds the real φ
from analysis.packing import GEOMETRIES, JAMMING_PHI, grain_volume
from analysis import layout
from grainsound.common.specs import ConfigError, unique_runs
from grainsound.packing.spec import PackingRun

__all__ = ["SYSTEM", "DIMENSION_DEFAULTS", "complete_config", "expand", "reuses_packings", "packing_sweep", "check",
           "check_config", "targets",
           "result_files", "species_diameters", "initial_box", "initial_configuration", "start_configuration", "wall_flags", "CONSUMES",
           "packings_of", "cost_jobs"]

SYSTEM = "packing"

#: Defaults of the ``packing`` block that depend on the dimension D, used where the config
#: leaves them null.  W (``width_factor``) sets the channel: length ≈ N/W^(D-1), width ≈ W·(v/φ_J)^(1/D-1)…
#: In 2D the thesis's W = 10 (10,000 discs in a 1000 d × 10 d channel).  In 3D the cross-section
#: grows as W², so W = 10 leaves N = 1000 spheres a channel 10 d long, shorter than four walls;
#: W = 4 gives a ≈ 4.9 d square cross-section (above the 3 large diameters a periodic direction
#: needs) and L ≈ N/16, so 1000 spheres make a 62 d channel.
DIMENSION_DEFAULTS = {
    "width_factor": {2: 10.0, 3: 4.0},
}


def complete_config(config: dict) -> dict:
    """Fill the dimension-dependent defaults (:data:`DIMENSION_DEFAULTS`) left null in the config."""
    block = config.get("packing")
    if isinstance(block, dict):
        for key, by_dimension in DIMENSION_DEFAULTS.items():
            if block.get(key) is None:
                block[key] = by_dimension[int(config["dimension"])]
    return config


#: Systems this one consumes (none: a packing is built from its own parameters).
CONSUMES: tuple[str, ...] = ()


def expand(config: dict) -> list[PackingRun]:
    """The packings of a packing sweep (pressure outer, seed inner).

    A system that consumes packings (it lists ``"packing"`` in its ``CONSUMES``) names the packings
    it needs itself (its ``consumed_runs``, usually :func:`packings_of`); the registry then has
    ``packing.smk`` build them (:func:`grainsound.common.registry.runs_to_build`).
    """
    if config.get("system") != SYSTEM:
        return []
    return packings_of(config)


def reuses_packings(config: dict) -> bool:
    """True if a sweep that consumes packings takes them from another sweep (config key ``packings_from``)."""
    return config.get("system") != SYSTEM and bool(config.get("packings_from"))


def packing_sweep(config: dict) -> str:
    """The sweep whose results folder holds this config's packings: ``packings_from`` or its own ``name``."""
    return config["packings_from"] if reuses_packings(config) else config["name"]


def packings_of(config: dict) -> list[PackingRun]:
    """The packings a config's ``packing`` block and ``sweep.pressure`` × ``sweep.seed`` define.

    Separate from :func:`expand` so that other systems (waves) build the same packings.
    """
    return unique_runs(_sweep_points(config), noun="packing")


def _sweep_points(config: dict):
    """Each (pressure, seed) of the sweep as the config spells it, with its packing."""
    block, sweep = config["packing"], config["sweep"]
    source = block.get("decompress_from")
    # exact: the value names the packing (its run_id) the lower pressures start from
    if source is not None and float(source) not in [float(p) for p in sweep["pressure"]]:
        raise ConfigError(
            f"packing.decompress_from = {source} is not a pressure of the sweep: the packing it names is built "
            f"by the same sweep. Allowed: one of sweep.pressure = {list(sweep['pressure'])}, or null")
    for pressure, seed in itertools.product(sweep["pressure"], sweep["seed"]):
        yield f"pressure={pressure}, seed={seed}", PackingRun(
            name=config["name"], dimension=int(config["dimension"]), n_grains=int(config["n_grains"]),
            pressure_target=float(pressure), seed=int(seed),
            diameter_ratio=float(block["diameter_ratio"]), fraction_large=float(block["fraction_large"]),
            polydispersity=float(block["polydispersity"]), size_bins=int(block["size_bins"]),
            width_factor=float(block["width_factor"]), wall_thickness=float(block["wall_thickness"]),
            phi_init=None if block["phi_init"] is None else float(block["phi_init"]),
            pressure_tolerance=float(block["pressure_tolerance"]), max_cycles=int(block["max_cycles"]),
            check_time=float(block["check_time"]), geometry=str(block["geometry"]),
            start_pressure=float(source) if source is not None and float(pressure) < float(source) else None,
        )


def check_config(config: dict) -> None:
    """Config-level checks of a packing sweep: every packing passes :func:`check`."""
    if config.get("system") != SYSTEM:
        return
    for run in expand(config):
        check(run)


def check(run: PackingRun) -> None:
    """Geometric checks the schema cannot express; raise :class:`ConfigError` naming the key."""
    if run.geometry not in GEOMETRIES:
        raise ConfigError(f"packing.geometry = {run.geometry!r} is not a packing geometry. "
                          f"Allowed: one of {', '.join(GEOMETRIES)}")
    d_max = float(species_diameters(run).max())
    if run.has_walls and run.wall_thickness <= d_max:
        raise ConfigError(
            f"packing.wall_thickness = {run.wall_thickness} must exceed the largest contact distance, the "
            f"large diameter {d_max:g} (else a bulk grain could touch a grain across the periodic x face "
            f"that the wall cuts). Allowed: wall_thickness > {d_max:g}")
    n_small = round((1 - run.fraction_large) * run.n_grains)
    if min(n_small, run.n_grains - n_small) == 0 and run.fraction_large not in (0.0, 1.0):
        raise ConfigError(f"packing.fraction_large = {run.fraction_large} leaves a species empty for "
                          f"n_grains = {run.n_grains}")
    if run.phi_init is not None and run.phi_init <= JAMMING_PHI[run.dimension]:
        raise ConfigError(
            f"packing.phi_init = {run.phi_init} is below jamming in {run.dimension}D "
            f"(φ_J ≈ {JAMMING_PHI[run.dimension]}); the first minimisation would not jam. "
            f"Allowed: {JAMMING_PHI[run.dimension]} < phi_init <= 0.95")
    state = initial_configuration(run)
    volume = float(grain_volume(state["diameters"], run.dimension).sum())
    length, width = float(state["box"][0]), float(state["box"][1])  # initial box, a few % larger
    if not run.has_walls:
        # the same floor as a channel's periodic width: a contact must never reach its own image
        # (minimum image needs L > 2 d_max) with room for the box to shrink while it jams
        if width < 3 * d_max:
            n_min = math.ceil(run.n_grains * (3 * d_max / width) ** run.dimension)
            raise ConfigError(
                f"n_grains = {run.n_grains} with packing.geometry = 'periodic' gives a box only {width:.3g} d "
                f"wide; a periodic direction needs at least 3 large diameters ({3 * d_max:g} d). "
                f"Allowed: n_grains >= {n_min} in {run.dimension}D")
        return
    if width < 3 * d_max:
        raise ConfigError(
            f"packing.width_factor = {run.width_factor} with n_grains = {run.n_grains} gives a channel only "
            f"{width:.3g} d wide (grain volume {volume:.4g}); a periodic direction needs at least 3 large "
            f"diameters ({3 * d_max:g} d). Allowed: a larger width_factor")
    if length < 4 * run.wall_thickness:
        raise ConfigError(
            f"n_grains = {run.n_grains} with packing.width_factor = {run.width_factor} gives a channel "
            f"{length:.3g} d long, shorter than 4 wall thicknesses ({4 * run.wall_thickness:g} d). "
            "Allowed: more grains, a smaller width_factor or a thinner wall")


def targets(config: dict) -> list[str]:
    """Everything ``rule all`` builds for a packing sweep."""
    name = config["name"]
    ids = [run.run_id for run in expand(config)]
    return [layout.PACKINGS_TABLE.format(name=name), layout.figure(layout.PACKING_SWEEP_FIGURE).format(name=name),
            *(layout.figure(layout.PACKING_FIGURE).format(name=name, packing_id=pid) for pid in ids),
            *result_files(config),
            *(layout.PACKING_RUN.path(layout.PACKING_DATA, name, pid) for pid in ids)]


def result_files(config: dict) -> list[str]:
    """The per-packing HDF5 files of the sweep (the files the corruption guard checks)."""
    return [layout.PACKING_RUN.path(layout.PACKING_H5, config["name"], run.run_id) for run in expand(config)]


def species_diameters(run: PackingRun) -> np.ndarray:
    """Diameter of each species type (1-based type t ↔ index t-1), small types first.

    With polydispersity σ each species is split into K = ``size_bins`` equally likely
    diameters d_s (1 + u_k), u_k evenly spaced and symmetric, with standard deviation σ.
    """
    bases = np.array([1.0, run.diameter_ratio])
    if run.polydispersity <= 0 or run.size_bins <= 1:
        return bases
    k = run.size_bins
    half_width = run.polydispersity * math.sqrt(3.0 * (k - 1) / (k + 1))
    u = np.linspace(-half_width, half_width, k)
    return np.concatenate([b * (1.0 + u) for b in bases])


def initial_box(run: PackingRun, grain_volume_total: float) -> np.ndarray:
    """Edge lengths of the initial periodic box (in d_small).

    A channel's nominal final box has length L_x = N / W^(D-1) and a square cross-section that
    holds the grains at φ_J; a periodic packing's is the square (cube) of edge (V_grains/φ_J)^(1/D).
    The initial box is the nominal one scaled to ``phi_init``.
    """
    dim = run.dimension
    phi_j = JAMMING_PHI[dim]
    if run.has_walls:
        length = run.n_grains / run.width_factor ** (dim - 1)
        cross = grain_volume_total / phi_j / length
        width = cross ** (1.0 / (dim - 1))
    else:
        length = width = (grain_volume_total / phi_j) ** (1.0 / dim)
    phi_init = run.phi_init if run.phi_init is not None else phi_j + 0.03
    scale = (phi_j / phi_init) ** (1.0 / dim)
    return np.array([length] + [width] * (dim - 1)) * scale


def initial_configuration(run: PackingRun) -> dict:
    """Seeded random initial state: ``types`` (1-based), ``diameters``, ``positions``, ``box``."""
    rng = np.random.default_rng(run.seed)
    n = run.n_grains
    n_large = int(round(run.fraction_large * n))
    species = np.zeros(n, int)
    species[rng.permutation(n)[:n_large]] = 1
    bins = 1 if run.polydispersity <= 0 else run.size_bins
    bin_index = np.zeros(n, int)
    for sp in (0, 1):  # equal counts of every size bin within each species
        members = np.flatnonzero(species == sp)
        bin_index[members] = rng.permutation(np.arange(len(members)) % bins)
    types = species * bins + bin_index + 1
    diameters = species_diameters(run)[types - 1]
    box = initial_box(run, float(grain_volume(diameters, run.dimension).sum()))
    positions = rng.random((n, run.dimension)) * box
    return {"types": types, "diameters": diameters, "positions": positions, "box": box}


def start_configuration(run: PackingRun, start) -> dict:
    """The initial state of a build that starts from another packing (``run.start``): its grains and
    box as :func:`initial_configuration` returns them (positions from the box's lower corner).

    Parameters
    ----------
    run : PackingRun
        The build, with ``start_pressure`` set.
    start : analysis.results.PackingResult
        The packing of ``run.start`` (its ``packing.h5``).

    Raises
    ------
    ConfigError
        If the file is not the packing ``run.start`` names (another size, seed, species or geometry).
    """
    expected = run.start.as_dict()
    found = {key: start.parameters.get(key) for key in expected}
    found["geometry"] = start.parameters.get("geometry", "channel")
    expected.setdefault("geometry", "channel")
    differs = sorted(key for key in expected if key not in ("name", "run_id") and found.get(key) != expected[key])
    if differs:
        raise ConfigError(f"{run.run_id}: packing.decompress_from: the starting packing {start.path} is not "
                          f"{run.start_id} of this sweep (differs in {', '.join(differs)})")
    grains = start.grains
    return {"types": np.asarray(grains["types"], int), "diameters": np.asarray(grains["diameters"], float),
            "positions": np.asarray(grains["positions"], float) - np.asarray(start.box_lo, float),
            "box": np.asarray(start.box_lengths, float)}


def wall_flags(x: np.ndarray, xlo: float, xhi: float, thickness: float) -> np.ndarray:
    """-1 for the left wall slab, +1 for the right one, 0 for the bulk."""
    flags = np.zeros(len(x), np.int8)
    flags[x - xlo < thickness] = -1
    flags[xhi - x <= thickness] = 1
    return flags




def cost_jobs(runs: list[PackingRun], config: dict, results_root) -> list[tuple[str, str, float, dict]]:
    """``(rule, job, work, disk work)`` of every build of ``runs`` (for :mod:`grainsound.common.cost`):
    work is grains, and so is the disk work (the calibration's ``packing`` entry)."""
    return [("build_packing", run.run_id, float(run.n_grains), {"packing": {"grain": int(run.n_grains)}})
            for run in runs]
