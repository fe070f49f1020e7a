"""A 20-point chain curve over 3 decades of ω̂γ̂ from pulses (docs/performance.md, 'Broadband pulses'), against one
continuous run per frequency.

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/broadband.py [--gamma-hat 1] [--skip-lowest]
        [--amplitude 1e-4] [--only K] [--record-factor 1]

The curve: γ̂ = 1, 20 log-spaced ω̂ from 1.5e-3 to 1.5 (ω̂γ̂ over 3 decades).  Pulses: one per decade
(:func:`grainsound.chain.broadband.pulse_runs`; why one pulse cannot span 3 decades cheaply is in that
module's docstring).  Each pulse is run in full; its spectral-ratio q̂(ω̂)
(:func:`analysis.spectral.chain_spectral_ratio`) is read at the curve points of its decade and
compared with the exact lattice (targets k̂ 1 %, α̂ 2 %) and the time-discrete chain.

Continuous reference: the 20 runs as planned (:func:`grainsound.chain.broadband.continuous_runs`, the
existing continuous mode sized by ``sized_chain`` with the shortest cap its schedule accepts, a
lower bound on their cost).  Running them takes ≈ 2 core-hours, so their core-hours are their
planned atom-steps over the continuous deck's atom-step rate measured in this run on the dominant
point (its N, a shortened run).  The pulses' core-hours are their measured LAMMPS loop times
(``--skip-lowest``: the lowest pulse is not run, and costed from its atom-steps at the rate the
other pulses reached, which is pessimistic: their small N is overhead-bound; ``--only K`` runs
pulse K alone, costing the others the same way).  Both ratios (core-hours and atom-steps) are
printed, with the load; the exit status is 0 only if every curve point is delivered within 1 % (k̂)
and 2 % (α̂) of the exact lattice.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from analysis import layout
from analysis.signals import ChainSignal
from analysis.spectral import chain_spectral_ratio
from analysis.theory import q_hat_lattice, q_hat_lattice_verlet
from grainsound.chain import jobs as chain_jobs
from grainsound.chain.broadband import atom_steps, continuous_runs, curve_frequencies, pulse_runs
from grainsound.chain.plan import deck_variables, plan_chain_run
from grainsound.common.decks import render_deck
from grainsound.common.runner import run_and_record

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "lammps_inputs" / "chain.lmp"


def _load() -> str:
    return "load %.1f %.1f %.1f" % os.getloadavg()


def continuous_rate(run, folder: Path, steps: int) -> float:
    """Atom-steps/s of the continuous deck at ``run``'s planned N (and health stride), ``steps`` steps."""
    plan = plan_chain_run(run)
    every = plan.timestep.sample_every
    n = max(every, steps // every * every)
    values = {**deck_variables(run, plan), "n_steps": n, "sample_start": n, "thermo_every": n}
    folder.mkdir(parents=True, exist_ok=True)
    deck = folder / "in.lmp"
    deck.write_text(render_deck(TEMPLATE.read_text(), values))
    info = run_and_record(deck, {n: folder / n for n in chain_jobs.DECK_WRITES}, folder / layout.RUN_JSON,
                          folder / layout.LAMMPS_LOG)
    return info.atom_steps_per_second


def run_pulse(band, folder: Path, record_factor: float = 1.0) -> dict:
    """Run one pulse in full, extract q̂(ω̂), return its cost and its errors at the curve points.

    ``record_factor`` > 1 runs the deck that many times the plan's N − 1 time units (whole carrier
    periods): every receiver j keeps its own reflection-free window (it ends at 2(N − 1) − j less the
    diffusive spread, :func:`analysis.spectral.chain_spectral_ratio`), so the far receivers see the
    pulse's low-frequency tail instead of a record cut at N − 1."""
    run = band.run
    folder.mkdir(parents=True, exist_ok=True)
    plan = plan_chain_run(run)
    per = plan.timestep.steps_per_period
    n_steps = max(plan.n_steps, int(record_factor * plan.n_steps / per) * per)
    values = {**deck_variables(run, plan), "n_steps": n_steps}
    (folder / "in.lmp").write_text(render_deck(TEMPLATE.read_text(), values))
    info = run_and_record(folder / "in.lmp", {n: folder / n for n in chain_jobs.DECK_WRITES}, folder / layout.RUN_JSON,
                          folder / layout.LAMMPS_LOG)
    dt = plan.timestep.dt_hat
    signal = ChainSignal.from_run_folder(folder, run.as_dict(), dt, n_steps * dt)
    start = time.perf_counter()
    fit = chain_spectral_ratio(signal)
    extract_seconds = time.perf_counter() - start
    return {"fit": fit, "dt_hat": dt, "loop_seconds": info.loop_seconds, "atom_steps": plan.n_grains * n_steps,
            "extract_seconds": extract_seconds, "band": fit.band_edges()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gamma-hat", type=float, default=1.0)
    parser.add_argument("--omega-min", type=float, default=1.5e-3)
    parser.add_argument("--omega-max", type=float, default=1.5)
    parser.add_argument("--points", type=int, default=20)
    parser.add_argument("--rate-steps", type=int, default=4000, help="steps of the continuous rate run")
    parser.add_argument("--skip-lowest", action="store_true", help="cost the lowest pulse from its atom-steps")
    parser.add_argument("--amplitude", type=float, default=1e-4, help="pulse amplitude A/d")
    parser.add_argument("--only", type=int, default=None, help="run only pulse number ONLY (0 = lowest)")
    parser.add_argument("--record-factor", type=float, default=1.0,
                        help="pulse records this many times N - 1 time units (windows stay reflection-free)")
    args = parser.parse_args(argv)
    g = args.gamma_hat
    omegas = curve_frequencies(args.omega_min, args.omega_max, args.points)
    print(f"curve: γ̂ = {g}, {len(omegas)} ω̂ from {omegas[0]:.3g} to {omegas[-1]:.3g} "
          f"(ω̂γ̂ {omegas[0] * g:.3g}–{omegas[-1] * g:.3g}); {_load()}")

    cont = continuous_runs(omegas, g)
    cont_steps = [atom_steps(r) for r in cont]
    for r, s in zip(cont, cont_steps):
        p = plan_chain_run(r)
        print(f"  continuous ω̂ {r.omega_hat:.4g}: N {p.n_grains}, {p.n_steps} steps, Δt̂ {p.timestep.dt_hat:.3g}, "
              f"{s:.3g} atom-steps")
    total_cont = float(sum(cont_steps))
    dominant = cont[int(np.argmax(cont_steps))]

    bands = pulse_runs(args.omega_min, args.omega_max, g, amplitude=args.amplitude)
    with tempfile.TemporaryDirectory(prefix="broadband_") as tmp:
        tmp = Path(tmp)
        rate_cont = continuous_rate(dominant, tmp / "rate", args.rate_steps)
        print(f"continuous deck rate at N = {plan_chain_run(dominant).n_grains}: {rate_cont:.3g} atom-steps/s; {_load()}")
        results, worst, missing, delivered = [], {"lat_k": 0.0, "lat_a": 0.0, "ver_k": 0.0, "ver_a": 0.0}, [], 0
        for i, band in enumerate(bands):
            run = band.run
            skip = (args.skip_lowest and i == 0) or (args.only is not None and i != args.only)
            p = plan_chain_run(run)
            print(f"pulse {i}: decade ω̂ {band.omega_lo:.3g}–{band.omega_hi:.3g}, carrier {run.omega_hat:.3g}, "
                  f"N {p.n_grains}, {p.n_steps} steps, Δt̂ {p.timestep.dt_hat:.3g} (tolerance at the carrier "
                  f"{run.tolerance:.2g}), record × {args.record_factor:g}{' (not run)' if skip else ''}")
            if skip:
                per = p.timestep.steps_per_period
                steps = max(p.n_steps, int(args.record_factor * p.n_steps / per) * per)
                results.append({"atom_steps": p.n_grains * steps, "loop_seconds": None})
                continue
            res = run_pulse(band, tmp / f"pulse{i}", args.record_factor)
            results.append(res)
            fit = res["fit"]
            inside = omegas[(omegas >= band.omega_lo * (1 - 1e-9)) & (omegas <= band.omega_hi * (1 + 1e-9))]
            k, a, ke, ae = fit.at(inside)
            lat = q_hat_lattice(inside, g)
            ver = q_hat_lattice_verlet(inside, g, res["dt_hat"])
            print(f"  ran in {res['loop_seconds']:.1f} s loop ({res['atom_steps'] / res['loop_seconds']:.3g} "
                  f"atom-steps/s), extraction {res['extract_seconds']:.2f} s; band ω̂ {res['band'][0]:.3g}–"
                  f"{res['band'][1]:.3g}; {_load()}")
            for w, kk, aa, l, v in zip(inside, k, a, lat, ver):
                ek, ea = kk / l.real - 1, aa / l.imag - 1
                vk, va = kk / v.real - 1, aa / v.imag - 1
                print(f"    ω̂ {w:.4g}: k̂ {kk:.6g} ({ek:+.2e} lattice, {vk:+.2e} discrete), α̂ {aa:.6g} "
                      f"({ea:+.2e}, {va:+.2e})")
                if not np.isfinite(kk):
                    missing.append(float(w))
                    continue
                delivered += 1
                worst["lat_k"] = max(worst["lat_k"], abs(ek))
                worst["lat_a"] = max(worst["lat_a"], abs(ea))
                worst["ver_k"] = max(worst["ver_k"], abs(vk))
                worst["ver_a"] = max(worst["ver_a"], abs(va))
    ran = [r for r in results if r["loop_seconds"] is not None]
    rate_pulse = sum(r["atom_steps"] for r in ran) / sum(r["loop_seconds"] for r in ran)
    pulse_seconds = sum(r["loop_seconds"] if r["loop_seconds"] is not None else r["atom_steps"] / rate_pulse
                        for r in results)
    total_pulse = float(sum(r["atom_steps"] for r in results))
    cont_seconds = total_cont / rate_cont
    print(f"curve points delivered by the pulses run: {delivered}; outside their band: "
          f"{', '.join(format(w, '.4g') for w in missing) or 'none'}")
    print(f"worst over the delivered points: vs lattice k̂ {worst['lat_k']:.2e}, α̂ {worst['lat_a']:.2e}; "
          f"vs the time-discrete chain k̂ {worst['ver_k']:.2e}, α̂ {worst['ver_a']:.2e}")
    print(f"atom-steps: continuous {total_cont:.3g}, pulses {total_pulse:.3g}: {total_cont / total_pulse:.1f}x fewer")
    print(f"core-hours: continuous {cont_seconds / 3600:.3g} (at {rate_cont:.3g} atom-steps/s), pulses "
          f"{pulse_seconds / 3600:.3g} (measured{', lowest at ' + format(rate_pulse, '.3g') + ' atom-steps/s' if args.skip_lowest else ''}): "
          f"{cont_seconds / pulse_seconds:.1f}x fewer; {_load()}")
    ok = worst["lat_k"] < 0.01 and worst["lat_a"] < 0.02 and not missing
    print("every point run within the accuracy targets (k̂ 1 %, α̂ 2 %):", "yes" if ok else "NO")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
