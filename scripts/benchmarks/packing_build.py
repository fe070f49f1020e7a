"""Packing build time against N, 2D and 3D, channel or fully periodic (docs/performance.md, "Packing builds").

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/packing_build.py                  # the curve
    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/packing_build.py --sizes-2d 10000 --sizes-3d \\
        --baseline ../old-checkout --repeat 2                                             # before/after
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
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd

import grainsound
from analysis.results import load_packing
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after the backend is chosen

ROOT = Path(__file__).resolve().parents[2]
#: Channel width factor W per dimension: the thesis's 2D channel and config/thesis_3d.yaml's 3D one.
WIDTH = {2: 10.0, 3: 4.0}


def build_one(dim: int, n_grains: int, pressure: float, ranks: int, seed: int, geometry: str = "channel") -> dict:
    """One packing job in a scratch folder, timed, by the grainsound this process imports (its checkout's
    decks too)."""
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
        log = (folder / "log.lammps").read_text(errors="replace")
    iterations = [int(m) for m in re.findall(r"Iterations, force evaluations\s*=\s*(\d+)", log)]
    stress = np.diag(packing.stress)
    return {"wall_s": wall, "protocol_s": float(packing.protocol["wall_seconds"]),
            "cycles": int(packing.protocol["n_cycles"]), "fire_iterations": int(sum(iterations)),
            "minimisations": len(iterations), "phi": float(packing.stats["phi"]),
            "box_lengths": " ".join(f"{length:.6g}" for length in packing.box_lengths),
            "z_no_rattlers": float(packing.stats["z_no_rattlers"]),
            "pressure_error": float(np.abs(stress / pressure - 1.0).max()),
            "max_force_residual": float(packing.stats["max_force_residual"])}


def timed_in_subprocess(checkout: Path, dim: int, n_grains: int, pressure: float, ranks: int, seed: int,
                        geometry: str = "channel") -> dict:
    """:func:`build_one` in a fresh Python that imports ``checkout``'s grainsound and analysis."""
    env = dict(os.environ, PYTHONPATH=str(checkout))
    load_before = os.getloadavg()[0]
    children_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([sys.executable, __file__, "--one", str(dim), str(n_grains), str(pressure), str(ranks),
                          str(seed), geometry], env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"build D={dim} N={n_grains} with {checkout} failed: {out.stderr[-2000:]}")
    row = json.loads(out.stdout.strip().splitlines()[-1])
    children_after = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of the build's processes (every rank, waited for): on a shared machine the wall time
    # grows with the others' load, the CPU time much less (MPICH's busy-waiting ranks still count)
    cpu = sum(getattr(children_after, f) - getattr(children_before, f) for f in ("ru_utime", "ru_stime"))
    row.update(load_before=load_before, load_after=os.getloadavg()[0], cpu_s=cpu)
    return row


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
    args = parser.parse_args()
    if args.out is None:
        stem = "packing_build" if args.geometry == "channel" else f"packing_build_{args.geometry}"
        args.out = ROOT / "results" / "benchmarks" / f"{stem}.csv"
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
    if len(sys.argv) == 8 and sys.argv[1] == "--one":
        dim, n_grains, pressure, ranks, seed, geometry = sys.argv[2:]
        print(json.dumps(build_one(int(dim), int(n_grains), float(pressure), int(ranks), int(seed), geometry)))
    else:
        main()
