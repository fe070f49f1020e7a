"""The packing protocol: a seeded random state to a static packing at the target pressure (LAMMPS).

Protocol (docs/packings.md)
---------------------------
1. **Initial state.**  numpy's seeded generator places N grains uniformly at random
   (overlaps allowed) in a fully periodic box of packing fraction ``phi_init``, a few
   per cent above jamming.  Species (small d = 1, large d = ``diameter_ratio``) are
   assigned by a seeded permutation, so the large fraction is exact.  The box is a
   channel, whose final length is about L_x = N d / W^(D-1) (eq. 3.2 for D = 2), or for
   ``geometry = periodic`` a square (cube) of edge about (V_grains/φ_J)^(1/D).
2. **Pressure control.**  LAMMPS minimises the elastic energy at fixed box with FIRE
   (``pair harmonic/cut``, the Hooke law with an energy).  After each minimisation
   grainsound reads the diagonal virial stress and rescales the box affinely (one log
   strain per axis) with a Broyden quasi-Newton step, until every diagonal component
   is within ``pressure_tolerance`` of the target.  The boxes are searched at the loose force
   tolerance (10⁻⁵ P̂); only the box on target is minimised to the tight one and judged again.
   The deck (``packing.lmp``) compresses to within 1 % with FIRE's ``tmax`` 5; the refiner,
   which only relaxes inside the basin the deck reached, lets FIRE's step grow to ``tmax`` 10.
   All diagonal components are then
   equal, so the directions that stay periodic in a wave run (y, and z in 3D) carry the
   target pressure and the x direction does too.  The shear components are not
   controlled (that would need a tilted box, at odds with walls at the x faces); they
   are the finite-size fluctuation of the packing, ~N^(-1/2), and are reported.
3. **Static check.**  The contact law is switched to the wave runs' ``pair granular``
   (Hooke, no tangential force), the box is frozen (no barostat) and the grains move
   freely from rest without damping.  The kinetic energy per grain (mean, as in the
   thesis, and the largest single grain's) and the stress at the end are recorded; the
   packing passes if the KE per grain stays below 10⁻²⁰ κd² (the thesis's criterion)
   throughout and the stress is still within tolerance.
4. **Walls** (a channel only; a periodic packing has none).  Grains within ``wall_thickness``
   of either x face become the rigid walls of the wave runs (types shifted by S and 2S for S
   species).  The slab is thicker than the largest contact distance, so no bulk grain ever
   touched a grain across the periodic x face: the bulk's forces are unchanged and it stays
   exactly balanced.

Units: κ = 1, m_small = 1, d_small = 1; P̂ = P d^(D-2)/κ; masses m ∝ d^D.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis import layout
from analysis.atomic import atomic_write_text
from analysis.packing import JAMMING_PHI
from analysis.results import load_packing
from grainsound.common import lammps_shim
from grainsound.common.decks import render_deck
from grainsound.packing.plan import initial_configuration, start_configuration, wall_flags
from grainsound.packing.data import write_initial_data
from grainsound.packing.pressure_control import PressureController
from grainsound.common.runner import first_error, run_program
from grainsound.packing.spec import PackingRun
from grainsound.common.specs import spec_from_dict

__all__ = ["PackingFailed", "PackingOutcome", "build_packing", "STATIC_KE_PER_GRAIN", "MAX_ITERATIONS",
           "CHECK_DT", "TEMPLATE_NAMES", "templates", "fire_iterations"]

#: Kinetic energy per grain below which a packing is static (thesis §3.1.2), in κ d².
STATIC_KE_PER_GRAIN = 1.0e-20
#: FIRE iterations per minimisation cycle.
MAX_ITERATIONS = 400000
#: Timestep t̂ of the static check (stable: ω_max ≈ 2√(Zκ/m) ≈ 6, so ω_max Δt ≈ 0.3 ≪ 2).
CHECK_DT = 0.05
#: The deck's own compression (packing.lmp) stops within this multiple of pressure_tolerance: 5 × 0.2 %
#: = 1 %; the refiner takes it to the tolerance at the loose force tolerance, then tightens (``close``).
DECK_TOLERANCE_FACTOR = 5.0
#: FIRE's largest step in the refiner, in units of its initial step (LAMMPS's ``min_modify tmax``, its
#: default).  The deck compresses with tmax 5 (its path to the packing, kept as it is); the refiner only
#: relaxes within the basin the deck reached, where tmax 10 takes 0.57 × the iterations to the tight
#: tolerance (docs/performance.md, "Packing builds").  Stable: the step grows to 10 × 0.05 = 0.5 t̂,
#: inside the velocity-Verlet bound 2/ω_max ≥ 0.58, since ω_max² ≤ 2 Z_max κ/m_small with Z_max = 6 for
#: the small grain (Gershgorin on the mass-weighted stiffness), and FIRE halves the step on any uphill move.
REFINER_FIRE_TMAX = 10.0
#: packing.lmp's compression settings (lammps_inputs/README.md): first bulk modulus and shear modulus
#: of its Newton step, largest Δ ln V per cycle, MD steps per `fix deform` box change, fix viscous γ
#: and the MD timestep (well below the stability limit, as CHECK_DT).
DECK_COMPRESSION = {"bulk_guess": 0.3, "shear": 0.1, "max_step": 0.05, "compress_steps": 200,
                    "damping": 1.0, "md_dt": 0.05}
#: Files of the driver's working folder: its job (the run and force tolerances), rank 0's outcome
#: (arrays, then the scalars, written last) or its failure.
JOB_FILE, OUTCOME_ARRAYS, OUTCOME_JSON, FAILURE_JSON = "job.json", "outcome.npz", "outcome.json", "failure.json"
#: The deck templates the protocol reads, by role: their file names in ``lammps_inputs/``.  The caller
#: passes their paths (the rule its declared inputs, a script or test :func:`templates`).
TEMPLATE_NAMES = {"packing": "packing.lmp", "check": "packing_check.lmp"}


def templates(folder: str | Path) -> dict[str, Path]:
    """The protocol's deck templates by role (:data:`TEMPLATE_NAMES`) in ``folder``, a checkout's ``lammps_inputs/``."""
    return {role: Path(folder) / name for role, name in TEMPLATE_NAMES.items()}


def fire_iterations(log_text: str) -> list[int]:
    """FIRE iterations of every minimisation in a packing's LAMMPS log (``log.lammps``), in order."""
    return [int(m) for m in re.findall(r"Iterations, force evaluations\s*=\s*(\d+)", log_text)]


class PackingFailed(RuntimeError):
    """The protocol did not reach the target pressure or a static state."""


@dataclass
class PackingOutcome:
    """What :func:`build_packing` produced (arrays in LAMMPS id order)."""

    run: PackingRun
    positions: np.ndarray
    diameters: np.ndarray
    masses: np.ndarray
    types: np.ndarray
    walls: np.ndarray
    box_lo: np.ndarray
    box_lengths: np.ndarray
    stress_lammps: np.ndarray
    stress_after_check: np.ndarray
    ke_max_per_grain: float
    ke_mean_per_grain_max: float
    fmax_lammps: float
    cycles: list[dict]
    wall_seconds: float
    lammps_version: str
    decks: dict
    ftol: float = 0.0
    ftol_loose: float = 0.0
    deck_pressure: float = float("nan")
    mpi_ranks: int = 1

    def cycles_json(self) -> str:
        return json.dumps(self.cycles)


def _stress(lmp, n: int = 6) -> np.ndarray:
    """The first ``n`` components of the virial stress compute (xx, yy, zz, xy, xz, yz)."""
    vector = lmp.extract_compute("stress", 0, 1)
    return np.array([vector[i] for i in range(n)])


def _box(lmp, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper box corners, first ``dim`` components."""
    lo, hi = lmp.extract_box()[:2]
    return np.array(lo[:dim]), np.array(hi[:dim])


def build_packing(run: PackingRun, workdir: Path, templates: dict[str, Path], progress=print,
                  mpi_ranks: int = 1, start: Path | None = None) -> PackingOutcome:
    """Run the protocol in ``workdir`` (initial.data, log.lammps, packing.data are written there).

    Parameters
    ----------
    run : PackingRun
    workdir : Path
        Scratch folder.
    templates : dict
        Paths of the deck templates by role (:data:`TEMPLATE_NAMES`: ``packing``, ``check``); the
        Snakemake rule passes its declared inputs, so an edited template is the one used.
    progress : callable
        Receives one line per cycle.
    mpi_ranks : int
        MPI ranks of the LAMMPS driver (1 = serial); started like every LAMMPS run
        (:func:`grainsound.common.lammps_shim.mpi_argv`), atoms read with ``gather_atoms``.
    start : Path, optional
        ``packing.h5`` of ``run.start`` (required exactly when ``run.start_pressure`` is set): the
        initial state is that packing, which the same deck and refiner decompress to the target.

    Raises
    ------
    PackingFailed
        If the pressure is not reached in ``max_cycles`` or the packing is not static.
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    dim = run.dimension
    if (start is None) != (run.start_pressure is None):
        raise ValueError(f"{run.run_id}: a start packing is needed exactly when start_pressure is set "
                         f"(start_pressure = {run.start_pressure}, start = {start})")
    config = initial_configuration(run) if start is None else start_configuration(run, load_packing(start))
    write_initial_data(workdir / layout.INITIAL_DATA, run, config)
    # Force tolerance.  Contact forces scale as P̂ d^(D-1): converge the largest residual to
    # 1e-10 of that, far below what the stress tolerance needs; cap it at 1e-12 κd, since a
    # residual f gives a grain ~(f t)²/2m of kinetic energy over the check time t and the static
    # criterion is 1e-20; but never ask for less than double precision resolves: a coordinate x
    # carries a round-off eps·|x|, hence a force noise κ eps L_max (FIRE stalls at ~5e-13 κd
    # in a 1000 d box).  Far from the target the cycles use the loose 1e-5 P̂.
    force_scale = run.pressure_target
    ftol = float(max(min(1.0e-10 * force_scale, 1.0e-12 * run.kappa),
                     8.0 * np.finfo(float).eps * run.kappa * float(np.max(config["box"]))))
    loose_ftol = 1.0e-5 * force_scale
    decks = {
        # the deck compresses the numpy-seeded initial.data to within DECK_TOLERANCE_FACTOR ×
        # pressure_tolerance (n_grains ... phi_init only matter for `initial random`, a hand run)
        "packing.lmp": render_deck(Path(templates["packing"]).read_text(), {
            "dimension": dim, "seed": run.seed, "initial": "data", "n_grains": run.n_grains,
            "diameter_ratio": run.diameter_ratio, "fraction_large": run.fraction_large,
            "width_factor": run.width_factor, "geometry": run.geometry,
            "phi_init": run.phi_init if run.phi_init is not None else JAMMING_PHI[dim] + 0.03,
            "kappa": run.kappa, "pressure": run.pressure_target,
            "tolerance": DECK_TOLERANCE_FACTOR * run.pressure_tolerance, "max_cycles": run.max_cycles,
            **DECK_COMPRESSION, "ftol": 1.0e-5, "max_iterations": MAX_ITERATIONS, "fire_dt": 0.05},
            source="lammps_inputs/packing.lmp"),
        "packing_check.lmp": render_deck(Path(templates["check"]).read_text(), {
            "kappa": run.kappa, "dt": CHECK_DT}, source="lammps_inputs/packing_check.lmp"),
    }
    for name, text in decks.items():
        (workdir / name).write_text(text)

    pt = run.pressure_target
    (workdir / JOB_FILE).write_text(json.dumps({"run": run.as_dict(), "ftol": ftol, "loose_ftol": loose_ftol}))
    for stale in (OUTCOME_ARRAYS, OUTCOME_JSON, FAILURE_JSON):
        (workdir / stale).unlink(missing_ok=True)
    ranks = max(1, int(mpi_ranks))
    # The driver (_drive, below) runs on every rank: `python -m grainsound.packing.protocol` started
    # through the one launch path (lammps_shim.mpi_argv: serial, srun under SLURM, else mpiexec).
    argv = lammps_shim.mpi_argv([sys.executable, "-m", "grainsound.packing.protocol", JOB_FILE], ranks)
    returncode, output = run_program(argv, workdir, _driver_environment(), workdir / layout.LAMMPS_LOG,
                                     on_line=progress)
    if (workdir / FAILURE_JSON).exists():
        failure = json.loads((workdir / FAILURE_JSON).read_text())
        raise (PackingFailed if failure["kind"] == "PackingFailed" else RuntimeError)(failure["message"])
    if returncode != 0 or not (workdir / OUTCOME_JSON).exists():
        log = workdir / layout.LAMMPS_LOG
        error = first_error(log.read_text(errors="replace") if log.exists() else "") or first_error(output)
        tail = " | ".join(output.strip().splitlines()[-5:])
        raise RuntimeError(f"{run.run_id}: the packing driver on {ranks} rank(s) exited with code {returncode}: "
                           f"{error or tail or 'no output'}")
    result = json.loads((workdir / OUTCOME_JSON).read_text())
    with np.load(workdir / OUTCOME_ARRAYS) as arrays:
        arrays = {key: arrays[key] for key in arrays.files}
    stress_after = arrays["stress_after"]
    ke_max, ke_mean_max = result["ke_max"], result["ke_mean_max"]
    after = stress_after[:dim] / pt - 1.0
    progress(f"[{run.run_id}] static check: KE per grain ≤ {ke_mean_max:.2e} κd² (one grain ≤ {ke_max:.2e}), "
             f"σ_ii/P - 1 after "
             f"{run.check_time:g} t̂ without barostat: " + " ".join(f"{r:+.2e}" for r in after))
    if ke_mean_max >= STATIC_KE_PER_GRAIN:
        raise PackingFailed(f"{run.run_id}: not static, the kinetic energy per grain reached {ke_mean_max:.3g} "
                            f"κd² (limit {STATIC_KE_PER_GRAIN:g}) during the check run")
    if np.abs(after).max() >= run.pressure_tolerance:
        raise PackingFailed(f"{run.run_id}: stress drifted to σ_ii/P - 1 = {after.tolist()} without barostat")
    return PackingOutcome(
        run=run, positions=arrays["positions"], diameters=2.0 * arrays["radius"], masses=arrays["masses"],
        types=arrays["types"], walls=arrays["walls"], box_lo=arrays["box_lo"],
        box_lengths=arrays["box_hi"] - arrays["box_lo"], stress_lammps=arrays["stress_lammps"],
        stress_after_check=stress_after, ke_max_per_grain=ke_max, ke_mean_per_grain_max=ke_mean_max,
        fmax_lammps=result["fmax"], cycles=result["cycles"], wall_seconds=result["wall_seconds"],
        lammps_version=result["version"], decks=decks, ftol=ftol, ftol_loose=loose_ftol,
        deck_pressure=result["deck_pressure"], mpi_ranks=result["world_size"])


def _driver_environment() -> dict:
    """The environment of the driver's ranks: the wheel's (one OpenMP thread per rank, libmpi on the
    loader path) and a ``PYTHONPATH`` that imports this very copy of grainsound and analysis."""
    env = lammps_shim.lmp_binary()[1]
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
    return env


def _gathered(lmp, name: str, dtype: int, count: int) -> np.ndarray:
    """Per-atom ``name`` of every atom on every rank, in atom-id order (``gather_atoms``: collective,
    needs the atom map; each rank contributes its own atoms, so the result is exact, not a sum of
    round-offs)."""
    data = np.ctypeslib.as_array(lmp.gather_atoms(name, dtype, count)).copy()
    return data.reshape(-1, count) if count > 1 else data


def _protocol(lmp, run: PackingRun, ftol: float, loose_ftol: float, say) -> tuple[dict, dict]:
    """Stages 2 and 3 in a started LAMMPS instance (the same on every MPI rank); ``(scalars, arrays)``.

    Every rank takes every decision from the same numbers: global computes and thermo keywords
    are reduced over all ranks (MPI_Allreduce gives each rank the same result, which LAMMPS's own
    barostats rely on too) and per-atom data are gathered, so every rank issues the same commands.
    """
    dim = run.dimension
    pt = run.pressure_target
    cycles: list[dict] = []
    start = time.perf_counter()
    lmp.file("packing.lmp")  # compresses to near the target and writes compressed.data
    deck_pressure = float(_stress(lmp, dim).mean())
    say(f"[{run.run_id}] deck: P/P_target - 1 = {deck_pressure / pt - 1.0:+.2e}")
    lmp.command(f"min_modify tmax {REFINER_FIRE_TMAX!r}")
    controller = PressureController(pt, dim)
    converged = False
    # The box search runs at the loose force tolerance: a loose minimum's stress is within
    # ~loose_ftol/P̂ = 1e-5 of the tight one's, far inside the 0.2 % tolerance, and a tight FIRE run
    # costs ~3e4 iterations at N = 1e4 (docs/performance.md, "Packing builds").  Only a box whose
    # loose stress is on target is tightened and judged again; from then on every cycle is tight.
    close = False
    for cycle in range(run.max_cycles):
        cycle_ftol = ftol if close else loose_ftol
        lmp.command(f"minimize 0.0 {cycle_ftol!r} {MAX_ITERATIONS} {10 * MAX_ITERATIONS}")
        sigma = _stress(lmp, dim)
        fmax = float(lmp.get_thermo("fmax"))
        residual = sigma / pt - 1.0
        lo, hi = _box(lmp, dim)
        e = np.log(hi - lo)
        cycles.append({"cycle": cycle, "stress": sigma.tolist(), "fmax": fmax,
                       "log_lengths": e.tolist()})
        say(f"[{run.run_id}] cycle {cycle:2d}: σ_ii/P_target - 1 = "
            + " ".join(f"{r:+.2e}" for r in residual) + f"  (fmax {fmax:.1e})")
        if np.abs(residual).max() < run.pressure_tolerance and fmax <= 10 * ftol:
            converged = True
            break
        if not close and np.abs(residual).max() < run.pressure_tolerance:
            close = True
            continue  # same box, tighter forces, then judge again
        if close and fmax > 10 * ftol:
            raise PackingFailed(
                f"{run.run_id}: the minimiser stopped at a largest force {fmax:.3g} κd, above "
                f"10 × ftol = {10 * ftol:.3g} (max iterations); the packing is not force-balanced")
        step = controller.propose(e, sigma)
        scale = np.exp(step)
        axes = "xyz"[:dim]
        lmp.command("change_box all " + " ".join(
            f"{a} scale {float(s)!r}" for a, s in zip(axes, scale)) + " remap")
    if not converged:
        raise PackingFailed(
            f"{run.run_id}: pressure not within {run.pressure_tolerance:g} of P̂ = {pt:g} after "
            f"{run.max_cycles} cycles; last σ_ii/P - 1 = {residual.tolist()}")
    # `run 0` sets up (re-neighbours), which wraps every grain into the box exactly as
    # write_data will, so the wall flags below see the coordinates the data file gets.
    lmp.command("run 0 post no")
    positions = _gathered(lmp, "x", 1, 3)[:, :dim]
    radius = _gathered(lmp, "radius", 1, 1)
    masses = _gathered(lmp, "rmass", 1, 1)
    types = _gathered(lmp, "type", 0, 1)
    boxlo, boxhi = _box(lmp, dim)
    stress_lammps = _stress(lmp)
    fmax_final = float(lmp.get_thermo("fmax"))

    walls = (wall_flags(positions[:, 0], boxlo[0], boxhi[0], run.wall_thickness) if run.has_walls
             else np.zeros(len(types), np.int8))
    s = run.n_species_types
    new_types = types + np.where(walls == -1, s, np.where(walls == 1, 2 * s, 0))
    # write the data file with the wall types (arrays are in id order, as scatter_atoms
    # expects), then restore the bulk types for the static check
    lmp.scatter_atoms("type", 0, 1, _int_array(new_types))
    lmp.command(f"write_data {layout.PACKING_DATA} nocoeff")
    lmp.scatter_atoms("type", 0, 1, _int_array(types))

    lmp.file("packing_check.lmp")
    n_steps = int(math.ceil(run.check_time / CHECK_DT))
    chunk = max(1, n_steps // 20)
    ke_max = ke_mean_max = 0.0
    done = 0
    while done < n_steps:
        lmp.command(f"run {chunk} pre no post no")
        done += chunk
        ke_max = max(ke_max, float(lmp.extract_compute("ke_max", 0, 0)))
        ke_mean_max = max(ke_mean_max, float(lmp.extract_compute("ke_total", 0, 0)) / run.n_grains)
    stress_after = _stress(lmp)
    scalars = {"deck_pressure": deck_pressure, "cycles": cycles, "fmax": fmax_final, "ke_max": ke_max,
               "ke_mean_max": ke_mean_max, "version": str(lmp.version()),
               "wall_seconds": time.perf_counter() - start,
               "world_size": int(lmp.extract_setting("world_size"))}
    arrays = {"positions": positions, "radius": radius, "masses": masses, "types": types, "walls": walls,
              "box_lo": boxlo, "box_hi": boxhi, "stress_lammps": stress_lammps, "stress_after": stress_after}
    return scalars, arrays


def _drive(job_file: str) -> int:
    """The driver's entry on each MPI rank (``python -m grainsound.packing.protocol job.json``).

    Runs :func:`_protocol` in the job's folder; rank 0 alone writes the outcome (or the failure)
    and prints the progress lines, which :func:`build_packing` reads.  Returns the exit code.
    """
    job = json.loads(Path(job_file).read_text())
    run = spec_from_dict(PackingRun, job["run"])
    lmp = lammps_shim.new_instance(["-screen", "none", "-nocite", "-log", layout.LAMMPS_LOG])
    rank = int(lmp.extract_setting("world_rank"))

    def say(line: str) -> None:
        if rank == 0:
            print(line, flush=True)

    code = 0
    try:
        scalars, arrays = _protocol(lmp, run, job["ftol"], job["loose_ftol"], say)
        if rank == 0:
            np.savez(OUTCOME_ARRAYS, **arrays)
            atomic_write_text(OUTCOME_JSON, json.dumps(scalars))  # last: its presence means success
    except Exception as exc:  # noqa: BLE001 - handed to build_packing, which raises it again
        code = 1
        if rank == 0:
            atomic_write_text(FAILURE_JSON, json.dumps({"kind": type(exc).__name__, "message": str(exc)}))
    finally:
        lmp.close()
        lmp.finalize()
    return code


def _int_array(values: np.ndarray):
    values = np.ascontiguousarray(values, dtype=np.int32)
    return (ctypes.c_int * len(values))(*values.tolist())


if __name__ == "__main__":
    sys.exit(_drive(sys.argv[1]))
