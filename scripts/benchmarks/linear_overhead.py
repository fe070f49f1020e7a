"""Job overhead of linear waves campaigns through Snakemake (docs/performance.md, 'Waves run overheads').

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/linear_overhead.py [--sweeps demo large] [--repeat 2]

Each sweep runs through Snakemake (``--cores 2``) in a fresh scratch folder with ``engine: linear``;
its packings are built first (not timed), then the ``solve_waves_linear`` jobs are forced ``--repeat``
times.  For each job: its wall time (Snakemake's benchmark file, ``s``) and CPU time (``cpu_time``), the
solve time Σ over its runs of the driven solve (``run.wall_seconds`` of every result file: the
block-tridiagonal solve, :func:`analysis.linear_response.driven_response`), and the overhead
(job wall − solve) / solve, and the same in CPU seconds (the job's ``cpu_time`` against the solves'
``time.process_time``, solved again here: on a loaded machine the wall times mostly measure the wait for
a core); and the batch's own CPU in a fresh process (``time.process_time`` around
:func:`~grainsound.waves.jobs.solve_linear_batch`, imports not counted), by this checkout and by
``--checkout``.  Where the rest goes: the Python start-up of the job (a fresh interpreter
importing :mod:`grainsound.waves.jobs`, timed here) and the per-run work outside the solve (the fit,
the HDF5 write; :func:`grainsound.waves.jobs.solve_linear_batch` called in this process, timed).

With ``--from-sweep NAME`` nothing is run: the ``solve_waves_linear`` jobs a finished sweep
``results/NAME`` already ran are read (their benchmark files against their result files), e.g. a
thesis-scale campaign whose jobs each solve 27 runs of a 10⁴-disc packing.

Sweeps: ``demo`` is ``config/waves_demo.yaml`` (2 packings × 2 ω̂ × 1 γ̂); ``large`` one 2500-disc packing
(W = 10, P̂ = 10⁻²) × the thesis's 9 ω̂ × 3 γ̂; ``thesis`` one packing of ``config/thesis_2d.yaml`` (10⁴ discs,
P̂ = 0.0058, seed 1, its 27 runs; ``--packings results/thesis_2d/packings``).  The load average is printed: the 2 cores are shared.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import yaml

from analysis import layout

ROOT = Path(__file__).resolve().parents[2]
SNAKEMAKE = [str(Path(sys.executable).with_name("snakemake"))]
#: The sweeps measured (merged over config/config.yaml, as --configfile does).
SWEEPS = {
    "demo": {**yaml.safe_load((ROOT / "config" / "waves_demo.yaml").read_text()), "engine": "linear"},
    "large": {"name": "linear_large", "system": "waves", "engine": "linear", "dimension": 2, "n_grains": 2500,
              "packing": {"width_factor": 10},
              "drive": {"mode": "continuous", "amplitude": 1e-6, "ramp_periods": 2, "lockin_periods": 4,
                        "samples_per_period": 32},
              "timestep": {"tolerance": 1e-2}, "waves": {"absorber_length": 60.0, "absorber_strength": 1.0,
                                                          "slab_width": 1.0},
              "sweep": {"pressure": [0.01], "seed": [1], "omega_hat": [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0],
                        "gamma_hat": [0.1, 0.3, 1.0]}},
}
#: ``thesis``: one packing of config/thesis_2d.yaml (10⁴ discs, P̂ = 0.0058, seed 1) with its 27 runs and
#: its settings (auto amplitude and absorber, coherent slabs); its packing from ``--packings``.
SWEEPS["thesis"] = {**yaml.safe_load((ROOT / "config" / "thesis_2d.yaml").read_text()), "name": "linear_thesis"}
SWEEPS["thesis"]["sweep"] = {**SWEEPS["thesis"]["sweep"], "pressure": [0.0058], "seed": [1]}


def _sweep_packings(config: dict) -> set[str]:
    """The packing folder names a sweep uses (``d<dim>_p<P̂>_s<seed>``)."""
    sweep = config["sweep"]
    return {f"d{config['dimension']}_p{p:g}_s{s}" for p in sweep["pressure"] for s in sweep["seed"]}


def _snakemake(folder: Path, extra: list[str], checkout: Path = ROOT) -> float:
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    start = time.perf_counter()
    proc = subprocess.run(SNAKEMAKE + ["--cores", "2", "--snakefile", str(checkout / "Snakefile"), "--directory",
                                       str(folder), "--configfile", "sweep.yaml", "--quiet", *extra],
                          cwd=folder, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-3000:])
    return time.perf_counter() - start


def _solve_jobs(folder: Path, name: str) -> list[dict]:
    """Per ``solve_waves_linear`` job: wall and CPU s (benchmark file), Σ solve s and runs (result files)."""
    out = []
    for tsv in sorted((folder / "results" / name / "benchmarks" / "solve_waves_linear").glob("*.tsv")):
        with open(tsv) as fh:
            row = list(csv.DictReader(fh, delimiter="\t"))[-1]
        packing = tsv.stem
        solves = []
        for h5 in sorted((folder / "results" / name / "waves").glob(f"{packing}_w*/{layout.LINEAR_H5}")):
            with h5py.File(h5) as f:
                solves.append(float(f["run"].attrs["wall_seconds"]))
        out.append({"packing": packing, "wall_s": float(row["s"]), "cpu_s": float(row["cpu_time"]),
                    "solve_s": sum(solves), "runs": len(solves)})
    return out


def _start_up() -> float:
    """Wall seconds of a fresh interpreter importing the solve job's module (best of 3)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import grainsound.waves.jobs"], env=env, check=True)
        best = min(best, time.perf_counter() - start)
    return best


def _solve_cpu(packing_h5: Path, runs) -> float:
    """CPU seconds (``time.process_time``) of the driven solves alone of ``runs`` on their packing: the
    load-independent counterpart of the solve time (under load a wall time includes waiting for a core)."""
    import numpy as np

    from analysis.linear_response import LinearSystem, driven_response
    from analysis.results import load_packing
    from grainsound.waves.plan import absorber_damping, packing_bounds, resolve_run

    packing = load_packing(packing_h5)
    bounds = packing_bounds(packing)
    walls, x0 = np.asarray(packing.grains["walls"]), np.asarray(packing.grains["positions"], float)[:, 0]
    systems: dict[str, LinearSystem] = {}
    total = 0.0
    for run in runs:
        run = resolve_run(run, bounds)  # auto absorber and amplitude on the packing, as the solve job does
        system = systems.setdefault(run.network, LinearSystem.from_packing(packing, network=run.network))
        eta = absorber_damping(run, x0, walls)
        start = time.process_time()
        driven_response(system, run.omega_hat, run.gamma_hat, eta=eta)
        total += time.process_time() - start
    return total


_BATCH_CPU = """
import json, sys, tempfile, time
from pathlib import Path
from grainsound.waves.jobs import solve_linear_batch
batch = json.loads(Path(sys.argv[1]).read_text())
with tempfile.TemporaryDirectory() as tmp:
    results = [Path(tmp) / "results" / "s" / "waves" / r["run_id"] / sys.argv[3] for r in batch["runs"]]
    for r in results:
        r.parent.mkdir(parents=True)
    start = time.process_time()
    solve_linear_batch(batch, Path(sys.argv[2]), results)
    print(time.process_time() - start)
"""


def _batch_cpu(checkout: Path, batch: dict, packing_h5: Path, scratch: Path) -> float:
    """CPU seconds (``time.process_time``) of one batch solved by ``checkout``'s code in a fresh process
    (the imports not counted): the load-independent cost of the job's work."""
    (scratch / "batch.json").write_text(json.dumps(batch))
    out = subprocess.run([sys.executable, "-c", _BATCH_CPU, str(scratch / "batch.json"), str(packing_h5.resolve()),
                          layout.LINEAR_H5], env={**os.environ, "PYTHONPATH": str(checkout)}, check=True,
                         capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def _in_process(folder: Path, config: dict, checkout: Path) -> list[dict]:
    """Each packing's batch solved again in this process: its wall time against Σ solve."""
    from grainsound.common.config import load_schema, validate_config
    from grainsound.waves.jobs import solve_linear_batch
    from grainsound.waves.plan import linear_batches

    base = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    merged = {**base, **config}
    for key, value in config.items():
        if isinstance(value, dict):
            merged[key] = {**base.get(key, {}), **value}
    cfg = validate_config(merged, load_schema(ROOT / "workflow/schemas/config.schema.yaml"))
    rows = []
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        for batch in linear_batches(cfg):
            h5 = Path(layout.PACKING_RUN.path(layout.PACKING_H5, cfg["name"], batch.packing_id))
            with tempfile.TemporaryDirectory() as tmp:
                results = [Path(tmp) / "results" / cfg["name"] / "waves" / r.run_id / layout.LINEAR_H5 for r in batch.runs]
                for r in results:
                    r.parent.mkdir(parents=True)
                start = time.perf_counter()
                solve_linear_batch(batch.as_dict(), h5, results)
                wall = time.perf_counter() - start
                solve = 0.0
                for r in results:
                    with h5py.File(r) as f:
                        solve += float(f["run"].attrs["wall_seconds"])
            with tempfile.TemporaryDirectory() as tmp:
                cpu = {"this": _batch_cpu(ROOT, batch.as_dict(), h5, Path(tmp))}
                if checkout != ROOT:
                    cpu["checkout"] = _batch_cpu(checkout, batch.as_dict(), h5, Path(tmp))
            rows.append({"packing": batch.packing_id, "wall_s": wall, "solve_s": solve, "runs": len(results),
                         "solve_cpu_s": _solve_cpu(h5, batch.runs), "batch_cpu_s": cpu})
    finally:
        os.chdir(cwd)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sweeps", nargs="+", default=["demo", "large"], choices=sorted(SWEEPS))
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--checkout", type=Path, default=ROOT, help="run the sweeps with another checkout's "
                        "workflow and code (e.g. the code before this change; the solves are timed with this one's)")
    parser.add_argument("--in-process-only", action="store_true", help="no Snakemake: the batches' own CPU only "
                        "(needs --packings)")
    parser.add_argument("--packings", type=Path, help="a packings folder (results/<sweep>/packings) holding the "
                        "sweep's packings already: copied in, not built")
    parser.add_argument("--from-sweep", metavar="NAME", help="read the solve jobs of the finished sweep "
                        "results/NAME instead of running any (job wall against Σ solve, per job and in all)")
    args = parser.parse_args()
    if args.from_sweep:
        jobs = _solve_jobs(ROOT, args.from_sweep)
        if not jobs:
            raise SystemExit(f"no solve_waves_linear benchmark files under results/{args.from_sweep}")
        wall, solve = sum(j["wall_s"] for j in jobs), sum(j["solve_s"] for j in jobs)
        ratios = sorted((j["wall_s"] - j["solve_s"]) / j["solve_s"] for j in jobs)
        print(f"{args.from_sweep}: {len(jobs)} solve_waves_linear jobs, {sum(j['runs'] for j in jobs)} runs; job wall "
              f"{wall:.1f} s (CPU {sum(j['cpu_s'] for j in jobs):.1f} s), Σ driven solve {solve:.1f} s: overhead "
              f"{100 * (wall - solve) / solve:.0f} % (per job: median {100 * ratios[len(ratios) // 2]:.0f} %, "
              f"{100 * ratios[0]:.0f}–{100 * ratios[-1]:.0f} %; target ≤ 10 %)")
        if args.json:
            args.json.write_text(json.dumps({"sweep": args.from_sweep, "jobs": jobs}, indent=2))
        return
    out = {"load_start": os.getloadavg(), "start_up_s": _start_up(), "sweeps": {}}
    print(f"load average: {out['load_start']}; job start-up (python -c 'import grainsound.waves.jobs', best of 3): "
          f"{out['start_up_s']:.2f} s")
    for label in args.sweeps:
        config = SWEEPS[label]
        with tempfile.TemporaryDirectory(dir=os.environ.get("BENCH_TMP")) as tmp:
            folder = Path(tmp)
            (folder / "sweep.yaml").write_text(yaml.safe_dump(config))
            if args.packings:
                for packing in (p for p in args.packings.iterdir() if p.name in _sweep_packings(config)):
                    shutil.copytree(packing, folder / "results" / config["name"] / "packings" / packing.name)
            if args.in_process_only:
                in_process = _in_process(folder, config, args.checkout)
                out["sweeps"][label] = {"in_process": in_process}
                print(f"{label}: in one process: " + "; ".join(
                    f"{r['packing']}: {r['runs']} runs, solves {r['solve_cpu_s']:.2f} s CPU, batch CPU "
                    + ", ".join(f"{k} {v:.2f} s" for k, v in r["batch_cpu_s"].items()) for r in in_process))
                continue
            first = _snakemake(folder, [], args.checkout)
            repeats = []
            for _ in range(args.repeat):
                wall = _snakemake(folder, ["--forcerun", "solve_waves_linear"], args.checkout)
                repeats.append({"snakemake_wall_s": wall, "jobs": _solve_jobs(folder, config["name"])})
            in_process = _in_process(folder, config, args.checkout)
        best = min(repeats, key=lambda r: sum(j["wall_s"] for j in r["jobs"]))
        wall = sum(j["wall_s"] for j in best["jobs"])
        solve = sum(j["solve_s"] for j in best["jobs"])
        runs = sum(j["runs"] for j in best["jobs"])
        ip_wall, ip_solve = sum(r["wall_s"] for r in in_process), sum(r["solve_s"] for r in in_process)
        job_cpu = sum(j["cpu_s"] for j in best["jobs"])
        solve_cpu = sum(r["solve_cpu_s"] for r in in_process)
        summary = {"first_snakemake_wall_s": first, "repeats": repeats, "in_process": in_process,
                   "job_wall_s": wall, "solve_s": solve, "runs": runs, "overhead": (wall - solve) / solve,
                   "in_process_overhead": (ip_wall - ip_solve) / ip_solve, "job_cpu_s": job_cpu,
                   "solve_cpu_s": solve_cpu, "cpu_overhead": (job_cpu - solve_cpu) / solve_cpu}
        out["sweeps"][label] = summary
        print(f"{label}: {len(best['jobs'])} solve_waves_linear job(s), {runs} runs; job wall {wall:.2f} s "
              f"(CPU {sum(j['cpu_s'] for j in best['jobs']):.2f} s), Σ solve {solve:.2f} s: overhead "
              f"{100 * summary['overhead']:.0f} % (target ≤ 10 %); in one process {ip_wall:.2f} s for "
              f"{ip_solve:.2f} s of solve ({100 * summary['in_process_overhead']:.0f} %); whole sweep through "
              f"Snakemake first time {first:.1f} s; CPU: job {job_cpu:.2f} s against {solve_cpu:.2f} s of solve "
              f"({100 * summary['cpu_overhead']:.0f} %); the batch's own CPU (fresh process, imports not counted): "
              + ", ".join(f"{k} {sum(r['batch_cpu_s'][k] for r in in_process):.2f} s" for k in in_process[0]["batch_cpu_s"]))
    out["load_end"] = os.getloadavg()
    print(f"load average: {out['load_end']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
