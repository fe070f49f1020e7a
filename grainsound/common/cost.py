"""The cost model of a sweep (docs/performance.md, 'Cost model'): core-seconds and disk per rule, before anything runs.

The model knows no system: each system lists the jobs of its runs (its ``cost_jobs``, from the
plans the jobs themselves will use: :func:`grainsound.chain.plan.plan_chain_run`,
:func:`grainsound.waves.plan.plan_waves_run`), and every job costs ``overhead + work / rate`` CPU
seconds on one core:

==================  =====================================================  =====================
rule                work                                                   rate
==================  =====================================================  =====================
run_chain           atom-steps N × n_steps                                 atom-steps / CPU s
run_waves           atom-steps (every grain of the packing, walls too)     atom-steps / CPU s
solve_waves_linear  grain-solves (the packing's grains × its runs)         grain-solves / CPU s
extract_*           grain-frames N × n_frames                              grain-frames / CPU s
build_packing       grains                                                 grains / CPU s
the others          none (render, aggregate, figures: Python start-up)     –
==================  =====================================================  =====================

Disk: a job's disk work names an entry of the calibration's ``disk`` section and its amounts,
``{"chain_run": {"grain_frame": …, "grain": …}}``; it costs ``bytes_per_run`` + Σ
``bytes_per_<quantity>`` × amount (a run folder: the text dump and the result file per
grain-frame, initial/final dumps per grain; a packing: per grain); a sweep adds its summaries,
figures, logs.

The overheads and rates are not constants of this module: they are read from a calibration file
(``workflow/cost_rates.json``) that ``scripts/benchmarks/calibrate_cost.py`` writes from the Snakemake benchmark
files of calibration sweeps run on this machine, with its provenance (command, date, commit, load).
A waves sweep's plans need its packings (the speed bounds and the timestep come from the packing),
so for waves the estimate is made once the packings exist (the system's ``estimate_inputs``); their
own cost is estimated from the calibrated rate and reported with the rest.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

from grainsound.common.registry import SYSTEMS, get_system, runs_to_build, systems_built

__all__ = ["JobCost", "load_rates", "job_cpu_seconds", "sweep_jobs", "estimate", "format_estimate", "measured", "fit_linear",
           "estimate_inputs", "sweep_identity", "by_rule", "fit_rate", "disk_bytes", "RATES_FILE"]

#: The calibration file, relative to the repository root.
RATES_FILE = Path("workflow") / "cost_rates.json"


@dataclass(frozen=True)
class JobCost:
    """One job of a sweep: its rule, what it is for, its work and its cost."""

    rule: str
    job: str
    work: float
    cpu_s: float
    disk_bytes: float


def load_rates(path: str | Path) -> dict:
    """The calibration (``jobs``: per rule ``overhead_s`` and ``rate``; ``disk``; ``provenance``)."""
    data = json.loads(Path(path).read_text())
    for key in ("jobs", "disk", "provenance"):
        if key not in data:
            raise ValueError(f"{path}: no '{key}' section; rerun scripts/benchmarks/calibrate_cost.py")
    return data


def job_cpu_seconds(rates: dict, rule: str, work: float) -> float:
    """CPU seconds of one job of ``rule`` doing ``work``: the calibration's ``overhead + work / rate``."""
    entry = rates["jobs"].get(rule)
    if entry is None:
        raise ValueError(f"the cost calibration has no rule {rule!r}; rerun scripts/benchmarks/calibrate_cost.py")
    rate = entry.get("rate")
    return float(entry["overhead_s"]) + (work / rate if rate else 0.0)


def sweep_jobs(config: dict, results_root: str | Path = ".") -> list[tuple[str, str, float, dict]]:
    """``(rule, job, work, disk work)`` for every job of the validated ``config`` (no LAMMPS): each
    system the sweep builds runs of (the systems it consumes, then itself) lists the jobs of its runs
    (its ``cost_jobs``)."""
    out = []
    for name in systems_built(config["system"]):
        system = get_system(name)
        if not hasattr(system, "cost_jobs"):
            raise ValueError(f"system = {name!r} has no cost model (no cost_jobs); the estimate covers "
                             f"{', '.join(sorted(n for n, s in SYSTEMS.items() if hasattr(s, 'cost_jobs')))}")
        out += system.cost_jobs(runs_to_build(name, config), config, Path(results_root))
    return out


def estimate(config: dict, rates: dict, results_root: str | Path = ".", reads: list | None = None) -> list[JobCost]:
    """The cost of every job of ``config`` from the calibration ``rates``.

    ``reads`` are the files the plans read (rule ``estimate``'s declared input ``reads``, from
    :func:`estimate_inputs`); a missing one is named before any plan is made.
    """
    missing = [str(path) for path in (reads or []) if not (Path(results_root) / path).exists()]
    if missing:
        raise FileNotFoundError(f"the estimate needs {', '.join(missing)} (build them first: "
                                "snakemake --configfile ... estimate does)")
    disk = rates["disk"]
    jobs = [JobCost(rule=rule, job=job, work=work, cpu_s=job_cpu_seconds(rates, rule, work),
                    disk_bytes=disk_bytes(disk, disk_work))
            for rule, job, work, disk_work in sweep_jobs(config, results_root)]
    jobs.append(JobCost(rule="(sweep files)", job=config["name"], work=0.0, cpu_s=0.0,
                        disk_bytes=float(disk["sweep"]["bytes"])))
    return jobs


def disk_bytes(disk: dict, disk_work: dict) -> float:
    """Bytes a job leaves: for each calibration entry its disk work names, ``bytes_per_run`` plus
    ``bytes_per_<quantity>`` × amount of each quantity (``disk`` is the calibration's section)."""
    size = 0.0
    for entry, amounts in disk_work.items():
        if entry not in disk:
            raise ValueError(f"the cost calibration has no disk entry {entry!r}; rerun "
                             "scripts/benchmarks/calibrate_cost.py")
        rates = disk[entry]
        size += float(rates["bytes_per_run"]) + sum(float(rates[f"bytes_per_{quantity}"]) * amount
                                                    for quantity, amount in amounts.items())
    return size


def estimate_inputs(config: dict, basedir: str | Path) -> dict:
    """Inputs of rule ``estimate``: the calibration file (``rates``) and what the active system's
    estimate reads (``reads``: its ``estimate_inputs``, e.g. the packings of a waves sweep; none
    for the others)."""
    inputs = getattr(get_system(config["system"]), "estimate_inputs", None)
    return {"rates": str(Path(basedir) / RATES_FILE), "reads": inputs(config) if inputs is not None else []}


def sweep_identity(config: dict) -> list[str]:
    """The run ids of the sweep (rule ``estimate``'s params: another sweep is estimated anew)."""
    return [run.run_id for run in get_system(config["system"]).expand(config)]


def by_rule(jobs: list[JobCost]) -> dict[str, dict]:
    """Per rule: jobs, work, CPU s and bytes summed (insertion order)."""
    out: dict[str, dict] = {}
    for j in jobs:
        row = out.setdefault(j.rule, {"jobs": 0, "work": 0.0, "cpu_s": 0.0, "disk_bytes": 0.0})
        row["jobs"] += 1
        row["work"] += j.work
        row["cpu_s"] += j.cpu_s
        row["disk_bytes"] += j.disk_bytes
    return out


def format_estimate(jobs: list[JobCost], rates: dict, name: str) -> str:
    """The printed table: per rule and in total, core-hours and disk."""
    rules = by_rule(jobs)
    lines = [f"grainsound cost estimate for sweep {name!r} (one core per job; calibration "
             f"{rates['provenance'].get('date', '?')}, {rates['provenance'].get('command', '?')})",
             f"{'rule':22s} {'jobs':>5s} {'work':>12s} {'core-h':>9s} {'core-s':>9s} {'disk MB':>9s}"]
    for rule, row in rules.items():
        lines.append(f"{rule:22s} {row['jobs']:>5d} {row['work']:>12.4g} {row['cpu_s'] / 3600:>9.4f} "
                     f"{row['cpu_s']:>9.1f} {row['disk_bytes'] / 1e6:>9.2f}")
    total_s = sum(r["cpu_s"] for r in rules.values())
    total_b = sum(r["disk_bytes"] for r in rules.values())
    lines.append(f"{'total':22s} {sum(r['jobs'] for r in rules.values() if r['cpu_s'] > 0):>5d} {'':>12s} "
                 f"{total_s / 3600:>9.4f} {total_s:>9.1f} {total_b / 1e6:>9.2f}")
    lines.append("work: atom-steps (run_*), grain-frames (extract_*), grains (build_packing), "
                 "grain-solves (solve_waves_linear: grains × runs)")
    return "\n".join(lines) + "\n"


def measured(results_dir: str | Path) -> dict[str, dict]:
    """Per rule from the Snakemake benchmark files of a finished sweep: jobs, CPU s (``cpu_time``)
    and wall s (``s``) summed; plus ``"(disk)"``: the bytes of every file under ``results_dir``."""
    results_dir = Path(results_dir)
    out: dict[str, dict] = {}
    for tsv in sorted((results_dir / "benchmarks").rglob("*.tsv")):
        # layout.rule_benchmark: benchmarks/<rule>/<job>.tsv, or benchmarks/<rule>.tsv for a sweep's job
        rule = tsv.parent.name if tsv.parent.name != "benchmarks" else tsv.stem
        with open(tsv) as fh:
            rows = list(csv.DictReader(fh, delimiter="\t"))
        row = out.setdefault(rule, {"jobs": 0, "cpu_s": 0.0, "wall_s": 0.0})
        row["jobs"] += 1
        row["cpu_s"] += float(rows[-1]["cpu_time"])
        row["wall_s"] += float(rows[-1]["s"])
    out["(disk)"] = {"bytes": float(sum(p.stat().st_size for p in results_dir.rglob("*") if p.is_file()))}
    return out


def fit_rate(work: list[float], cpu: list[float], overhead: float) -> tuple[float, float | None]:
    """``(overhead, rate)`` of cpu = overhead + work/rate with the overhead given (a job's start-up):
    rate = Σ work / Σ (cpu − overhead); None (no measurable work) if the jobs took no longer."""
    excess = float(np.sum(np.asarray(cpu, float) - overhead))
    return float(overhead), (float(np.sum(work)) / excess if excess > 0 else None)


def fit_linear(work: list[float], cpu: list[float]) -> tuple[float, float | None]:
    """``(overhead, rate)`` of cpu = overhead + work/rate by non-negative least squares; rate None
    (constant cost) when the work does not vary."""
    work, cpu = np.asarray(work, float), np.asarray(cpu, float)
    if len(work) < 2 or np.ptp(work) <= 0.05 * max(float(np.max(work)), 1e-300):
        return float(np.mean(cpu)), None
    (a, b), _ = nnls(np.column_stack([np.ones_like(work), work]), cpu)
    return float(a), (1.0 / b if b > 0 else None) if not math.isclose(b, 0.0) else None
