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

Every schema (chain, linear chain, packing, waves) is a :class:`Layout`, the one
description that the one writer (:func:`_write_result`) and the one loader
(:func:`_read_result`) follow; the public ``write_*``/``load_*`` functions only say
what goes where.  Files are written under a temporary name and renamed
(:mod:`analysis.atomic`); ``complete`` is set just before closing, so a file without
it (interrupted write, truncated copy) is refused by every loader with
:class:`IncompleteResult`.  Reading needs only h5py and numpy, never LAMMPS.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import math
import platform
import subprocess
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import h5py
import numpy as np

from analysis.atomic import atomic_path
from analysis.chain_fit import WaveFit
from analysis.packing import periodic_axes
from analysis.signals import ChainSignal

__all__ = ["SCHEMA", "SUMMARY_COLUMNS", "TIMING_COLUMNS", "timing_row", "is_complete", "IncompleteResult",
           "RunResult", "write_run", "load_run",
           "PACKING_SCHEMA", "PACKING_COLUMNS", "PackingResult", "write_packing", "load_packing", "read_packing_parameters", "packing_row",
           "packing_geometry",
           "summary_row", "provenance", "provenance_time",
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
        "created_utc": provenance_time(),
    }


def provenance_time() -> str:
    """The ``created_utc`` of :func:`provenance`: now, UTC, ISO 8601 to the second (for a job that
    writes several results with one provenance)."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _set_attrs(group, mapping: dict) -> None:
    for key, value in mapping.items():
        if value is None:
            value = "None"
        elif isinstance(value, dict):
            value = json.dumps(value, sort_keys=True)
        group.attrs[key] = value


@dataclass(frozen=True)
class Layout:
    """What one schema's file holds: the description the one writer and the one loader follow.

    Every file has the root attributes ``schema``, ``system`` and ``complete`` (set last) and a
    ``/parameters`` group whose ``json`` attribute holds every run parameter.  Group paths are
    relative to the root; ``""`` is the root itself.

    Attributes
    ----------
    schema : str
        The root ``schema`` attribute, with its version (``grainsound.run/1``).
    system : str
        The root ``system`` attribute.
    what : str
        What an error message calls the file (``waves result``).
    root : tuple of str
        The other root attributes (``run_id``, ``dimension``, ...).
    attributes : tuple of str
        Objects holding scalar attributes, each read into a dict on load (a dataset's path, such
        as ``stress``, gives its attributes).
    datasets : tuple of str
        Groups holding datasets (a ``str`` value becomes a UTF-8 string dataset).
    compressed : tuple of str
        Those of ``datasets`` stored with gzip and shuffle (the signals, the only large arrays).
    loaded : tuple of str
        Those of ``datasets`` read on load; the others are read on access by the result's methods.
    optional : tuple of str
        Those of ``attributes`` that older files may lack (read as ``{}``).
    parameter_attributes : bool
        ``/parameters`` also holds every parameter as an attribute of its own (not only ``json``).
    probe : str
        A dataset whose shape the loader reads, so that a truncated file is refused on load.
    """

    schema: str
    system: str
    what: str
    root: tuple[str, ...]
    attributes: tuple[str, ...]
    datasets: tuple[str, ...]
    compressed: tuple[str, ...] = ()
    loaded: tuple[str, ...] = ()
    optional: tuple[str, ...] = ()
    parameter_attributes: bool = True
    probe: str = ""


@contextlib.contextmanager
def _atomic_result(path: Path, schema: str):
    """An HDF5 file open at a temporary sibling of ``path`` with ``schema`` and ``complete = False``;
    on a clean exit ``complete = True`` is set last, the file closed and renamed onto ``path``
    (:func:`analysis.atomic.atomic_path`: on an error nothing is left)."""
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as h5:
            h5.attrs["schema"] = schema
            h5.attrs["complete"] = False
            yield h5
            h5.flush()
            h5.attrs["complete"] = True


def _write_result(path: str | Path, layout: Layout, parameters: dict, *, root: dict, attrs: dict[str, dict],
                  data: dict[str, dict]) -> Path:
    """Write one result file of ``layout`` atomically and mark it complete last.

    ``root`` gives the layout's root attributes, ``attrs`` the mapping of every attribute object
    and ``data`` the datasets (name → array or text) of every dataset group: exactly those the
    layout names, so that a writer cannot drift from its description.
    """
    for part, given, declared in (("root attributes", root, layout.root),
                                  ("attribute groups", attrs, layout.attributes),
                                  ("dataset groups", data, layout.datasets)):
        if set(given) != set(declared):
            raise ValueError(f"{layout.schema}: {part} {sorted(given)} are not the layout's {sorted(declared)}")
    path = Path(path)
    with _atomic_result(path, layout.schema) as h5:
        h5.attrs["system"] = layout.system
        _set_attrs(h5, root)
        par = h5.create_group("parameters")
        if layout.parameter_attributes:
            _set_attrs(par, parameters)
        par.attrs["json"] = json.dumps(parameters, sort_keys=True)
        for name, arrays in data.items():
            group = h5.require_group(name) if name else h5
            options = {"compression": "gzip", "shuffle": True} if name in layout.compressed else {}
            for key, value in arrays.items():
                if isinstance(value, str):
                    group.create_dataset(key, data=value, dtype=h5py.string_dtype())
                else:
                    group.create_dataset(key, data=np.asarray(value), **options)
        for name, mapping in attrs.items():
            _set_attrs(h5[name] if name in h5 else h5.create_group(name), mapping or {})
    return path


def _value(value):
    """An HDF5 scalar or array as Python reads it back: text decoded, numpy scalars as Python ones."""
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _datasets(path: Path, group: str) -> dict:
    """Every dataset of one group (``""``: the root) of an HDF5 file, read whole (text decoded)."""
    with h5py.File(path, "r") as h5:
        return _group_datasets(h5[group] if group else h5)


def _group_datasets(group) -> dict:
    return {key: _value(ds[()]) for key, ds in group.items() if isinstance(ds, h5py.Dataset)}


def _attrs(group) -> dict:
    return {key: _value(value) for key, value in group.attrs.items()}


@contextlib.contextmanager
def _refuse_unreadable(path: Path, what: str):
    """Turn any read error of an HDF5 file into :class:`IncompleteResult` (never half-read it)."""
    try:
        yield
    except IncompleteResult:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise IncompleteResult(f"{path}: unreadable or corrupted {what} ({exc})") from exc


@dataclass
class _Content:
    """What :func:`_read_result` found: the layout, the parameters, every attribute object as a dict
    and the datasets of the layout's ``loaded`` groups."""

    layout: Layout
    parameters: dict
    attrs: dict[str, dict]
    data: dict[str, dict]


def _read_result(path: str | Path, layouts: tuple[Layout, ...], arrays: bool = True) -> _Content:
    """Open a result file of one of ``layouts``, refusing incomplete or corrupted ones.

    Parameters
    ----------
    path : path
    layouts : tuple of Layout
        The schemas the caller reads (the file's ``schema`` attribute picks one).
    arrays : bool
        Read the layout's ``loaded`` datasets (False: the parameters and attributes only).

    Raises
    ------
    IncompleteResult
        If the file is missing, unreadable, of another schema or not marked complete.
    """
    path = Path(path)
    with _refuse_unreadable(path, layouts[0].what):
        with h5py.File(path, "r") as h5:
            schema = h5.attrs.get("schema")
            layout = next((layout for layout in layouts if layout.schema == schema), None)
            if layout is None or not bool(h5.attrs.get("complete", False)):
                raise IncompleteResult(f"{path}: not a complete {' or '.join(l.schema for l in layouts)} file")
            attrs = {name: _attrs(h5[name]) if name in h5 or name not in layout.optional else {}
                     for name in layout.attributes}
            data = {name: _group_datasets(h5[name] if name else h5) for name in (layout.loaded if arrays else ())}
            if layout.probe:
                _ = h5[layout.probe].shape  # touch the data to detect truncation
            return _Content(layout, json.loads(h5["parameters"].attrs["json"]), attrs, data)


#: A chain run file (its groups: the module docstring).
CHAIN_LAYOUT = Layout(
    schema=SCHEMA, system="chain", what="result", root=("run_id", "dimension", "mode"),
    attributes=("provenance", "plan", "signal", "fit", "theory", "health", "run"),
    datasets=("", "signal", "fit/profile"), compressed=("signal",), loaded=("",), optional=("health",),
    probe="signal/displacement")


def write_run(path: str | Path, *, signal: ChainSignal, fit: WaveFit, parameters: dict, plan: dict,
              deck_text: str, theory: dict, run_info: dict, prov: dict, health: dict | None = None) -> Path:
    """Write one run's result atomically and mark it complete last."""
    return _write_result(
        path, CHAIN_LAYOUT, parameters,
        root={"run_id": parameters["run_id"], "dimension": 1, "mode": parameters["mode"]},
        attrs={"provenance": prov, "plan": plan, "signal": {"spacing": signal.spacing, "duration": signal.duration},
               "fit": fit.scalars(), "theory": theory, "health": health, "run": run_info},
        data={"": {"deck": deck_text}, "signal": {"time": signal.time, "displacement": signal.displacement,
                                                  "x0": signal.x0}, "fit/profile": fit.profile})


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
        return _datasets(self.path, "fit/profile")


def load_run(path: str | Path) -> RunResult:
    """Open a run file (either engine's schema), refusing incomplete or corrupted ones.

    Raises
    ------
    IncompleteResult
        If the file is missing, unreadable, of another schema or not marked complete.
    """
    content = _read_result(path, (CHAIN_LAYOUT, LINEAR_LAYOUT))
    a = content.attrs
    return RunResult(path=Path(path), parameters=content.parameters, plan=a["plan"], fit=a["fit"],
                     theory=a["theory"], run=a["run"], provenance=a["provenance"],
                     deck=content.data.get("", {}).get("deck", ""), health=a["health"])


# Linear engine (``engine: linear``): the frequency-domain solve of the same chain.  A linear run
# file has the run file's groups except /signal and /deck, plus::
#
#     /response    x0 (rest positions, d), amplitude (complex û per grain, per unit drive amplitude)
#
# /plan holds dt_hat = NaN (continuous time) and integrator_error = 0; /run the solve's wall time
# and residual; /health the solve's energy balance.  load_run reads both schemas into RunResult.
LINEAR_SCHEMA = "grainsound.linear/1"
#: A linear-engine chain file: no /signal or /deck, per-parameter attributes or dimension.
LINEAR_LAYOUT = Layout(
    schema=LINEAR_SCHEMA, system="chain", what="result", root=("run_id", "mode"),
    attributes=("plan", "provenance", "fit", "theory", "health", "run"), datasets=("response", "fit/profile"),
    parameter_attributes=False, probe="response/amplitude")


def write_linear_run(path: str | Path, *, x0, amplitude, fit: WaveFit, parameters: dict, plan: dict,
                     theory: dict, run_info: dict, prov: dict, health: dict) -> Path:
    """Write a linear-engine chain result atomically (``complete`` set last)."""
    return _write_result(
        path, LINEAR_LAYOUT, parameters, root={"run_id": parameters["run_id"], "mode": parameters["mode"]},
        attrs={"plan": plan, "provenance": prov, "fit": fit.scalars(), "theory": theory, "health": health,
               "run": run_info},
        data={"response": {"x0": np.asarray(x0, dtype=np.float64),
                           "amplitude": np.asarray(amplitude, dtype=np.complex128)},
              "fit/profile": fit.profile})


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
    """True if ``path`` is a readable, complete result file of any schema (its arrays read too)."""
    try:
        _read_result(path, LAYOUTS)
    except IncompleteResult:
        return False
    return True


# ----------------------------------------------------------------------------------------
# Packings (system: packing).  A packing file (results/<name>/packings/<id>/packing.h5)::
#
#     /            attrs  schema "grainsound.packing/1", complete (set last), run_id, system, dimension
#     /provenance  attrs  as for runs
#     /parameters  attrs  every packing parameter (and ``json``); ``geometry`` "periodic" for a fully
#                         periodic box, absent for a channel (the default; every file made before the key)
#     /box         lo (D,), lengths (D,); attrs periodic: the directions periodic where the packing is
#                         used, "y" / "y z" for a channel (x bounded by its walls), "x y" / "x y z" for a
#                         periodic box (files made before the geometry key say "x y" / "x y z", the box
#                         they were jammed in; they are channels: read PackingResult.periodic)
#     /grains      positions (N, D), diameters, masses, types, walls (-1/0/+1; all 0 for a periodic
#                  box), rattler, net_force (N, D)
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
    "mean_contact_force", "box_x", "box_y", "box_z", "n_wall_grains", "geometry",
]


#: A packing file (its groups: above).
PACKING_LAYOUT = Layout(
    schema=PACKING_SCHEMA, system="packing", what="packing", root=("run_id", "dimension"),
    attributes=("provenance", "box", "stats", "stress", "check", "protocol"),
    datasets=("", "box", "grains", "contacts", "protocol"), loaded=("", "box", "grains", "contacts"))


def write_packing(path: str | Path, *, parameters: dict, positions, diameters, masses, types, walls,
                  box_lo, box_lengths, stats, network, rattlers, net_force, stress_lammps,
                  stress_after_check, check: dict, protocol: dict, decks: dict, prov: dict) -> Path:
    """Write one packing atomically and mark it complete last (``parameters["geometry"]``: see
    :attr:`PackingResult.geometry`)."""
    dim = int(parameters["dimension"])
    periodic = periodic_axes(packing_geometry(parameters), dim)
    return _write_result(
        path, PACKING_LAYOUT, parameters, root={"run_id": parameters["run_id"], "dimension": dim},
        attrs={"provenance": prov, "box": {"periodic": " ".join(a for a, p in zip("xyz", periodic) if p)},
               "stats": {key: value for key, value in vars(stats).items() if key != "stress"},
               "stress": {"lammps": np.asarray(stress_lammps, float),
                          "after_check": np.asarray(stress_after_check, float)},
               "check": check, "protocol": protocol},
        data={"": {"stress": stats.stress},
              "box": {"lo": np.asarray(box_lo, float), "lengths": np.asarray(box_lengths, float)},
              "grains": {"positions": positions, "diameters": diameters, "masses": masses, "types": types,
                         "walls": walls, "rattler": rattlers, "net_force": net_force},
              "contacts": {key: getattr(network, key) for key in ("pairs", "force", "overlap", "normal")},
              "protocol": decks})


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

    @property
    def geometry(self) -> str:
        """``channel`` (x bounded by wall slabs, y and z periodic) or ``periodic`` (no walls)."""
        return packing_geometry(self.parameters)

    @property
    def periodic(self) -> np.ndarray:
        """(D,) bool: the directions periodic where the packing is used (:func:`analysis.packing.periodic_axes`):
        what :meth:`analysis.linear_response.LinearSystem.from_packing` takes by default."""
        return periodic_axes(self.geometry, self.dimension)


def packing_geometry(parameters: dict) -> str:
    """The geometry of a packing from its parameters: ``channel`` where the key is absent (the
    default, left out of a channel's parameters; every packing made before the key existed)."""
    return str(parameters.get("geometry", "channel"))


def load_packing(path: str | Path) -> PackingResult:
    """Open a packing file, refusing incomplete or corrupted ones (:class:`IncompleteResult`)."""
    content = _read_result(path, (PACKING_LAYOUT,))
    a, d = content.attrs, content.data
    return PackingResult(path=Path(path), parameters=content.parameters, stats=a["stats"], check=a["check"],
                         protocol=a["protocol"], provenance=a["provenance"], box_lo=d["box"]["lo"],
                         box_lengths=d["box"]["lengths"], grains=d["grains"], contacts=d["contacts"],
                         stress=d[""]["stress"])


def read_packing_parameters(path: str | Path) -> dict:
    """The ``parameters`` of a complete packing file only (its identity), without loading its arrays.

    Raises :class:`IncompleteResult` for an incomplete, corrupted or foreign file, as :func:`load_packing`.
    """
    return _read_result(path, (PACKING_LAYOUT,), arrays=False).parameters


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
        "geometry": result.geometry,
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
    "absorber_reflection", "absorber_reflection_layer", "k_hat", "k_hat_err", "alpha_hat", "alpha_hat_err", "c_hat", "c_hat_err", "c_L_hat", "fit_x_min", "fit_x_max",
    "n_fit", "n_slabs", "k_residual", "alpha_residual", "reliable", "reliability", "dt_hat", "integrator_error",
    "duration", "finite_ok", "contacts_changed", "contacts_changed_backbone", "contacts_closed_backbone",
    "linear_departure", "changed_force_share",
    "contacts_ok", "power_in", "energy_residual", "energy_ok", "valid", "grainsound_version", "git_commit", "lammps_version",
]

#: Columns of a waves sweep's timings.csv.
WAVES_TIMING_COLUMNS = ["run_id", "omega_hat", "gamma_hat", "pressure", "seed", "n_grains", "n_steps",
                        "wall_seconds", "loop_seconds", "atom_steps_per_second"]

#: Fitted values that are NaN for a run that is not finite.
WAVES_FITTED = ["k_hat", "k_hat_err", "alpha_hat", "alpha_hat_err", "c_hat", "c_hat_err", "k_residual",
                "alpha_residual", "absorber_reflection", "absorber_reflection_layer"]


#: A waves run file (its groups: above).
WAVES_LAYOUT = Layout(
    schema=WAVES_SCHEMA, system="waves", what="waves result", root=("run_id", "dimension", "engine", "mode"),
    attributes=("provenance", "plan", "packing", "fit", "theory", "health", "run"),
    datasets=("", "signal", "grains", "fit/slabs"), compressed=("signal",), probe="signal/displacement")


def write_waves_run(path: str | Path, *, parameters: dict, plan: dict, deck_text: str, packing: dict,
                    time, displacement, grains: dict, fit: dict, slabs: dict, theory: dict, health: dict,
                    run_info: dict, prov: dict) -> Path:
    """Write one waves run atomically and mark it complete last."""
    return _write_result(
        path, WAVES_LAYOUT, parameters,
        root={"run_id": parameters["run_id"], "dimension": int(parameters["dimension"]),
              "engine": parameters["engine"], "mode": parameters["mode"]},
        attrs={"provenance": prov, "plan": plan, "packing": packing, "fit": fit, "theory": theory, "health": health,
               "run": run_info},
        data={"": {"deck": deck_text},
              "signal": {"time": np.asarray(time, float), "displacement": np.asarray(displacement, float)},
              "grains": grains, "fit/slabs": slabs})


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
        out = _datasets(self.path, "grains")
        out["amplitude"] = out["amplitude_real"] + 1j * out["amplitude_imag"]
        return out

    def slabs(self) -> dict:
        return _datasets(self.path, "fit/slabs")

    def signal(self) -> tuple[np.ndarray, np.ndarray]:
        """(time, displacement) of every grain, float64."""
        with h5py.File(self.path, "r") as h5:
            return h5["signal/time"][()], h5["signal/displacement"][()]


def load_waves_run(path: str | Path) -> WavesResult:
    """Open a waves run file, refusing incomplete or corrupted ones (:class:`IncompleteResult`)."""
    content = _read_result(path, (WAVES_LAYOUT,))
    a = content.attrs
    return WavesResult(path=Path(path), parameters=content.parameters, plan=a["plan"], packing=a["packing"],
                       fit=a["fit"], theory=a["theory"], health=a["health"], run=a["run"],
                       provenance=a["provenance"])


#: Every schema's layout: what :func:`is_complete` accepts.
LAYOUTS = (CHAIN_LAYOUT, LINEAR_LAYOUT, PACKING_LAYOUT, WAVES_LAYOUT)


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
        # measured against a reference solve, and the layer's own (analysis.absorber); NaN without a
        # layer and in older files
        "absorber_reflection": f.get("absorber_reflection", math.nan),
        "absorber_reflection_layer": f.get("absorber_reflection_layer", math.nan),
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
        # the field's largest departure from the linear model per slab of the window, and the share of
        # the contact force the changed grains carry (analysis.health); NaN for the linear engine
        "linear_departure": h.get("linear_departure", math.nan),
        "changed_force_share": h.get("changed_force_share", math.nan),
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
           "seed": p["seed"], "n_grains": r.get("n_atoms", result.packing.get("n_grains", -1)),  # the grains simulated (a cropped run: fewer)
           "n_steps": r.get("n_steps", -1),
           "wall_seconds": r.get("wall_seconds", math.nan), "loop_seconds": r.get("loop_seconds", math.nan),
           "atom_steps_per_second": r.get("atom_steps_per_second", math.nan)}
    return {key: row[key] for key in WAVES_TIMING_COLUMNS}


#: Columns of a waves sweep's waves_by_pressure.csv (one row per dimension, engine, P̂, ω̂, γ̂).
WAVES_BY_PRESSURE_COLUMNS = [
    "dimension", "engine", "pressure", "omega_hat", "gamma_hat", "omega_gamma", "n_seeds", "n_reliable", "reliable",
    "k_hat", "k_hat_std", "alpha_hat", "alpha_hat_std", "c_hat", "c_hat_std", "c_L_hat", "c_L_hat_std",
    "c_over_cL", "c_over_cL_std", "k_hat_err_mean", "alpha_hat_err_mean", "absorber_reflection_max",
    "absorber_reflection_layer_max", "seeds_unreliable",
]


def waves_by_pressure(summary) -> "pd.DataFrame":
    """Mean ± std over seeds of a waves ``summary.csv``, per (dimension, engine, P̂, ω̂, γ̂).

    Means and sample standard deviations (ddof = 1; NaN for one seed) are over the **reliable**
    seeds only (``reliable`` in the summary: the fit's criteria and a valid run); ``n_reliable``
    of ``n_seeds`` says how many, ``seeds_unreliable`` which were left out.  A row is
    ``reliable`` only if every seed is: a mean over the seeds that happened to fit would be biased
    towards the easy packings, so a partly reliable point is flagged as a whole (and drawn
    as flagged).  ``c_over_cL`` is the mean of the per-seed ĉ/c_L (each seed's own packing's c_L);
    ``k_hat_err_mean``, ``alpha_hat_err_mean`` the mean per-seed fit errors, to compare with the std;
    ``absorber_reflection_max``, ``absorber_reflection_layer_max`` the largest over every seed (NaN
    for summaries written before the columns existed).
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
        for col in ("absorber_reflection", "absorber_reflection_layer"):
            values = group[col].to_numpy(float) if col in group else np.full(1, math.nan)
            row[f"{col}_max"] = float(np.nanmax(values)) if np.isfinite(values).any() else math.nan
        rows.append(row)
    out = pd.DataFrame(rows, columns=WAVES_BY_PRESSURE_COLUMNS)
    return out.sort_values(["dimension", "engine", "pressure", "gamma_hat", "omega_hat"],
                           ascending=[True, True, False, True, True]).reset_index(drop=True)
