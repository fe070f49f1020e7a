"""Packing build time against N, 2D and 3D, channel or fully periodic (docs/performance.md, "Packing builds").

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/packing_build.py                  # the curve
    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/packing_build.py --sizes-2d 10000 --sizes-3d \\
        --baseline ../old-checkout --repeat 2                                             # before/after
    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/packing_build.py --ensemble --baseline ../old-checkout \\
        --ranks 1 --ensemble-seeds 10                         # jamming statistics, old against new (same seeds)
    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/packing_build.py --geometry periodic \\
        --sizes-2d 1000 10000 --sizes-3d                                                  # square boxes

Each point is one production packing job (``grainsound.packing.jobs.run_packing_job``: the deck's
compression, the refiner, the static check and every check of the job), P̂ = 1e-2 by default, on
``--ranks`` MPI ranks, started in its own Python process so that ``--baseline`` (another checkout's
root, e.g. ``git worktree add ../old main``) times that checkout's code the same way.  With a baseline
the two are interleaved, point by point (A, B, A, B …), because the machine is shared: each row
records the 1-minute load average before and after (``uptime``'s first number).

``--geometry periodic`` builds square (cubic) fully periodic boxes (``packing.geometry``) instead of the
channels of width factor :data:`WIDTH`; a ``--baseline`` checkout must then know the key.

Writes ``results/benchmarks/packing_build.csv`` (``packing_build_periodic.csv`` for ``--geometry
periodic``; one row per build: code, geometry, D, N, ranks, wall s, CPU s of all its processes, the
protocol's own seconds, FIRE iterations, cycles, load, and the packing's φ, Z_nr, P̂/P̂_t − 1 and
largest residual force, so a faster build is seen to give the same kind of packing) and
``packing_build.png`` / ``.pdf`` (log-log wall time against N with the fitted power law per D).
``--ensemble`` writes ``results/benchmarks/packing_ensemble.csv`` (one row per build, the new rows with their
grain-by-grain comparison against the old build of the same seed), ``packing_ensemble_summary.csv`` and the
kept packings under ``results/benchmarks/packing_ensemble/`` (:func:`ensemble`).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd

import grainsound
from analysis.packing import rattler_mask
from analysis.results import load_packing
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import fire_iterations, templates
from grainsound.packing.spec import PackingRun

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after the backend is chosen

ROOT = Path(__file__).resolve().parents[2]
#: Channel width factor W per dimension: the thesis's 2D channel and config/thesis_3d.yaml's 3D one.
WIDTH = {2: 10.0, 3: 4.0}


def build_one(dim: int, n_grains: int, pressure: float, ranks: int, seed: int, geometry: str = "channel",
              keep: Path | None = None) -> dict:
    """One packing job in a scratch folder, timed, by the grainsound this process imports (its checkout's
    decks too); ``keep``: where to copy its packing.h5 (the realisation, for :func:`compare_realisations`)."""
    checkout = Path(grainsound.__file__).resolve().parents[1]
    shape = {} if geometry == "channel" else {"geometry": geometry}  # a baseline may predate the key
    run = PackingRun(name="benchmark_packing", dimension=dim, n_grains=n_grains, pressure_target=pressure,
                     seed=seed, width_factor=WIDTH[dim], **shape)
    with tempfile.TemporaryDirectory(prefix="packing-build-") as scratch:
        folder = Path(scratch)
        start = time.perf_counter()
        run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                        templates(checkout / "lammps_inputs"), progress=lambda line: None, mpi_ranks=ranks)
        wall = time.perf_counter() - start
        packing = load_packing(folder / "packing.h5")
        if keep is not None:
            keep.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(folder / "packing.h5", keep)
        log = (folder / "log.lammps").read_text(errors="replace")
    iterations = fire_iterations(log)
    stress = np.diag(packing.stress)
    return {"wall_s": wall, "protocol_s": float(packing.protocol["wall_seconds"]),
            "cycles": int(packing.protocol["n_cycles"]), "fire_iterations": int(sum(iterations)),
            "minimisations": len(iterations), "phi": float(packing.stats["phi"]),
            "box_lengths": " ".join(f"{length:.6g}" for length in packing.box_lengths),
            "z_no_rattlers": float(packing.stats["z_no_rattlers"]),
            "rattler_fraction": float(packing.stats["rattler_fraction"]),
            "pressure_error": float(np.abs(stress / pressure - 1.0).max()),
            "max_force_residual": float(packing.stats["max_force_residual"])}


def timed_in_subprocess(checkout: Path, dim: int, n_grains: int, pressure: float, ranks: int, seed: int,
                        geometry: str = "channel", keep: Path | None = None) -> dict:
    """:func:`build_one` in a fresh Python that imports ``checkout``'s grainsound and analysis."""
    env = dict(os.environ, PYTHONPATH=str(checkout))
    load_before = os.getloadavg()[0]
    children_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([sys.executable, __file__, "--one", str(dim), str(n_grains), str(pressure), str(ranks),
                          str(seed), geometry, str(keep or "")], env=env, capture_output=True, text=True,
                         check=False)
    if out.returncode != 0:
        raise RuntimeError(f"build D={dim} N={n_grains} with {checkout} failed: {out.stderr[-2000:]}")
    row = json.loads(out.stdout.strip().splitlines()[-1])
    children_after = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of the build's processes (every rank, waited for): on a shared machine the wall time
    # grows with the others' load, the CPU time much less (MPICH's busy-waiting ranks still count)
    cpu = sum(getattr(children_after, f) - getattr(children_before, f) for f in ("ru_utime", "ru_stime"))
    row.update(load_before=load_before, load_after=os.getloadavg()[0], cpu_s=cpu)
    return row


def compare_realisations(new: Path, old: Path) -> dict:
    """How far two builds of the same spec (same seed) are from being the same packing.

    Positions are compared grain by grain (same LAMMPS ids, same initial state) with the minimum image
    of the new build's box; the box lengths, the contact lists and the rattler sets too.  A build that
    only converges the same basin's minimum differently moves grains by about the force tolerance over
    the contact stiffness; a different realisation (a rearrangement on the way) moves some by ~d.

    Returns
    -------
    dict
        ``box_change`` (largest |ΔL_a/L_a|), ``rms_shift`` and ``max_shift`` (d_small, grains that are
        no rattler in either build, after removing their mean shift), ``grains_moved`` (fraction of those
        moved by more than 1e-3 d), ``contacts_only_new``,
        ``contacts_only_old`` (counts of pairs in one network only), ``rattlers_differ`` (grains that
        are a rattler in one build only).
    """
    a, b = load_packing(new), load_packing(old)
    lengths = np.asarray(a.box_lengths, dtype=float)

    def pairs(result) -> set:
        return {tuple(sorted(map(int, pair))) for pair in np.asarray(result.contacts["pairs"])}

    def rattlers(result) -> np.ndarray:
        n = len(result.grains["positions"])
        return rattler_mask(n, np.asarray(result.contacts["pairs"]), a.dimension)

    # a rattler carries no force, so any place in its cage is a minimum: only the grains that bear load
    # in both builds say whether the packing is the same
    rattler_a, rattler_b = rattlers(a), rattlers(b)
    backbone = ~(rattler_a | rattler_b)
    shift = np.asarray(a.grains["positions"], float) - np.asarray(b.grains["positions"], float)
    shift -= lengths * np.round(shift / lengths)
    shift -= shift[backbone].mean(axis=0)
    distance = np.linalg.norm(shift, axis=1)[backbone]
    pa, pb = pairs(a), pairs(b)
    return {"box_change": float(np.abs(lengths / np.asarray(b.box_lengths, float) - 1.0).max()),
            "rms_shift": float(np.sqrt(np.mean(distance**2))), "max_shift": float(distance.max()),
            "grains_moved": float(np.mean(distance > 1e-3)), "contacts_only_new": len(pa - pb),
            "contacts_only_old": len(pb - pa), "rattlers_differ": int(np.count_nonzero(rattler_a != rattler_b))}


def ensemble(baseline: Path, pressures: list[float], seeds: list[int], n_grains: int, ranks: int,
             out: Path, resamples: int = 2000, candidate: Path = ROOT) -> pd.DataFrame:
    """Old against new protocol over seeds and pressures (2D, W = 10): the jamming statistics.

    Each (P̂, seed) is built by ``candidate`` (default this checkout) and by ``baseline``, interleaved; the packings are kept under
    ``out``'s folder and compared grain by grain (:func:`compare_realisations`).  Printed and written
    (``<out>_summary.csv``): per code and P̂ the mean φ, Z_nr and rattler fraction with their standard
    errors over seeds (sample standard deviation / √n), the mean paired difference new − old with its
    standard error, and the exponent β of Z_nr − 2D ∝ P̂^β between the two lowest pressures with its
    bootstrap spread over seeds (``resamples``, old and new resampled together).
    """
    keep = out.parent / out.stem
    codes = {"new": candidate.resolve(), "old": baseline.resolve()}
    rows = []
    for pressure in pressures:
        for seed in seeds:
            built = {}
            for code, checkout in codes.items():
                built[code] = keep / f"{code}_n{n_grains}_p{pressure:g}_s{seed}.h5"
                row = {"code": code, "dimension": 2, "n_grains": n_grains, "pressure_target": pressure,
                       "seed": seed, "ranks": ranks,
                       **timed_in_subprocess(checkout, 2, n_grains, pressure, ranks, seed, keep=built[code])}
                rows.append(row)
            same = compare_realisations(built["new"], built["old"])
            rows[-2].update(same)
            new, old = rows[-2], rows[-1]
            print(f"P̂ {pressure:g} seed {seed:2d}: φ {new['phi']:.6f} / {old['phi']:.6f}, Z_nr "
                  f"{new['z_no_rattlers']:.4f} / {old['z_no_rattlers']:.4f}, rattlers {new['rattler_fraction']:.3f} / "
                  f"{old['rattler_fraction']:.3f}; wall {new['wall_s']:.1f} / {old['wall_s']:.1f} s; largest shift "
                  f"{same['max_shift']:.1e} d, contacts only new/old {same['contacts_only_new']}/"
                  f"{same['contacts_only_old']}", flush=True)
            pd.DataFrame(rows).to_csv(out, index=False)
    table = pd.DataFrame(rows)
    summary = summarise_ensemble(table, n_grains, resamples)
    summary.to_csv(out.with_name(out.stem + "_summary.csv"), index=False)
    with pd.option_context("display.width", 250, "display.max_columns", 40):
        print(summary.to_string(index=False))
    return table


def summarise_ensemble(table: pd.DataFrame, n_grains: int, resamples: int) -> pd.DataFrame:
    """Means and standard errors over seeds per (code, P̂), paired differences and β (see :func:`ensemble`)."""
    quantities = ["phi", "z_no_rattlers", "rattler_fraction"]
    wide = table.pivot_table(index=["pressure_target", "seed"], columns="code", values=quantities + ["wall_s"])
    lines = []
    for pressure, block in wide.groupby(level="pressure_target"):
        line = {"pressure_target": pressure, "n_seeds": len(block)}
        for q in quantities + ["wall_s"]:
            for code in ("old", "new"):
                values = block[(q, code)].to_numpy()
                line[f"{q}_{code}"] = values.mean()
                line[f"{q}_{code}_se"] = values.std(ddof=1) / np.sqrt(len(values))
            difference = (block[(q, "new")] - block[(q, "old")]).to_numpy()
            line[f"{q}_diff"] = difference.mean()
            line[f"{q}_diff_se"] = difference.std(ddof=1) / np.sqrt(len(difference))
            line[f"{q}_diff_max"] = np.abs(difference).max()
        lines.append(line)
    summary = pd.DataFrame(lines)
    # β of Z_nr − 2D ∝ P̂^β between the lowest two pressures (the scaling window φ − φ_J < 0.1 of
    # analysis.packing.jamming_scaling holds there and not at P̂ = 0.1, where φ ≈ 1.00), per code on all
    # seeds, and its spread over seed resamples (the same resample for both codes: the paired spread)
    rng = np.random.default_rng(0)
    low, high = sorted(table["pressure_target"].unique())[:2]
    dimension = int(table["dimension"].iloc[0])
    excess = {code: {p: table[(table["code"] == code) & (table["pressure_target"] == p)].set_index("seed")
                     ["z_no_rattlers"].sort_index().to_numpy() - 2.0 * dimension for p in (low, high)} for code in ("old", "new")}

    def slope(dz_low: np.ndarray, dz_high: np.ndarray) -> float:
        return float(np.log(dz_high.mean() / dz_low.mean()) / np.log(high / low))

    n_seeds = len(excess["old"][low])
    draws = {code: [] for code in excess}
    for _ in range(resamples):
        pick = rng.integers(0, n_seeds, n_seeds)
        for code, dz in excess.items():
            draws[code].append(slope(dz[low][pick], dz[high][pick]))
    for code, dz in excess.items():
        summary[f"z_exponent_{code}"] = slope(dz[low], dz[high])
        summary[f"z_exponent_{code}_se"] = np.std(draws[code], ddof=1)
    summary["z_exponent_diff"] = summary["z_exponent_new"] - summary["z_exponent_old"]
    summary["z_exponent_diff_se"] = np.std(np.array(draws["new"]) - np.array(draws["old"]), ddof=1)
    summary["z_exponent_pressures"] = f"{low:g}, {high:g}"
    return summary


def plot(table: pd.DataFrame, png: Path, pdf: Path) -> None:
    """Wall time against N, log-log, with a power-law fit per (code, D)."""
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for (code, dim), rows in table.groupby(["code", "dimension"]):
        best = rows.groupby("n_grains")["wall_s"].min()
        label = f"{dim}D, {code}"
        if len(best) >= 2:
            slope, intercept = np.polyfit(np.log(best.index), np.log(best.values), 1)
            label += f" (∝ N^{slope:.2f})"
        ax.loglog(best.index, best.values, "o-" if code == "this checkout" else "s--", label=label)
    ax.axhline(90.0, color="0.6", lw=0.8, ls=":")
    ax.axhline(1200.0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("grains N")
    ax.set_ylabel("packing job wall time (s)")
    ax.set_title(f"{table['geometry'].iloc[0]} packing builds, P̂ = {table['pressure'].iloc[0]:g}, "
                 f"{int(table['ranks'].iloc[0])} ranks")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=150)
    fig.savefig(pdf)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes-2d", type=int, nargs="*", default=[1000, 3000, 10000, 30000])
    parser.add_argument("--sizes-3d", type=int, nargs="*", default=[1000, 3000, 10000])
    parser.add_argument("--pressure", type=float, default=1e-2)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=1, help="builds per point (and per code)")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="another checkout's root to time interleaved with this one (before/after)")
    parser.add_argument("--geometry", choices=("channel", "periodic"), default="channel",
                        help="channel (width factor WIDTH) or a square/cubic fully periodic box")
    parser.add_argument("--out", type=Path, default=None,
                        help="default results/benchmarks/packing_build.csv (packing_build_periodic.csv)")
    parser.add_argument("--ensemble", action="store_true",
                        help="old (--baseline) against new jamming statistics instead of timings: 2D, "
                             "--ensemble-n grains, --ensemble-pressures × --ensemble-seeds")
    parser.add_argument("--ensemble-n", type=int, default=1000)
    parser.add_argument("--ensemble-pressures", type=float, nargs="*", default=[1e-1, 1e-2, 1e-3])
    parser.add_argument("--ensemble-seeds", type=int, default=12, help="seeds 1 … this")
    parser.add_argument("--ensemble-summary", type=Path, default=None,
                        help="only summarise an --ensemble table already written (its csv)")
    parser.add_argument("--candidate", type=Path, default=ROOT,
                        help="the checkout whose protocol --ensemble tests against --baseline (default: this one)")
    args = parser.parse_args()
    if args.out is None:
        stem = "packing_build" if args.geometry == "channel" else f"packing_build_{args.geometry}"
        args.out = ROOT / "results" / "benchmarks" / f"{stem}.csv"
    if args.ensemble_summary is not None:
        table = pd.read_csv(args.ensemble_summary)
        summary = summarise_ensemble(table, args.ensemble_n, 2000)
        summary.to_csv(args.ensemble_summary.with_name(args.ensemble_summary.stem + "_summary.csv"), index=False)
        with pd.option_context("display.width", 250, "display.max_columns", 80):
            print(summary.T.to_string())
        return
    if args.ensemble:
        if args.baseline is None:
            parser.error("--ensemble needs --baseline")
        ensemble(args.baseline, args.ensemble_pressures, list(range(1, args.ensemble_seeds + 1)), args.ensemble_n,
                 args.ranks, args.out.with_name("packing_ensemble.csv") if args.candidate == ROOT
                 else args.out.with_name(f"packing_ensemble_{args.candidate.resolve().name}.csv"),
                 candidate=args.candidate)
        return
    codes = {"this checkout": ROOT}
    if args.baseline is not None:
        codes["baseline"] = args.baseline.resolve()
    points = [(2, n) for n in args.sizes_2d] + [(3, n) for n in args.sizes_3d]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for dim, n_grains in points:
        for repeat in range(args.repeat):
            for code, checkout in codes.items():
                row = {"code": code, "geometry": args.geometry, "dimension": dim, "n_grains": n_grains,
                       "pressure": args.pressure, "ranks": args.ranks, "repeat": repeat,
                       **timed_in_subprocess(checkout, dim, n_grains, args.pressure, args.ranks, args.seed,
                                             args.geometry)}
                rows.append(row)
                print(f"{code:>13s} D={dim} N={n_grains:6d}: {row['wall_s']:7.1f} s wall, {row['cpu_s']:7.1f} s CPU "
                      f"({row['fire_iterations']} FIRE iterations, {row['cycles']} cycles), load "
                      f"{row['load_before']:.2f} → {row['load_after']:.2f}; φ {row['phi']:.5f}, "
                      f"Z_nr {row['z_no_rattlers']:.3f}, |σ/P̂ − 1| ≤ {row['pressure_error']:.1e}, "
                      f"residual {row['max_force_residual']:.1e}", flush=True)
                pd.DataFrame(rows).to_csv(args.out, index=False)  # kept after every build
    table = pd.DataFrame(rows)
    plot(table, args.out.with_suffix(".png"), args.out.with_suffix(".pdf"))
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")


if __name__ == "__main__":
    if len(sys.argv) == 9 and sys.argv[1] == "--one":
        dim, n_grains, pressure, ranks, seed, geometry, keep = sys.argv[2:]
        print(json.dumps(build_one(int(dim), int(n_grains), float(pressure), int(ranks), int(seed), geometry,
                                   Path(keep) if keep else None)))
    else:
        main()
