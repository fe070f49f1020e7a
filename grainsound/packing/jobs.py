"""The jobs of system ``packing``: build one packing, draw the figures (its summary is
:mod:`grainsound.packing.summary`).  Every file a job reads or writes is an argument."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import layout
from analysis.figures import plot_packing, plot_packing_sweep, save_figure_files
from analysis.packing import net_forces, packing_stats
from analysis.atomic import atomic_write_csv
from analysis.results import is_complete, load_packing, provenance, write_packing
from grainsound.packing.plan import check as check_packing
from grainsound.packing.protocol import (CHECK_DT, MAX_ITERATIONS, STATIC_KE_PER_GRAIN, PackingFailed,
                                         build_packing)
from grainsound.packing.spec import PackingRun
from grainsound.common.specs import spec_from_dict

__all__ = ["FORCE_BALANCE_LIMIT", "run_packing_job", "plot_packing_file", "plot_packing_table"]

#: Largest net force on a non-rattler, relative to the mean contact force, for force balance.
FORCE_BALANCE_LIMIT = 1.0e-6


def run_packing_job(params: dict, h5_out: Path, data_out: Path, lammps_log: Path, templates: dict[str, Path],
                    progress=print, mpi_ranks: int = 1, start_h5: Path | None = None) -> None:
    """Build one packing and write its data file and HDF5 result (the Snakemake job).

    Work happens in a scratch folder next to the outputs; the data file is moved into place
    and the HDF5 file (marked complete last) is written only after every check passed, so
    an interrupted or failed job leaves no output that looks valid.  The LAMMPS log is
    copied to ``lammps_log`` whatever happens.  ``mpi_ranks`` is the rank count of the LAMMPS
    driver (the rule's threads); it changes round-off only, never what the packing is.  ``start_h5`` is
    the packing a decompressed build starts from (``packing.decompress_from``; the rule's declared input).
    """
    run = spec_from_dict(PackingRun, params)
    check_packing(run)  # geometry errors name the key, before any LAMMPS time
    h5_out, data_out, lammps_log = Path(h5_out), Path(data_out), Path(lammps_log)
    h5_out.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=".scratch-", dir=h5_out.parent))
    try:
        try:
            outcome = build_packing(run, scratch, templates, progress=progress, mpi_ranks=mpi_ranks,
                                    start=None if start_h5 is None else Path(start_h5))
        except Exception as exc:  # a LAMMPS ERROR line or a failed check: say where the log is
            raise PackingFailed(f"{exc} (LAMMPS log: {lammps_log})") from exc
        stats, network, rattlers = packing_stats(outcome.positions - outcome.box_lo, outcome.diameters,
                                                 outcome.box_lengths, kappa=run.kappa, periodic=run.periodic)
        # the contact-level stress must reproduce LAMMPS's virial (same contacts, same law)
        lammps_diag = outcome.stress_lammps[: run.dimension]
        mismatch = np.abs(np.diag(stats.stress) / lammps_diag - 1.0).max()
        if mismatch > 1e-8:
            raise PackingFailed(f"{run.run_id}: contact stress differs from LAMMPS's virial by {mismatch:.2e} "
                                f"(LAMMPS log: {lammps_log})")
        if not stats.max_force_residual < FORCE_BALANCE_LIMIT:
            raise PackingFailed(
                f"{run.run_id}: not force-balanced: the largest net force on a non-rattler is "
                f"{stats.max_force_residual:.3g} of the mean contact force (limit {FORCE_BALANCE_LIMIT:g}; "
                f"LAMMPS log: {lammps_log})")
        check = {
            "ke_max_per_grain": outcome.ke_max_per_grain,
            "ke_mean_per_grain_max": outcome.ke_mean_per_grain_max,
            "check_time": run.check_time,
            "static_ke_limit": STATIC_KE_PER_GRAIN,
            "pressure_after_check": float(np.mean(outcome.stress_after_check[: run.dimension])),
            "fmax_lammps": outcome.fmax_lammps,
        }
        protocol = {"cycles": outcome.cycles_json(), "n_cycles": len(outcome.cycles),
                    "wall_seconds": outcome.wall_seconds, "ftol": outcome.ftol, "ftol_loose": outcome.ftol_loose,
                    "max_iterations_per_cycle": MAX_ITERATIONS, "check_dt": CHECK_DT,
                    "deck_pressure": outcome.deck_pressure, "mpi_ranks": outcome.mpi_ranks}
        shutil.move(str(scratch / layout.PACKING_DATA), data_out)
        try:
            write_packing(
                h5_out, parameters=run.as_dict(), positions=outcome.positions, diameters=outcome.diameters,
                masses=outcome.masses, types=outcome.types, walls=outcome.walls, box_lo=outcome.box_lo,
                box_lengths=outcome.box_lengths, stats=stats, network=network, rattlers=rattlers,
                net_force=net_forces(run.n_grains, network), stress_lammps=outcome.stress_lammps,
                stress_after_check=outcome.stress_after_check, check=check, protocol=protocol,
                decks=outcome.decks, prov=provenance(outcome.lammps_version))
        except BaseException:
            data_out.unlink(missing_ok=True)  # no data file without its complete packing.h5
            raise
    finally:
        if (scratch / layout.LAMMPS_LOG).exists():
            lammps_log.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(scratch / layout.LAMMPS_LOG, lammps_log)
        shutil.rmtree(scratch, ignore_errors=True)


def cached_packing(run: PackingRun, folder: Path, templates: dict[str, Path], progress=print,
                   mpi_ranks: int = 1) -> Path:
    """The packing of ``run`` in ``folder`` (``packing.h5``, ``packing.data``, ``log.lammps``): built there by
    :func:`run_packing_job` unless a complete one is already there.  For studies and benchmarks that
    keep their own packing outside a sweep; ``progress`` hears whether it was built (and how long it
    took) or reused.  Returns the ``packing.h5`` path."""
    import time

    folder = Path(folder)
    h5 = folder / layout.PACKING_H5
    if is_complete(h5):
        progress(f"packing {run.run_id}: reused from {folder}")
        return h5
    start = time.perf_counter()
    run_packing_job(run.as_dict(), h5, folder / layout.PACKING_DATA, folder / layout.LAMMPS_LOG, templates,
                    progress=lambda message: None, mpi_ranks=mpi_ranks)
    progress(f"packing {run.run_id}: built in {time.perf_counter() - start:.1f} s on {mpi_ranks} rank(s)")
    return h5


def plot_packing_file(packing_h5: Path, png: Path, pdf: Path) -> None:
    """Force-network figure of one packing (``png`` and ``pdf``); long channels show their first 6 widths."""
    packing = load_packing(packing_h5)
    lx, ly = packing.box_lengths[0], packing.box_lengths[1]
    window = None if lx <= 6 * ly else (0.0, 6 * ly)
    save_figure_files(plot_packing(packing, x_window=window), png, pdf, provenance=packing.provenance)


def plot_packing_table(table_path: Path, png: Path, pdf: Path, name: str) -> None:
    """φ, Z and P̂ across the pressure sweep (``png`` and ``pdf``) from the packing table."""
    save_figure_files(plot_packing_sweep(pd.read_csv(table_path), title=f"{name}: packings"), png, pdf,
                      provenance=provenance())
