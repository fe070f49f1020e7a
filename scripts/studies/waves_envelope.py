"""Thesis Fig. 5.1 and its low-frequency envelope: what sets it, with controlled changes.

    PYTHONPATH=$PWD .venv/bin/python scripts/studies/waves_envelope.py [--work DIR]

1. Builds one 2D packing in the thesis geometry (W = 10; ``--n-grains`` discs, P̂ = ``--pressure``).
2. The thesis's set-up in LAMMPS: ``lammps_inputs/waves.lmp`` rendered with the drive's ramp 0 (the
   abrupt start of thesis eq. 3.12), no absorber (the closed cavity: right wall held), low γ̂, run for
   ``--periods`` periods and every sample recorded from t̂ = 0 for a few probe grains at different
   depths (script-side rendering: sample_start = 0 and a ``dump`` of the probe group only; the
   template is not edited).
3. The same run with :func:`analysis.grain_motion.simulate_driven` (the linearised packing stepped by
   the deck's velocity-Verlet recursion): grain-by-grain agreement over the whole record.
4. Controlled changes with that integrator (ramp length, absorber on/off, γ̂, ω̂, channel length ×2)
   and the closed channel's normal modes (:func:`analysis.grain_motion.channel_modes`): the spectral
   lines of the grain motion against the cavity's longitudinal modes nπc/L.
Writes ``waves_envelope*.png`` (Fig. 5.1 from LAMMPS; spectra), ``waves_envelope.csv`` and ``.json`` under
``--figures`` (default: ``--work``, itself ``results/waves_envelope``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from analysis import layout
from analysis.figures import save_figure
from analysis.grain_motion import (channel_modes, envelope_modulation, motion_spectrum, period_lockin,
                                   simulate_driven, spectral_peaks)
from analysis.linear_response import LinearSystem, driven_response
from analysis.results import load_packing
from analysis.signals import lockin, read_dump_positions
from grainsound.common.decks import render_deck
from grainsound.packing.jobs import cached_packing
from grainsound.packing.protocol import templates
from grainsound.common.runner import run_and_record
from grainsound.packing.spec import PackingRun
from grainsound.waves.spec import WavesRun
from grainsound.waves.plan import absorber_damping, deck_variables, packing_bounds, plan_waves_run

ROOT = Path(__file__).resolve().parents[2]
TEMPLATES = ROOT / "lammps_inputs"
DEPTHS = (10.0, 40.0, 80.0, 140.0)  # probe depths from the driven face, d_small


def _probes(system: LinearSystem, depths) -> np.ndarray:
    x = system.positions[:, 0]
    y = system.positions[:, 1]
    ok = (system.walls == 0) & ~system.rattler & ~system.isolated
    x_left = x[system.walls == -1].max()
    mid = 0.5 * system.box_lengths[1]
    out = []
    for d in depths:
        cost = np.where(ok, np.abs(x - x_left - d) + 0.2 * np.abs(y - mid), np.inf)
        out.append(int(np.argmin(cost)))
    return np.array(out)


def _lammps_thesis_run(run: WavesRun, packing_dir: Path, work: Path, probes: np.ndarray, n_periods: int):
    """The deck with the run's values, recorded from t̂ = 0 for the probes only."""
    pk = load_packing(packing_dir / "packing.h5")
    plan = plan_waves_run(run, packing_bounds(pk))
    spp = plan.timestep.steps_per_period
    plan = replace(plan, n_periods=n_periods, n_steps=n_periods * spp, sample_start=0,
                   thermo_every=n_periods * spp // 20)
    text = render_deck((TEMPLATES / "waves.lmp").read_text(), deck_variables(run, plan), source="lammps_inputs/waves.lmp")
    marker = "dump            signal all custom"
    if text.count(marker) != 1:
        raise RuntimeError("waves.lmp's signal dump line changed; update this script's rendering")
    ids = " ".join(str(int(i) + 1) for i in probes)  # LAMMPS ids are the packing's rows + 1
    text = text.replace(marker, f"group           probe id {ids}\ndump            signal probe custom")
    work.mkdir(parents=True, exist_ok=True)
    deck = work / "waves_thesis.lmp"
    info = None
    if not ((work / "run.json").exists() and deck.exists() and deck.read_text() == text):
        deck.write_text(text)
        kept = (layout.INITIAL_DUMP, layout.SIGNAL_DUMP, layout.FINAL_DUMP, layout.CONTACTS_TXT)
        info = run_and_record(deck, {n: work / n for n in kept}, work / layout.RUN_JSON, work / layout.LAMMPS_LOG,
                              inputs={layout.PACKING_DATA: packing_dir / layout.PACKING_DATA})
    steps, ids_read, x = read_dump_positions(work / "signal.dump")
    _, ids0, x0 = read_dump_positions(work / "initial.dump")
    order = np.searchsorted(ids_read, probes + 1)  # the dump is sorted by id, the probes by depth
    if not np.array_equal(ids_read[order], probes + 1):
        raise RuntimeError("the dump does not hold the probe grains")
    x_init = x0[0][np.searchsorted(ids0, probes + 1)]
    return plan, steps * plan.timestep.dt_hat, x[:, order] - x_init, info


def _line_table(name, motion, system, cavity, probes_depth, t_min, omega_hat, steady, lockin_periods=4):
    spec = motion_spectrum(motion.time, motion.displacement, t_min=t_min)
    lock = period_lockin(motion.time, motion.displacement, omega_hat)
    mod = envelope_modulation(lock, t_min)
    # the pipeline's lock-in (analysis.signals.lockin: cos, sin, constant, drift) over the last periods,
    # against the exact time-discrete steady state: what the envelope does to a measured Z
    per = int(round(2 * math.pi / omega_hat / (motion.time[1] - motion.time[0])))
    last = slice(len(motion.time) - lockin_periods * per, None)
    z = lockin(motion.time[last], motion.displacement[last], omega_hat).amplitude
    bias = np.abs(z - steady) / np.abs(steady)
    rows = []
    for c, depth in enumerate(probes_depth):
        w, a = spectral_peaks(spec, c, omega_max=0.5 * omega_hat, n_peaks=3, relative_height=1e-6)
        drive = float(np.interp(omega_hat, spec.omega_hat, spec.amplitude[:, c]))
        rows.append({"case": name, "depth": depth, "drive_line": drive,
                     "low_line_omega": float(w[0]) if len(w) else float("nan"),
                     "low_line": float(a[0]) if len(a) else 0.0,
                     "low_lines_omega": " ".join(f"{v:.5f}" for v in w),
                     "envelope_rms": float(mod[0, c]), "baseline_rms": float(mod[1, c]),
                     "lockin_bias": float(bias[c]),
                     "resolution": spec.resolution})
    return rows, spec, lock


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=ROOT / "results" / "waves_envelope")
    parser.add_argument("--n-grains", type=int, default=2000)
    parser.add_argument("--pressure", type=float, default=0.01)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--omega", type=float, default=0.5)
    parser.add_argument("--gamma", type=float, default=0.1)
    parser.add_argument("--periods", type=int, default=300)
    parser.add_argument("--skip-lammps", action="store_true")
    parser.add_argument("--figures", type=Path, default=None, help="default: the --work folder")
    args = parser.parse_args()
    args.figures = args.figures or args.work

    spec = PackingRun(name="envelope", dimension=2, n_grains=args.n_grains, pressure_target=args.pressure,
                      seed=args.seed, width_factor=10.0)
    pdir = args.work / "packings" / spec.run_id
    pk = load_packing(cached_packing(spec, pdir, templates(TEMPLATES)))
    system = LinearSystem.from_packing(pk)
    probes = _probes(system, DEPTHS)
    x = system.positions[:, 0]
    x_left = x[system.walls == -1].max()
    depth = x[probes] - x_left
    amplitude = 1e-6
    thesis = WavesRun(name="envelope", packing_id=spec.run_id, dimension=2, pressure=args.pressure, seed=args.seed,
                      omega_hat=args.omega, gamma_hat=args.gamma, amplitude=amplitude, ramp_periods=0,
                      absorber_length=0.0, absorber_strength=0.0)
    plan = plan_waves_run(thesis, packing_bounds(pk))
    dt, spp, every = plan.timestep.dt_hat, plan.timestep.steps_per_period, plan.timestep.sample_every
    n_steps = args.periods * spp
    t_total = n_steps * dt
    t_min = t_total / 3.0
    t0 = time.perf_counter()
    cavity = channel_modes(system, n_modes=40)
    print(f"channel modes: {time.perf_counter() - t0:.1f} s; L = {cavity.length:.2f} d; longitudinal n = 1, 2, 3: "
          + ", ".join(f"{cavity.longitudinal_frequency(n):.5f}" for n in (1, 2, 3)))
    out = {"packing": spec.run_id, "length": cavity.length, "dt_hat": dt, "steps": n_steps, "duration": t_total,
           "probe_depths": depth.tolist(), "cavity_longitudinal": [cavity.longitudinal_frequency(n) for n in (1, 2, 3, 4)],
           "cavity_lowest": cavity.omega_hat[:12].tolist()}

    lammps = None
    if not args.skip_lammps:
        t0 = time.perf_counter()
        _, t_l, u_l, info = _lammps_thesis_run(thesis, pdir, args.work / "lammps_thesis", probes, args.periods)
        run_json = json.loads((args.work / "lammps_thesis" / "run.json").read_text())
        out["lammps_wall_s"] = run_json.get("wall_seconds")
        lammps = (t_l, u_l)
        print(f"LAMMPS thesis run: {n_steps} steps, {out['lammps_wall_s']} s (this call {time.perf_counter() - t0:.1f} s)")

    cases = {
        "thesis: ramp 0, no absorber": dict(ramp=0, absorber=0.0),
        "ramp 3 (default), no absorber": dict(ramp=3, absorber=0.0),
        "ramp 10, no absorber": dict(ramp=10, absorber=0.0),
        "ramp 0, absorber 40 d": dict(ramp=0, absorber=40.0),
        "ramp 3 + absorber 40 d": dict(ramp=3, absorber=40.0),
        "ramp 0, gamma x10": dict(ramp=0, absorber=0.0, gamma=10 * args.gamma),
        "ramp 0, omega x1.4": dict(ramp=0, absorber=0.0, omega=1.4 * args.omega),
        "ramp 0, channel x2": dict(ramp=0, absorber=0.0, copies=2),
    }
    rows, spectra = [], {}
    for name, case in cases.items():
        omega = case.get("omega", args.omega)
        gamma = case.get("gamma", args.gamma)
        sys_c = LinearSystem.from_packing(pk, copies=case.get("copies", 1))
        run_c = replace(thesis, omega_hat=omega, gamma_hat=gamma, ramp_periods=case["ramp"],
                        absorber_length=case["absorber"], absorber_strength=1.0 if case["absorber"] else 0.0)
        eta = absorber_damping(run_c, sys_c.positions[:, 0], sys_c.walls)
        plan_c = plan_waves_run(run_c, packing_bounds(pk)) if omega != args.omega or gamma != args.gamma else plan
        dt_c, every_c = plan_c.timestep.dt_hat, plan_c.timestep.sample_every
        steps_c = int(round(t_total / (plan_c.timestep.steps_per_period * dt_c))) * plan_c.timestep.steps_per_period
        t0 = time.perf_counter()
        motion = simulate_driven(sys_c, omega, gamma, dt_c, steps_c, ramp_periods=case["ramp"], amplitude=amplitude,
                                 eta=eta, grains=probes, record_every=every_c)
        elapsed = time.perf_counter() - t0
        steady = 1j * amplitude * driven_response(sys_c, omega, gamma, dt_hat=dt_c, eta=eta).x_amplitude[probes]
        r, s, lock = _line_table(name, motion, sys_c, cavity, depth, t_min, omega, steady)
        if case.get("copies", 1) > 1:
            cav2 = channel_modes(sys_c, n_modes=40)
            for row in r:
                row["cavity_n1"] = cav2.longitudinal_frequency(1)
        for row in r:
            row.setdefault("cavity_n1", cavity.longitudinal_frequency(1))
            row["seconds"] = elapsed
        rows += r
        spectra[name] = (s, motion, lock)
        print(f"{name}: {elapsed:.1f} s; " + "; ".join(
            f"x={row['depth']:.0f}: low {row['low_line_omega']:.4f} ({row['low_line'] / amplitude:.2e} A), "
            f"drive {row['drive_line'] / amplitude:.2e} A, env {row['envelope_rms']:.2g}, base {row['baseline_rms']:.2g}, "
            f"lock-in bias {row['lockin_bias']:.2g}"
            for row in r), flush=True)
        if name.startswith("thesis") and lammps is not None:
            t_l, u_l = lammps
            n = min(len(t_l), len(motion.time))
            if not np.allclose(t_l[:n], motion.time[:n], rtol=0, atol=1e-9 * t_total):
                raise RuntimeError("LAMMPS and the integrator sample different times")
            err = np.linalg.norm(u_l[:n] - motion.displacement[:n], axis=0) / np.linalg.norm(motion.displacement[:n], axis=0)
            out["lammps_vs_integrator_rel_l2"] = err.tolist()
            print("LAMMPS vs linear integrator, relative L2 per probe over the whole record:", err, flush=True)

    args.figures.mkdir(parents=True, exist_ok=True)
    with open(args.figures / "waves_envelope.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)
    (args.figures / "waves_envelope.json").write_text(json.dumps(out, indent=2))
    _figures(args, lammps, spectra, cavity, depth, amplitude, t_min)


def _figures(args, lammps, spectra, cavity, depth, amplitude, t_min) -> None:
    import matplotlib.pyplot as plt

    from analysis.figures import plot_grain_motion

    thesis = spectra["thesis: ramp 0, no absorber"]
    default = spectra["ramp 3 + absorber 40 d"]
    fig, axes = plt.subplots(len(depth), 2, figsize=(11, 2.0 * len(depth)), sharex=True, squeeze=False)
    t_l, u_l = lammps if lammps is not None else (thesis[1].time, thesis[1].displacement)
    src = "LAMMPS" if lammps is not None else "linear integrator"
    plot_grain_motion(t_l, u_l / amplitude, depth, axes[:, 0],
                      title=f"thesis set-up ({src}): abrupt start, closed cavity, γ̂ = {args.gamma:g}")
    plot_grain_motion(default[1].time, default[1].displacement / amplitude, depth, axes[:, 1],
                      title="pipeline settings: sin² ramp 3 periods, absorber 40 d")
    fig.tight_layout()
    save_figure(fig, args.figures / "waves_envelope_fig51", {"script": "scripts/studies/waves_envelope.py"})
    plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    col = len(depth) - 2
    for name, (spec, _, _) in spectra.items():
        if name.startswith("ramp 0, omega"):
            continue
        axes[0].semilogy(spec.omega_hat, spec.amplitude[:, col] / amplitude, lw=0.9, label=name)
    for n in (1, 2, 3, 4):
        axes[0].axvline(cavity.longitudinal_frequency(n), color="k", lw=0.5, ls=":")
    axes[0].set_xlim(0, 0.7 * args.omega * 1.4)
    axes[0].set_ylim(1e-9, 10)
    axes[0].set_xlabel("ω̂")
    axes[0].set_ylabel(f"|u(ω̂)|/A, grain at {depth[col]:.0f} d")
    axes[0].set_title("spectrum (t̂ > T/3); dotted: cavity modes nπc/L")
    axes[0].legend(fontsize=6)
    spec_t = spectra["thesis: ramp 0, no absorber"][0]
    spec_2 = spectra["ramp 0, channel x2"][0]
    axes[1].semilogy(spec_t.omega_hat, spec_t.amplitude[:, col] / amplitude, label="channel L")
    axes[1].semilogy(spec_2.omega_hat, spec_2.amplitude[:, col] / amplitude, label="channel 2L")
    axes[1].set_xlim(0, 0.06)
    axes[1].set_ylim(1e-5, 1)
    axes[1].set_xlabel("ω̂")
    axes[1].set_title("the low lines move with the channel length")
    axes[1].legend(fontsize=7)
    for name in ("thesis: ramp 0, no absorber", "ramp 3 (default), no absorber", "ramp 0, absorber 40 d",
                 "ramp 3 + absorber 40 d"):
        lock = spectra[name][2]
        axes[2].plot(lock.time, np.abs(lock.amplitude[:, 1]) / amplitude, lw=0.9, label=name)
    axes[2].set_xlabel("t̂")
    axes[2].set_ylabel(f"|Z| per period / A at {depth[1]:.0f} d")
    axes[2].set_title("envelope (lock-in per period)")
    axes[2].legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, args.figures / "waves_envelope_spectrum", {"script": "scripts/studies/waves_envelope.py"})
    plt.close(fig)


if __name__ == "__main__":
    main()
