"""The jobs of system ``waves``: render (with the packing's checks), run, extract, solve, figures
(its summary is :mod:`grainsound.waves.summary`).

Each job reads files and writes files (``workflow/rules/waves.smk``); every file a job reads or
writes is an argument (the rule script passes the rule's declared inputs and outputs by name).
Tests and scripts call the same functions (:func:`run_point` chains the first three in one
folder, under :mod:`analysis.layout`'s file names).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, replace
import logging
import os
import tempfile
from pathlib import Path

import numpy as np

from analysis import layout
from analysis.elastic import longitudinal_modulus
from analysis.health import (MAX_LINEAR_DEPARTURE, WAVES_ENERGY_RTOL, changed_force_share, linear_departure,
                             read_wall_force, waves_energy_balance)
from analysis.linear_response import LinearSystem, driven_response, energy_balance
from analysis.figures import save_figure_files, waves_dispersion_figure, waves_field_figure, waves_grain_motion_figure
from analysis.absorber import (MAX_ECHO_AT_WINDOW, REFERENCE_COPIES, ReflectionEstimate, absorber_reflection,
                               echo_at_window, with_reflection)
from analysis.atomic import atomic_write_csv, atomic_write_text
from analysis.results import load_packing, load_waves_run, provenance, provenance_time, write_waves_run
from analysis.signals import read_dump_positions
from analysis.spectral import fit_pulse_waves
from analysis.theory import q_hat_lattice, q_hat_lattice_verlet
from analysis.waves import fit_field, fit_waves
from grainsound.common.decks import render_deck
from grainsound.packing.data import write_bonded_data, write_cropped_data
from grainsound.common.runner import run_and_record
from grainsound.waves.spec import WavesRun
from grainsound.common.specs import spec_from_dict
from grainsound.waves.crop import CROP_AMPLITUDE_FLOOR, packing_for_run
from grainsound.waves.plan import (WALL_SKIP, absorber_damping, absorber_design, absorber_record,
                                   check_against_packing, deck_variables, packing_bounds, plan_on_packing,
                                   resolve_run)

__all__ = ["DECK_WRITES", "render_run", "execute_run", "extract_run", "linear_start_state", "write_linear_start", "solve_linear_run", "solve_linear_batch", "make_figures",
           "run_point", "LINEAR_ROUNDOFF", "LINEAR_ENERGY_TOLERANCE"]

log = logging.getLogger("grainsound")

#: The files the waves deck writes, each moved to its declared path when the deck completes.
DECK_WRITES = layout.DECK_WRITES[layout.template_name("waves")]
#: Linear engine: the solve's relative round-off (SuperLU, residual ~1e-15), as the "noise" of its
#: SNR; with the extraction's MIN_SNR = 1e3, grains above ~1e-10 of the largest amplitude are used.
LINEAR_ROUNDOFF = 1.0e-13
#: Linear engine: the energy balance of the solve is flagged above this relative residual.
LINEAR_ENERGY_TOLERANCE = 1.0e-9


def render_run(run_params: dict, template: Path, packing_h5: Path, deck_out: Path, params_out: Path) -> None:
    """Check the run against its packing (before any LAMMPS time), plan it, render deck and params.

    ``auto`` values (``drive.amplitude``, ``waves.absorber_*``) are resolved on the packing
    (:func:`grainsound.waves.plan.resolve_run`): ``params_out`` holds the resolved run as ``run`` (what
    the deck ran and the extraction reads) and the config's values as ``requested``.

    Raises :class:`~grainsound.common.specs.ConfigError` if the amplitude is too large for the packing's
    mean overlap or the channel too short for the schedule.
    """
    requested = spec_from_dict(WavesRun, run_params)
    packing = load_packing(packing_h5)
    # resolves the auto values, runs check_against_packing first; crops the channel where it saves
    plan = plan_on_packing(requested, packing)
    run = plan.run
    text = render_deck(Path(template).read_text(encoding="utf-8"), deck_variables(run, plan),
                       source=f"lammps_inputs/{Path(template).name}")
    payload = {"run": run.as_dict(), "requested": requested.as_dict(), "plan": plan.as_dict(),
               "template": Path(template).name}
    atomic_write_text(Path(params_out), json.dumps(payload, indent=2, sort_keys=True))
    atomic_write_text(Path(deck_out), text)
    log.info("render %s: Δt̂=%.4g (%s), %d steps, duration %.4g, fit target %.4g d, reflection-free %.4g d, "
             "A = %.3g, absorber %.4g d (%s)", run.run_id, plan.timestep.dt_hat, plan.timestep.limited_by,
             plan.n_steps, plan.duration, plan.fit_length_target, plan.reflection_free_length, run.amplitude,
             run.absorber_length, _absorber_note(plan.absorber))
    if plan.crop is not None:
        c = plan.crop
        log.info("render %s: cropped at x = %.4g d (the wave at ½ its estimated α̂ = %.3g falls to %g over %.4g d): "
                 "%d of %d grains simulated for %d steps (the whole channel: %d), %.3g× fewer atom-steps",
                 run.run_id, c.x_cut, c.alpha_estimate, CROP_AMPLITUDE_FLOOR, c.reach, c.n_kept, c.n_grains,
                 plan.n_steps, c.whole_n_steps, c.atom_step_saving)


def _absorber_note(design) -> str:
    """One line on a run's absorber design for the log."""
    if design is None:
        return "none"
    return (f"{design.slabs} slabs, strength {design.strength:.3g}, {design.length / design.wavelength:.2g} "
            f"wavelengths, set by {design.limited_by}, designed |R| {design.reflection_band:.2g}")


def execute_run(deck: Path, params: Path, packing_data: Path, outputs: dict[str, Path], run_json: Path,
                lammps_log: Path, mpi_ranks: int = 1, packing_h5: Path | None = None) -> None:
    """Run a rendered deck on the packing's data file; ``outputs`` (``{file name the deck writes:
    declared path}``, :data:`DECK_WRITES`) land at their paths, ``run_json`` is written last.

    ``network: bonds`` runs on ``bonded.data``, the packing with a bond at every contact
    (:func:`grainsound.packing.data.write_bonded_data`, from ``packing_h5``), written for this run.
    """
    expected = set(DECK_WRITES)
    if set(outputs) != expected:
        raise ValueError(f"outputs of a waves run: {sorted(outputs)}; the deck writes exactly {sorted(expected)}")
    payload = json.loads(Path(params).read_text())
    cropped = math.isfinite(float(payload.get("plan", {}).get("crop_x_cut", math.nan)))
    if cropped and packing_h5 is None:
        raise ValueError("a cropped run needs the packing's packing.h5 (which grains it keeps)")
    with tempfile.TemporaryDirectory() as scratch:
        inputs = {layout.PACKING_DATA: Path(packing_data)}
        if cropped:
            data = Path(scratch) / layout.PACKING_DATA
            write_cropped_data(Path(packing_data), packing_for_run(load_packing(packing_h5), payload["plan"]), data)
            inputs = {layout.PACKING_DATA: data}
        if payload["run"].get("network", "contacts") == "bonds":
            if packing_h5 is None:
                raise ValueError("network: bonds needs the packing's packing.h5 (its contact network)")
            bonded = Path(scratch) / layout.BONDED_DATA
            n_bonds = write_bonded_data(Path(packing_h5), Path(packing_data), bonded)
            log.info("run %s: %d bonds (the fixed network)", payload["run"]["run_id"], n_bonds)
            inputs = {layout.BONDED_DATA: bonded}
        if payload["run"].get("start", "rest") == "linear":
            if packing_h5 is None:
                raise ValueError("start: linear needs the packing's packing.h5 (its linear steady state)")
            start = Path(scratch) / layout.START_DUMP
            write_linear_start(payload, Path(packing_h5), start)
            inputs[layout.START_DUMP] = start
        info = run_and_record(Path(deck), outputs, Path(run_json), Path(lammps_log), mpi_ranks=mpi_ranks,
                              inputs=inputs)
    log.info("run %s: %.1f s wall on %d rank(s), %.3g atom-steps/s", payload["run"]["run_id"],
             info.wall_seconds, mpi_ranks, info.atom_steps_per_second)


def linear_start_state(payload: dict, packing) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(positions, velocities, û)`` of a run at step 0 on the time-discrete linear steady state.

    The steady state is that of the model the deck integrates (``payload``: the rendered params,
    :func:`render_run`): the run's network with κ̂' and γ̂' of the corrected dashpot, its Δt̂, its
    absorber and the wall drive A sin ω̂t̂ (lock-in amplitude iA; :func:`analysis.linear_response.driven_response`).
    With u_n = Re(û e^{−iω̂nΔt̂}) the positions are x⁰ = x_rest + Re û and the velocities the half
    step before, v^(−1/2) = (u_0 − u_{−1})/Δt̂ = Re[û (1 − e^{iω̂Δt̂})]/Δt̂: what the dashpot sees when
    step 0's forces are computed (``lammps_inputs/waves.lmp``, ``start = linear``).  The walls get
    their prescribed motion (the driven wall's backward-difference velocity A sin(ω̂Δt̂)/Δt̂).

    Returns
    -------
    positions, velocities : (N, D) arrays
        x⁰ (d_small) and v^(−1/2) (d_small per time unit), in grain order (LAMMPS id − 1).
    amplitude : (N, D) complex array
        û of every grain (d_small).
    """
    run, plan = payload["run"], payload["plan"]
    g = packing.grains
    x_rest = np.asarray(g["positions"], float)
    walls = np.asarray(g["walls"])
    system = LinearSystem.from_packing(packing, network=run.get("network", "contacts"),
                                       kappa=float(plan.get("kappa_deck", 1.0)))
    dt = float(plan["dt_hat"])
    response = driven_response(system, float(run["omega_hat"]), float(plan.get("gamma_deck", run["gamma_hat"])),
                               dt_hat=dt, eta=absorber_damping(spec_from_dict(WavesRun, run), x_rest[:, 0], walls))
    amplitude = 1j * float(run["amplitude"]) * response.displacement
    back = amplitude * (1.0 - np.exp(1j * float(run["omega_hat"]) * dt))
    return x_rest + amplitude.real, back.real / dt, amplitude


def write_linear_start(payload: dict, packing_h5: Path, path: Path) -> None:
    """Write :func:`linear_start_state` as the LAMMPS dump ``path`` that ``waves.lmp`` reads
    (``read_dump … box no replace yes``; the LAMMPS ids of the run's grains, cropped where its plan says,
    ``%.17g``)."""
    packing = packing_for_run(load_packing(packing_h5), payload["plan"])
    positions, velocities, _ = linear_start_state(payload, packing)
    n, dim = positions.shape
    pad = np.zeros((n, 3 - dim))
    ids = np.asarray(packing.grains.get("ids", np.arange(1, n + 1)))
    columns = np.column_stack([ids, positions, pad, velocities, pad])
    header = ("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp pp\n"
              "0 1\n0 1\n0 1\nITEM: ATOMS id x y z vx vy vz\n").format(n=n)
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(header)
        np.savetxt(handle, columns, fmt=["%d"] + ["%.17g"] * 6)


def _read_final(path: Path) -> np.ndarray:
    """final.dump rows (id type x vx fx ncontact0 ncontact changed closed), sorted by id."""
    return np.loadtxt(path, skiprows=9, ndmin=2)


def _packing_info(run_id: str, packing, packing_h5: Path, result: Path, system: LinearSystem | None = None) -> dict:
    """The packing's identity, statistics and quasi-static longitudinal speed for the result file.

    ``c_L_hat`` = √(M/ρ) from the relaxed uniaxial strain of the packing between its walls
    (:func:`analysis.elastic.longitudinal_modulus`, ρ of the grains with contacts): the
    independent speed that ĉ(ω̂ → 0) must reach (docs/waves.md, 'Independent speed c_L').  One static sparse solve
    (~0.02 s for 3000 grains).
    """
    results_root = Path(result).resolve().parents[2]
    stats = packing.stats
    elastic = longitudinal_modulus(system if system is not None else LinearSystem.from_packing(packing),
                                   wall_skip=WALL_SKIP)
    return {"packing_id": run_id, "n_grains": len(packing.grains["diameters"]),
            "packing_h5": os.path.relpath(Path(packing_h5).resolve(), results_root),
            "pressure": stats["pressure"], "phi": stats["phi"], "z": stats["z"],
            "z_no_rattlers": stats["z_no_rattlers"], "rattler_fraction": stats["rattler_fraction"],
            "c_L_hat": elastic.c_longitudinal, "c_L_all_hat": elastic.c_all, "modulus_M": elastic.modulus,
            "density": elastic.density, "density_coupled": elastic.density_coupled,
            "modulus_strain_residual": elastic.strain_residual}


def extract_run(params: Path, run_json: Path, deck: Path, initial: Path, signal: Path, final: Path,
                wall_force: Path, packing_h5: Path, result: Path) -> None:
    """Lock-in amplitudes, slab fit of α̂ and k̂ with errors, health flags → ``result``.

    ``initial``, ``signal``, ``final`` and ``wall_force`` are the files the deck wrote
    (:mod:`analysis.layout`: ``initial.dump``, ``signal.dump``, ``final.dump``, ``wall_force.txt``).
    A pulse run (``mode: pulse``) goes through :func:`analysis.spectral.fit_pulse_waves` instead: the
    summary values at the carrier, the whole band in the result's ``fit/slabs/spectral_*`` arrays."""
    payload = json.loads(Path(params).read_text())
    run, plan = payload["run"], payload["plan"]
    info = json.loads(Path(run_json).read_text())
    whole = load_packing(packing_h5)
    packing = packing_for_run(whole, plan)  # the grains the run simulated (cropped where its plan says)
    g = packing.grains
    _, ids0, x_initial = read_dump_positions(initial)
    steps, ids, x = read_dump_positions(signal)
    n = len(g["diameters"])
    if not (np.array_equal(ids0, np.asarray(g.get("ids", np.arange(1, n + 1)))) and np.array_equal(ids, ids0)):
        raise ValueError(f"{signal}: dump ids do not match the run's {n} grains of the packing")
    x0 = x_initial[0]
    time = steps * plan["dt_hat"]
    displacement = x - x0
    finite_ok = bool(np.isfinite(displacement).all())
    walls, rattler = np.asarray(g["walls"]), np.asarray(g["rattler"], bool)
    clean = np.where(np.isfinite(displacement), displacement, 0.0)
    if run["mode"] == "pulse":
        # the spectral ratios of coherent slab means over the whole band; summary values at the carrier
        fit, _ = fit_pulse_waves(time, clean, x0, walls, rattler, run["omega_hat"], x_left=plan["packing_x_left"],
                                 x_right=plan["packing_x_right"], d_max=plan["packing_d_max"],
                                 amplitude=run["amplitude"], slab_width=run["slab_width"], wall_skip=WALL_SKIP,
                                 absorber_length=run["absorber_length"],
                                 reflection_free_length=plan["reflection_free_length"], c_max=plan["packing_c_max"])
    else:
        # waves.record = run keeps every frame from t̂ = 0 (the grain-motion figure); the lock-in uses the last periods
        lock = steps >= plan.get("lockin_start", plan["sample_start"])
        fit = fit_waves(time[lock], clean[lock], x0, walls == 0, rattler, run["omega_hat"],
                        x_left=plan["packing_x_left"], x_right=plan["packing_x_right"], d_max=plan["packing_d_max"],
                        slab_width=run["slab_width"], wall_skip=WALL_SKIP, absorber_length=run["absorber_length"],
                        reflection_free_length=plan["reflection_free_length"], average=run.get("slab_average", "median"))
        fit = _with_absorber_reflection(fit, run, plan, packing, absorber_damping(spec_from_dict(WavesRun, run), x0, walls))
    final_rows = _read_final(final)
    changed = final_rows[:, 7] > 0
    changed_backbone = int((changed & ~rattler).sum())
    closed = (final_rows[:, 8] > 0) if final_rows.shape[1] > 8 else np.zeros(len(final_rows), bool)
    closed_backbone = int((closed & ~rattler).sum())
    bonded = run.get("network", "contacts") == "bonds"
    # contacts: a change of a non-rattler's contact count departs from the linear model.  bonds: the
    # bonded pairs stay linear springs whatever their distance (their crossings of r_i + r_j are counted
    # and flagged, not fatal); only a pair that was not bonded and closed (pair granular acts) departs.
    health = {"finite_ok": finite_ok, "contacts_changed": int(changed.sum()),
              "contacts_changed_backbone": changed_backbone, "contacts_closed_backbone": closed_backbone,
              "contacts_closed": int(closed.sum()),
              "contacts_ok": (closed_backbone == 0) if bonded else changed_backbone == 0}
    # whether such a change matters is measured: the field against the linear model's in the fit window
    # the linear model the deck integrates (its network, κ̂' of the corrected dashpot): for the
    # departure below and the energy balance
    deck_system = LinearSystem.from_packing(packing, network=run.get("network", "contacts"),
                                            kappa=float(plan.get("kappa_deck", 1.0)))
    departure, share = (_linear_departure(fit, run, plan, deck_system, x0, walls, rattler, changed & ~rattler)
                        if run["mode"] != "pulse" else (math.nan, math.nan))
    health["linear_departure"], health["changed_force_share"] = departure, share
    linear_ok = bool(departure <= MAX_LINEAR_DEPARTURE)  # NaN (no window): the contact rule alone
    if run.get("start", "rest") == "linear":
        # started on the linear model, the run measures its departure from it: that decides, contacts or not
        # (NaN: no window and no channel to measure over, nothing the run can be trusted for)
        health["valid"] = bool(finite_ok and linear_ok)
    else:
        health["valid"] = bool(finite_ok and (health["contacts_ok"] or linear_ok))
    changes = (f"{closed_backbone} non-rattler grains touched a grain they are not bonded to" if bonded
               else f"{changed_backbone} non-rattler grains changed their contact count")
    health["reason"] = ("ok" if health["valid"] else "non-finite signal" if not finite_ok else
                        f"the field departs {departure:.2g} from the linear steady state it started on (allowed "
                        f"{MAX_LINEAR_DEPARTURE:g}; {changes})" if run.get("start", "rest") == "linear" else
                        f"{changes} and the field departs {departure:.2g} from the linear one "
                        f"(allowed {MAX_LINEAR_DEPARTURE:g})" if math.isfinite(departure) else changes)
    if health["valid"] and not health["contacts_ok"]:
        log.info("extract %s: %s (carrying %.2g of the contact force), but the field departs only %.2g from "
                 "the linear one (allowed %g): valid", run["run_id"], changes, share, departure, MAX_LINEAR_DEPARTURE)
    # its own flag (energy_ok), not part of valid: the lock-in balance holds for a window steady to
    # first order; an unsteady far field fails it even where the near-field fit is good (docs/waves.md)
    health.update(_energy_balance(initial, signal, wall_force, run, plan, packing, deck_system, steps, time, x0))
    if not health["energy_ok"]:
        # bonds: the budget counts the bonds' springs and dashpots only.  A pair no bond joins that touches
        # (a rattler hitting its cage, rattlers included here) acts through pair granular, outside it, and
        # a kick before the window leaves a slowly decaying transient in it (docs/waves.md), so say how many
        closings = (f"; {health['contacts_closed']} grains (rattlers included) touched a grain they are not "
                    "bonded to during the run, whose contact forces and the transients they start are outside "
                    "the bonds' budget" if bonded and health["contacts_closed"] else "")
        log.warning("extract %s: energy balance off by %.3g (allowed %g)%s", run["run_id"], health["energy_residual"],
                    WAVES_ENERGY_RTOL, closings)
    theory = {}
    if packing.protocol.get("lattice"):
        a = float(packing.protocol["spacing"])  # q̂ is per spacing a; α̂, k̂ here are per d
        # the time-discrete lattice with the coefficients the deck integrated (κ̂', γ̂' when corrected)
        qv = complex(q_hat_lattice_verlet(run["omega_hat"], plan.get("gamma_deck", run["gamma_hat"]), plan["dt_hat"],
                                          plan.get("kappa_deck", 1.0)))
        ql = complex(q_hat_lattice(run["omega_hat"], run["gamma_hat"]))
        theory = {"spacing": a, "k_hat_verlet": qv.real / a, "alpha_hat_verlet": qv.imag / a,
                  "k_hat_lattice": ql.real / a, "alpha_hat_lattice": ql.imag / a}
    packing_info = _packing_info(run["packing_id"], whole, packing_h5, result)
    slabs = dict(fit.fit.slabs)
    grains = {**fit.grains, "walls": walls, "rattler": rattler}
    write_waves_run(result, parameters=run, plan=plan, deck_text=Path(deck).read_text(), packing=packing_info,
                    time=time, displacement=displacement, grains=grains, fit=fit.scalars(), slabs=slabs,
                    theory=theory, health=health, run_info=info, prov=provenance(info.get("lammps_version", "")))
    f = fit.fit
    log.info("extract %s: k̂=%.6g±%.2g α̂=%.6g±%.2g over x∈[%.4g, %.4g) (%d slabs, %d grains), reliable=%s (%s); "
             "contacts changed %d (backbone %d)", run["run_id"], f.k_hat, f.k_hat_err, f.alpha_hat, f.alpha_hat_err,
             f.fit_x_min, f.fit_x_max, f.n_slabs, f.n_fit, fit.reliable, fit.reason, health["contacts_changed"],
             changed_backbone)


def _linear_departure(fit, run: dict, plan: dict, system: LinearSystem, x0: np.ndarray, walls: np.ndarray,
                      rattler: np.ndarray, changed: np.ndarray) -> tuple[float, float]:
    """``(departure, share)``: :func:`analysis.health.linear_departure` of the run's field from the
    time-discrete linear steady state of its packing over its fit window (without one, over the
    channel the window could have used: from the driven wall's skip to the absorber, the right wall or
    the reflection), and :func:`analysis.health.changed_force_share` of the grains in ``changed``.
    The linear model is the one the deck integrates: ``system`` (the run's network with κ̂'), γ̂'
    (``gamma_deck``: the corrected dashpot), Δt̂, absorber and drive (lock-in amplitude iA)."""
    share = changed_force_share(system.network.pairs, system.network.force, changed)
    f = fit.fit
    # no fitted window (e.g. unsteady from the first slab): the channel the window could have used
    x_min, x_max = ((f.fit_x_min, f.fit_x_max) if f.status == "ok" else
                    (plan["packing_x_left"] + WALL_SKIP * plan["packing_d_max"],
                     min(v for k, v in fit.window_limits.items() if k != "steady")))
    eta = absorber_damping(spec_from_dict(WavesRun, run), x0, walls)
    response = driven_response(system, run["omega_hat"], float(plan.get("gamma_deck", run["gamma_hat"])),
                               dt_hat=float(plan["dt_hat"]), eta=eta)
    z = np.asarray(fit.grains["amplitude_real"]) + 1j * np.asarray(fit.grains["amplitude_imag"])
    departure = linear_departure(z, 1j * run["amplitude"] * response.x_amplitude, x0, (walls == 0) & ~rattler,
                                 x_min, x_max, float(run["slab_width"]))
    return departure, share


def _with_absorber_reflection(fit, run: dict, plan: dict, packing, eta: np.ndarray, z: np.ndarray | None = None,
                              system: LinearSystem | None = None, reference_of=None):
    """A continuous run's fit with its layer's reflection (:func:`analysis.absorber.absorber_reflection`,
    the same two exact solves for both engines) and the flag above 1 %; unchanged without a layer.
    ``z`` is the run's own solve when it has one; ``system`` its channel's linear system and
    ``reference_of(network)`` the reference channel's, when the caller keeps them for several runs.
    The wave's q is the run's fitted k̂ + iα̂ when its fit succeeded, else the design's plane-wave
    estimate.  Where the fitted wave reaches the layer so weak that even
    total reflection would return less than ``MAX_ECHO_AT_WINDOW`` of it to the window's end
    (:func:`analysis.absorber.echo_at_window`), the reference solve is skipped: the measured
    reflection is NaN and its status gives that bound."""
    if not float(run["absorber_length"]) > 0:
        return fit
    f = fit.fit
    x_entrance = plan["packing_x_right"] - float(run["absorber_length"])
    layer = float(plan["absorber_design_reflection"])
    echo = echo_at_window(f.alpha_hat, x_entrance, f.fit_x_max) if f.status == "ok" else 1.0
    if echo < MAX_ECHO_AT_WINDOW:
        estimate = ReflectionEstimate(math.nan, f"not measured: a total reflection would return {echo:.1e} of the "
                                      "forward wave to the window's end", math.nan, math.nan, 0,
                                      layer_reflection=layer)
        log.info("run %s: absorber reflection not measured (echo bound %.1e at the window's end), %.3g the "
                 "layer's own", run["run_id"], echo, layer)
        return with_reflection(fit, estimate)
    q = (complex(f.k_hat, max(f.alpha_hat, 0.0)) if f.status == "ok" and f.k_hat > 0 else
         complex(plan["absorber_design_q_estimate_real"], plan["absorber_design_q_estimate_imag"]))
    reference = reference_of(run.get("network", "contacts")) if reference_of is not None else None
    estimate = absorber_reflection(packing, run["omega_hat"], run["gamma_hat"], eta, x_entrance=x_entrance, q=q,
                                   c_hat=plan["packing_c_longitudinal"], mean_mass=plan["packing_mean_mass"],
                                   x_min=plan["packing_x_left"] + WALL_SKIP * plan["packing_d_max"],
                                   slab_width=float(run["slab_width"]), z=z, network=run.get("network", "contacts"),
                                   system=system, reference=reference)
    estimate = replace(estimate, layer_reflection=layer)
    log.info("run %s: absorber reflection %.3g measured (%s), %.3g the layer's own; reference layer %.2g",
             run["run_id"], estimate.reflection, estimate.status, estimate.layer_reflection,
             estimate.reference_reflection)
    return with_reflection(fit, estimate)


def _energy_balance(initial: Path, signal: Path, wall_force: Path, run: dict, plan: dict, packing,
                    system: LinearSystem, steps, time, x0) -> dict:
    """The run's power budget over the recorded window (:func:`analysis.health.waves_energy_balance`)
    from the ``signal`` dump (all components), the ``initial`` dump and the ``wall_force`` table;
    ``system`` is the run's network with the deck's κ̂' (its stiffness)."""
    dim = packing.dimension
    axes = "xyz"[:dim]
    _, _, xyz0 = read_dump_positions(initial, axes=axes)
    _, _, xyz = read_dump_positions(signal, axes=axes)
    disp = xyz - xyz0[0][None]
    lengths = np.asarray(packing.box_lengths, float)
    disp[..., 1:] -= lengths[1:dim] * np.round(disp[..., 1:] / lengths[1:dim])  # periodic y (z): minimum image
    g = packing.grains
    walls = np.asarray(g["walls"])
    network = run.get("network", "contacts")
    # the balance is an identity of the simulated system: the coefficients the deck integrated
    # (κ̂', γ̂' when the dashpot is corrected, grainsound.common.timestep), not the physical ones
    kappa_deck = float(plan.get("kappa_deck", 1.0))
    touching = (system if network == "bonds" else
                LinearSystem.from_packing(packing, network="bonds", kappa=kappa_deck))  # every pair with δ > 0
    eta = absorber_damping(spec_from_dict(WavesRun, run), x0, walls)
    force_steps, wall_forces = read_wall_force(wall_force)
    return waves_energy_balance(time, disp, force_steps, wall_forces, steps, omega_hat=run["omega_hat"],
                                dt_hat=plan["dt_hat"], gamma_hat=float(plan.get("gamma_deck", run["gamma_hat"])),
                                masses=np.asarray(g["masses"], float), walls=walls, pairs=touching.network.pairs,
                                normals=touching.network.normal, eta=eta, stiffness=system.stiffness)


def solve_linear_run(run_params: dict, packing_h5: Path, result: Path) -> None:
    """``engine: linear``: the continuous-time steady state of the run's packing, fitted like a run.

    The packing's linearised equations (``analysis.linear_response``: Hookean contacts with their
    pre-stress, normal dashpots γ̂, masses, the deck's absorber as per-grain viscous damping
    (:func:`grainsound.waves.plan.absorber_damping`), left wall driven rigidly along x, right wall
    fixed) are solved at ω̂; the field goes through the same window, slabs, fit and reliability
    criteria as a LAMMPS run (:func:`analysis.waves.fit_field`), with no unsteadiness (it is the
    steady state) and an SNR against round-off.  The result file has the waves schema with an
    empty time signal, so ``summary.csv`` has the same columns.
    """
    _LinearPacking(Path(packing_h5), Path(result)).solve(spec_from_dict(WavesRun, run_params), Path(result))


class _LinearPacking:
    """What every linear run of one packing shares, made once: the packing, its bounds, its linear
    system per network, the packing's statistics and quasi-static modulus (a static solve) and the
    provenance (two ``git`` calls).  Rebuilt per run they cost about as much as the driven solve
    itself (docs/performance.md, 'Waves run overheads')."""

    def __init__(self, packing_h5: Path, first_result: Path):
        self.packing_h5 = Path(packing_h5)
        self.packing = load_packing(self.packing_h5)
        self.bounds = packing_bounds(self.packing)
        self._first_result = Path(first_result)
        self._systems: dict[str, LinearSystem] = {}
        self._info: dict[tuple[str, str], dict] = {}
        self.prov = provenance()

    def system(self, network: str) -> LinearSystem:
        if network not in self._systems:
            self._systems[network] = LinearSystem.from_packing(self.packing, network=network)
        return self._systems[network]

    def reference_system(self, network: str) -> LinearSystem:
        """The absorber reflection's reference channel (``REFERENCE_COPIES`` copies) on ``network``."""
        key = f"reference {network}"
        if key not in self._systems:
            self._systems[key] = LinearSystem.from_packing(self.packing, network=network, copies=REFERENCE_COPIES)
        return self._systems[key]

    def info(self, packing_id: str, network: str) -> dict:
        """:func:`_packing_info` of the packing ``packing_id`` on ``network``."""
        if (packing_id, network) not in self._info:
            self._info[packing_id, network] = _packing_info(packing_id, self.packing, self.packing_h5,
                                                            self._first_result, self.system(network))
        return self._info[packing_id, network]

    def solve(self, requested: WavesRun, result: Path) -> None:
        """One run (:func:`solve_linear_run`) into ``result``."""
        bounds, packing = self.bounds, self.packing
        design = absorber_design(requested, bounds)
        run = resolve_run(requested, bounds)  # the auto values on this packing, as the render job does
        check_against_packing(run, bounds)  # the amplitude against the mean overlap, as for LAMMPS
        g = packing.grains
        walls, rattler = np.asarray(g["walls"]), np.asarray(g["rattler"], bool)
        x0 = np.asarray(g["positions"], float)[:, 0]
        system = self.system(run.network)
        eta = absorber_damping(run, x0, walls)
        response = driven_response(system, run.omega_hat, run.gamma_hat, eta=eta)
        balance = energy_balance(system, response)
        z = run.amplitude * 1j * response.x_amplitude  # the deck's drive A sin ω̂t̂ has lock-in amplitude iA
        finite_ok = bool(np.isfinite(z).all())
        snr = np.abs(z) / (LINEAR_ROUNDOFF * np.abs(z).max())
        fit = fit_field(z, x0, walls == 0, rattler, run.omega_hat, x_left=bounds.x_left, x_right=bounds.x_right,
                        d_max=bounds.d_max, slab_width=run.slab_width, wall_skip=WALL_SKIP,
                        absorber_length=run.absorber_length, snr=snr, average=run.slab_average)
        plan = {"dt_hat": float("nan"), "integrator_error": 0.0, "duration": float("nan"),
                **{f"packing_{k}": v for k, v in asdict(bounds).items()}, **absorber_record(design)}
        fit = _with_absorber_reflection(fit, run.as_dict(), plan, packing, eta, z=response.x_amplitude,
                                        system=system, reference_of=self.reference_system)
        energy_ok = abs(balance.relative_residual) < LINEAR_ENERGY_TOLERANCE
        health = {"finite_ok": finite_ok, "contacts_changed": 0, "contacts_changed_backbone": 0,
                  "contacts_closed_backbone": 0, "contacts_closed": 0, "contacts_ok": True,  # the linear model's contact network is fixed by construction
                  "power_in": balance.power_in, "energy_residual": balance.relative_residual, "energy_ok": energy_ok,
                  "valid": bool(finite_ok and energy_ok),
                  "reason": "ok" if finite_ok and energy_ok else
                  f"solve energy residual {balance.relative_residual:.3g}" if finite_ok else "non-finite solve"}
        packing_info = self.info(run.packing_id, run.network)
        info = {"wall_seconds": response.solve_seconds, "n_steps": 0, "loop_seconds": float("nan"),
                "atom_steps_per_second": float("nan"), "solve_residual": response.residual,
                "n_unknowns": response.n_unknowns}
        grains = {**fit.grains, "walls": walls, "rattler": rattler}
        prov = {**self.prov, "created_utc": provenance_time()}
        write_waves_run(result, parameters=run.as_dict(), plan=plan, deck_text="", packing=packing_info,
                        time=np.zeros(0), displacement=np.zeros((0, len(x0))), grains=grains, fit=fit.scalars(),
                        slabs=dict(fit.fit.slabs), theory={}, health=health, run_info=info, prov=prov)
        f = fit.fit
        log.info("linear %s: k̂=%.6g±%.2g α̂=%.6g±%.2g over x∈[%.4g, %.4g) (%d slabs), reliable=%s (%s); energy "
                 "residual %.2e; %.3f s", run.run_id, f.k_hat, f.k_hat_err, f.alpha_hat, f.alpha_hat_err, f.fit_x_min,
                 f.fit_x_max, f.n_slabs, fit.reliable, fit.reason, balance.relative_residual, response.solve_seconds)


def solve_linear_batch(batch: dict, packing_h5: Path, results: list[Path]) -> None:
    """``engine: linear``: every run of one packing in one process (rule ``solve_waves_linear``).

    ``batch`` is :meth:`grainsound.waves.plan.LinearBatch.as_dict`; ``results`` holds one file per
    run, in the batch's order, each in the run's own folder (checked: a mismatch would file one
    run's result under another's name).  Each run is :func:`solve_linear_run`, on the packing, linear
    system and packing statistics made once for the batch.
    """
    runs = batch["runs"]
    if len(runs) != len(results):
        raise ValueError(f"packing {batch['packing_id']}: {len(runs)} runs but {len(results)} result files")
    for run, result in zip(runs, results):
        if Path(result).parent.name != run["run_id"]:
            raise ValueError(f"{result}: not the folder of run {run['run_id']}")
    if not runs:
        return
    shared = _LinearPacking(Path(packing_h5), Path(results[0]))
    for run, result in zip(runs, results):
        shared.solve(spec_from_dict(WavesRun, run), Path(result))


def make_figures(summary: Path, by_pressure: Path, field_results: list[Path], name: str, *,
                 dispersion: tuple[Path, Path], displacement: tuple[Path, Path], amplitude: tuple[Path, Path],
                 grain_motion: tuple[Path, Path]) -> None:
    """Figures of a waves sweep, each written to its ``(png, pdf)`` paths: α̂, ĉ, ĉ/c_L against ω̂γ̂
    by pressure (``dispersion``, Figs. 4.8/4.9), Re Z against x₀ (``displacement``, Figs. 4.6/4.7),
    |Z| against x₀ with the fit (``amplitude``, Fig. 5.2) and grain x(t) (``grain_motion``, Fig. 5.1)
    for ``field_results``."""
    import pandas as pd  # here, not at import: the run and solve jobs import this module too

    frame, table = pd.read_csv(summary), pd.read_csv(by_pressure)
    loaded = [load_waves_run(p) for p in field_results]
    prov = {key: value for key, value in (loaded[0].provenance if loaded else {}).items() if key != "created_utc"}
    prov["sweep"] = name
    engine = ", ".join(sorted(set(frame["engine"])))
    save_figure_files(waves_dispersion_figure(table, frame, title=f"{name} ({engine}): mean ± std over seeds; hollow "
                                              "grey: unreliable fits (flags, not data)"), *dispersion, prov)
    save_figure_files(waves_field_figure(loaded, "displacement", title=f"{name}: in-phase displacement Re Z/A"),
                      *displacement, prov)
    save_figure_files(waves_field_figure(loaded, "amplitude", title=f"{name}: amplitude |Z|/A and the slab fit"),
                      *amplitude, prov)
    save_figure_files(waves_grain_motion_figure(loaded, title=f"{name}: grain motion x(t), four depths in the fit "
                                                "window"), *grain_motion, prov)


def run_point(run: WavesRun, folder: Path, template: Path, packing_h5: Path, packing_data: Path,
              mpi_ranks: int = 1) -> Path:
    """Render, run and extract one run in ``folder`` (outside Snakemake, under the layout's file
    names); return the result path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    deck, params = folder / layout.deck_name("waves"), folder / layout.PARAMS_JSON
    run_json, result = folder / layout.RUN_JSON, folder / layout.RESULT_H5
    render_run(run.as_dict(), Path(template), Path(packing_h5), deck, params)
    execute_run(deck, params, Path(packing_data), {n: folder / n for n in DECK_WRITES}, run_json,
                folder / layout.LAMMPS_LOG, mpi_ranks=mpi_ranks, packing_h5=Path(packing_h5))
    extract_run(params, run_json, deck, initial=folder / layout.INITIAL_DUMP, signal=folder / layout.SIGNAL_DUMP,
                final=folder / layout.FINAL_DUMP, wall_force=folder / layout.WALL_FORCE_TXT,
                packing_h5=Path(packing_h5), result=result)
    return result
