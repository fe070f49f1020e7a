"""Refresh the cost model's calibration, ``workflow/cost_rates.json`` (issue 12 item 7).

    PYTHONPATH=$PWD .venv/bin/python scripts/calibrate_cost.py [--out workflow/cost_rates.json]

Runs small calibration sweeps (not the demo sweeps the model is checked on) through Snakemake with
``--cores 2`` in a scratch folder, reads every job's Snakemake benchmark file (``cpu_time``) and the
sizes of what the jobs wrote, and fits per rule cpu = overhead + work / rate
(:func:`grainsound.cost.fit_linear`; work from the same plans the estimate uses) and the disk model.
The file records its provenance: the command, the date, the commit, the load average and the
calibration sweeps.  Rates are CPU seconds: under load a job's wall time includes the time it waited
for a core, its CPU time does not.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import nnls

from grainsound import paths
from grainsound.config import load_schema, validate_config
from grainsound.cost import _RULE_OF_BENCHMARK, LAMMPS_RULES, RATES_FILE, fit_linear, sweep_jobs

ROOT = Path(__file__).resolve().parent.parent
#: Calibration sweeps: chains of several lengths and dashpots; waves on 2D packings of two sizes.
CALIBRATION = {
    "cal_chain": {"name": "cal_chain", "system": "chain", "n_grains": 700,
                  "sweep": {"omega_hat": [0.3, 1.2], "gamma_hat": [0.05, 0.5, 5.0]}},
    "cal_waves_a": {"name": "cal_waves_a", "system": "waves", "dimension": 2, "n_grains": 250,
                    "packing": {"width_factor": 5}, "drive": {"amplitude": 1e-6, "ramp_periods": 2},
                    "timestep": {"tolerance": 1e-2},
                    "waves": {"absorber_length": 12.0, "absorber_strength": 1.0},
                    "sweep": {"pressure": [0.03], "seed": [2], "omega_hat": [0.7], "gamma_hat": [1.0]}},
    "cal_waves_b": {"name": "cal_waves_b", "system": "waves", "dimension": 2, "n_grains": 600,
                    "packing": {"width_factor": 5}, "drive": {"amplitude": 1e-6, "ramp_periods": 2},
                    "timestep": {"tolerance": 1e-2},
                    "waves": {"absorber_length": 15.0, "absorber_strength": 1.0},
                    "sweep": {"pressure": [0.03], "seed": [2], "omega_hat": [0.7], "gamma_hat": [0.3]}},
}


def full_config(extra: dict) -> dict:
    """The demo config with ``extra`` merged over it (as ``--configfile`` does), validated."""
    base = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())

    def merge(a, b):
        for k, v in b.items():
            a[k] = merge(dict(a.get(k, {})), v) if isinstance(v, dict) else v
        return a

    return validate_config(merge(base, extra), load_schema(ROOT / "workflow/schemas/config.schema.yaml"))


def benchmark_file(results: Path, rule: str, job: str) -> Path:
    folder = {v: k for k, v in _RULE_OF_BENCHMARK.items()}.get(rule, rule)
    per_job = results / "benchmarks" / folder / f"{job}.tsv"
    return per_job if per_job.exists() else results / "benchmarks" / f"{folder}.tsv"


def cpu_of(tsv: Path) -> float:
    lines = tsv.read_text().strip().splitlines()
    head, last = lines[0].split("\t"), lines[-1].split("\t")
    return float(last[head.index("cpu_time")])


def folder_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def run_sweep(config: dict, work: Path) -> Path:
    cfg = work / f"{config['name']}.yaml"
    cfg.write_text(yaml.safe_dump(config))
    subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", "--snakefile", str(ROOT / "Snakefile"),
                    "--directory", str(work), "--configfile", str(cfg), "--quiet"], check=True,
                   env={**os.environ, "PYTHONPATH": str(ROOT)})
    return work / "results" / config["name"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / RATES_FILE)
    args = parser.parse_args()
    load = [os.getloadavg()]
    samples: dict[str, list[tuple[float, float]]] = {}
    disk_runs = {"chain": [], "waves": []}
    disk_packings, sweep_bytes = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for key, extra in CALIBRATION.items():
            config = full_config(extra)
            work = Path(tmp) / key
            work.mkdir()
            results = run_sweep(config, work)
            load.append(os.getloadavg())
            accounted = 0
            for rule, job, amount, disk_work in sweep_jobs(config, work):
                samples.setdefault(rule, []).append((amount, cpu_of(benchmark_file(results, rule, job))))
                if "run" in disk_work:
                    pattern = paths.RUN_DIR if config["system"] == "chain" else paths.WAVES_DIR
                    folder = work / pattern.format(name=config["name"], run_id=job, waves_id=job)
                    size = folder_bytes(folder)
                    disk_runs[config["system"]].append((*disk_work["run"], size))
                    accounted += size
                if "packing" in disk_work:
                    folder = work / paths.PACKING_DIR.format(name=config["name"], packing_id=job)
                    size = folder_bytes(folder)
                    disk_packings.append((disk_work["packing"], size))
                    accounted += size
            sweep_bytes.append(folder_bytes(results) - accounted)
    jobs = {}
    for rule, pairs in samples.items():
        overhead, rate = fit_linear([p[0] for p in pairs], [p[1] for p in pairs])
        jobs[rule] = {"overhead_s": overhead, "rate": rate, "samples": len(pairs),
                      "work": "atom-steps" if rule in LAMMPS_RULES else "grain-frames" if rule.startswith("extract")
                      else "grains" if rule == "build_packing" else "none"}
    disk = {}
    for system, rows in disk_runs.items():
        a = np.array(rows, float)
        (per_gf, per_grain, per_run), _ = nnls(np.column_stack([a[:, 0], a[:, 1], np.ones(len(a))]), a[:, 2])
        disk[f"{system}_run"] = {"bytes_per_grain_frame": per_gf, "bytes_per_grain": per_grain, "bytes_per_run": per_run}
    a = np.array(disk_packings, float)
    (per_grain, per_run), _ = nnls(np.column_stack([a[:, 0], np.ones(len(a))]), a[:, 1])
    disk["packing"] = {"bytes_per_grain": per_grain, "bytes_per_run": per_run}
    disk["sweep"] = {"bytes": float(np.mean(sweep_bytes))}
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    payload = {
        "provenance": {"command": "PYTHONPATH=$PWD .venv/bin/python scripts/calibrate_cost.py",
                       "date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "commit": commit,
                       "load_average": load, "cpus": os.cpu_count(), "sweeps": CALIBRATION,
                       "note": "CPU seconds per job (Snakemake benchmark cpu_time), one core per job"},
        "jobs": jobs, "disk": disk}
    args.out.write_text(json.dumps(payload, indent=2) + "\n")
    for rule, entry in jobs.items():
        rate = f"{entry['rate']:.3g} {entry['work']}/CPU s" if entry["rate"] else "constant"
        print(f"  {rule:22s} overhead {entry['overhead_s']:.2f} s, rate {rate} ({entry['samples']} jobs)")
    print(f"  disk: {json.dumps(disk)}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
