"""The one results schema: per-run HDF5 files and the sweep's ``summary.csv``.

A run file (``results/<name>/runs/<run_id>/result.h5``) holds::

    /            attrs  schema, complete (set last), run_id, system, dimension, mode
    /provenance  attrs  grainsound_version, git_commit, git_dirty, lammps_version, python, created_utc
    /parameters  attrs  every run parameter (and ``json``: all of them)
    /plan        attrs  dt_hat, steps_per_period, n_steps, sample_start, sample_every, ...
    /deck               the concrete LAMMPS deck that ran (text)
    /signal      time (n_frames,), displacement (n_frames, n_grains), x0 (n_grains,)  float64
    /fit         attrs  k_hat, alpha_hat, c_hat, n_fit, residuals, status, ...
    /fit/profile        per-grain amplitude, phase, used mask, diagnostics
    /theory      attrs  exact lattice, continuum and time-discrete (Verlet) k̂, α̂
    /health      attrs  energy balance (W, D, K, Ũ, residual, ok), finite_ok, contacts_opened, valid
    /run         attrs  wall_seconds, atom_steps_per_second, ...

``summary.csv`` is deterministic: same config and code give the same bytes.
Timings live in ``timings.csv`` (:data:`TIMING_COLUMNS`).  A run whose health is
not ``valid`` keeps its row, flagged; a non-finite run has NaN for every fitted
value and ``fit_status`` starting with ``invalid``.

Files are written under a temporary name and renamed; ``complete`` is set
just before closing, so a file without it (interrupted write, truncated copy)
is refused by :func:`load_run` with :class:`IncompleteResult`.  Reading needs
only h5py and numpy, never LAMMPS.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import math
import os
import platform
import subprocess
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import h5py
import numpy as np

from analysis.chain_fit import WaveFit
from analysis.signals import ChainSignal

__all__ = ["SCHEMA", "SUMMARY_COLUMNS", "TIMING_COLUMNS", "timing_row", "is_complete", "IncompleteResult",
           "RunResult", "write_run", "load_run",
           "PACKING_SCHEMA", "PACKING_COLUMNS", "PackingResult", "write_packing", "load_packing", "read_packing_parameters", "packing_row",
           "summary_row", "provenance", "atomic_write_csv",
           "WAVES_SCHEMA", "WAVES_COLUMNS", "WAVES_TIMING_COLUMNS", "WavesResult", "write_waves_run", "load_waves_run",
           "waves_row", "waves_timing_row", "WAVES_BY_PRESSURE_COLUMNS", "waves_by_pressure"]

SCHEMA = "grainsound.run/1"

#: Columns of summary.csv, in order.  "theory" is the exact lattice value for a chain.
SUMMARY_COLUMNS = [
    "run_id", "system", "engine", "dimension", "mode", "omega_hat", "gamma_hat", "omega_gamma", "pressure", "seed",
    "n_grains", "k_hat", "alpha_hat", "c_hat", "k_hat_theory", "alpha_hat_theory", "c_hat_theory",
    "k_hat_continuum", "alpha_hat_continuum", "k_rel_err", "alpha_rel_err", "n_fit", "j_first", "j_last",
    "k_residual", "alpha_residual", "k_stderr", "alpha_stderr", "group_speed_hat", "alpha_hat_spectral",
    "dt_hat", "integrator_error", "fit_status", "energy_residual", "energy_ok", "finite_ok", "contacts_opened",
    "valid", "grainsound_version", "git_commit", "lammps_version",
]

#: Columns of timings.csv (wall-clock numbers, not reproducible, kept out of summary.csv).
TIMING_COLUMNS = ["run_id", "mode", "omega_hat", "gamma_hat", "n_grains", "n_steps", "wall_seconds",
                  "loop_seconds", "atom_steps_per_second"]

#: Summary values that are NaN for a run whose signal or fit is not finite.
FITTED_COLUMNS = ["k_hat", "alpha_hat", "c_hat", "k_rel_err", "alpha_rel_err", "k_residual", "alpha_residual",
                  "k_stderr", "alpha_stderr", "group_speed_hat", "alpha_hat_spectral"]


class IncompleteResult(RuntimeError):
    """A result file is missing, truncated, corrupted or was never marked complete."""


def _git(*args: str) -> str:
    root = Path(__file__).resolve().parent.parent
    try:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10,
                              check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _package_version() -> str:
    """The installed grainsound distribution's version (analysis never imports grainsound)."""
    try:
        return metadata.version("grainsound")
    except metadata.PackageNotFoundError:
        return "unknown"


def provenance(lammps_version: str = "") -> dict:
    """Versions and git state recorded with every result."""
    return {
        "grainsound_version": _package_version(),
        "git_commit": _git("rev-parse", "HEAD") or "unknown",
        "git_dirty": bool(_git("status", "--porcelain", "--untracked-files=no")),
        "lammps_version": lammps_version,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "h5py": h5py.__version__,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


def _set_attrs(group, mapping: dict) -> None:
    for key, value in mapping.items():
        if value is None:
            value = "None"
        elif isinstance(value, dict):
            value = json.dumps(value, sort_keys=True)
        group.attrs[key] = value


def _write_arrays(group, arrays: dict) -> None:
    """One dataset per entry of ``arrays`` (as numpy arrays)."""
    for key, value in arrays.items():
        group.create_dataset(key, data=np.asarray(value))


def _write_attr_groups(h5, **groups: dict) -> None:
    """One group of scalar attributes per keyword (``theory=…, health=…, run=…``)."""
    for name, mapping in groups.items():
        _set_attrs(h5.create_group(name), mapping or {})


@contextlib.contextmanager
def _atomic_result(path: Path, schema: str):
    """Open ``.<name>.tmp-<pid>`` for writing with ``schema`` and ``complete = False``; on a clean
    exit set ``complete = True`` last, close, and rename onto ``path`` (else remove the temporary)."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with h5py.File(tmp, "w") as h5:
            h5.attrs["schema"] = schema
            h5.attrs["complete"] = False
            yield h5
            h5.flush()
            h5.attrs["complete"] = True
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_run(path: str | Path, *, signal: ChainSignal, fit: WaveFit, parameters: dict, plan: dict,
              deck_text: str, theory: dict, run_info: dict, prov: dict, health: dict | None = None) -> Path:
    """Write one run's result atomically and mark it complete last."""
    path = Path(path)
    with _atomic_result(path, SCHEMA) as h5:
        h5.attrs["run_id"] = parameters["run_id"]
        h5.attrs["system"] = "chain"
        h5.attrs["dimension"] = 1
        h5.attrs["mode"] = parameters["mode"]
        _set_attrs(h5.create_group("provenance"), prov)
        par = h5.create_group("parameters")
        _set_attrs(par, parameters)
        par.attrs["json"] = json.dumps(parameters, sort_keys=True)
        _set_attrs(h5.create_group("plan"), plan)
        h5.create_dataset("deck", data=deck_text, dtype=h5py.string_dtype())
        sig = h5.create_group("signal")
        opts = {"compression": "gzip", "shuffle": True}
        sig.create_dataset("time", data=signal.time, **opts)
        sig.create_dataset("displacement", data=signal.displacement, **opts)
        sig.create_dataset("x0", data=signal.x0, **opts)
        sig.attrs.update({"spacing": signal.spacing, "duration": signal.duration})
        grp = h5.create_group("fit")
        _set_attrs(grp, fit.scalars())
        _write_arrays(grp.create_group("profile"), fit.profile)
        _write_attr_groups(h5, theory=theory, health=health, run=run_info)
    return path


@dataclass
class RunResult:
    """A loaded run: scalars as dicts, arrays loaded on access."""

    path: Path
    parameters: dict
    plan: dict
    fit: dict
    theory: dict
    run: dict
    provenance: dict
    deck: str
    health: dict

    def signal(self) -> ChainSignal:
        """The stored displacement signal (float64); a linear-engine run has none (see :meth:`snapshot`)."""
        if self.engine == "linear":
            raise ValueError(f"{self.path}: a linear-engine run has no time signal; use snapshot() or the "
                             "complex amplitudes in /response")
        with h5py.File(self.path, "r") as h5:
            sig = h5["signal"]
            return ChainSignal(time=sig["time"][()], displacement=sig["displacement"][()],
                               x0=sig["x0"][()], spacing=float(sig.attrs["spacing"]),
                               omega_hat=self.parameters["omega_hat"], gamma_hat=self.parameters["gamma_hat"],
                               mode=self.parameters["mode"], duration=float(sig.attrs["duration"]))

    def snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """(rest position x₀, displacement u) at one instant: the last recorded frame, or for the
        linear engine the steady state Re(û) at t̂ = 0 (both in d)."""
        if self.engine == "linear":
            with h5py.File(self.path, "r") as h5:
                z = h5["response/amplitude"][()]
                return h5["response/x0"][()], self.parameters["amplitude"] * z.real
        sig = self.signal()
        return sig.x0, sig.displacement[-1]

    @property
    def engine(self) -> str:
        """``lammps`` (a simulated signal) or ``linear`` (the frequency-domain solve)."""
        return self.parameters.get("engine", "lammps")

    def profile(self) -> dict:
        """Per-grain fit profile arrays (amplitude, phase, used, ...)."""
        with h5py.File(self.path, "r") as h5:
            return {key: ds[()] for key, ds in h5["fit/profile"].items()}


def _attrs(group) -> dict:
    out = {}
    for key, value in group.attrs.items():
        if isinstance(value, bytes):
            value = value.decode()
        if isinstance(value, np.generic):
            value = value.item()
        out[key] = value
    return out


@contextlib.contextmanager
def _refuse_unreadable(path: Path, what: str):
    """Turn any read error of an HDF5 file into :class:`IncompleteResult` (never half-read it)."""
    try:
        yield
    except IncompleteResult:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise IncompleteResult(f"{path}: unreadable or corrupted {what} ({exc})") from exc


def load_run(path: str | Path) -> RunResult:
    """Open a run file, refusing incomplete or corrupted ones.

    Raises
    ------
    IncompleteResult
        If the file is missing, unreadable, of another schema or not marked complete.
    """
    path = Path(path)
    with _refuse_unreadable(path, "result"):
        with h5py.File(path, "r") as h5:
            schema = h5.attrs.get("schema")
            if schema not in (SCHEMA, LINEAR_SCHEMA) or not bool(h5.attrs.get("complete", False)):
                raise IncompleteResult(f"{path}: not a complete {SCHEMA} or {LINEAR_SCHEMA} file")
            parameters = json.loads(h5["parameters"].attrs["json"])
            deck = h5["deck"][()] if "deck" in h5 else ""
            deck = deck.decode() if isinstance(deck, bytes) else deck
            result = RunResult(path=path, parameters=parameters, plan=_attrs(h5["plan"]),
                               fit=_attrs(h5["fit"]), theory=_attrs(h5["theory"]), run=_attrs(h5["run"]),
                               provenance=_attrs(h5["provenance"]), deck=deck,
                               health=_attrs(h5["health"]) if "health" in h5 else {})
            # touch the data to detect truncation
            _ = h5["signal/displacement" if schema == SCHEMA else "response/amplitude"].shape
    return result


# Linear engine (``engine: linear``): the frequency-domain solve of the same chain.  A linear run
# file has the run file's groups except /signal and /deck, plus::
#
#     /response    x0 (rest positions, d), amplitude (complex û per grain, per unit drive amplitude)
#
# /plan holds dt_hat = NaN (continuous time) and integrator_error = 0; /run the solve's wall time
# and residual; /health the solve's energy balance.  load_run reads both schemas into RunResult.
LINEAR_SCHEMA = "grainsound.linear/1"


def write_linear_run(path: str | Path, *, x0, amplitude, fit: WaveFit, parameters: dict, plan: dict,
                     theory: dict, run_info: dict, prov: dict, health: dict) -> Path:
    """Write a linear-engine chain result atomically (``complete`` set last)."""
    path = Path(path)
    with _atomic_result(path, LINEAR_SCHEMA) as h5:
        h5.attrs["run_id"] = parameters["run_id"]
        h5.attrs["system"] = "chain"
        h5.attrs["mode"] = parameters["mode"]
        h5.create_group("parameters").attrs["json"] = json.dumps(parameters, sort_keys=True)
        _set_attrs(h5.create_group("plan"), plan)
        _set_attrs(h5.create_group("provenance"), prov)
        resp = h5.create_group("response")
        resp.create_dataset("x0", data=np.asarray(x0, dtype=np.float64))
        resp.create_dataset("amplitude", data=np.asarray(amplitude, dtype=np.complex128))
        grp = h5.create_group("fit")
        _set_attrs(grp, fit.scalars())
        _write_arrays(grp.create_group("profile"), fit.profile)
        _write_attr_groups(h5, theory=theory, health=health, run=run_info)
    return path


def summary_row(result: RunResult) -> dict:
    """One summary.csv row for a loaded run."""
    p, f, th = result.parameters, result.fit, result.theory

    def rel(measured, exact):
        return measured / exact - 1.0 if exact and math.isfinite(measured) else math.nan

    row = {
        "run_id": p["run_id"], "system": "chain", "engine": p.get("engine", "lammps"), "dimension": 1,
        "mode": p["mode"],
        "omega_hat": p["omega_hat"], "gamma_hat": p["gamma_hat"], "omega_gamma": p["omega_hat"] * p["gamma_hat"],
        "pressure": math.nan, "seed": 0, "n_grains": int(result.plan.get("n_grains", 0) or p["n_grains"]),
        "k_hat": f["k_hat"], "alpha_hat": f["alpha_hat"], "c_hat": f["c_hat"],
        "k_hat_theory": th["k_hat_lattice"], "alpha_hat_theory": th["alpha_hat_lattice"],
        "c_hat_theory": p["omega_hat"] / th["k_hat_lattice"],
        "k_hat_continuum": th["k_hat_continuum"], "alpha_hat_continuum": th["alpha_hat_continuum"],
        "k_rel_err": rel(f["k_hat"], th["k_hat_lattice"]),
        "alpha_rel_err": rel(f["alpha_hat"], th["alpha_hat_lattice"]),
        "n_fit": f["n_fit"], "j_first": f["j_first"], "j_last": f["j_last"],
        "k_residual": f["k_residual"], "alpha_residual": f["alpha_residual"],
        "k_stderr": f["k_stderr"], "alpha_stderr": f["alpha_stderr"],
        "group_speed_hat": f["group_speed_hat"], "alpha_hat_spectral": f["alpha_hat_spectral"],
        "dt_hat": result.plan["dt_hat"], "integrator_error": result.plan["integrator_error"],
        "fit_status": f["status"],
    }
    h = result.health
    finite = bool(h.get("finite_ok", False))
    row.update({
        "energy_residual": h.get("energy_residual", math.nan), "energy_ok": bool(h.get("energy_ok", False)),
        "finite_ok": finite, "contacts_opened": int(h.get("contacts_opened", -1)),
        "valid": bool(h.get("valid", False)),
        "grainsound_version": result.provenance.get("grainsound_version", ""),
        "git_commit": result.provenance.get("git_commit", ""),
        "lammps_version": result.provenance.get("lammps_version", ""),
    })
    if not finite:  # nothing of a non-finite run may look like a measurement
        row.update({key: math.nan for key in FITTED_COLUMNS})
        if not str(row["fit_status"]).startswith("invalid"):
            row["fit_status"] = f"invalid: non-finite ({row['fit_status']})"
    return {key: row[key] for key in SUMMARY_COLUMNS}


def timing_row(result: RunResult) -> dict:
    """One timings.csv row for a loaded run."""
    p, r = result.parameters, result.run
    row = {"run_id": p["run_id"], "mode": p["mode"], "omega_hat": p["omega_hat"], "gamma_hat": p["gamma_hat"],
           "n_grains": int(result.plan.get("n_grains", 0) or p["n_grains"]), "n_steps": r.get("n_steps", -1),
           "wall_seconds": r.get("wall_seconds", math.nan), "loop_seconds": r.get("loop_seconds", math.nan),
           "atom_steps_per_second": r.get("atom_steps_per_second", math.nan)}
    return {key: row[key] for key in TIMING_COLUMNS}


def is_complete(path: str | Path) -> bool:
    """True if ``path`` is a readable, complete run or packing file (of either schema)."""
    for loader in (load_run, load_packing, load_waves_run):
        try:
            loader(path)
        except IncompleteResult:
            continue
        return True
    return False


def atomic_write_csv(frame, path: str | Path) -> None:
    """Write a DataFrame to CSV through a temporary file and a rename (17 significant digits)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    frame.to_csv(tmp, index=False, float_format="%.17g")
    os.replace(tmp, path)


# ----------------------------------------------------------------------------------------
# Packings (system: packing).  A packing file (results/<name>/packings/<id>/packing.h5)::
#
#     /            attrs  schema "grainsound.packing/1", complete (set last), run_id, system, dimension
#     /provenance  attrs  as for runs
#     /parameters  attrs  every packing parameter (and ``json``)
#     /box         lo (D,), lengths (D,); attrs periodic ("x y" / "x y z" at packing time)
#     /grains      positions (N, D), diameters, masses, types, walls (-1/0/+1), rattler, net_force (N, D)
#     /contacts    pairs (n_c, 2) 0-based, force, overlap, normal (n_c, D)
#     /stats       attrs  phi, pressure, pressure_periodic, pressure_rms_overlap, z, z_no_rattlers, ...
#     /stress      virial stress (D, D) from the contacts; attrs lammps (6 components) and after_check
#     /check       attrs  ke_max_per_grain, ke_mean_per_grain_max, check_time, pressure_after_check
#     /protocol    attrs  cycles (json), wall_seconds, mpi_ranks; datasets with the rendered decks
# ----------------------------------------------------------------------------------------

PACKING_SCHEMA = "grainsound.packing/1"

#: Columns of packings.csv, in order (deterministic: no timings, which live in the benchmarks).
PACKING_COLUMNS = [
    "run_id", "dimension", "n_grains", "pressure_target", "pressure", "seed", "phi", "z", "z_no_rattlers",
    "rattler_fraction", "max_force_residual", "pressure_periodic", "pressure_after_check",
    "pressure_rms_overlap", "diagonal_spread", "shear_stress_max", "principal_anisotropy", "ke_per_grain", "ke_max_per_grain", "n_contacts", "n_cycles",
    "mean_contact_force", "box_x", "box_y", "box_z", "n_wall_grains",
]


def write_packing(path: str | Path, *, parameters: dict, positions, diameters, masses, types, walls,
                  box_lo, box_lengths, stats, network, rattlers, net_force, stress_lammps,
                  stress_after_check, check: dict, protocol: dict, decks: dict, prov: dict) -> Path:
    """Write one packing atomically and mark it complete last."""
    path = Path(path)
    dim = int(parameters["dimension"])
    with _atomic_result(path, PACKING_SCHEMA) as h5:
        h5.attrs["run_id"] = parameters["run_id"]
        h5.attrs["system"] = "packing"
        h5.attrs["dimension"] = dim
        _set_attrs(h5.create_group("provenance"), prov)
        par = h5.create_group("parameters")
        _set_attrs(par, parameters)
        par.attrs["json"] = json.dumps(parameters, sort_keys=True)
        box = h5.create_group("box")
        box.create_dataset("lo", data=np.asarray(box_lo, float))
        box.create_dataset("lengths", data=np.asarray(box_lengths, float))
        box.attrs["periodic"] = " ".join("xyz"[:dim])
        grains = h5.create_group("grains")
        for key, value in (("positions", positions), ("diameters", diameters), ("masses", masses),
                           ("types", types), ("walls", walls), ("rattler", rattlers), ("net_force", net_force)):
            grains.create_dataset(key, data=np.asarray(value))
        contacts = h5.create_group("contacts")
        for key in ("pairs", "force", "overlap", "normal"):
            contacts.create_dataset(key, data=np.asarray(getattr(network, key)))
        st = h5.create_group("stats")
        for key, value in vars(stats).items():
            if key != "stress":
                st.attrs[key] = value
        stress = h5.create_dataset("stress", data=np.asarray(stats.stress))
        stress.attrs["lammps"] = np.asarray(stress_lammps, float)
        stress.attrs["after_check"] = np.asarray(stress_after_check, float)
        _set_attrs(h5.create_group("check"), check)
        proto = h5.create_group("protocol")
        _set_attrs(proto, protocol)
        for name, text in decks.items():
            proto.create_dataset(name, data=text)
    return path


@dataclass
class PackingResult:
    """A loaded packing: scalars as dicts, arrays as numpy arrays."""

    path: Path
    parameters: dict
    stats: dict
    check: dict
    protocol: dict
    provenance: dict
    box_lo: np.ndarray
    box_lengths: np.ndarray
    grains: dict
    contacts: dict
    stress: np.ndarray

    @property
    def dimension(self) -> int:
        return int(self.parameters["dimension"])


def load_packing(path: str | Path) -> PackingResult:
    """Open a packing file, refusing incomplete or corrupted ones (:class:`IncompleteResult`)."""
    path = Path(path)
    with _refuse_unreadable(path, "packing"):
        with h5py.File(path, "r") as h5:
            if h5.attrs.get("schema") != PACKING_SCHEMA or not bool(h5.attrs.get("complete", False)):
                raise IncompleteResult(f"{path}: not a complete {PACKING_SCHEMA} file")
            result = PackingResult(
                path=path, parameters=json.loads(h5["parameters"].attrs["json"]), stats=_attrs(h5["stats"]),
                check=_attrs(h5["check"]), protocol=_attrs(h5["protocol"]), provenance=_attrs(h5["provenance"]),
                box_lo=h5["box/lo"][()], box_lengths=h5["box/lengths"][()],
                grains={key: ds[()] for key, ds in h5["grains"].items()},
                contacts={key: ds[()] for key, ds in h5["contacts"].items()},
                stress=h5["stress"][()])
    return result


def read_packing_parameters(path: str | Path) -> dict:
    """The ``parameters`` of a complete packing file only (its identity), without loading its arrays.

    Raises :class:`IncompleteResult` for an incomplete, corrupted or foreign file, as :func:`load_packing`.
    """
    path = Path(path)
    with _refuse_unreadable(path, "packing"):
        with h5py.File(path, "r") as h5:
            if h5.attrs.get("schema") != PACKING_SCHEMA or not bool(h5.attrs.get("complete", False)):
                raise IncompleteResult(f"{path}: not a complete {PACKING_SCHEMA} file")
            return json.loads(h5["parameters"].attrs["json"])


def packing_row(result: PackingResult) -> dict:
    """One packings.csv row for a loaded packing."""
    p, s, c = result.parameters, result.stats, result.check
    dim = result.dimension
    diag = np.diag(result.stress)
    lengths = list(result.box_lengths) + [math.nan] * (3 - dim)
    row = {
        "run_id": p["run_id"], "dimension": dim, "n_grains": p["n_grains"],
        "pressure_target": p["pressure_target"], "pressure": s["pressure"], "seed": p["seed"],
        "phi": s["phi"], "z": s["z"], "z_no_rattlers": s["z_no_rattlers"],
        "rattler_fraction": s["rattler_fraction"], "max_force_residual": s["max_force_residual"],
        "pressure_periodic": s["pressure_periodic"], "pressure_after_check": c["pressure_after_check"],
        "pressure_rms_overlap": s["pressure_rms_overlap"],
        "diagonal_spread": float((diag.max() - diag.min()) / diag.mean()),
        # the shear components are not controlled: their size is the finite-N fluctuation
        "shear_stress_max": float(np.abs(result.stress - np.diag(diag)).max() / diag.mean()),
        "principal_anisotropy": float(np.ptp(np.linalg.eigvalsh(result.stress)) / diag.mean()),
        "ke_per_grain": c["ke_mean_per_grain_max"], "ke_max_per_grain": c["ke_max_per_grain"],
        "n_contacts": s["n_contacts"],
        "n_cycles": len(json.loads(result.protocol["cycles"])),
        "mean_contact_force": s["mean_contact_force"],
        "box_x": lengths[0], "box_y": lengths[1], "box_z": lengths[2],
        "n_wall_grains": int(np.count_nonzero(result.grains["walls"])),
    }
    return {key: row[key] for key in PACKING_COLUMNS}


# ----------------------------------------------------------------------------------------
# Wave runs through packings (system: waves).  A run file
# (results/<name>/waves/<run_id>/result.h5)::
#
#     /            attrs  schema "grainsound.waves/1", complete (set last), run_id, system, dimension,
#                         engine, mode
#     /provenance  attrs  as for runs
#     /parameters  attrs  every run parameter (and ``json``)
#     /plan        attrs  timestep, schedule, the packing's bounds (packing_mu_max, packing_c_max, ...)
#     /deck               the concrete deck that ran (text)
#     /packing     attrs  packing_h5 (relative to the results folder), packing_id, pressure, z, phi, ...
#     /signal      time (n_frames,), displacement (n_frames, N) float64 of every grain
#     /grains      x0, walls, rattler, amplitude_real/imag (lock-in Z), unsteadiness, snr, used
#     /fit         attrs  k_hat(_err), alpha_hat(_err), c_hat(_err), fit_x_min/max, n_fit, n_slabs,
#                         reliable, reliability (the reason), window limits
#     /fit/slabs          per slab x, log_amplitude, phase (unwrapped), count, used
#     /theory      attrs  a reference, if the packing has one (the square lattice: the chain's q̂)
#     /health      attrs  finite_ok, contacts_changed (all grains), contacts_changed_backbone, contacts_ok, valid
#     /run         attrs  wall_seconds, atom_steps_per_second, ...
# ----------------------------------------------------------------------------------------

WAVES_SCHEMA = "grainsound.waves/1"

#: Columns of a waves sweep's summary.csv, in order.
WAVES_COLUMNS = [
    "run_id", "system", "dimension", "engine", "network", "mode", "omega_hat", "gamma_hat", "omega_gamma", "pressure",
    "pressure_measured", "seed", "packing_id", "packing_h5", "n_grains", "amplitude", "absorber_length",
    "k_hat", "k_hat_err", "alpha_hat", "alpha_hat_err", "c_hat", "c_hat_err", "c_L_hat", "fit_x_min", "fit_x_max",
    "n_fit", "n_slabs", "k_residual", "alpha_residual", "reliable", "reliability", "dt_hat", "integrator_error",
    "duration", "finite_ok", "contacts_changed", "contacts_changed_backbone", "contacts_closed_backbone",
    "contacts_ok", "power_in", "energy_residual", "energy_ok", "valid", "grainsound_version", "git_commit", "lammps_version",
]

#: Columns of a waves sweep's timings.csv.
WAVES_TIMING_COLUMNS = ["run_id", "omega_hat", "gamma_hat", "pressure", "seed", "n_grains", "n_steps",
                        "wall_seconds", "loop_seconds", "atom_steps_per_second"]

#: Fitted values that are NaN for a run that is not finite.
WAVES_FITTED = ["k_hat", "k_hat_err", "alpha_hat", "alpha_hat_err", "c_hat", "c_hat_err", "k_residual",
                "alpha_residual"]


def write_waves_run(path: str | Path, *, parameters: dict, plan: dict, deck_text: str, packing: dict,
                    time, displacement, grains: dict, fit: dict, slabs: dict, theory: dict, health: dict,
                    run_info: dict, prov: dict) -> Path:
    """Write one waves run atomically and mark it complete last."""
    path = Path(path)
    opts = {"compression": "gzip", "shuffle": True}
    with _atomic_result(path, WAVES_SCHEMA) as h5:
        h5.attrs["run_id"] = parameters["run_id"]
        h5.attrs["system"] = "waves"
        h5.attrs["dimension"] = int(parameters["dimension"])
        h5.attrs["engine"] = parameters["engine"]
        h5.attrs["mode"] = parameters["mode"]
        _set_attrs(h5.create_group("provenance"), prov)
        par = h5.create_group("parameters")
        _set_attrs(par, parameters)
        par.attrs["json"] = json.dumps(parameters, sort_keys=True)
        _set_attrs(h5.create_group("plan"), plan)
        h5.create_dataset("deck", data=deck_text, dtype=h5py.string_dtype())
        _set_attrs(h5.create_group("packing"), packing)
        sig = h5.create_group("signal")
        sig.create_dataset("time", data=np.asarray(time, float), **opts)
        sig.create_dataset("displacement", data=np.asarray(displacement, float), **opts)
        _write_arrays(h5.create_group("grains"), grains)
        fgrp = h5.create_group("fit")
        _set_attrs(fgrp, fit)
        _write_arrays(fgrp.create_group("slabs"), slabs)
        _write_attr_groups(h5, theory=theory, health=health, run=run_info)
    return path


@dataclass
class WavesResult:
    """A loaded waves run: scalars as dicts, arrays loaded on access."""

    path: Path
    parameters: dict
    plan: dict
    packing: dict
    fit: dict
    theory: dict
    health: dict
    run: dict
    provenance: dict

    def grains(self) -> dict:
        """Per-grain arrays; ``amplitude`` is the complex lock-in Z."""
        with h5py.File(self.path, "r") as h5:
            out = {key: ds[()] for key, ds in h5["grains"].items()}
        out["amplitude"] = out["amplitude_real"] + 1j * out["amplitude_imag"]
        return out

    def slabs(self) -> dict:
        with h5py.File(self.path, "r") as h5:
            return {key: ds[()] for key, ds in h5["fit/slabs"].items()}

    def signal(self) -> tuple[np.ndarray, np.ndarray]:
        """(time, displacement) of every grain, float64."""
        with h5py.File(self.path, "r") as h5:
            return h5["signal/time"][()], h5["signal/displacement"][()]


def load_waves_run(path: str | Path) -> WavesResult:
    """Open a waves run file, refusing incomplete or corrupted ones (:class:`IncompleteResult`)."""
    path = Path(path)
    with _refuse_unreadable(path, "waves result"):
        with h5py.File(path, "r") as h5:
            if h5.attrs.get("schema") != WAVES_SCHEMA or not bool(h5.attrs.get("complete", False)):
                raise IncompleteResult(f"{path}: not a complete {WAVES_SCHEMA} file")
            result = WavesResult(path=path, parameters=json.loads(h5["parameters"].attrs["json"]),
                                 plan=_attrs(h5["plan"]), packing=_attrs(h5["packing"]), fit=_attrs(h5["fit"]),
                                 theory=_attrs(h5["theory"]), health=_attrs(h5["health"]), run=_attrs(h5["run"]),
                                 provenance=_attrs(h5["provenance"]))
            _ = h5["signal/displacement"].shape  # touch the data to detect truncation
    return result


def waves_row(result: WavesResult) -> dict:
    """One summary.csv row of a waves sweep."""
    p, f, h, pk = result.parameters, result.fit, result.health, result.packing
    finite = bool(h.get("finite_ok", False))
    row = {
        "run_id": p["run_id"], "system": "waves", "dimension": p["dimension"], "engine": p["engine"],
        "network": p.get("network", "contacts"), "mode": p["mode"], "omega_hat": p["omega_hat"], "gamma_hat": p["gamma_hat"],
        "omega_gamma": p["omega_hat"] * p["gamma_hat"], "pressure": p["pressure"],
        "pressure_measured": pk.get("pressure", math.nan), "seed": p["seed"], "packing_id": p["packing_id"],
        "packing_h5": pk.get("packing_h5", ""), "n_grains": pk.get("n_grains", -1), "amplitude": p["amplitude"],
        "absorber_length": p["absorber_length"], "c_L_hat": pk.get("c_L_hat", math.nan),
        **{key: f.get(key, math.nan) for key in ("k_hat", "k_hat_err", "alpha_hat", "alpha_hat_err", "c_hat",
                                                  "c_hat_err", "fit_x_min", "fit_x_max", "k_residual",
                                                  "alpha_residual")},
        "n_fit": f.get("n_fit", 0), "n_slabs": f.get("n_slabs", 0),
        "reliable": bool(f.get("reliable", False)) and bool(h.get("valid", False)),
        "reliability": f.get("reliability", "") if bool(h.get("valid", False)) else
        f"invalid run ({h.get('reason', 'health')}); fit: {f.get('reliability', '')}",
        "dt_hat": result.plan["dt_hat"], "integrator_error": result.plan["integrator_error"],
        "duration": result.plan["duration"], "finite_ok": finite,
        "contacts_changed": int(h.get("contacts_changed", -1)),
        "contacts_changed_backbone": int(h.get("contacts_changed_backbone", -1)),
        "contacts_closed_backbone": int(h.get("contacts_closed_backbone", 0)),
        "power_in": h.get("power_in", math.nan), "energy_residual": h.get("energy_residual", math.nan),
        "energy_ok": bool(h.get("energy_ok", False)),
        "contacts_ok": bool(h.get("contacts_ok", False)), "valid": bool(h.get("valid", False)),
        "grainsound_version": result.provenance.get("grainsound_version", ""),
        "git_commit": result.provenance.get("git_commit", ""),
        "lammps_version": result.provenance.get("lammps_version", ""),
    }
    if not finite:
        row.update({key: math.nan for key in WAVES_FITTED})
    return {key: row[key] for key in WAVES_COLUMNS}


def waves_timing_row(result: WavesResult) -> dict:
    """One timings.csv row of a waves sweep."""
    p, r = result.parameters, result.run
    row = {"run_id": p["run_id"], "omega_hat": p["omega_hat"], "gamma_hat": p["gamma_hat"], "pressure": p["pressure"],
           "seed": p["seed"], "n_grains": result.packing.get("n_grains", -1), "n_steps": r.get("n_steps", -1),
           "wall_seconds": r.get("wall_seconds", math.nan), "loop_seconds": r.get("loop_seconds", math.nan),
           "atom_steps_per_second": r.get("atom_steps_per_second", math.nan)}
    return {key: row[key] for key in WAVES_TIMING_COLUMNS}


#: Columns of a waves sweep's waves_by_pressure.csv (one row per dimension, engine, P̂, ω̂, γ̂).
WAVES_BY_PRESSURE_COLUMNS = [
    "dimension", "engine", "pressure", "omega_hat", "gamma_hat", "omega_gamma", "n_seeds", "n_reliable", "reliable",
    "k_hat", "k_hat_std", "alpha_hat", "alpha_hat_std", "c_hat", "c_hat_std", "c_L_hat", "c_L_hat_std",
    "c_over_cL", "c_over_cL_std", "k_hat_err_mean", "alpha_hat_err_mean", "seeds_unreliable",
]


def waves_by_pressure(summary) -> "pd.DataFrame":
    """Mean ± std over seeds of a waves ``summary.csv``, per (dimension, engine, P̂, ω̂, γ̂).

    Means and sample standard deviations (ddof = 1; NaN for one seed) are over the **reliable**
    seeds only (``reliable`` in the summary: the fit's criteria and a valid run); ``n_reliable``
    of ``n_seeds`` says how many, ``seeds_unreliable`` which were left out.  A row is
    ``reliable`` only if every seed is: a mean over the seeds that happened to fit would be biased
    towards the easy packings, so a partly reliable point is flagged as a whole (and drawn
    as flagged).  ``c_over_cL`` is the mean of the per-seed ĉ/c_L (each seed's own packing's c_L);
    ``k_hat_err_mean``, ``alpha_hat_err_mean`` the mean per-seed fit errors, to compare with the std.
    """
    import pandas as pd

    frame = summary.copy()
    frame["c_over_cL"] = frame["c_hat"] / frame["c_L_hat"]
    rows = []
    keys = ["dimension", "engine", "pressure", "omega_hat", "gamma_hat"]
    for key, group in frame.groupby(keys, sort=True):
        good = group[group["reliable"].astype(bool)]
        row = dict(zip(keys, key))
        row.update({"omega_gamma": row["omega_hat"] * row["gamma_hat"], "n_seeds": int(len(group)),
                    "n_reliable": int(len(good)), "reliable": bool(len(good) == len(group) and len(group) > 0),
                    "seeds_unreliable": " ".join(str(int(s)) for s in sorted(set(group["seed"]) - set(good["seed"])))})
        for col in ("k_hat", "alpha_hat", "c_hat", "c_L_hat", "c_over_cL"):
            values = good[col].to_numpy(float)
            row[col] = float(values.mean()) if len(values) else math.nan
            row[f"{col}_std"] = float(values.std(ddof=1)) if len(values) > 1 else math.nan
        row["k_hat_err_mean"] = float(good["k_hat_err"].mean()) if len(good) else math.nan
        row["alpha_hat_err_mean"] = float(good["alpha_hat_err"].mean()) if len(good) else math.nan
        rows.append(row)
    out = pd.DataFrame(rows, columns=WAVES_BY_PRESSURE_COLUMNS)
    return out.sort_values(["dimension", "engine", "pressure", "gamma_hat", "omega_hat"],
                           ascending=[True, True, False, True, True]).reset_index(drop=True)
