"""A plane wave's free decay in LAMMPS (``lammps_inputs/plane_wave.lmp``): write, run, read.

The LAMMPS side of the cross-check of :mod:`analysis.plane_waves`' linewidth Γ(k): the rattler-free
backbone of a fully periodic packing (:func:`analysis.plane_waves.periodic_backbone`) is written as
the deck's data file, so that LAMMPS and the linear engine integrate one system (same grains, same
bonds); the deck starts it with the velocity of a plane wave and records the wave's projections.
:func:`run_plane_wave` runs the real (phase 0) and imaginary (phase π/2) parts of A ê e^{ik·r} through
the project's runner (:func:`grainsound.common.runner.run_deck`, the one LAMMPS launch path) and returns
the combined :class:`analysis.plane_wave_decay.PlaneWaveSeries`, which
:func:`analysis.plane_wave_decay.linear_time_series` predicts step for step.

Units: κ = m_small = d_small = 1.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis import layout
from analysis.linear_response import LinearSystem
from analysis.plane_wave_decay import PlaneWaveSeries, check_stability, combine_phases, damped_cosine_fit, linear_time_series, series_line
from analysis.plane_waves import PlaneWave, plane_wave, plane_wave_line
from grainsound.common.decks import render_deck
from grainsound.common.runner import run_deck

__all__ = ["TEMPLATE", "DECK_WRITES", "write_backbone_data", "deck_values", "LammpsPlaneWave", "run_plane_wave",
           "CrossCheck", "cross_check"]

#: The deck template (``lammps_inputs/plane_wave.lmp``) and the files it writes.
TEMPLATE = Path(__file__).resolve().parents[2] / "lammps_inputs" / layout.template_name("plane_wave")
DECK_WRITES = layout.DECK_WRITES[layout.template_name("plane_wave")]
_DECK_LINE = re.compile(r"^grainsound-deck: (\w+) (\S+)", re.M)


def write_backbone_data(path: Path, system: LinearSystem, box_lo: np.ndarray, network: str) -> int:
    """The LAMMPS data file of a periodic backbone; returns the number of bonds written.

    Parameters
    ----------
    path : Path
        Output (``backbone.data``).
    system : LinearSystem
        Fully periodic backbone; atom i + 1 is grain i.  ``network = "bonds"`` needs a system built
        with ``network="bonds"``: its ``network.pairs`` (every pair with a positive overlap, minimum
        image) become the bonds.
    box_lo : (D,) array
        Lower box corner (the packing's ``box_lo``); the box is [lo, lo + L) per axis.
    network : str
        ``bonds`` (atom_style hybrid sphere bond: ``id type x y z diameter density molecule``, one bond
        type, a Bonds section) or ``contacts`` (atom_style sphere: ``id type diameter density x y z``).
        Densities are 1: the deck sets m = d^D itself.
    """
    if network not in ("bonds", "contacts"):
        raise ValueError(f"network must be bonds or contacts, got {network!r}")
    if network == "bonds" and system.prestress:
        raise ValueError("network = bonds needs a LinearSystem built with network='bonds'")
    dim = system.dimension
    lo = np.asarray(box_lo, float)
    hi = lo + system.box_lengths
    pairs = np.asarray(system.network.pairs, int) + 1 if network == "bonds" else np.zeros((0, 2), int)
    lines = ["grainsound plane-wave backbone (written by grainsound.waves.plane_wave)", "",
             f"{system.n_grains} atoms", "1 atom types"]
    if network == "bonds":
        lines += [f"{len(pairs)} bonds", "1 bond types"]
    lines.append("")
    for a, name in enumerate("xyz"[:dim]):
        lines.append(f"{float(lo[a])!r} {float(hi[a])!r} {name}lo {name}hi")
    if dim == 2:
        lines.append("-0.5 0.5 zlo zhi")
    lines += ["", "Atoms # " + ("hybrid sphere bond" if network == "bonds" else "sphere"), ""]
    pos = np.zeros((system.n_grains, 3))
    pos[:, :dim] = system.positions
    for i in range(system.n_grains):
        x, y, z = (repr(float(c)) for c in pos[i])
        d = repr(float(system.diameters[i]))
        lines.append(f"{i + 1} 1 {x} {y} {z} {d} 1.0 0" if network == "bonds" else f"{i + 1} 1 {d} 1.0 {x} {y} {z}")
    if network == "bonds":
        lines += ["", "Bonds", ""] + [f"{n + 1} 1 {i} {j}" for n, (i, j) in enumerate(pairs)]
    Path(path).write_text("\n".join(lines) + "\n")
    return len(pairs)


def deck_values(system: LinearSystem, wave: PlaneWave, gamma_hat: float, network: str, amplitude: float,
                phase: float, dt: float, n_steps: int, sample_every: int) -> dict:
    """The ``index`` values of ``plane_wave.lmp`` for one run (phase 0: v ∝ cos k·r; π/2: sin k·r)."""
    k = np.zeros(3)
    k[:system.dimension] = wave.wavevector
    e = np.zeros(3)
    e[wave.axis if wave.polarisation == "longitudinal" else (wave.axis + 1) % system.dimension] = 1.0
    return dict(dimension=system.dimension, network=network, kappa=float(system.kappa), gamma=float(gamma_hat),
                kx=float(k[0]), ky=float(k[1]), kz=float(k[2]), ex=float(e[0]), ey=float(e[1]), ez=float(e[2]),
                amplitude=float(amplitude), phase=float(phase), dt=float(dt), n_steps=int(n_steps),
                sample_every=int(sample_every), thermo_every=int(max(n_steps // 10, 1)))


@dataclass
class LammpsPlaneWave:
    """A LAMMPS plane-wave decay (both phases).

    Attributes
    ----------
    series : PlaneWaveSeries
        V(t), X(t) of the complex initial velocity A ê e^{ik·r}, normalised by A Σ m.
    wall_seconds : float
        LAMMPS wall time of all its runs (two; three for contacts, whose A = 0 run is subtracted).
    mass_total : float
        Σ m_i as LAMMPS set it (checked against the system's).
    touching_grains : int
        Largest count, over the two runs, of grains with a pair (non-bond) force at the last step
        (bonds: a contact that closed, expected 0; contacts: every grain in contact).
    n_bonds : int
        Bonds in the data file (0 for contacts).
    """

    series: PlaneWaveSeries
    wall_seconds: float
    mass_total: float
    touching_grains: int
    n_bonds: int


def run_plane_wave(system: LinearSystem, box_lo: np.ndarray, wave: PlaneWave, gamma_hat: float, folder: Path,
                   network: str = "bonds", amplitude: float = 1.0e-6, dt: float = 0.05, n_steps: int = 10000,
                   sample_every: int = 10, template: Path = TEMPLATE) -> LammpsPlaneWave:
    """Run both phases of the plane wave in LAMMPS and return the combined projections.

    For ``network = "contacts"`` a third run at A = 0 records the motion that the static state's residual
    forces (the packing's force tolerance) cause by themselves; it is subtracted from both phases.

    Parameters
    ----------
    system : LinearSystem
        Fully periodic backbone (``network="bonds"`` for ``network = "bonds"``).
    box_lo : (D,) array
        The packing's lower box corner.
    wave : PlaneWave
        k on the box's reciprocal lattice and ê (:func:`analysis.plane_waves.plane_wave`).
    gamma_hat : float
        Normal dashpot γ̂.
    folder : Path
        Where the decks, data file, logs and outputs go (``phase0/``, ``phase1/``).
    network : str
        ``bonds`` (exact modal damping, the default) or ``contacts``.
    amplitude : float
        Velocity amplitude A; the displacement is ~A/Ω: keep it far below the mean overlap (contacts)
        or the bond length (bonds: geometric nonlinearity O(A/Ω)).
    dt, n_steps, sample_every : float, int, int
        Δt̂, steps, steps between records.
    template : Path
        The deck template.
    """
    check_stability(system, gamma_hat, dt)  # before any LAMMPS time
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    data = folder / layout.BACKBONE_DATA
    n_bonds = write_backbone_data(data, system, box_lo, network)
    text = Path(template).read_text(encoding="utf-8")
    norm = amplitude * float(system.masses.sum())
    runs, wall, masses, touching = [], 0.0, [], []
    # contacts: the static state is force-balanced only to the packing's force tolerance, and those residual
    # forces move the grains by themselves; a run at A = 0 records that motion, and the linear equations
    # superpose, so it is subtracted (bonds: rest lengths = the static distances, no residual force)
    settings = [(0.0, amplitude), (0.5 * math.pi, amplitude)] + ([(0.0, 0.0)] if network == "contacts" else [])
    for index, (phase, run_amplitude) in enumerate(settings):
        run_folder = folder / (f"phase{index}" if run_amplitude else "static")
        run_folder.mkdir(exist_ok=True)
        deck = run_folder / layout.deck_name("plane_wave")
        values = deck_values(system, wave, gamma_hat, network, run_amplitude, phase, dt, n_steps, sample_every)
        deck.write_text(render_deck(text, values, source=f"lammps_inputs/{Path(template).name}"))
        output = run_folder / layout.PLANE_WAVE_TXT
        log = run_folder / layout.LAMMPS_LOG
        info = run_deck(deck, {layout.PLANE_WAVE_TXT: output}, log, inputs={layout.BACKBONE_DATA: data})
        wall += info.wall_seconds
        table = np.loadtxt(output, comments="#")
        if table.shape[0] != n_steps // sample_every + 1 or table[0, 0] != 0:
            raise RuntimeError(f"{output}: expected records from step 0 every {sample_every} steps")
        runs.append(table[:, 1:5] / norm)
        reported = dict(_DECK_LINE.findall(log.read_text(errors="replace")))
        masses.append(float(reported["mass_total"]))
        touching.append(int(float(reported["touching_grains"])))
    if network == "contacts":
        static = runs.pop()
        runs = [r - static for r in runs]
    if abs(masses[0] / system.masses.sum() - 1.0) > 1e-12:
        raise RuntimeError(f"LAMMPS masses sum to {masses[0]}, the system's to {system.masses.sum()}")
    velocity, displacement = combine_phases(runs[0], runs[1])
    times = dt * sample_every * np.arange(len(velocity))
    return LammpsPlaneWave(series=PlaneWaveSeries(times=times, velocity=velocity, displacement=displacement),
                           wall_seconds=wall, mass_total=masses[0], touching_grains=max(touching), n_bonds=n_bonds)


@dataclass
class CrossCheck:
    """One plane wave's damping from LAMMPS against the linear engine (:func:`cross_check`).

    Attributes
    ----------
    polarisation : str
    mode_number : int
    k_hat, gamma_hat : float
        |k| (1/d_small) and γ̂.
    center : float
        Ω of the engine's line (:func:`analysis.plane_waves.plane_wave_line`).
    width_line : float
        (a) Γ of the engine's line: FWHM of ω̂ Im χ.
    width_linear_fit : float
        (b) Γ of the damped-cosine fit to the linear equations' time series (same Δt, same window).
    width_lammps_fit : float
        Γ of the damped-cosine fit to LAMMPS's V(t) over 0 … ``fit_widths``/Γ_line.
    width_lammps_ft : float
        Γ of the line of LAMMPS's record (Fourier transform of X(t), :func:`analysis.plane_wave_decay.series_line`).
    series_difference : float
        max_t |V_LAMMPS − V_linear| (V(0) = 1).
    dt, t_record, t_fit : float
        Δt̂, record length and fit window end.
    wall_seconds : float
        LAMMPS wall time (both phases).
    touching_grains : int
        :attr:`LammpsPlaneWave.touching_grains`.
    """

    polarisation: str
    mode_number: int
    k_hat: float
    gamma_hat: float
    center: float
    width_line: float
    width_linear_fit: float
    width_lammps_fit: float
    width_lammps_ft: float
    series_difference: float
    dt: float
    t_record: float
    t_fit: float
    wall_seconds: float
    touching_grains: int


def cross_check(system: LinearSystem, box_lo: np.ndarray, polarisation: str, mode_number: int, gamma_hat: float,
                folder: Path, dt: float = 0.05, sample_every: int = 10, record_widths: float = 24.0,
                fit_widths: float = 4.0, amplitude: float = 1.0e-6, resolvent=None, axis: int = 0) -> CrossCheck:
    """Predict a plane wave's Γ with the linear engine, run it in LAMMPS, and measure Γ both ways.

    The engine's line (a) gives Ω and Γ; the record then lasts ``record_widths``/Γ (so X(t) has decayed
    before its Fourier transform is taken) and the damped cosine is fitted over 0 … ``fit_widths``/Γ, to
    LAMMPS's record and to the linear equations integrated with the same Δt (b).  ``resolvent``: a
    :class:`analysis.plane_waves.ModalResolvent` of ``system`` at ``gamma_hat`` (exact for the bonded network,
    and after one eigen-decomposition far cheaper than the sparse default).
    """
    wave = plane_wave(system, mode_number, polarisation, axis)
    line = plane_wave_line(system, wave, gamma_hat, resolvent=resolvent)
    n_steps = int(math.ceil(record_widths / line.width / dt / sample_every)) * sample_every
    run = run_plane_wave(system, box_lo, wave, gamma_hat, folder, amplitude=amplitude, dt=dt, n_steps=n_steps,
                         sample_every=sample_every)
    linear = linear_time_series(system, wave, gamma_hat, dt, n_steps, sample_every)
    t_fit = fit_widths / line.width
    fit_lammps = damped_cosine_fit(run.series, t_fit, line.center, line.width)
    fit_linear = damped_cosine_fit(linear, t_fit, line.center, line.width)
    ft = series_line(system, wave, gamma_hat, run.series)
    return CrossCheck(polarisation=polarisation, mode_number=int(mode_number), k_hat=wave.k_hat,
                      gamma_hat=float(gamma_hat), center=line.center, width_line=line.width,
                      width_linear_fit=fit_linear.width, width_lammps_fit=fit_lammps.width, width_lammps_ft=ft.width,
                      series_difference=float(np.max(np.abs(run.series.velocity - linear.velocity))), dt=float(dt),
                      t_record=float(run.series.times[-1]), t_fit=float(t_fit), wall_seconds=run.wall_seconds,
                      touching_grains=run.touching_grains)
