"""Notebook API: a finished sweep folder of any system as a tidy table and lazily loaded runs.

    >>> from analysis.sweep import Sweep
    >>> sweep = Sweep.load("results/demo")          # system chain
    >>> sweep.system, sweep.table                   # "chain", one row per run (summary.csv)
    >>> run = sweep.run("continuous_w0.5_g1")
    >>> run.signal.time, run.signal.displacement, run.fit, run.theory, run.provenance
    >>> u = sweep.trajectory("continuous_w0.5_g1")  # MDAnalysis Universe of signal.dump
    >>> sweep.plot()                                # the dispersion against the lattice theory
    >>> waves = Sweep.load("results/waves_demo")    # system waves: summary.csv of the waves runs
    >>> run = waves.run(waves.run_ids[0])
    >>> run.field.x0, run.field.amplitude           # u(x₀) = Re(Z e^{−iω̂t̂}) of every grain
    >>> run.slabs, run.window, run.packing          # the slab fit, its window, the packing it ran on
    >>> run.plot(); run.packing.plot()              # the field with the fit; the force network
    >>> pk = Sweep.load("results/packing_demo")     # system packing: one row per packing (packings.csv)
    >>> p = pk.run("d2_p0.01_s1")                   # positions, diameters, contacts, stress, stats
    >>> fit = Sweep.load("results/fit_demo").run("fit")   # system fit: fit.json and its data

Modelled on MDAnalysis' ``analysis.base`` results and freud's compute objects: properties, nothing
read before it is asked for, a clear error naming what is missing, ``plot(ax=None)`` on the objects
that have a natural figure (drawn by :mod:`analysis.figures`, the workflow's own figures), and every
path relative to the sweep folder so a moved or copied ``results/<name>/`` loads as it is.  Every
file and folder name comes from :mod:`analysis.layout`.  Needs no LAMMPS.

:meth:`Sweep.load` tells the system from what the folder holds: ``summary.csv`` (its ``system``
column: ``chain`` runs in ``runs/<run_id>/``, ``waves`` runs in ``waves/<waves_id>/``),
``packings.csv`` (``packing``) or ``fit.json`` (``fit``).  :attr:`Sweep.table` has one row per run
whatever the system, ``run_id`` a column, and :meth:`Sweep.run` takes any of those ids: a
:class:`Run` (chain), :class:`WavesRunData`, :class:`PackingData` or :class:`FitData`.  A run's
result file is that of its engine (``result.h5`` or ``linear.h5``, the ``engine`` column).
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import layout
from analysis.figures import (plot_dispersion, plot_packing, plot_packing_sweep, plot_waves_amplitude,
                              plot_waves_displacement, waves_dispersion_figure)
from analysis.fitting import FitResult
from analysis.results import (PACKING_COLUMNS, PackingResult, RunResult, WavesResult, load_packing, load_run,
                              load_waves_run, waves_by_pressure)

__all__ = ["Sweep", "Run", "WavesRunData", "WavesField", "FitWindow", "PackingData", "FitData", "SYSTEMS",
           "PACKING_COLUMNS"]

#: The systems :meth:`Sweep.load` recognises.
SYSTEMS = ("chain", "waves", "packing", "fit")


def _in_sweep(pattern: str, **wildcards) -> Path:
    """A :mod:`analysis.layout` pattern relative to its sweep folder, e.g. ``runs/<run_id>/result.h5``."""
    prefix = layout.RESULTS + "/"
    if not pattern.startswith(prefix):
        raise ValueError(f"{pattern!r} is not a path inside a sweep folder ({prefix}...)")
    return Path(pattern[len(prefix):].format(**wildcards))


#: The id of a fit sweep's one run (it has one job, named after its result file).
FIT_RUN_ID = _in_sweep(layout.FIT_JSON).stem


def _require(path: Path, what: str) -> Path:
    if not path.exists():
        raise FileNotFoundError(f"{path}: {what} is missing")
    return path


def _new_axes(ax, n: int = 1, figsize=(9, 3.4)):
    """``ax`` as given, or ``n`` new Axes side by side (a single Axes for ``n = 1``)."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, axes = plt.subplots(1, n, figsize=figsize, constrained_layout=True)
    return axes


@dataclass
class Run:
    """One run of a chain sweep; arrays load on first access and are then kept.

    Attributes
    ----------
    run_id : str
    folder : Path
        ``runs/<run_id>/`` (deck, LAMMPS log, dumps, ``result.h5``; ``linear.h5`` for the linear engine).
    parameters, plan, fit, theory, health, provenance : dict
        Scalars of the run file (see :mod:`analysis.results`); ``theory`` holds the exact lattice,
        continuum and time-discrete k̂, α̂.
    """

    run_id: str
    folder: Path
    result: RunResult = field(repr=False)

    @property
    def parameters(self) -> dict:
        return self.result.parameters

    @property
    def plan(self) -> dict:
        return self.result.plan

    @property
    def fit(self) -> dict:
        return self.result.fit

    @property
    def theory(self) -> dict:
        return self.result.theory

    @property
    def health(self) -> dict:
        return self.result.health

    @property
    def provenance(self) -> dict:
        return self.result.provenance

    @property
    def engine(self) -> str:
        """``lammps`` or ``linear``."""
        return self.result.engine

    @property
    def deck(self) -> str:
        """The concrete LAMMPS deck that ran (empty for the linear engine)."""
        return self.result.deck

    @functools.cached_property
    def signal(self):
        """:class:`analysis.signals.ChainSignal`: time and float64 displacements of every grain
        (a linear-engine run has none: ValueError, see :attr:`snapshot`)."""
        return self.result.signal()

    @functools.cached_property
    def snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """(rest positions x₀, displacements u) in d at the last frame, or for the linear engine the
        steady state at t̂ = 0."""
        return self.result.snapshot()

    @functools.cached_property
    def profile(self) -> dict:
        """Per-grain fit profile (amplitude, phase, used mask, diagnostics)."""
        return self.result.profile()

    @property
    def positions(self):
        """Positions x_j(t) = x0_j + u_j(t), shape (n_frames, n_grains)."""
        return self.signal.x0[None, :] + self.signal.displacement

    def trajectory(self):
        """MDAnalysis Universe of ``signal.dump`` (float32 positions: for looking, not for fitting)."""
        import MDAnalysis as mda

        dump = self.folder / layout.SIGNAL_DUMP
        _require(dump, "the run's trajectory dump")
        return mda.Universe(str(dump), format="LAMMPSDUMP", topology_format="LAMMPSDUMP")

    def plot(self, ax=None):
        """The displacement snapshot u/A against x₀ (:attr:`snapshot`), titled with the fit and the
        exact lattice k̂, α̂; returns the Figure."""
        ax = _new_axes(ax)
        x0, u = self.snapshot
        ax.plot(x0, u / self.parameters["amplitude"], lw=0.9)
        f, th = self.fit, self.theory
        ax.set(xlabel="rest position $x_0$ (grain diameters)", ylabel="displacement $u/A$",
               title=f"{self.run_id} ({self.engine}): k̂ = {f['k_hat']:.5g} (lattice {th['k_hat_lattice']:.5g}), "
                     f"α̂ = {f['alpha_hat']:.5g} (lattice {th['alpha_hat_lattice']:.5g})")
        ax.title.set_fontsize(9)
        return ax.figure


@dataclass(frozen=True)
class WavesField:
    """The steady grain field of a waves run: u_j(t) = Re(Z_j e^{−iω̂t̂}) along x.

    Attributes
    ----------
    x0 : ndarray (N,)
        Rest x-position of every grain (d_small).
    amplitude : ndarray (N,) complex
        Complex x-amplitude Z of every grain (d_small): the lock-in of a LAMMPS run, the solve of
        the linear engine; the drive A sin ω̂t̂ has Z = iA.
    walls : ndarray (N,) int
        −1 driven wall, +1 far wall, 0 bulk.
    rattler : ndarray (N,) bool
    used : ndarray (N,) bool
        Grains inside the fit window (bulk, not rattlers).
    """

    x0: np.ndarray
    amplitude: np.ndarray
    walls: np.ndarray
    rattler: np.ndarray
    used: np.ndarray

    @property
    def bulk(self) -> np.ndarray:
        """Grains that are neither wall nor rattler."""
        return (self.walls == 0) & ~self.rattler

    @property
    def displacement(self) -> np.ndarray:
        """Re Z: every grain's x-displacement at the drive's phase t̂ = 0 of a period (d_small)."""
        return self.amplitude.real


@dataclass(frozen=True)
class FitWindow:
    """Where a waves run was fitted.

    Attributes
    ----------
    x_min, x_max : float
        Ends of the fitted slabs (d_small); NaN if no fit was made.
    limits : dict
        The window's upper limits that were considered (``right_wall``, ``absorber``,
        ``reflection``, ``steady``; d_small, inf where not applicable): the window ends at the least.
    """

    x_min: float
    x_max: float
    limits: dict

    @property
    def width(self) -> float:
        return self.x_max - self.x_min


class PackingData:
    """One packing (``packings/<packing_id>/packing.h5``) with its LAMMPS data file.

    The loaded file is :attr:`result` (:class:`analysis.results.PackingResult`); its fields are
    also properties here.
    """

    def __init__(self, result: PackingResult):
        self.result = result
        self.path = Path(result.path)

    def __repr__(self) -> str:
        return f"<PackingData {self.parameters['run_id']!r}: {len(self.grains['diameters'])} grains at {self.path}>"

    parameters = property(lambda self: self.result.parameters, doc="Every packing parameter.")
    stats = property(lambda self: self.result.stats, doc="φ, P̂, Z, rattler fraction, ...")
    check = property(lambda self: self.result.check, doc="The free run after the protocol.")
    protocol = property(lambda self: self.result.protocol, doc="Cycles and wall time of the protocol.")
    provenance = property(lambda self: self.result.provenance)
    box_lo = property(lambda self: self.result.box_lo, doc="Box origin (D,), d_small.")
    box_lengths = property(lambda self: self.result.box_lengths, doc="Box lengths (D,), d_small.")
    grains = property(lambda self: self.result.grains, doc="positions, diameters, masses, types, walls, rattler, "
                                                           "net_force.")
    contacts = property(lambda self: self.result.contacts, doc="pairs (0-based), force, overlap, normal.")
    stress = property(lambda self: self.result.stress, doc="Virial stress (D, D) from the contacts.")
    dimension = property(lambda self: self.result.dimension)

    @property
    def data_file(self) -> Path:
        """The packing's LAMMPS data file, next to its ``packing.h5``."""
        return self.path.with_name(layout.PACKING_DATA)

    def universe(self):
        """MDAnalysis Universe of the LAMMPS data file (atom_style sphere; walls are types S+1…2S
        (left) and 2S+1…3S (right) for S species types)."""
        import MDAnalysis as mda

        data = _require(self.data_file, "the packing's LAMMPS data file")
        return mda.Universe(str(data), atom_style="id type diameter density x y z")

    def plot(self, ax=None, x_window=None):
        """The grains and the contact-force network (:func:`analysis.figures.plot_packing`; line
        width ∝ force); ``x_window`` (d_small) limits a long channel.  Returns the Figure."""
        return plot_packing(self.result, x_window=x_window, ax=ax)


class WavesRunData:
    """One run of a waves sweep (``waves/<waves_id>/``); arrays load on first access and are kept.

    Attributes
    ----------
    run_id : str
    folder : Path
    result : analysis.results.WavesResult
    parameters, plan, fit, theory, health, provenance : dict
        Scalars of the run file (see :mod:`analysis.results`).
    """

    def __init__(self, run_id: str, folder: Path, result: WavesResult, sweep_path: Path):
        self.run_id, self.folder, self.result = run_id, folder, result
        self._sweep_path = sweep_path

    def __repr__(self) -> str:
        return f"<WavesRunData {self.run_id!r} ({self.engine}) at {self.folder}>"

    parameters = property(lambda self: self.result.parameters)
    plan = property(lambda self: self.result.plan)
    fit = property(lambda self: self.result.fit, doc="k̂, α̂, ĉ with errors, the window, reliability.")
    theory = property(lambda self: self.result.theory)
    health = property(lambda self: self.result.health)
    provenance = property(lambda self: self.result.provenance)

    @property
    def engine(self) -> str:
        """``lammps`` or ``linear``."""
        return self.parameters["engine"]

    @property
    def packing_file(self) -> Path:
        """The packing's ``packing.h5`` (stored relative to the sweep folder: this sweep's own packings,
        or those of the ``packings_from`` sweep beside it)."""
        return (self._sweep_path / self.result.packing["packing_h5"]).resolve()

    @functools.cached_property
    def packing(self) -> PackingData:
        """The packing the run went through (:func:`analysis.results.load_packing`)."""
        return PackingData(load_packing(_require(self.packing_file, f"the packing of run {self.run_id}")))

    @functools.cached_property
    def field(self) -> WavesField:
        """Positions x₀ and complex amplitude Z of every grain (:class:`WavesField`)."""
        g = self.result.grains()
        return WavesField(x0=np.asarray(g["x0"], float), amplitude=np.asarray(g["amplitude"], complex),
                          walls=np.asarray(g["walls"], int), rattler=np.asarray(g["rattler"], bool),
                          used=np.asarray(g["used"], bool))

    @functools.cached_property
    def slabs(self) -> dict:
        """The slab fit's slabs: ``x``, ``log_amplitude`` (ln|Z|), ``phase`` (unwrapped), ``count``, ``used``."""
        return self.result.slabs()

    @property
    def window(self) -> FitWindow:
        """The fit window and the limits it was chosen from."""
        f = self.fit
        return FitWindow(x_min=float(f["fit_x_min"]), x_max=float(f["fit_x_max"]),
                         limits={k[len("limit_"):]: float(v) for k, v in f.items() if k.startswith("limit_")})

    @functools.cached_property
    def signal(self) -> tuple[np.ndarray, np.ndarray]:
        """(time, displacement (n_frames, N)) of a LAMMPS run, float64; a linear-engine run has none
        (ValueError: use :attr:`field`)."""
        if self.engine == "linear":
            raise ValueError(f"{self.result.path}: a linear-engine run has no time signal; its steady state "
                             "is the field (run.field)")
        return self.result.signal()

    def plot(self, ax=None, kind: str = "amplitude"):
        """The grain field against x₀ with the fit window shaded; returns the Figure.

        ``kind="amplitude"``: |Z|/A of every bulk grain, the slab medians and the fitted decay
        (:func:`analysis.figures.plot_waves_amplitude`); ``"displacement"``: the in-phase
        displacement Re Z/A, the window's grains dark (:func:`analysis.figures.plot_waves_displacement`).
        """
        draw = {"amplitude": plot_waves_amplitude, "displacement": plot_waves_displacement}
        if kind not in draw:
            raise ValueError(f"kind = {kind!r}. Allowed: {sorted(draw)}")
        ax = draw[kind](self.result, ax=_new_axes(ax))
        w = self.window
        if np.isfinite([w.x_min, w.x_max]).all():
            ax.axvspan(w.x_min, w.x_max, color="C2", alpha=0.12, zorder=0,
                       label=f"fit window [{w.x_min:.3g}, {w.x_max:.3g})")
            ax.legend(fontsize=7, markerscale=3 if kind == "displacement" else 1)
        return ax.figure


class FitData:
    """The one job of a fit sweep: ``fit.json`` and the data it was fitted to.

    Attributes
    ----------
    run_id : str
        ``fit``.
    path : Path
        The ``fit.json`` file.
    """

    def __init__(self, path: Path):
        self.run_id = FIT_RUN_ID
        self.path = path

    def __repr__(self) -> str:
        return f"<FitData at {self.path}>"

    @functools.cached_property
    def fit(self) -> dict:
        """The scalars of ``fit.json`` (c₀ in m/s, f* in Hz, errors, χ², ...; no data)."""
        stored = json.loads(self.path.read_text())
        stored.pop("data", None)
        return stored

    @functools.cached_property
    def result(self) -> FitResult:
        """:class:`analysis.fitting.FitResult` rebuilt from the file (with its data)."""
        return FitResult.from_json(self.path)

    @property
    def data(self) -> pd.DataFrame:
        """The fitted measurements (:func:`analysis.fitting.load_sediment_csv` columns)."""
        if self.result.data is None:
            raise ValueError(f"{self.path} holds no data (written before fit.json kept it); rerun the fit")
        return self.result.data

    def plot(self, ax=None):
        """The data with error bars and the fitted curves (:meth:`analysis.fitting.FitResult.plot`);
        ``ax`` a pair (speed-ratio Axes, attenuation Axes).  Returns the Figure."""
        if self.result.data is None:
            raise ValueError(f"{self.path} holds no data to plot; rerun the fit")
        return self.result.plot(ax=ax)


class Sweep:
    """A finished sweep folder ``results/<name>/`` of any system.

    Use :meth:`load`; nothing but the table is read until asked for.

    Attributes
    ----------
    path : Path
        The sweep folder (wherever it now is).
    name : str
        Folder name, the sweep's ``name``.
    system : str
        ``chain``, ``waves``, ``packing`` or ``fit`` (:data:`SYSTEMS`).
    """

    def __init__(self, path: str | Path, system: str | None = None):
        self.path = Path(path).resolve()
        self.name = self.path.name
        self.system = system if system is not None else self._detect_system()
        if self.system not in SYSTEMS:
            raise ValueError(f"system = {self.system!r}. Allowed: {', '.join(SYSTEMS)}")
        self._runs: dict = {}

    @classmethod
    def load(cls, path: str | Path) -> "Sweep":
        """Open a sweep folder of any system (told from what it holds).

        Raises
        ------
        FileNotFoundError
            If it has none of ``summary.csv`` (chain, waves), ``packings.csv`` (packing) or
            ``fit.json`` (fit), e.g. a sweep that has not finished.
        """
        return cls(path)

    def _file(self, pattern: str, **wildcards) -> Path:
        return self.path / _in_sweep(pattern, **wildcards)

    def _detect_system(self) -> str:
        summary = self._file(layout.SUMMARY)
        if summary.exists():
            systems = set(pd.read_csv(summary)["system"])
            if len(systems) > 1:
                raise ValueError(f"{summary}: runs of several systems ({sorted(systems)}); one sweep is one system")
            if systems:
                return systems.pop()
            return "waves" if self._file(layout.WAVES_RUN.dir, waves_id="_").parent.is_dir() else "chain"
        if self._file(layout.PACKINGS_TABLE).exists():
            return "packing"
        if self._file(layout.FIT_JSON).exists():
            return "fit"
        expected = ", ".join(str(_in_sweep(p)) for p in (layout.SUMMARY, layout.PACKINGS_TABLE, layout.FIT_JSON))
        raise FileNotFoundError(f"{self.path}: none of {expected} (is it a sweep folder, and has the sweep finished?)")

    def __repr__(self) -> str:
        return f"<Sweep {self.name!r} (system {self.system}): {len(self.table)} runs at {self.path}>"

    @functools.cached_property
    def table(self) -> pd.DataFrame:
        """One row per run, indexed 0..n-1, ``run_id`` a column: ``summary.csv`` (chain, waves),
        ``packings.csv`` (packing, one row per packing), or the one row of ``fit.json``'s scalars
        (fit; ``fixed`` flattened to ``fixed_c0_m_s``, ``fixed_f_star_hz``)."""
        if self.system == "packing":
            return self.packings
        if self.system == "fit":
            scalars = FitData(self._file(layout.FIT_JSON)).fit
            return pd.json_normalize({"run_id": FIT_RUN_ID, **scalars}, sep="_")
        return pd.read_csv(self._file(layout.SUMMARY))

    @functools.cached_property
    def timings(self) -> pd.DataFrame:
        """Wall-clock numbers per run (``timings.csv``; empty if absent)."""
        path = self._file(layout.TIMINGS)
        return pd.read_csv(path) if path.exists() else pd.DataFrame()

    @functools.cached_property
    def by_pressure(self) -> pd.DataFrame:
        """A waves sweep's mean ± std over seeds (``waves_by_pressure.csv``, or computed from the table
        by :func:`analysis.results.waves_by_pressure` if the file is absent)."""
        self._expect("waves", "by_pressure")
        path = self._file(layout.WAVES_BY_PRESSURE)
        return pd.read_csv(path) if path.exists() else waves_by_pressure(self.table)

    @functools.cached_property
    def packings(self) -> pd.DataFrame:
        """Packings of the sweep (``packings.csv``), or an empty table with :data:`PACKING_COLUMNS`."""
        path = self._file(layout.PACKINGS_TABLE)
        return pd.read_csv(path) if path.exists() else pd.DataFrame(columns=PACKING_COLUMNS)

    def _expect(self, system: str, what: str) -> None:
        if self.system != system:
            raise AttributeError(f"{what} is of a {system} sweep; {self.name!r} is a {self.system} sweep")

    def packing(self, packing_id: str) -> PackingData:
        """One packing of ``packings.csv`` (``packings/<packing_id>/packing.h5``), checked complete."""
        ids = set(self.packings["run_id"])
        if packing_id not in ids:
            raise KeyError(f"{packing_id!r} is not a packing of sweep {self.name!r}; packings: {sorted(ids)}")
        return PackingData(load_packing(self._file(layout.PACKING_RUN.file(layout.PACKING_H5), packing_id=packing_id)))

    def packing_universe(self, packing_id: str):
        """MDAnalysis Universe of a packing's LAMMPS data file (:meth:`PackingData.universe`)."""
        return self.packing(packing_id).universe()

    @property
    def run_ids(self) -> list[str]:
        return list(self.table["run_id"])

    def _engine_of(self, run_id: str) -> str:
        row = self.table.loc[self.table["run_id"] == run_id]
        return str(row["engine"].iloc[0]) if "engine" in row else "lammps"

    def run(self, run_id: str):
        """The run ``run_id`` of :attr:`table`, its result file opened once and checked complete:
        :class:`Run` (chain), :class:`WavesRunData` (waves), :class:`PackingData` (packing) or
        :class:`FitData` (fit)."""
        if run_id not in self._runs:
            if run_id not in set(self.table["run_id"]):
                raise KeyError(f"{run_id!r} is not a run of sweep {self.name!r}; runs: {self.run_ids}")
            self._runs[run_id] = self._open_run(run_id)
        return self._runs[run_id]

    def _open_run(self, run_id: str):
        linear = self._engine_of(run_id) == "linear"
        if self.system == "chain":
            result = self._file(layout.CHAIN_RUN.file(layout.LINEAR_H5 if linear else layout.RESULT_H5), run_id=run_id)
            return Run(run_id=run_id, folder=result.parent, result=load_run(result))
        if self.system == "waves":
            result = self._file(layout.WAVES_RUN.file(layout.LINEAR_H5 if linear else layout.RESULT_H5), waves_id=run_id)
            return WavesRunData(run_id, result.parent, load_waves_run(result), self.path)
        if self.system == "packing":
            return self.packing(run_id)
        return FitData(self._file(layout.FIT_JSON))

    def runs(self):
        """Iterate over all runs in table order."""
        for run_id in self.run_ids:
            yield self.run(run_id)

    def trajectory(self, run_id: str):
        """MDAnalysis Universe of one chain run's ``signal.dump``."""
        self._expect("chain", "trajectory")
        return self.run(run_id).trajectory()

    def plot(self, ax=None):
        """The sweep's figure, as the workflow draws it; returns the Figure.

        chain: α̂ and ĉ against ω̂γ̂ with the exact lattice and continuum theory
        (:func:`analysis.figures.plot_dispersion`, ``ax`` two Axes); waves: α̂, ĉ and ĉ/c_L against
        ω̂γ̂ by pressure, mean ± std over seeds (:func:`analysis.figures.waves_dispersion_figure`,
        three Axes); packing: φ, Z and P̂ against the target P̂ (three Axes); fit: the data and the
        fit (:meth:`FitData.plot`).
        """
        if self.system == "chain":
            return plot_dispersion(self.table, title=self.name, axes=ax)
        if self.system == "waves":
            return waves_dispersion_figure(self.by_pressure, self.table, title=self.name, axes=ax)
        if self.system == "packing":
            return plot_packing_sweep(self.table, title=self.name, axes=ax)
        return self.run(FIT_RUN_ID).plot(ax=ax)

    def figure(self, name: str) -> Path:
        """Path of a sweep figure, e.g. ``sweep.figure("dispersion")`` → ``figures/dispersion.png``."""
        return self.path / _in_sweep(layout.figure(name))
