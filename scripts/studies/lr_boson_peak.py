"""ω* against pressure: the boson peak of D(ω̂)/ω̂ and the excess coordination ΔZ (docs/linear_response.md).

    PYTHONPATH=. .venv/bin/python scripts/studies/lr_boson_peak.py --seeds 1 2 --split results/lr_attenuation_split/attenuation_split.csv

For each 2D packing (fully periodic, as jammed; rattlers removed) every normal mode is computed
(dense eigensolve, :func:`analysis.linear_response.normal_modes`), ω̂* is the maximum of the reduced
DOS (:func:`analysis.lr_physics.boson_peak_frequency`) and ΔZ = Z − 4 of the backbone.  The old
criterion (:func:`analysis.linear_response.debye_departure_frequency`, cumulative count twice the
Debye count from c_L, c_T) is printed next to it.  With ``--split`` the figure also marks ω̂* on the
α̂(ω̂), ĉ(ω̂) curves of ``scripts/studies/lr_attenuation_split.py``.  Writes under ``--out`` (default
``results/lr_boson_peak``) the modes, ``boson_peak.csv``/``.json`` and ``lr_boson_peak.png``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path

import numpy as np

from analysis.linear_response import (LinearSystem, debye_departure_frequency, debye_prefactor, normal_modes,
                                      plane_wave_speeds)
from analysis.lr_physics import boson_peak_frequency, excess_coordination
from analysis.results import load_packing

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "lr_packings" / "packings")
    parser.add_argument("--pressures", type=float, nargs="+", default=[1e-3, 1e-2, 1e-1])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--split", type=Path, default=None, help="attenuation_split.csv to mark ω̂* on")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "lr_boson_peak")
    parser.add_argument("--figure", type=Path, default=None, help="default: OUT/lr_boson_peak.png")
    args = parser.parse_args()
    args.figure = args.figure or args.out / "lr_boson_peak.png"
    rows, spectra = [], {}
    args.out.mkdir(parents=True, exist_ok=True)
    for pressure in args.pressures:
        for seed in args.seeds:
            packing = load_packing(args.packings / f"d2_p{pressure:g}_s{seed}" / "packing.h5")
            system = LinearSystem.from_packing(packing, periodic=[True, True])
            start = time.perf_counter()
            modes = normal_modes(system)
            seconds = time.perf_counter() - start
            w = modes.omega_hat
            np.save(args.out / f"modes_p{pressure:g}_s{seed}.npy", w)
            c_l, c_t = plane_wave_speeds(system, modes, axis=0)
            # Below 2π c_T / L_y the channel (L_y ≈ 13.6 d) has no transverse standing mode across
            # its width: it is quasi-1D there, D(ω) → const and D/ω ∝ 1/ω grows as ω → 0, a
            # geometric artefact that the maximum must not pick up.  Bin from that frequency.
            omega_min = 2 * math.pi * c_t / float(system.box_lengths[1])
            peak = boson_peak_frequency(w, 2, omega_min=omega_min)
            z, dz = excess_coordination(system)
            area = float(np.prod(system.box_lengths))
            old = debye_departure_frequency(w, 2, debye_prefactor=debye_prefactor(area, 2, c_l, c_t))
            rows.append(dict(pressure=pressure, seed=seed, n_modes=len(w), omega_star=peak.omega_star, z=z,
                             delta_z=dz, c_l=c_l, c_t=c_t, omega_min=omega_min,
                             at_lower_edge=bool(peak.omega_star < 1.3 * omega_min), old_debye_departure=old, eig_seconds=seconds,
                             omega_max=float(w.max())))
            spectra[(pressure, seed)] = peak
            print(f"P̂={pressure:g} s{seed}: ω̂*={peak.omega_star:.3f} Z={z:.3f} ΔZ={dz:.3f} c_L={c_l:.3f} "
                  f"c_T={c_t:.3f} old criterion {old:.3g}; {len(w)} modes, eigh {seconds:.1f} s", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "boson_peak.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    summary = {}
    for pressure in args.pressures:
        sel = [r for r in rows if r["pressure"] == pressure]
        summary[f"{pressure:g}"] = {key: (float(np.mean([r[key] for r in sel])),
                                          float(np.std([r[key] for r in sel], ddof=1)) if len(sel) > 1 else math.nan)
                                    for key in ("omega_star", "delta_z", "c_l", "c_t")}
    p = np.array(args.pressures)
    ws = np.array([summary[f"{x:g}"]["omega_star"][0] for x in p])
    dz = np.array([summary[f"{x:g}"]["delta_z"][0] for x in p])
    summary["omega_star_over_delta_z"] = (ws / dz).tolist()
    summary["omega_star_vs_P_exponent"] = float(np.polyfit(np.log(p), np.log(ws), 1)[0])
    summary["delta_z_vs_P_exponent"] = float(np.polyfit(np.log(p), np.log(dz), 1)[0])
    (args.out / "boson_peak.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))
    plot(args, rows, spectra, summary)


def plot(args, rows, spectra, summary) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    split = []
    if args.split is not None and args.split.exists():
        with open(args.split) as fh:
            split = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    ncols = 3 if split else 1
    fig, axes = plt.subplots(1, ncols, figsize=(5.2 * ncols, 4.3))
    axes = np.atleast_1d(axes)
    colours = dict(zip(args.pressures, ["tab:blue", "tab:orange", "tab:green"]))
    for (pressure, seed), peak in spectra.items():
        axes[0].plot(peak.bin_centres, peak.reduced, "-", color=colours[pressure], lw=1,
                     label=rf"$\hat P$={pressure:g}" if seed == args.seeds[0] else None)
        axes[0].axvline(peak.omega_star, color=colours[pressure], ls=":", lw=0.8)
    axes[0].set_xscale("log")
    axes[0].set_yscale("log")
    axes[0].set_xlabel(r"$\hat\omega$")
    axes[0].set_ylabel(r"$D(\hat\omega)/\hat\omega$")
    axes[0].set_title(r"Reduced DOS; dotted: $\hat\omega^*$ (maximum)")
    axes[0].legend(fontsize=8)
    if split:
        for pressure in args.pressures:
            star = summary[f"{pressure:g}"]["omega_star"][0]
            for gamma, style in ((0.0, "o-"), (0.1, "s--")):
                sel = [r for r in split if r["pressure"] == pressure and r["gamma_hat"] == gamma]
                w = np.array([r["omega_hat"] for r in sel])
                a = np.array([r["alpha_hat"] for r in sel])
                c = w / np.array([r["k_hat"] for r in sel])
                lab = rf"$\hat P$={pressure:g}, $\hat\gamma$={gamma:g}"
                axes[1].plot(w, np.where(a > 0, a, np.nan), style, color=colours[pressure], ms=3, label=lab)
                axes[2].plot(w, np.where((c > 0) & (c < 3), c, np.nan), style, color=colours[pressure], ms=3,
                             label=lab)
            for ax in axes[1:]:
                ax.axvline(star, color=colours[pressure], ls=":", lw=1.2)
        axes[1].set_xscale("log")
        axes[1].set_yscale("log")
        axes[1].set_ylabel(r"$\hat\alpha$ (per $d_{small}$)")
        axes[1].set_title(r"$\hat\alpha(\hat\omega)$, dotted: $\hat\omega^*$")
        axes[2].set_xscale("log")
        axes[2].set_ylabel(r"$\hat c = \hat\omega/\hat k$ ($d\sqrt{\kappa/m}$)")
        axes[2].set_title(r"$\hat c(\hat\omega)$, dotted: $\hat\omega^*$")
        axes[1].legend(fontsize=6)
        for ax in axes[1:]:
            ax.set_xlabel(r"$\hat\omega$")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Boson peak ω̂* of 2D packings (2000 discs, all modes) and where it sits on α̂, ĉ", fontsize=10)
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.figure, dpi=150, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
