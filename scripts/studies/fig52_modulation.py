"""Thesis Fig. 5.2: the modulation of the amplitude along the decay, reflection (2k̂) or beat (Δk̂).

    PYTHONPATH=$PWD .venv/bin/python scripts/studies/fig52_modulation.py [--work DIR]

1. Builds the Fig. 5.1 packing (2D, W = 10, ``--n-grains`` discs, P̂ = ``--pressure``, seed ``--seed``;
   the project's packing job, as ``scripts/studies/waves_envelope.py``).
2. Per channel and ω̂ (γ̂ = ``--gamma``), two exact steady states of the linear engine
   (:func:`analysis.linear_response.driven_response`): the closed cavity (no absorber, right wall held,
   the thesis's set-up) and the same packing with a designed absorbing layer
   (:meth:`analysis.linear_response.AbsorbingLayer.designed`, 3 wavelengths at ω̂/c_L) in front of it.
3. The prediction from the absorbed run: the forward wave's k̂, the peak of the decay-compensated
   wavenumber spectrum of Z over the window (:func:`analysis.waves.wavenumber_spectrum`; the pipeline's
   coherent slab fit, :func:`analysis.waves.fit_slabs`, alongside), so a reflection modulates at 2k̂; and
   the beat candidate, the difference Δk̂ between its two strongest forward peaks.
4. The measurement: :func:`analysis.waves.amplitude_modulation` of the cavity's coherent slab amplitudes
   |Z̄| over the whole channel (2 d_max inside both walls), and the depth at 2k̂ in the absorbed run
   over the window in front of the layer (the same window for the cavity); how far the wall's
   reflection reaches, ‖Z_cavity − Z_absorbed‖/‖Z_absorbed‖ over the first and second half of that window.
Channels: the thesis's (``--omegas``) and the packing replicated ``--copies`` times along x for the
low frequencies (``--low-omegas``), where the wave crosses the channel before it has decayed.
5. With ``--time-domain``: the thesis's measurement, the peaks (max − min)/2 of each grain's x(t) over the
   last 4 periods of a run from rest with the abrupt start (:func:`analysis.grain_motion.simulate_driven`,
   the linearised packing stepped by the deck's velocity Verlet, Δt̂ = period/``spp`` ≤ 0.1), modulated
   as in 4 against the time-discrete steady state; the thesis channel (300 periods) and the long
   channel at its lowest ω̂ (``--round-trips`` round trips 2L/c_L; about 2 min).
Writes ``fig52_modulation.csv`` (and ``fig52_time_domain.csv``) and ``fig52_modulation.png`` under
``--work`` (``results/fig52_modulation``).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

from analysis.elastic import longitudinal_modulus
from analysis.figures import save_figure
from analysis.grain_motion import simulate_driven
from analysis.linear_response import AbsorbingLayer, LinearSystem, driven_response
from analysis.results import load_packing
from analysis.waves import amplitude_modulation, fit_slabs, slab_medians, wavenumber_spectrum
from grainsound.packing.jobs import cached_packing
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun

ROOT = Path(__file__).resolve().parents[2]


def _forward_peaks(x, z, alpha, k_max, resolution):
    """The two strongest forward (k > 0) maxima of the decay-compensated wavenumber spectrum."""
    grid = np.arange(0.25 * resolution, k_max, resolution / 16)
    spec = wavenumber_spectrum(x, z, grid, alpha_hat=alpha, x_ref=float(x.min()))
    inner = np.flatnonzero((spec[1:-1] > spec[:-2]) & (spec[1:-1] >= spec[2:])) + 1
    top = inner[np.argsort(spec[inner])[::-1][:2]]
    return grid[top], spec[top] / spec[top[0]]


def _case(system, channel, omega, gamma, c_l, slab_width):
    x = system.positions[:, 0]
    walls = system.walls
    bulk = (walls == 0) & ~system.rattler & ~system.isolated
    x_left, x_right = float(x[walls == -1].max()), float(x[walls == 1].min())
    d_max = float(system.diameters.max())
    layer = AbsorbingLayer.designed(system, omega, omega / c_l, n_wavelengths=3.0)
    t0 = time.perf_counter()
    z_cav = 1j * driven_response(system, omega, gamma).x_amplitude
    z_abs = 1j * driven_response(system, omega, gamma, layer=layer).x_amplitude
    solve_s = time.perf_counter() - t0
    lo, hi_abs, hi_cav = x_left + 2 * d_max, layer.start_x - 2 * d_max, x_right - 2 * d_max
    # prediction: the forward wave of the absorbed run
    fit = fit_slabs(x, z_abs, bulk, slab_width, lo, hi_abs, omega_hat=omega, average="coherent")
    win = bulk & (x >= lo) & (x < hi_abs)
    res_abs = 2 * math.pi / (hi_abs - lo)
    peaks, heights = _forward_peaks(x[win], z_abs[win], fit.alpha_hat, 3 * omega / c_l, res_abs)
    k_fwd = float(peaks[0])
    beat = float(abs(peaks[1] - peaks[0])) if len(peaks) > 1 else math.nan
    # the independent beat candidate: the plane longitudinal wave against the first channel mode across
    # the periodic width W (k_y = 2π/W) on the same branch, k₁ = √(k_L² − k_y²), k_L = ω̂/c_L
    k_l, k_y = omega / c_l, 2 * math.pi / float(system.box_lengths[1])
    beat_mode = k_l - math.sqrt(k_l**2 - k_y**2) if k_l > k_y else math.nan
    # measurement: the cavity over the whole channel
    cav = slab_medians(x, z_cav, bulk, slab_width, lo, hi_cav, average="coherent")
    m = amplitude_modulation(cav["x"], np.exp(cav["log_amplitude"]))
    # the depth at 2k̂ with and without the layer, in front of it
    cav_f = slab_medians(x, z_cav, bulk, slab_width, lo, hi_abs, average="coherent")
    abs_f = slab_medians(x, z_abs, bulk, slab_width, lo, hi_abs, average="coherent")
    band = dict(k_min=max(2 * k_fwd - 2 * res_abs, 0.5 * res_abs), k_max=2 * k_fwd + 2 * res_abs, growth=False)
    m_cf = amplitude_modulation(cav_f["x"], np.exp(cav_f["log_amplitude"]), **band)
    m_af = amplitude_modulation(abs_f["x"], np.exp(abs_f["log_amplitude"]), **band)
    mid = 0.5 * (lo + hi_abs)
    reach = []
    for sel in (win & (x < mid), win & (x >= mid)):
        reach.append(float(np.linalg.norm(z_cav[sel] - z_abs[sel]) / np.linalg.norm(z_abs[sel])))
    row = {"channel": channel, "length": x_right - x_left, "omega_hat": omega, "gamma_hat": gamma,
           "k_forward": k_fwd, "k_forward_resolution": res_abs, "k_slab": fit.k_hat, "k_slab_err": fit.k_hat_err,
           "slab_max_phase_step": fit.max_phase_step, "alpha_slab": fit.alpha_hat, "two_alpha_length":
           2 * fit.alpha_hat * (x_right - x_left), "predicted_2k": 2 * k_fwd, "beat_dk": beat,
           "beat_dk_resolutions": beat / res_abs, "beat_channel_mode": beat_mode,
           "second_peak_height": float(heights[1]) if len(heights) > 1 else math.nan,
           "k_modulation": m.wavenumber, "k_modulation_err": m.wavenumber_err, "resolution": m.resolution,
           "rel_diff_2k": m.wavenumber / (2 * k_fwd) - 1, "rel_diff_beat": m.wavenumber / beat - 1,
           "rel_diff_channel_mode_beat": m.wavenumber / beat_mode - 1,
           "depth": m.depth, "growth": m.growth, "growth_over_2alpha": m.growth / (2 * fit.alpha_hat),
           "explained": m.explained, "residual_rms": m.residual_rms, "peak_to_median": m.peak_to_median,
           "false_alarm": m.false_alarm,
           "depth_2k_cavity_front": m_cf.depth, "depth_2k_absorbed_front": m_af.depth,
           "reflected_share_first_half": reach[0], "reflected_share_second_half": reach[1],
           "window_min": lo - x_left, "window_max": hi_cav - x_left, "layer_start": layer.start_x - x_left,
           "solve_seconds": solve_s}
    curves = {"x": x - x_left, "z_cav": z_cav, "z_abs": z_abs, "bulk": bulk, "cav": cav, "abs": abs_f,
              "fit": m, "layer_start": layer.start_x - x_left, "x_left": x_left}
    return row, curves


def _time_domain(system, channel, omega, gamma, n_periods, slab_width, predicted_2k, stride=1):
    """Peaks of x(t) over the last 4 periods of an abrupt-start run from rest, and their modulation."""
    x = system.positions[:, 0]
    walls = system.walls
    bulk = (walls == 0) & ~system.rattler & ~system.isolated
    x_left, x_right = float(x[walls == -1].max()), float(x[walls == 1].min())
    d_max = float(system.diameters.max())
    spp = 16
    while 2 * math.pi / omega / spp > 0.1:  # Δt̂ ≤ 0.1, half the plan's 0.14–0.20 at ω̂ = 0.3–0.7
        spp *= 2
    dt = 2 * math.pi / omega / spp
    grains = np.flatnonzero(bulk)[::stride]
    t0 = time.perf_counter()
    motion = simulate_driven(system, omega, gamma, dt, n_periods * spp, ramp_periods=0, grains=grains,
                             record_every=spp // 16)
    wall = time.perf_counter() - t0
    last = motion.time >= motion.time[-1] - 4 * 2 * math.pi / omega - 1e-9
    u = motion.displacement[last]
    peak = 0.5 * (u.max(axis=0) - u.min(axis=0))  # 16 samples a period: ≤ 2 % low, phase-dependent
    steady = 1j * driven_response(system, omega, gamma, dt_hat=dt).x_amplitude
    chosen = np.zeros(system.n_grains, bool)
    chosen[grains] = True
    field = np.zeros(system.n_grains, complex)
    field[grains] = peak
    lo, hi = x_left + 2 * d_max, x_right - 2 * d_max
    out = {"channel": channel, "omega_hat": omega, "gamma_hat": gamma, "periods": n_periods, "dt_hat": dt,
           "steps": n_periods * spp, "time": n_periods * spp * dt, "wall_seconds": wall, "predicted_2k": predicted_2k}
    for name, amp, average in (("peaks", field, "median"), ("steady", steady, "coherent")):
        slabs = slab_medians(x, amp, chosen, slab_width, lo, hi, average=average)
        m = amplitude_modulation(slabs["x"], np.exp(slabs["log_amplitude"]))
        out.update({f"k_{name}": m.wavenumber, f"k_{name}_err": m.wavenumber_err, f"depth_{name}": m.depth,
                    f"explained_{name}": m.explained, f"slope_{name}": m.slope,
                    f"rel_diff_2k_{name}": m.wavenumber / predicted_2k - 1})
    out["resolution"] = m.resolution
    out["peaks_vs_steady_median"] = float(np.median(np.abs(peak - np.abs(steady[grains])) / np.abs(steady[grains])))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=ROOT / "results" / "fig52_modulation")
    parser.add_argument("--n-grains", type=int, default=2000)
    parser.add_argument("--pressure", type=float, default=0.01)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--gamma", type=float, default=0.1)
    parser.add_argument("--omegas", type=float, nargs="+", default=[0.3, 0.5, 0.7], help="thesis channel")
    parser.add_argument("--low-omegas", type=float, nargs="+", default=[0.02, 0.03, 0.05, 0.07], help="long channel")
    parser.add_argument("--copies", type=int, default=5, help="replicas along x of the long channel")
    parser.add_argument("--slab-width", type=float, default=1.0)
    parser.add_argument("--figure-cases", type=str, nargs=2, default=["thesis:0.5", "long:0.03"])
    parser.add_argument("--time-domain", action="store_true", help="also the peaks of x(t) (about 2 min)")
    parser.add_argument("--round-trips", type=float, default=8.0, help="long channel's time-domain run")
    args = parser.parse_args()
    start = time.perf_counter()
    spec = PackingRun(name="envelope", dimension=2, n_grains=args.n_grains, pressure_target=args.pressure,
                      seed=args.seed, width_factor=10.0)
    pk = load_packing(cached_packing(spec, args.work / "packings" / spec.run_id, templates(ROOT / "lammps_inputs")))
    rows, curves, timed = [], {}, []
    for channel, copies, omegas in (("thesis", 1, args.omegas), ("long", args.copies, args.low_omegas)):
        system = LinearSystem.from_packing(pk, copies=copies)
        c_l = longitudinal_modulus(system).c_longitudinal
        for omega in omegas:
            row, cur = _case(system, channel, omega, args.gamma, c_l, args.slab_width)
            row["c_L"] = c_l
            rows.append(row)
            curves[f"{channel}:{omega:g}"] = cur
            print(f"{channel} (L = {row['length']:.0f} d) ω̂ = {omega:g}: 2k̂ = {row['predicted_2k']:.4f} "
                  f"(forward peak; slab k̂ = {row['k_slab']:.4f} ± {row['k_slab_err']:.4f}, step "
                  f"{row['slab_max_phase_step']:.2f}), 2α̂L = {row['two_alpha_length']:.1f}; cavity k_m = "
                  f"{row['k_modulation']:.4f} ± {row['k_modulation_err']:.4f} (resolution {row['resolution']:.4f}): "
                  f"{100 * row['rel_diff_2k']:+.1f} % of 2k̂, beat Δk̂ = {row['beat_dk']:.4f} "
                  f"({100 * row['rel_diff_beat']:+.0f} %, {row['beat_dk_resolutions']:.1f} resolutions apart), "
                  f"channel-mode beat {row['beat_channel_mode']:.4f}; depth {row['depth']:.3f}, β/2α̂ "
                  f"{row['growth_over_2alpha']:.2f}, explained {row['explained']:.2f} of rms {row['residual_rms']:.2f}, "
                  f"peak/median {row['peak_to_median']:.1f} (false alarm {row['false_alarm']:.1e}); "
                  f"depth at 2k̂ in front of the layer {row['depth_2k_cavity_front']:.3f} → absorbed "
                  f"{row['depth_2k_absorbed_front']:.3f}; reflected share {row['reflected_share_first_half']:.1e} / "
                  f"{row['reflected_share_second_half']:.1e}", flush=True)
            if args.time_domain and (channel == "thesis" or omega == min(omegas)):
                if channel == "thesis":
                    periods, stride = 300, 1
                else:  # enough round trips 2L/c_L for the standing wave; every 2nd grain (memory)
                    periods = int(math.ceil(args.round_trips * 2 * row["length"] / c_l * omega / (2 * math.pi)))
                    stride = 2
                td = _time_domain(system, channel, omega, args.gamma, periods, args.slab_width, row["predicted_2k"],
                                  stride)
                timed.append(td)
                print(f"  time domain ({periods} periods, {td['steps']} steps, {td['wall_seconds']:.0f} s): peaks k_m = "
                      f"{td['k_peaks']:.4f} ± {td['k_peaks_err']:.4f} ({100 * td['rel_diff_2k_peaks']:+.1f} % of 2k̂), "
                      f"depth {td['depth_peaks']:.2f}, explained {td['explained_peaks']:.2f}, slope "
                      f"{td['slope_peaks']:.4f}; steady k_m = {td['k_steady']:.4f} (slope {td['slope_steady']:.4f}); "
                      f"peaks vs |Z| median {td['peaks_vs_steady_median']:.2g}", flush=True)
    args.work.mkdir(parents=True, exist_ok=True)
    with open(args.work / "fig52_modulation.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    if timed:
        with open(args.work / "fig52_time_domain.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(timed[0]))
            writer.writeheader()
            writer.writerows(timed)
    _figure(args, curves, {f"{r['channel']}:{r['omega_hat']:g}": r for r in rows})
    print(f"total {time.perf_counter() - start:.1f} s wall")


def _figure(args, curves, rows) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(10, 9.5), gridspec_kw={"width_ratios": [2.2, 1]})
    for ax, ax_p, key in zip(axes[:2, 0], axes[:2, 1], args.figure_cases):
        c, r = curves[key], rows[key]
        x, bulk = c["x"], c["bulk"]
        for name, z, colour in (("closed cavity", c["z_cav"], "C0"), ("absorbing layer", c["z_abs"], "C1")):
            ax.semilogy(x[bulk], np.abs(z[bulk]), ".", ms=1.0, color=colour, alpha=0.25, rasterized=True)
        ax.semilogy(c["cav"]["x"] - c["x_left"], np.exp(c["cav"]["log_amplitude"]), "-", color="C0", lw=1.0,
                    label="closed cavity, slab |Z̄|/A")
        ax.semilogy(c["abs"]["x"] - c["x_left"], np.exp(c["abs"]["log_amplitude"]), "-", color="C1", lw=1.0,
                    label="absorbing layer, slab |Z̄|/A")
        m = c["fit"]
        xs = np.linspace(m.x_min, m.x_max, 2000)
        xi = xs - m.x_ref
        # the fitted model, drawn from its parameters: the decay line through the slabs plus the sinusoid
        cav = c["cav"]
        sel = (cav["x"] >= m.x_min) & (cav["x"] <= m.x_max)
        env = np.exp(m.growth * (cav["x"][sel] - m.x_ref))
        basis = np.column_stack([np.ones(sel.sum()), cav["x"][sel] - m.x_ref,
                                 env * np.cos(m.wavenumber * (cav["x"][sel] - m.x_ref)),
                                 env * np.sin(m.wavenumber * (cav["x"][sel] - m.x_ref))])
        coef, *_ = np.linalg.lstsq(basis, cav["log_amplitude"][sel], rcond=None)
        model = (coef[0] + coef[1] * xi + np.exp(m.growth * xi) * (coef[2] * np.cos(m.wavenumber * xi)
                                                                  + coef[3] * np.sin(m.wavenumber * xi)))
        ax.semilogy(xs - c["x_left"], np.exp(model), "k--", lw=0.9,
                    label=f"fit: k_m = {m.wavenumber:.4f} (2k̂ = {r['predicted_2k']:.4f}), depth {m.depth:.2f}")
        ax.axvline(c["layer_start"], color="C1", ls=":", lw=0.8)
        ax.text(0.99, 0.97, f"wall's share of Z in front of the layer: {r['reflected_share_first_half']:.1e} "
                f"(first half), {r['reflected_share_second_half']:.1e} (second)", transform=ax.transAxes,
                ha="right", va="top", fontsize=7)
        ax.set_xlabel("initial x from the driven wall (d)")
        ax.set_ylabel("|Z|/A")
        ax.set_title(f"{key.split(':')[0]} channel, L = {r['length']:.0f} d, ω̂ = {r['omega_hat']:g}, "
                     f"γ̂ = {r['gamma_hat']:g}, 2α̂L = {r['two_alpha_length']:.1f}", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
        ax_p.plot(m.periodogram_k, m.periodogram, color="C0", lw=1.0, label="closed cavity")
        ax_p.axvline(r["predicted_2k"], color="k", ls="--", lw=0.9, label="2k̂ (absorbed run's forward wave)")
        ax_p.axvline(r["beat_dk"], color="C3", ls=":", lw=0.9, label="Δk̂ (the two strongest forward peaks of Z)")
        ax_p.axvline(m.wavenumber, color="C0", ls="-", lw=0.5, alpha=0.6)
        ax_p.set_xlim(0, min(m.periodogram_k.max(), 3.0 * r["predicted_2k"]))
        ax_p.set_ylim(0, 1.45 * m.periodogram.max())  # room for the legend above the lines
        ax_p.set_xlabel("k of ln|Z̄| (rad/d)")
        ax_p.set_ylabel("periodogram amplitude (Np)")
        ax_p.legend(fontsize=7)
    # the ω̂ scan: the measured line against 2k̂ and the beat candidate, and its depth with the layer
    ax, ax_d = axes[2]
    for channel, marker in (("thesis", "o"), ("long", "s")):
        sel = [r for r in rows.values() if r["channel"] == channel]
        w = [r["omega_hat"] for r in sel]
        ax.loglog(w, [r["k_modulation"] for r in sel], marker, color="C0", label=f"k_m, cavity ({channel})")
        ax.loglog(w, [r["predicted_2k"] for r in sel], marker, mfc="none", color="k", label=f"2k̂ ({channel})")
        ax.loglog(w, [r["beat_dk"] for r in sel], marker, mfc="none", color="C3", ms=4,
                  label=f"Δk̂ of Z's spectrum ({channel})")
        ax.loglog(w, [r["beat_channel_mode"] for r in sel], "x", color="C2", label=f"k_L − k₁ ({channel})")
        ax_d.semilogx(w, [r["depth_2k_cavity_front"] for r in sel], marker, color="C0", label=f"cavity ({channel})")
        ax_d.semilogx(w, [r["depth_2k_absorbed_front"] for r in sel], marker, mfc="none", color="C1",
                      label=f"absorbing layer ({channel})")
    ax.set_xlabel("ω̂")
    ax.set_ylabel("wavenumber (rad/d)")
    ax.set_title("the strongest line of ln|Z̄| in the closed cavity against 2k̂ and Δk̂", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax_d.set_xlabel("ω̂")
    ax_d.set_ylabel("depth at 2k̂ in front of the layer (Np)")
    ax_d.legend(fontsize=7)
    from matplotlib.ticker import NullFormatter

    ticks = sorted({r["omega_hat"] for r in rows.values()})
    for a in (ax, ax_d):
        a.set_xticks(ticks)
        a.set_xticklabels([f"{t:g}" for t in ticks], fontsize=7)
        a.xaxis.set_minor_formatter(NullFormatter())
    fig.tight_layout()
    save_figure(fig, args.work / "fig52_modulation", {"script": "scripts/studies/fig52_modulation.py"})
    plt.close(fig)


if __name__ == "__main__":
    main()
