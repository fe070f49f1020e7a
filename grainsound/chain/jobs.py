"""The jobs of system ``chain``: render, run, extract, solve, figures (its summary is
:mod:`grainsound.chain.summary`).

Each job reads files and writes files, nothing else, so Snakemake decides what
reruns (``workflow/rules/chain.smk``); every file a job reads or writes is an argument (the rule
script passes the rule's declared inputs and outputs by name).  Tests, scripts and notebooks call
the same functions (:func:`run_point` chains the first three in one folder, under
:mod:`analysis.layout`'s file names).
"""

from __future__ import annotations

import json
import logging
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.chain_fit import WaveFit, fit_chain
from analysis import layout
from analysis.figures import plot_dispersion, plot_profiles, plot_snapshots, save_figure_files
from analysis.health import assess, signal_is_finite
from analysis.linear_response import AbsorbingLayer, chain_system, driven_response, energy_balance
from analysis.atomic import atomic_write_csv, atomic_write_text
from analysis.results import load_run, provenance, write_linear_run, write_run
from analysis.signals import ChainSignal
from analysis.waves import fit_slabs
from analysis.theory import q_hat_continuum, q_hat_lattice, q_hat_lattice_verlet
from grainsound.chain.plan import deck_variables, plan_chain_run
from grainsound.common.decks import render_deck
from grainsound.common.runner import run_and_record
from grainsound.chain.spec import ChainRun
from grainsound.common.specs import spec_from_dict

__all__ = ["DECK_WRITES", "render_run", "execute_run", "extract_run", "solve_linear_run", "make_figures", "run_point",
           "run_points", "LINEAR_FLOOR", "LAYER_WAVELENGTHS"]

log = logging.getLogger("grainsound")

#: The files the chain deck writes, each moved to its declared path when the deck completes.
DECK_WRITES = layout.DECK_WRITES[layout.template_name("chain")]
#: Linear engine: grains whose |û| is below this fraction of the drive are left out of the fit.  The
#: solve is exact to ~1e-15 relative; 1e-9 keeps six orders of magnitude above that round-off.
LINEAR_FLOOR = 1.0e-9
#: Linear engine: the absorbing layer appended behind the configured chain spans this many
#: wavelengths 2π/Re q̂ (continuum q̂); its reflection (analysis.linear_response.layer_reflection_estimate)
#: then biases the fitted k̂ by ≤ 1.3e-11 and α̂ by ≤ 1.5e-10 on the validation matrix
#: (tests/test_linear_engine.py; 40 wavelengths gave 1.3e-9 and 1.5e-8).  A longer layer costs
#: only grains of a banded solve: 13 points take about 1 s in all.
LAYER_WAVELENGTHS = 200.0
#: Energy balance of the solve: flagged above this relative residual (the solve reaches ~1e-15).
LINEAR_ENERGY_TOLERANCE = 1.0e-9


def render_run(run_params: dict, template: Path, deck_out: Path, params_out: Path) -> None:
    """Render the concrete deck and the parameter file of one run."""
    run = spec_from_dict(ChainRun, run_params)
    plan = plan_chain_run(run)
    text = render_deck(Path(template).read_text(encoding="utf-8"), deck_variables(run, plan),
                       source=f"lammps_inputs/{Path(template).name}")
    payload = {"run": run.as_dict(), "plan": plan.as_dict(), "template": Path(template).name}
    atomic_write_text(Path(params_out), json.dumps(payload, indent=2, sort_keys=True))
    atomic_write_text(Path(deck_out), text)


def execute_run(deck: Path, params: Path, outputs: dict[str, Path], run_json: Path, lammps_log: Path,
                mpi_ranks: int = 1) -> None:
    """Run a rendered deck; its ``outputs`` land at their declared paths, ``run_json`` is written last.

    ``outputs`` maps each file the deck writes (:data:`DECK_WRITES`) to its declared path.  ``mpi_ranks`` is how the run is executed, not what it is: it is not in
    ``params`` (the run's identity), so changing it reruns nothing.
    """
    expected = set(DECK_WRITES)
    if set(outputs) != expected:
        raise ValueError(f"outputs of a chain run: {sorted(outputs)}; the deck writes exactly {sorted(expected)}")
    payload = json.loads(Path(params).read_text())
    info = run_and_record(Path(deck), outputs, Path(run_json), Path(lammps_log), mpi_ranks=mpi_ranks)
    log.info("run %s: %.1f s wall on %d rank(s), %.3g atom-steps/s", payload["run"]["run_id"],
             info.wall_seconds, mpi_ranks, info.atom_steps_per_second)


def extract_run(params: Path, run_json: Path, deck: Path, initial: Path, signal: Path, final: Path,
                energy: Path, health: Path, result: Path) -> None:
    """Fit α̂, k̂ from a finished run's dumps and write its HDF5 ``result``.

    ``initial``, ``signal``, ``final``, ``energy`` and ``health`` are the files the deck wrote
    (:mod:`analysis.layout`: ``initial.dump``, ``signal.dump``, ``final.dump``, ``energy.txt``,
    ``health.txt``).
    """
    payload = json.loads(Path(params).read_text())
    run, plan = payload["run"], payload["plan"]
    info = json.loads(Path(run_json).read_text())
    chain_signal = ChainSignal.from_dumps(initial, signal, run, plan["dt_hat"], plan["duration"])
    if signal_is_finite(chain_signal):
        fit = fit_chain(chain_signal)
    else:  # never fit NaN/inf: the row must not look like a result
        fit = WaveFit(method={"continuous": "lockin", "pulse": "pulse"}[run["mode"]],
                      status="invalid: non-finite signal")
    assessed = assess(chain_signal, fit.scalars(), run, plan, initial=initial, final=final, energy=energy,
                      health=health)
    if fit.status == "ok" and not assessed.finite_ok:
        fit = WaveFit(method=fit.method, status="invalid: non-finite fit", profile=fit.profile)
    w, g = run["omega_hat"], run["gamma_hat"]
    lat, cont = complex(q_hat_lattice(w, g)), complex(q_hat_continuum(w, g))
    # the time-discrete chain with the coefficients the deck integrated (corrected: the exact lattice)
    verlet = complex(q_hat_lattice_verlet(w, plan.get("gamma_deck", g), plan["dt_hat"], plan.get("kappa_deck", 1.0)))
    theory = {"k_hat_lattice": lat.real, "alpha_hat_lattice": lat.imag, "k_hat_continuum": cont.real,
              "alpha_hat_continuum": cont.imag, "k_hat_verlet": verlet.real, "alpha_hat_verlet": verlet.imag}
    write_run(result, signal=chain_signal, fit=fit, parameters=run, plan=plan,
              deck_text=Path(deck).read_text(), theory=theory, run_info=info,
              prov=provenance(info.get("lammps_version", "")), health=assessed.as_dict())
    log.info("extract %s: k̂=%.6g (lattice %.6g), α̂=%.6g (lattice %.6g), %d grains, %s", run["run_id"],
             fit.k_hat, lat.real, fit.alpha_hat, lat.imag, fit.n_fit, fit.status)
    log.info("health %s: energy residual %.3g (ok=%s), finite=%s, contacts opened=%d, valid=%s", run["run_id"],
             assessed.energy_residual, assessed.energy_ok, assessed.finite_ok, assessed.contacts_opened,
             assessed.valid)


def solve_linear_run(run_params: dict, result: Path) -> None:
    """``engine: linear``: the steady state of the run's chain from one sparse solve, fitted like a run.

    The chain is the deck's (N grains at spacing a = 1 − δ0, grain 0 driven, κ = m = 1) followed
    by an absorbing layer of :data:`LAYER_WAVELENGTHS` wavelengths before the fixed end, so the
    steady state is the outgoing wave the LAMMPS run records before any reflection returns.  The
    fit is the slab fit of ``analysis.linear_response`` with one grain per slab (x in spacings), so
    k̂ and α̂ are per spacing as in ``summary.csv``; grains 2 … N−1 whose |û| exceeds
    :data:`LINEAR_FLOOR` of the drive are used (grain 1 is the first contact, left out as in the
    LAMMPS fit).
    """
    run = spec_from_dict(ChainRun, run_params)
    spacing = 1.0 - run.overlap
    # The layer is sized by the long-wavelength (continuum) wavenumber per spacing, Re q̂_c: only
    # its reflection depends on this design choice, never the physics of the fitted chain.
    k_design = complex(q_hat_continuum(run.omega_hat, run.gamma_hat)).real
    n_layer = int(math.ceil(LAYER_WAVELENGTHS * 2 * math.pi / k_design)) + 1
    system = chain_system(run.n_grains + n_layer + 1, overlap=run.overlap)
    layer_start = (run.n_grains - 1) * spacing
    layer = AbsorbingLayer.designed(system, run.omega_hat, k_design / spacing, LAYER_WAVELENGTHS)
    layer = AbsorbingLayer(layer_start, layer_start + n_layer * spacing, layer.rate_max, layer.exponent)
    response = driven_response(system, run.omega_hat, run.gamma_hat, layer)
    balance = energy_balance(system, response)
    z = response.x_amplitude[: run.n_grains]
    j = np.arange(run.n_grains)
    used = (j >= 2) & (j <= run.n_grains - 1) & (np.abs(z) > LINEAR_FLOOR)
    slabs = fit_slabs(j.astype(float), z, used, slab_width=1.0, x_min=-0.5, x_max=run.n_grains - 0.5,
                      omega_hat=run.omega_hat, average="coherent")
    finite = bool(np.all(np.isfinite(z)))
    profile = {"amplitude": np.abs(z), "phase": np.unwrap(np.angle(z)), "used": used}
    if slabs.status == "ok" and finite:
        fit = WaveFit(k_hat=slabs.k_hat, alpha_hat=slabs.alpha_hat, c_hat=run.omega_hat / slabs.k_hat,
                      n_fit=int(used.sum()), j_first=int(j[used][0]), j_last=int(j[used][-1]),
                      k_residual=slabs.k_residual, alpha_residual=slabs.alpha_residual,
                      k_stderr=slabs.k_hat_err, alpha_stderr=slabs.alpha_hat_err, method="linear", status="ok",
                      profile=profile)
    else:
        fit = WaveFit(method="linear", status=f"no fit: {slabs.status}" if finite else "invalid: non-finite solve",
                      profile=profile)
    energy_ok = abs(balance.relative_residual) < LINEAR_ENERGY_TOLERANCE
    health = {"energy_residual": balance.relative_residual, "energy_ok": energy_ok, "finite_ok": finite,
              "contacts_opened": 0,  # the linear model's contact network is fixed by construction
              "valid": energy_ok and finite, "power_in": balance.power_in, "dashpot_loss": balance.dashpot_loss,
              "layer_loss": balance.layer_loss}
    w, g = run.omega_hat, run.gamma_hat
    lat, cont = complex(q_hat_lattice(w, g)), complex(q_hat_continuum(w, g))
    theory = {"k_hat_lattice": lat.real, "alpha_hat_lattice": lat.imag, "k_hat_continuum": cont.real,
              "alpha_hat_continuum": cont.imag}
    plan = {"dt_hat": math.nan, "integrator_error": 0.0, "n_grains_solved": system.n_grains,
            "layer_start_x": layer.start_x, "layer_end_x": layer.end_x, "layer_rate_max": layer.rate_max,
            "floor": LINEAR_FLOOR}
    info = {"wall_seconds": response.solve_seconds, "n_steps": 0, "loop_seconds": math.nan,
            "atom_steps_per_second": math.nan, "solve_residual": response.residual,
            "n_unknowns": response.n_unknowns}
    write_linear_run(result, x0=system.positions[: run.n_grains, 0], amplitude=z, fit=fit,
                     parameters=run.as_dict(), plan=plan, theory=theory, run_info=info, prov=provenance(),
                     health=health)
    log.info("linear %s: k̂=%.10g (lattice %.10g), α̂=%.10g (lattice %.10g), %d grains, energy residual %.2e, "
             "%.3f s", run.run_id, fit.k_hat, lat.real, fit.alpha_hat, lat.imag, fit.n_fit,
             balance.relative_residual, response.solve_seconds)


def make_figures(summary: Path, results: list[Path], name: str, *, dispersion: tuple[Path, Path],
                 snapshot: tuple[Path, Path], profile: tuple[Path, Path]) -> None:
    """Dispersion, snapshot and profile figures of a sweep, each written to its ``(png, pdf)`` paths."""
    frame = pd.read_csv(summary)
    loaded = [load_run(p) for p in results]
    loaded.sort(key=lambda r: (r.parameters["omega_hat"], r.parameters["gamma_hat"]))
    prov = {key: value for key, value in (loaded[0].provenance if loaded else {}).items() if key != "created_utc"}
    prov["sweep"] = name
    save_figure_files(plot_dispersion(frame, title=f"{name}: 1D chain vs theory"), *dispersion, prov)

    def label(r):
        return f"ω̂={r.parameters['omega_hat']:g}, γ̂={r.parameters['gamma_hat']:g}"

    save_figure_files(plot_snapshots([(label(r), *r.snapshot(), r.parameters["amplitude"]) for r in loaded],
                                     title=f"{name}: displacement at the end of each run"), *snapshot, prov)
    save_figure_files(plot_profiles([(label(r), r.profile(), r.fit) for r in loaded],
                                    title=f"{name}: amplitude profiles (dots: fit window)"), *profile, prov)


def run_point(run: ChainRun, folder: Path, template: Path, mpi_ranks: int = 1) -> Path:
    """Render, run and extract one run in ``folder`` (outside Snakemake, under the layout's file
    names); return the result path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    deck, params = folder / layout.deck_name("chain"), folder / layout.PARAMS_JSON
    run_json, result = folder / layout.RUN_JSON, folder / layout.RESULT_H5
    render_run(run.as_dict(), Path(template), deck, params)
    execute_run(deck, params, {n: folder / n for n in DECK_WRITES}, run_json,
                folder / layout.LAMMPS_LOG, mpi_ranks=mpi_ranks)
    extract_run(params, run_json, deck, initial=folder / layout.INITIAL_DUMP, signal=folder / layout.SIGNAL_DUMP,
                final=folder / layout.FINAL_DUMP, energy=folder / layout.ENERGY_TXT,
                health=folder / layout.HEALTH_TXT, result=result)
    return result


def run_points(runs: list[ChainRun], base: Path, template: Path, workers: int = 2) -> dict[str, Path]:
    """Run several points in parallel worker processes; ``{run_id: result path}``."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {run.run_id: pool.submit(run_point, run, Path(base) / run.run_id, template) for run in runs}
        return {key: fut.result() for key, fut in futures.items()}
