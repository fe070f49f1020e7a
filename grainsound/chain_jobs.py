"""The jobs of system ``chain``: render, run, extract, aggregate, figures.

Each job reads files and writes files, nothing else, so Snakemake decides what
reruns (``workflow/rules/chain.smk``); tests, scripts and notebooks call the same
functions (:func:`run_point` chains the first three in one folder).  Path
patterns live in :mod:`grainsound.paths`.
"""

from __future__ import annotations

import json
import logging
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from analysis.extract import WaveFit, fit_chain
from analysis.figures import plot_dispersion, plot_profiles, plot_snapshots, save_figure
from analysis.health import assess, signal_is_finite
from analysis.results import (SUMMARY_COLUMNS, TIMING_COLUMNS, atomic_write_csv, load_run, provenance,
                              summary_row, timing_row, write_run)
from analysis.signals import ChainSignal
from analysis.theory import q_hat_continuum, q_hat_lattice, q_hat_lattice_verlet
from grainsound.chain import deck_variables, plan_chain_run
from grainsound.decks import render_deck
from grainsound.runner import atomic_write_text, run_deck, write_run_json
from grainsound.specs import ChainRun, spec_from_dict

__all__ = ["render_run", "execute_run", "extract_run", "aggregate", "make_figures", "RUN_OUTPUTS",
           "run_point", "run_points"]

log = logging.getLogger("grainsound")

#: Files a chain deck writes, moved into the run folder only when the deck completes.
RUN_OUTPUTS = ["initial.dump", "signal.dump", "drive.txt", "final.dump", "energy.txt"]


def render_run(run_params: dict, template: Path, deck_out: Path, params_out: Path) -> None:
    """Render the concrete deck and the parameter file of one run."""
    run = spec_from_dict(ChainRun, run_params)
    plan = plan_chain_run(run)
    text = render_deck(Path(template).read_text(encoding="utf-8"), deck_variables(run, plan),
                       source=f"lammps_inputs/{Path(template).name}")
    payload = {"run": run.as_dict(), "plan": plan.as_dict(), "template": Path(template).name}
    atomic_write_text(Path(params_out), json.dumps(payload, indent=2, sort_keys=True))
    atomic_write_text(Path(deck_out), text)


def execute_run(deck: Path, params: Path, run_json: Path, log_path: Path, mpi_ranks: int = 1) -> None:
    """Run a rendered deck; its outputs land next to ``run_json``, which is written last.

    ``mpi_ranks`` is how the run is executed, not what it is: it is not in ``params``
    (the run's identity), so changing it reruns nothing.
    """
    payload = json.loads(Path(params).read_text())
    folder = Path(run_json).parent
    info = run_deck(Path(deck), RUN_OUTPUTS, folder, Path(log_path), mpi_ranks=mpi_ranks)
    version = ""
    for line in Path(log_path).read_text(errors="replace").splitlines()[:3]:
        if line.startswith("LAMMPS ("):
            version = line.strip()
    write_run_json(Path(run_json), info, {"lammps_version": version})
    log.info("run %s: %.1f s wall on %d rank(s), %.3g atom-steps/s", payload["run"]["run_id"],
             info.wall_seconds, mpi_ranks, info.atom_steps_per_second)


def extract_run(params: Path, run_json: Path, deck: Path, result: Path) -> None:
    """Fit α̂, k̂ from a finished run and write its HDF5 result."""
    payload = json.loads(Path(params).read_text())
    run, plan = payload["run"], payload["plan"]
    folder = Path(run_json).parent
    info = json.loads(Path(run_json).read_text())
    signal = ChainSignal.from_run_folder(folder, run, plan["dt_hat"], plan["duration"])
    if signal_is_finite(signal):
        fit = fit_chain(signal)
    else:  # never fit NaN/inf: the row must not look like a result
        fit = WaveFit(method={"continuous": "lockin", "pulse": "pulse"}[run["mode"]],
                      status="invalid: non-finite signal")
    health = assess(folder, signal, fit.scalars(), run, plan)
    if fit.status == "ok" and not health.finite_ok:
        fit = WaveFit(method=fit.method, status="invalid: non-finite fit", profile=fit.profile)
    w, g = run["omega_hat"], run["gamma_hat"]
    lat, cont = complex(q_hat_lattice(w, g)), complex(q_hat_continuum(w, g))
    verlet = complex(q_hat_lattice_verlet(w, g, plan["dt_hat"]))
    theory = {"k_hat_lattice": lat.real, "alpha_hat_lattice": lat.imag, "k_hat_continuum": cont.real,
              "alpha_hat_continuum": cont.imag, "k_hat_verlet": verlet.real, "alpha_hat_verlet": verlet.imag}
    write_run(result, signal=signal, fit=fit, parameters=run, plan=plan,
              deck_text=Path(deck).read_text(), theory=theory, run_info=info,
              prov=provenance(info.get("lammps_version", "")), health=health.as_dict())
    log.info("extract %s: k̂=%.6g (lattice %.6g), α̂=%.6g (lattice %.6g), %d grains, %s", run["run_id"],
             fit.k_hat, lat.real, fit.alpha_hat, lat.imag, fit.n_fit, fit.status)
    log.info("health %s: energy residual %.3g (ok=%s), finite=%s, contacts opened=%d, valid=%s", run["run_id"],
             health.energy_residual, health.energy_ok, health.finite_ok, health.contacts_opened, health.valid)


def aggregate(results: list[Path], summary: Path, timings: Path | None = None) -> pd.DataFrame:
    """Collect run results into ``summary.csv`` (one row per run, stable order, deterministic).

    Wall-clock numbers differ from run to run, so they go to ``timings`` (default
    ``timings.csv`` next to the summary), never into the summary.
    """
    loaded = [load_run(path) for path in results]
    order = ["mode", "omega_hat", "gamma_hat"]
    frame = pd.DataFrame([summary_row(r) for r in loaded], columns=SUMMARY_COLUMNS).sort_values(order)
    frame = frame.reset_index(drop=True)
    atomic_write_csv(frame, summary)
    times = pd.DataFrame([timing_row(r) for r in loaded], columns=TIMING_COLUMNS).sort_values(order)
    atomic_write_csv(times, Path(timings) if timings else Path(summary).with_name("timings.csv"))
    return frame


def make_figures(summary: Path, results: list[Path], out_dir: Path, name: str) -> None:
    """Dispersion, snapshot and profile figures (PNG and PDF) of a sweep."""
    out_dir = Path(out_dir)
    frame = pd.read_csv(summary)
    loaded = [load_run(p) for p in results]
    loaded.sort(key=lambda r: (r.parameters["omega_hat"], r.parameters["gamma_hat"]))
    prov = {key: value for key, value in (loaded[0].provenance if loaded else {}).items() if key != "created_utc"}
    prov["sweep"] = name
    save_figure(plot_dispersion(frame, title=f"{name}: 1D chain vs theory"), out_dir / "dispersion", prov)

    def label(r):
        return f"ω̂={r.parameters['omega_hat']:g}, γ̂={r.parameters['gamma_hat']:g}"

    save_figure(plot_snapshots([(label(r), r.signal(), r.parameters["amplitude"]) for r in loaded],
                               title=f"{name}: displacement at the end of each run"), out_dir / "snapshot", prov)
    save_figure(plot_profiles([(label(r), r.profile(), r.fit) for r in loaded],
                              title=f"{name}: amplitude profiles (dots: fit window)"), out_dir / "profile", prov)


def run_point(run: ChainRun, folder: Path, template: Path, mpi_ranks: int = 1) -> Path:
    """Render, run and extract one run in ``folder`` (outside Snakemake); return the result path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    deck, params = folder / "in.chain.lmp", folder / "params.json"
    render_run(run.as_dict(), Path(template), deck, params)
    execute_run(deck, params, folder / "run.json", folder / "log.lammps", mpi_ranks=mpi_ranks)
    extract_run(params, folder / "run.json", deck, folder / "result.h5")
    return folder / "result.h5"


def run_points(runs: list[ChainRun], base: Path, template: Path, workers: int = 2) -> dict[str, Path]:
    """Run several points in parallel worker processes; ``{run_id: result path}``."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {run.run_id: pool.submit(run_point, run, Path(base) / run.run_id, template) for run in runs}
        return {key: fut.result() for key, fut in futures.items()}
