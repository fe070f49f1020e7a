"""The 9-point chain sweep through the pipeline, and the cost of the health sums (docs/performance.md, 'Benchmark table').

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/perf.py [--skip-sweep] [--skip-health] [--breakdown] [--repeat 3]

1. **Sweep** (``config/perf_sweep.yaml``): Snakemake with ``--cores 2`` in a fresh directory; prints
   the wall time of the whole pipeline (render, LAMMPS, extract, aggregate, figures), every run's
   simulated N and steps, and its k̂, α̂ against the exact lattice (targets 1 % and 2 %) and the
   energy-balance residual.  The *before* figure is the same nine points at the old schedule
   (every run N = 2500 grains for N − 1 time units, health summed every step); running it takes
   > 25 min, so it is extrapolated from its atom-steps and the atom-step rate of that deck, measured
   in this run (N = 2500, every-step sums; ``--before-steps`` steps).
2. **Health overhead**: the production deck at N = 2500, ω̂ = 1.3, γ̂ = 0.7 (≥ 21 760 steps), run with
   no health section at all, with the sums every step (the old deck) and every frame stride
   (the frame stride: k = 85 with the uncorrected dashpot, k = 1 with the corrected one, whose
   period is 32 steps); CPU seconds (user + sys of LAMMPS), the best of ``--repeat``.

   ``--breakdown``: each part of the health section (W, D and its reductions, the opening count,
   strided variants) evaluated every step in its own segment of ONE LAMMPS run, loop time against
   the bare segments (:func:`health_breakdown`).

3. **Sampled sums against every-step sums** (``--compare-sums``): the same production run rendered
   twice, health every step and every frame stride; W and D as analysis.health assembles them
   (preload share exact, boundary term of the rectangle rule) and their relative difference.

Load on the machine is printed (``os.getloadavg``): the cores are shared.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import yaml

from grainsound.chain.plan import deck_variables, plan_chain_run
from grainsound.chain.validation import validation_run
from grainsound.common.decks import render_deck
from grainsound.common.lammps_shim import lmp_binary
from grainsound.common.timestep import plan_timestep

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config" / "perf_sweep.yaml"
TEMPLATE = ROOT / "lammps_inputs" / "chain.lmp"


def _runs(config: dict):
    sweep = config["sweep"]
    return [dataclasses.replace(validation_run(w, g), n_grains=int(config["n_grains"]), name=config["name"])
            for w in sweep["omega_hat"] for g in sweep["gamma_hat"]]


def old_atom_steps(run) -> int:
    """Atom-steps of ``run`` under the old schedule: N = n_grains for N − 1 time units, the
    uncorrected dashpot's Δt̂."""
    tplan = plan_timestep(run.omega_hat, run.gamma_hat, run.tolerance, run.samples_per_period, corrected=False)
    n_periods = math.floor((run.n_grains - 1.0) / (2 * math.pi / run.omega_hat) + 1e-9)
    return run.n_grains * n_periods * tplan.steps_per_period


def _deck(run, n_steps: int, health_every: int | None, folder: Path) -> Path:
    """The production deck of ``run`` cut to ``n_steps`` (no frames), with the given health stride;
    ``None`` removes the health section (and its outputs) entirely."""
    plan = plan_chain_run(run)
    values = deck_variables(run, plan)
    values.update(n_steps=n_steps, sample_start=10 * n_steps, thermo_every=n_steps,
                  health_every=health_every or 1)
    values["n_grains"] = run.n_grains
    text = render_deck(TEMPLATE.read_text(), values, source="benchmark")
    if health_every is None:
        a = text.index("# ---------------------------- numerical health")
        b = text.index("# ---------------------------- run ")
        text = text[:a] + text[b:]
        text = text.replace(" v_w_total v_d_total v_opened", "").replace(" ke v_opened", " ke")
        i, j = text.index('print           """step'), text.index('print           "GRAINSOUND_RUN_COMPLETE"')
        text = text[:i] + text[j:]
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "in.lmp").write_text(text)
    return folder / "in.lmp"


def _cpu_seconds(deck: Path) -> tuple[float, float]:
    """(CPU s, wall s) of one serial LAMMPS run of ``deck``."""
    binary, env = lmp_binary()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([binary, "-in", deck.name, "-log", "none", "-screen", "none", "-nocite"], cwd=deck.parent,
                   env=env, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall


def health_overhead(tmp: Path, repeat: int) -> dict:
    run = dataclasses.replace(validation_run(1.3, 0.7), n_grains=2500)
    plan = plan_chain_run(run)
    stride = plan.health_every
    per = plan.timestep.steps_per_period
    n_steps = per * max(8, math.ceil(21760 / per))  # ≥ 8 drive periods and ≥ 21 760 steps (timing noise)
    cases = {"no health section": None, "sums every step (old)": 1, f"sums every k = {stride} steps (new)": stride}
    out = {}
    for label, k in cases.items():
        deck = _deck(run, n_steps, k, tmp / f"health_{k}")
        best = min(_cpu_seconds(deck) for _ in range(repeat))
        out[label] = {"cpu_s": best[0], "wall_s": best[1], "atom_steps": run.n_grains * n_steps}
    base = out["no health section"]["cpu_s"]
    for label, row in out.items():
        row["ratio"] = row["cpu_s"] / base
        print(f"  {label:34s} CPU {row['cpu_s']:7.2f} s  wall {row['wall_s']:7.2f} s  ×{row['ratio']:.3f} "
              f"({row['atom_steps'] / row['cpu_s']:.3g} atom-steps/CPU-s)")
    return out


#: The health section's parts, each timed alone (``--breakdown``): what a ``fix ave/time 1 1 1``
#: evaluates every step (the deck's own variables and computes; ``kia kib`` the two pair reductions
#: inside D; "D before" the deck's earlier D, pair-chunk sums of vx squared through vector variables).
BREAKDOWN = {"W (w_step)": "v_w_step", "D (d_step)": "v_d_step", "D: pair internal KE only": "c_kia c_kib",
             "openings (the compute)": "c_ncs", "openings (open_step formula)": "v_open_step",
             "all three (the deck)": "v_w_step v_d_step c_ncs",
             "D before (pair-chunk sums)": "v_hb_d_before", "D before: pair-chunk sums only": "v_hb_chunks"}
#: Strided cases (the health fix's Nevery = Nfreq = k; the openings every step): what a stride costs.
BREAKDOWN_STRIDED = {"k = 1 deck before (+ health.txt every step)": (1, "v_w_step v_d_step"),
                     "W, D every 4 + openings every step": (4, "v_w_step v_d_step"),
                     "W, D every 32 + openings every step": (32, "v_w_step v_d_step")}


def health_breakdown(tmp: Path, repeat: int, steps: int = 3200) -> dict:
    """Loop time of each health part against the bare run, all inside ONE LAMMPS process.

    The deck's health section is kept (its computes and variables cost nothing until evaluated) but
    its fixes are removed; the run is then cut into segments of ``steps`` steps, each with one part
    evaluated every step by its own ``fix ave/time 1 1 1`` (or none: the bare segments), interleaved
    ``repeat`` times so that load changes hit every case alike; the ratio is the best segment of a
    case over the best bare segment.  N = 2500, ω̂ = 1.3, γ̂ = 0.7 (32 steps per period).
    """
    import re

    run = dataclasses.replace(validation_run(1.3, 0.7), n_grains=2500)
    n_total = steps * repeat * (len(BREAKDOWN) + len(BREAKDOWN_STRIDED) + 1) + 10
    text = _deck(run, n_total, 1, tmp / "breakdown").read_text()
    text = text.replace(f"delay {10 * n_total}", f"delay {100 * n_total}")  # no frames at all
    for fix in ("health_sample", "health", "openings", "health_log"):
        text = re.sub(rf"\nfix +{fix} .*?(?<!&)\n", "\n", text, flags=re.S)
    text = text.replace(" v_w_total v_d_total v_opened", "").replace(" ke v_opened", " ke")
    text = text[:text.index("run             ")]
    text += ("variable hb_vx atom vx\n"
             "compute hb_vsa all reduce/chunk cha sum v_hb_vx\n"
             "compute hb_vsb all reduce/chunk chb sum v_hb_vx\n"
             "compute hb_vsq all reduce sumsq vx\n"
             "variable hb_vsa_sq vector c_hb_vsa^2\n"
             "variable hb_vsb_sq vector c_hb_vsb^2\n"
             "variable hb_chunks equal sum(v_hb_vsa_sq)+sum(v_hb_vsb_sq)\n"
             "variable hb_d_before equal (step>0)*dt*${gamma}*(4.0*c_hb_vsq-2.0*vx[1]^2-sum(v_hb_vsa_sq)"
             "-sum(v_hb_vsb_sq)-(vx[1]-vx[2])^2+0.5*(vx[1]-vx[2]+0.5*dt*fx[2]/${mass})*(vx[1]+v_e_next-2.0*vx[2]))\n"
             f"thermo {10 * n_total}\n")
    cases = {"bare": None, **BREAKDOWN, **BREAKDOWN_STRIDED}
    for _ in range(repeat):
        for label, ref in cases.items():
            text += f'print "CASE {label}"\n'
            if ref is None:
                text += f"run {steps}\n"
            elif isinstance(ref, tuple):
                k, refs = ref
                text += (f"fix hb all ave/time {k} 1 {k} {refs} ave running\n"
                         f"fix hbo all ave/time 1 1 1 c_ncs ave running\n")
                if k == 1:  # the print of the deck's health.txt as it was at k = 1
                    text += ('fix hbp all print 1 "$(step) $(v_w_step:%.17g) $(v_d_step:%.17g) $(v_open_step) '
                             '$(v_du_half:%.17g)" file hb_health.txt screen no\n')
                text += f"run {steps}\nunfix hb\nunfix hbo\n" + ("unfix hbp\n" if k == 1 else "")
            else:
                text += f"fix hb all ave/time 1 1 1 {ref} ave running\nrun {steps}\nunfix hb\n"
    folder = tmp / "breakdown"
    (folder / "in.lmp").write_text(text)
    binary, env = lmp_binary()
    subprocess.run([binary, "-in", "in.lmp", "-log", "log.lammps", "-screen", "none", "-nocite"], cwd=folder,
                   env=env, check=True)
    times: dict[str, list[float]] = {label: [] for label in cases}
    label = None
    for line in (folder / "log.lammps").read_text(encoding="utf-8", errors="replace").splitlines():
        if line.startswith("CASE "):
            label = line[5:]
        elif line.startswith("Loop time of") and label is not None:
            times[label].append(float(line.split()[3]))
            label = None
    base = min(times["bare"])
    out = {}
    for label, t in times.items():
        out[label] = {"best_s": min(t), "ratio": min(t) / base, "all_s": t}
        print(f"  {label:28s} best {min(t):6.3f} s  ×{min(t) / base:.3f}   ({', '.join(f'{x:.2f}' for x in t)})")
    return out


def compare_sums(tmp: Path, points) -> list[dict]:
    from analysis.health import energy_balance, read_dump_frame, read_energy, read_health_samples
    from grainsound.chain.jobs import render_run

    binary, env = lmp_binary()
    rows = []
    for (w, g, n) in points:
        run = dataclasses.replace(validation_run(w, g), n_grains=n)
        base = tmp / f"sums_{run.run_id}_{n}"
        base.mkdir(parents=True)
        render_run(run.as_dict(), TEMPLATE, base / "in.chain.lmp", base / "params.json")
        plan = json.loads((base / "params.json").read_text())["plan"]
        out = {}
        for k in sorted({1, plan["health_every"]}):  # a run at 1 step per frame samples every step
            folder = base / f"k{k}"
            folder.mkdir()
            text = (base / "in.chain.lmp").read_text().replace(
                f"variable health_every      index {plan['health_every']}", f"variable health_every      index {k}")
            (folder / "in.lmp").write_text(text)
            subprocess.run([binary, "-in", "in.lmp", "-log", "none", "-screen", "none", "-nocite"], cwd=folder,
                           env=env, check=True)
            out[k] = energy_balance(read_dump_frame(folder / "initial.dump"), read_dump_frame(folder / "final.dump"),
                                    read_energy(folder / "energy.txt"), plan["dt_hat"], plan["gamma_deck"],
                                    kappa=plan["kappa_deck"], samples=read_health_samples(folder / "health.txt") if k > 1 else None,
                                    stride=k,
                                    steps_per_period=plan["steps_per_period"], overlap=run.overlap)
        k = plan["health_every"]
        row = {"omega_hat": w, "gamma_hat": g, "n_grains": plan["n_grains"], "k": k,
               "W_rel_diff": out[k]["drive_work"] / out[1]["drive_work"] - 1,
               "D_rel_diff": out[k]["dashpot_loss"] / out[1]["dashpot_loss"] - 1,
               "residual_every_step": out[1]["energy_residual"], "residual_sampled": out[k]["energy_residual"]}
        rows.append(row)
        print(f"  ω̂={w:<4} γ̂={g:<5} N={row['n_grains']:<5} k={k:<4} W {row['W_rel_diff']:+.1e}  D {row['D_rel_diff']:+.1e}  "
              f"residual every step {row['residual_every_step']:.1e}, sampled {row['residual_sampled']:.1e}")
    return rows


def sweep(tmp: Path, config: dict, before_steps: int, repeat: int) -> dict:
    runs = _runs(config)
    print(f"load average before: {os.getloadavg()}")
    # the old rate: the deck as it was (N = 2500, every-step sums), measured now
    old_run = dataclasses.replace(validation_run(1.3, 0.7), n_grains=int(config["n_grains"]))
    deck = _deck(old_run, before_steps, 1, tmp / "old_rate")
    cpu, wall = min(_cpu_seconds(deck) for _ in range(repeat))
    old_rate = old_run.n_grains * before_steps / wall
    old_total = sum(old_atom_steps(r) for r in runs)
    work = tmp / "sweep"
    work.mkdir()
    cmd = [sys.executable, "-m", "snakemake", "--cores", "2", "--snakefile", str(ROOT / "Snakefile"),
           "--directory", str(work), "--configfile", str(CONFIG), "--quiet"]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    wall_sweep = time.perf_counter() - t0
    print(f"load average after: {os.getloadavg()}")
    summary = pd.read_csv(work / "results" / config["name"] / "summary.csv")
    new_total = 0
    print(f"  {'run':24s} {'N':>5} {'steps':>8} {'k_rel_err':>10} {'alpha_rel_err':>13} {'energy_res':>10} valid  reason")
    for run in runs:
        params = json.loads((work / "results" / config["name"] / "runs" / run.run_id / "params.json").read_text())
        plan = params["plan"]
        row = summary[summary.run_id == run.run_id].iloc[0]
        new_total += plan["n_grains"] * plan["n_steps"]
        print(f"  {run.run_id:24s} {plan['n_grains']:>5} {plan['n_steps']:>8} {row.k_rel_err:>+10.2e} "
              f"{row.alpha_rel_err:>+13.2e} {row.energy_residual:>10.1e} {row.valid!s:5s}  {plan['n_grains_reason']}")
    worst_k, worst_a = summary.k_rel_err.abs().max(), summary.alpha_rel_err.abs().max()
    before_est = old_total / old_rate / 2  # 2 cores, perfectly packed: a lower bound on the old wall time
    print(f"  sweep wall time through Snakemake: {wall_sweep:.1f} s (target ≤ 180 s)")
    print(f"  worst |k̂/k̂_lattice − 1| = {worst_k:.2e} (≤ 1e-2), worst |α̂/α̂_lattice − 1| = {worst_a:.2e} (≤ 2e-2), "
          f"all valid: {bool(summary.valid.all())}")
    print(f"  atom-steps: before {old_total:.3g}, after {new_total:.3g} (×{old_total / new_total:.1f} fewer)")
    print(f"  before (extrapolated): old deck {old_rate:.3g} atom-steps/s (wall, N = 2500, every-step sums) → "
          f"≥ {before_est:.0f} s on 2 cores (LAMMPS alone)")
    return {"wall_s": wall_sweep, "worst_k": worst_k, "worst_alpha": worst_a, "valid": bool(summary.valid.all()),
            "atom_steps_before": old_total, "atom_steps_after": new_total, "old_rate": old_rate,
            "before_estimate_s": before_est}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--skip-sweep", action="store_true")
    parser.add_argument("--skip-health", action="store_true")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--before-steps", type=int, default=21760)
    parser.add_argument("--breakdown", action="store_true",
                        help="also the cost of each health part, timed inside one LAMMPS run (about a minute)")
    parser.add_argument("--compare-sums", action="store_true", help="also part 3 (about a minute)")
    parser.add_argument("--json", type=Path, help="write the numbers here")
    args = parser.parse_args()
    config = yaml.safe_load(CONFIG.read_text())
    out = {"load_start": os.getloadavg()}
    with tempfile.TemporaryDirectory() as tmp:
        if not args.skip_health:
            print("health overhead (N = 2500, ω̂ = 1.3, γ̂ = 0.7):")
            out["health"] = health_overhead(Path(tmp), args.repeat)
        if args.breakdown:
            print("health parts, each evaluated every step (one LAMMPS run, N = 2500, ω̂ = 1.3, γ̂ = 0.7):")
            out["breakdown"] = health_breakdown(Path(tmp), args.repeat)
        if args.compare_sums:
            print("sampled vs every-step health sums (relative difference of W and D):")
            out["sums"] = compare_sums(Path(tmp), [(w, g, 2500) for w in (0.3, 0.9, 1.3) for g in (0.05, 0.7, 40)])
        if not args.skip_sweep:
            print("9-point sweep (config/perf_sweep.yaml):")
            out["sweep"] = sweep(Path(tmp), config, args.before_steps, args.repeat)
    out["load_end"] = os.getloadavg()
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=str))


if __name__ == "__main__":
    main()
