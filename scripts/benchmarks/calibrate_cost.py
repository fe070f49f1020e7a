"""Refresh the cost model's calibration, ``workflow/cost_rates.json`` (docs/performance.md, 'Cost model').

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/calibrate_cost.py [--out workflow/cost_rates.json]
    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/calibrate_cost.py --linear   # only solve_waves_linear, merged in

Runs small calibration sweeps (not the demo sweeps the model is checked on) through Snakemake with
``--cores 2`` in a scratch folder, reads every job's Snakemake benchmark file (``cpu_time``) and the
sizes of what the jobs wrote, and fits per rule cpu = overhead + work / rate (work from the same plans the estimate uses): the
overhead of a job with work is the Python job start-up that the system's render job measures (a
render job does nothing else).  The LAMMPS and extraction rates are measured directly: the sweep's
largest run is re-run with ``getrusage`` CPU of the LAMMPS process and its extraction re-done in
this process (``time.process_time``), because the benchmark's ``cpu_time`` of a job of a few seconds
is sampled and can miss a short child's CPU; the packing build's rate is Σ work / Σ (cpu − overhead)
(:func:`grainsound.common.cost.fit_rate`); rules without work cost their mean.  A free two-parameter fit
was tried first: on sweeps whose jobs are mostly start-up it gave rates 50× off.  The raw
(work, CPU s) samples are kept in the file.
``--linear`` calibrates the linear engine's rule alone (``solve_waves_linear``, work = grain-solves, the
packing's grains × its runs) on its own calibration sweep (:data:`LINEAR_CALIBRATION`) and merges it
into the file, with its own provenance under ``provenance.linear``: the rate is the batch solved again
in this process (``time.process_time``: solve, fit and result files of every run), the overhead the
job's ``cpu_time`` less that (the job's Python start-up); the disk entry ``waves_linear_run`` is
fitted to the result files' sizes (per file and per grain) and the job's logs (per job).
The file records its provenance: the command, the date, the commit, the load average and the
calibration sweeps.  Rates are CPU seconds: under load a job's wall time includes the time it waited
for a core, its CPU time does not.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import nnls

from grainsound.chain import jobs as chain_jobs

from analysis import layout

from grainsound.waves import jobs as waves_jobs
from grainsound.common.config import load_schema, validate_config
from grainsound.common.cost import RATES_FILE, fit_rate, sweep_jobs
from grainsound.common.lammps_shim import lmp_binary
from grainsound.waves.plan import linear_batches

ROOT = Path(__file__).resolve().parents[2]
#: Rules whose work is atom-steps (one core each: the rank count is an execution setting).
LAMMPS_RULES = ("run_chain", "run_waves")
#: Rules with work (and the system whose Python job start-up is their overhead).
WORK_RULES = {"run_chain": "chain", "extract_chain": "chain", "build_packing": "waves", "run_waves": "waves",
              "extract_waves": "waves"}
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

#: The linear engine's calibration sweep: one 1500-disc 2D packing × 4 ω̂ × 3 γ̂ (not a checked sweep).
LINEAR_CALIBRATION = {
    "cal_linear": {"name": "cal_linear", "system": "waves", "engine": "linear", "dimension": 2, "n_grains": 1500,
                   "packing": {"width_factor": 10}, "drive": {"amplitude": 1e-6, "ramp_periods": 2},
                   "timestep": {"tolerance": 1e-2},
                   "waves": {"absorber_length": 40.0, "absorber_strength": 1.0},
                   "sweep": {"pressure": [0.03], "seed": [3], "omega_hat": [0.1, 0.4, 0.9, 1.6],
                             "gamma_hat": [0.1, 0.5, 2.0]}},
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
    per_job = results / "benchmarks" / rule / f"{job}.tsv"  # layout.rule_benchmark: the folder is the rule
    return per_job if per_job.exists() else results / "benchmarks" / f"{rule}.tsv"


def cpu_of(tsv: Path) -> float:
    lines = tsv.read_text().strip().splitlines()
    head, last = lines[0].split("\t"), lines[-1].split("\t")
    return float(last[head.index("cpu_time")])


def folder_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def lammps_cpu(deck: Path, inputs: list[Path], folder: Path) -> float:
    """CPU seconds (user + sys) of one serial LAMMPS run of ``deck`` in a fresh ``folder``."""
    folder.mkdir(parents=True)
    shutil.copy(deck, folder / "in.lmp")
    for extra in inputs:
        shutil.copy(extra, folder / extra.name)
    binary, env = lmp_binary()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([binary, "-in", "in.lmp", "-log", "none", "-screen", "none", "-nocite"], cwd=folder, env=env,
                   check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def direct_rates(config: dict, work: Path, jobs: list, scratch: Path) -> dict:
    """Rates measured on the sweep's largest run and extraction, re-run here with the CPU clock of the
    process itself: LAMMPS by ``getrusage`` of the child, the extraction in this process.  The Snakemake
    benchmark's ``cpu_time`` of a short job is a sampled figure that can miss a child's CPU."""
    system, name = config["system"], config["name"]
    out = {}
    runs = [j for j in jobs if j[0].startswith("run_")]
    rule, job, amount, _ = max(runs, key=lambda j: j[2])
    if system == "chain":
        folder = work / layout.CHAIN_RUN.path("", name, job)
        cpu = lammps_cpu(folder / layout.deck_name("chain"), [], scratch / f"{job}_lmp")
    else:
        folder = work / layout.WAVES_RUN.path("", name, job)
        pid = json.loads((folder / layout.PARAMS_JSON).read_text())["run"]["packing_id"]
        data = work / layout.PACKING_RUN.path(layout.PACKING_DATA, name, pid)
        cpu = lammps_cpu(folder / layout.deck_name("waves"), [data], scratch / f"{job}_lmp")
    out[rule] = {"rate": amount / cpu, "measured_on": job, "work": amount, "cpu_s": cpu}
    extracts = [j for j in jobs if j[0].startswith("extract_")]
    rule, job, amount, _ = max(extracts, key=lambda j: j[2])
    t0 = time.process_time()
    if system == "chain":
        folder = work / layout.CHAIN_RUN.path("", name, job)
        chain_jobs.extract_run(folder / layout.PARAMS_JSON, folder / layout.RUN_JSON, folder / layout.deck_name("chain"),
                               initial=folder / layout.INITIAL_DUMP, signal=folder / layout.SIGNAL_DUMP,
                               final=folder / layout.FINAL_DUMP, energy=folder / layout.ENERGY_TXT,
                               health=folder / layout.HEALTH_TXT, result=scratch / f"{job}.h5")
    else:
        folder = work / layout.WAVES_RUN.path("", name, job)
        pid = json.loads((folder / layout.PARAMS_JSON).read_text())["run"]["packing_id"]
        waves_jobs.extract_run(folder / layout.PARAMS_JSON, folder / layout.RUN_JSON, folder / layout.deck_name("waves"),
                               initial=folder / layout.INITIAL_DUMP, signal=folder / layout.SIGNAL_DUMP,
                               final=folder / layout.FINAL_DUMP, wall_force=folder / layout.WALL_FORCE_TXT,
                               packing_h5=work / layout.PACKING_RUN.path(layout.PACKING_H5, name, pid),
                               result=scratch / f"{job}.h5")
    cpu = time.process_time() - t0
    out[rule] = {"rate": amount / cpu, "measured_on": job, "work": amount, "cpu_s": cpu}
    return out


def run_sweep(config: dict, work: Path) -> Path:
    cfg = work / f"{config['name']}.yaml"
    cfg.write_text(yaml.safe_dump(config))
    subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", "--snakefile", str(ROOT / "Snakefile"),
                    "--directory", str(work), "--configfile", str(cfg), "--quiet"], check=True,
                   env={**os.environ, "PYTHONPATH": str(ROOT)})
    return work / "results" / config["name"]


def calibrate_linear(out: Path) -> None:
    """``--linear``: the ``solve_waves_linear`` rate, overhead and disk entry, merged into ``out``."""
    payload = json.loads(out.read_text())
    load = [os.getloadavg()]
    samples, direct, result_sizes, job_sizes = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for key, extra in LINEAR_CALIBRATION.items():
            config = full_config(extra)
            work = Path(tmp) / key
            work.mkdir()
            results = run_sweep(config, work)
            load.append(os.getloadavg())
            for rule, job, amount, _ in sweep_jobs(config, work):
                if rule != "solve_waves_linear":
                    continue
                cpu = cpu_of(benchmark_file(results, rule, job))
                batch = next(b for b in linear_batches(config) if b.packing_id == job)
                h5 = work / layout.PACKING_RUN.path(layout.PACKING_H5, config["name"], job)
                files = [work / layout.WAVES_RUN.path(layout.LINEAR_H5, config["name"], r.run_id) for r in batch.runs]
                grains = amount / len(files)
                result_sizes += [(grains, f.stat().st_size) for f in files]
                job_sizes.append(sum(p.stat().st_size for p in results.rglob(f"*solve_waves_linear*/{job}*")))
                again = [Path(tmp) / f"{key}_direct" / r.run_id / layout.LINEAR_H5 for r in batch.runs]
                for f in again:
                    f.parent.mkdir(parents=True)
                t0 = time.process_time()
                waves_jobs.solve_linear_batch(batch.as_dict(), h5, again)
                direct_cpu = time.process_time() - t0
                samples.append((amount, cpu))
                direct.append({"rate": amount / direct_cpu, "measured_on": job, "work": amount, "cpu_s": direct_cpu,
                               "job_cpu_s": cpu})
    rate = sum(d["work"] for d in direct) / sum(d["cpu_s"] for d in direct)
    overhead = float(np.mean([d["job_cpu_s"] - d["cpu_s"] for d in direct]))
    payload["jobs"]["solve_waves_linear"] = {"overhead_s": overhead, "rate": rate, "samples": samples,
                                             "direct": direct, "work": "grain-solves"}
    a = np.array(result_sizes, float)
    (per_grain, per_result), _ = nnls(np.column_stack([a[:, 0], np.ones(len(a))]), a[:, 1])
    payload["disk"]["waves_linear_run"] = {"bytes_per_grain": per_grain, "bytes_per_result": per_result,
                                           "bytes_per_run": float(np.mean(job_sizes))}
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    payload["provenance"]["linear"] = {
        "command": "PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/calibrate_cost.py --linear",
        "date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "commit": commit,
        "load_average": load, "sweeps": LINEAR_CALIBRATION,
        "note": "rate: grain-solves per CPU s of the batch re-run in-process; overhead: job cpu_time less that"}
    out.write_text(json.dumps(payload, indent=2) + "\n")
    print(f"  solve_waves_linear     overhead {overhead:.2f} s, rate {rate:.3g} grain-solves/CPU s "
          f"({len(direct)} jobs); disk {json.dumps(payload['disk']['waves_linear_run'])}")
    print(f"wrote {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / RATES_FILE)
    parser.add_argument("--linear", action="store_true", help="calibrate solve_waves_linear only, merged into --out")
    args = parser.parse_args()
    if args.linear:
        calibrate_linear(args.out)
        return
    load = [os.getloadavg()]
    samples: dict[str, list[tuple[float, float]]] = {}
    disk_runs = {"chain_run": [], "waves_run": []}
    disk_packings, sweep_bytes = [], []
    direct: dict[str, list[dict]] = {}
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
                for entry, amounts in disk_work.items():
                    if entry == "packing":
                        folder = work / layout.PACKING_RUN.path("", config["name"], job)
                        size = folder_bytes(folder)
                        disk_packings.append((amounts["grain"], size))
                    else:
                        run_folder = layout.CHAIN_RUN if entry == "chain_run" else layout.WAVES_RUN
                        folder = work / run_folder.path("", config["name"], job)
                        size = folder_bytes(folder)
                        disk_runs[entry].append((amounts["grain_frame"], amounts["grain"], size))
                    accounted += size
            sweep_bytes.append(folder_bytes(results) - accounted)
            for rule, entry in direct_rates(config, work, sweep_jobs(config, work), Path(tmp) / f"{key}_direct").items():
                direct.setdefault(rule, []).append(entry)
    jobs = {}
    startup = {system: float(np.mean([c for _, c in samples[rule]]))
               for system, rule in (("chain", "render_chain_deck"), ("waves", "render_waves_deck"))}
    for rule, pairs in samples.items():
        measured_directly = None
        if rule in direct:  # LAMMPS and extraction: the rate of the process itself, the start-up from render
            overhead = startup[WORK_RULES[rule]]
            measured_directly = direct[rule]
            rate = sum(d["work"] for d in direct[rule]) / sum(d["cpu_s"] for d in direct[rule])
        elif rule in WORK_RULES:
            overhead, rate = fit_rate([p[0] for p in pairs], [p[1] for p in pairs], startup[WORK_RULES[rule]])
        else:
            overhead, rate = float(np.mean([p[1] for p in pairs])), None
        jobs[rule] = {"overhead_s": overhead, "rate": rate, "samples": pairs, "direct": measured_directly,
                      "work": "atom-steps" if rule in LAMMPS_RULES else "grain-frames" if rule.startswith("extract")
                      else "grains" if rule == "build_packing" else "none"}
    disk = {}
    for entry, rows in disk_runs.items():
        a = np.array(rows, float)
        (per_gf, per_grain, per_run), _ = nnls(np.column_stack([a[:, 0], a[:, 1], np.ones(len(a))]), a[:, 2])
        disk[entry] = {"bytes_per_grain_frame": per_gf, "bytes_per_grain": per_grain, "bytes_per_run": per_run}
    a = np.array(disk_packings, float)
    (per_grain, per_run), _ = nnls(np.column_stack([a[:, 0], np.ones(len(a))]), a[:, 1])
    disk["packing"] = {"bytes_per_grain": per_grain, "bytes_per_run": per_run}
    disk["sweep"] = {"bytes": float(np.mean(sweep_bytes))}
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    payload = {
        "provenance": {"command": "PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/calibrate_cost.py",
                       "date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "commit": commit,
                       "load_average": load, "cpus": os.cpu_count(), "sweeps": CALIBRATION,
                       "note": "CPU seconds per job (Snakemake benchmark cpu_time), one core per job"},
        "jobs": jobs, "disk": disk}
    args.out.write_text(json.dumps(payload, indent=2) + "\n")
    for rule, entry in jobs.items():
        rate = f"{entry['rate']:.3g} {entry['work']}/CPU s" if entry["rate"] else "constant"
        print(f"  {rule:22s} overhead {entry['overhead_s']:.2f} s, rate {rate} ({len(entry['samples'])} jobs)")
    print(f"  disk: {json.dumps(disk)}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
