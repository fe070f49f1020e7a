"""Peak memory and time per grain of the exact linear response against the number of grains.

    PYTHONPATH=. .venv/bin/python scripts/benchmarks/linear_scale.py
    PYTHONPATH=. .venv/bin/python scripts/benchmarks/linear_scale.py --sizes-2d 1e4 1e5 --sizes-3d 1e4 --solver sparse

A small jammed packing per dimension (2D: 100 discs, width factor W = 10; 3D: 250 spheres, W = 5;
P̂ = 10⁻², built once with the project's protocol, seconds of LAMMPS) is tiled along x
(``LinearSystem.from_packing(copies=n)``: the copies fit together force-balanced) up to each size N.
Every size runs in a fresh subprocess that builds the LinearSystem and solves one driven steady
state (ω̂ = 0.5, γ̂ = 0.5) and reports

* ``bytes_per_grain``: the peak resident memory (VmHWM of ``/proc/self/status``) above the
  process's resident memory after the imports and the small packing, over N (build and solve);
* ``build_bytes_per_grain``: the same peak right after building the system (K, C, contacts);
* ``traced_*``: with ``--trace``, tracemalloc's peaks of the build and of the solve (the numpy
  arrays; SuperLU's own allocations are not traced, VmHWM sees them);
* the wall times of the build and of the solve, per grain.

Sizes run in ascending order, one at a time, under an address-space limit (``--memory-limit-gb``);
a dimension stops at its first size that does not fit.  Writes ``results/benchmarks/linear_scale.csv``
and ``linear_scale.png`` next to it.
"""

from __future__ import annotations

import argparse
import csv
import json
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "results" / "benchmarks" / "linear_scale.csv"
#: The tile of each dimension: (grains, width factor W).
TILES = {2: (100, 10.0), 3: (250, 5.0)}
OMEGA_HAT, GAMMA_HAT = 0.5, 0.5
TARGET_BYTES_PER_GRAIN = 1500.0
FIELDS = ["dimension", "solver", "n_grains", "n_contacts", "n_unknowns", "copies", "build_s", "solve_s",
          "build_us_per_grain", "solve_us_per_grain", "build_bytes_per_grain", "bytes_per_grain",
          "traced_build_bytes_per_grain", "traced_solve_bytes_per_grain", "residual", "load_average"]


def _status_kib(key: str) -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    raise KeyError(key)


def tile_packing(dimension: int) -> Path:
    """The small packing that is tiled (built once, kept under results/benchmarks/linear_scale/)."""
    from grainsound.packing.jobs import cached_packing
    from grainsound.packing.protocol import templates
    from grainsound.packing.spec import PackingRun

    n_grains, width = TILES[dimension]
    run = PackingRun(name="tile", dimension=dimension, n_grains=n_grains, pressure_target=1e-2, seed=1,
                     width_factor=width, wall_thickness=1.5)
    return cached_packing(run, OUT.parent / "linear_scale" / f"tile_d{dimension}", templates(ROOT / "lammps_inputs"),
                          progress=lambda message: None)


def worker(packing_h5: str, copies: int, solver: str, trace: bool) -> dict:
    """One size in this process: build, solve, and the peaks above the starting resident memory."""
    from analysis.linear_response import LinearSystem, driven_response
    from analysis.results import load_packing

    packing = load_packing(packing_h5)
    base = _status_kib("VmRSS")
    if trace:
        tracemalloc.start()
    start = time.perf_counter()
    system = LinearSystem.from_packing(packing, copies=copies)
    build_s = time.perf_counter() - start
    n = system.n_grains
    build_peak = (_status_kib("VmHWM") - base) * 1024.0
    traced_build = traced_solve = float("nan")
    if trace:
        traced_build = tracemalloc.get_traced_memory()[1] / n
        tracemalloc.reset_peak()
    start = time.perf_counter()
    response = driven_response(system, OMEGA_HAT, GAMMA_HAT, solver=solver)
    solve_s = time.perf_counter() - start
    if trace:
        traced_solve = tracemalloc.get_traced_memory()[1] / n
    peak = (_status_kib("VmHWM") - base) * 1024.0
    return {"dimension": system.dimension, "solver": solver, "n_grains": n,
            "n_contacts": system.network.n_contacts, "n_unknowns": response.n_unknowns, "copies": copies,
            "build_s": build_s, "solve_s": solve_s, "build_us_per_grain": 1e6 * build_s / n,
            "solve_us_per_grain": 1e6 * solve_s / n, "build_bytes_per_grain": build_peak / n,
            "bytes_per_grain": peak / n, "traced_build_bytes_per_grain": traced_build,
            "traced_solve_bytes_per_grain": traced_solve, "residual": response.residual}


def run_size(packing_h5: Path, copies: int, solver: str, trace: bool, limit_gb: float) -> dict | None:
    def limit():
        cap = int(limit_gb * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    proc = subprocess.run([sys.executable, __file__, "--worker", str(packing_h5), str(copies), solver]
                          + (["--trace"] if trace else []), capture_output=True, text=True, preexec_fn=limit,
                          cwd=ROOT)
    if proc.returncode != 0:
        print(f"  copies {copies}: failed ({proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else proc.returncode})")
        return None
    row = json.loads(proc.stdout.strip().splitlines()[-1])
    with open("/proc/loadavg") as fh:
        row["load_average"] = float(fh.read().split()[0])
    return row


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (memory, timing) = plt.subplots(1, 2, figsize=(10, 4))
    for (dim, solver) in sorted({(r["dimension"], r["solver"]) for r in rows}):
        sel = sorted((r for r in rows if r["dimension"] == dim and r["solver"] == solver), key=lambda r: r["n_grains"])
        n = [r["n_grains"] for r in sel]
        label = f"{dim}D, {solver}"
        memory.loglog(n, [r["bytes_per_grain"] for r in sel], "o-", label=label)
        timing.loglog(n, [r["build_us_per_grain"] + r["solve_us_per_grain"] for r in sel], "o-", label=label)
    memory.axhline(TARGET_BYTES_PER_GRAIN, color="k", ls="--", lw=1, label="1.5 kB target")
    memory.set(xlabel="grains N", ylabel="peak memory per grain (bytes)")
    timing.set(xlabel="grains N", ylabel="build + solve time per grain (µs)")
    for ax in (memory, timing):
        ax.legend(fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", nargs=3, metavar=("PACKING", "COPIES", "SOLVER"), help=argparse.SUPPRESS)
    parser.add_argument("--trace", action="store_true", help="also record tracemalloc peaks (slower)")
    parser.add_argument("--sizes-2d", type=float, nargs="*", default=[1e4, 3e4, 1e5, 3e5, 1e6, 3e6])
    parser.add_argument("--sizes-3d", type=float, nargs="*", default=[1e4, 3e4, 1e5, 3e5])
    parser.add_argument("--solver", default="auto", help="driven_response's solver (auto, channel, sparse)")
    parser.add_argument("--memory-limit-gb", type=float, default=16.0)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    if args.worker:
        packing, copies, solver = args.worker
        print(json.dumps(worker(packing, int(copies), solver, args.trace)))
        return
    from analysis.results import load_packing

    rows = []
    if args.out.exists():  # keep the other solver's rows: the figure compares them
        with open(args.out) as fh:
            rows = [{k: (v if k == "solver" else int(v) if v.lstrip("-").isdigit() else float(v))
                     for k, v in r.items()} for r in csv.DictReader(fh) if r["solver"] != args.solver]
    for dim, sizes in ((2, args.sizes_2d), (3, args.sizes_3d)):
        packing_h5 = tile_packing(dim)
        tile = len(load_packing(packing_h5).grains["diameters"])
        for size in sizes:
            copies = max(1, round(size / tile))
            row = run_size(packing_h5, copies, args.solver, args.trace, args.memory_limit_gb)
            if row is None:
                break
            rows.append(row)
            print(f"  {dim}D N = {row['n_grains']:>9}: {row['bytes_per_grain']:7.0f} B/grain peak "
                  f"(build {row['build_bytes_per_grain']:.0f}), build {row['build_us_per_grain']:.1f} µs/grain, "
                  f"solve {row['solve_us_per_grain']:.1f} µs/grain, residual {row['residual']:.1e}, "
                  f"load {row['load_average']:.1f}", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    figure(rows, args.out.with_suffix(".png"))
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")


if __name__ == "__main__":
    main()
