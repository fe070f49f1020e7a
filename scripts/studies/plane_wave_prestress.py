"""Plane-wave damping of the pre-stressed contact network against its unstressed bonded twin (docs/plane_waves.md,
'Pre-stressed against unstressed network').

    PYTHONPATH=. .venv/bin/python scripts/studies/plane_wave_damping.py --network bonds --large none \
        --out results/plane_wave_damping_bonds
    PYTHONPATH=. .venv/bin/python scripts/studies/plane_wave_prestress.py

Both studies measure the γ̂ = 0 lines of the same periodic boxes (the same backbone grains; the bonded network
has a spring at every contact and no geometric term K_g).  Per pressure and polarisation: Γ ∝ Ω^n over each
network's resolved lines (:func:`analysis.plane_waves.linewidth_model`) and Γ at a common Ω̂_ref inside both
networks' ranges, with jackknife errors over the boxes; the ratio contacts/bonds says how much of the
scattering the pre-stress makes.  Writes ``plane_wave_prestress.csv`` and ``.png`` under ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.atomic import atomic_write_csv
from analysis.coherent import jackknife
from analysis.plane_waves import linewidth_model_of

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--contacts", type=Path, default=ROOT / "results" / "plane_wave_damping" / "lines.csv")
    parser.add_argument("--bonds", type=Path, default=ROOT / "results" / "plane_wave_damping_bonds" / "lines.csv")
    parser.add_argument("--max-grains", type=int, default=4000,
                        help="use the boxes up to this many grains (the 2000-disc ones of the default studies)")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "plane_wave_prestress")
    args = parser.parse_args()
    networks = {name: pd.read_csv(path) for name, path in (("contacts", args.contacts), ("bonds", args.bonds))}
    networks = {name: frame[frame["n_grains"] <= args.max_grains] for name, frame in networks.items()}
    rows = []
    for pressure in sorted(set(networks["contacts"]["pressure"]) & set(networks["bonds"]["pressure"])):
        for polarisation in ("longitudinal", "transverse"):
            sel = {name: frame[np.isclose(frame["pressure"], pressure) & (frame["polarisation"] == polarisation)]
                   for name, frame in networks.items()}
            if any(frame["resolved"].astype(bool).sum() < 3 for frame in sel.values()):
                continue
            models = {name: linewidth_model_of(frame) for name, frame in sel.items()}
            lo = max(m.omega_min for m in models.values())
            hi = min(m.omega_max for m in models.values())
            if not lo < hi:
                continue
            reference = float(np.sqrt(lo * hi))  # the geometric middle of the shared range
            row = dict(pressure=pressure, polarisation=polarisation, omega_ref=reference)
            replicas = {}
            for name, frame in sel.items():
                seeds = sorted(frame["seed"].unique())
                subsets = [frame[frame["seed"] != s] for s in seeds]
                # a jackknife needs ≥ 3 boxes, each replica ≥ 2 resolved lines
                ok = len(seeds) >= 3 and all(sub["resolved"].astype(bool).sum() >= 2 for sub in subsets)
                replicas[name] = [linewidth_model_of(sub) for sub in subsets] if ok else []
            for name, frame in sel.items():
                reps = replicas[name]
                err = (lambda values: jackknife(values) if reps else np.nan)
                row.update({f"{name}_n_lines": models[name].n_lines,
                            f"{name}_exponent": models[name].exponent,
                            f"{name}_exponent_err": err([m.exponent for m in reps]),
                            f"{name}_width_ref": models[name].width(reference),
                            f"{name}_width_ref_err": err([np.exp(m.log_prefactor) * reference ** m.exponent
                                                          for m in reps]),
                            f"{name}_omega_range": f"{models[name].omega_min:.3f}-{models[name].omega_max:.3f}"})
            row["ratio"] = row["contacts_width_ref"] / row["bonds_width_ref"]
            row["ratio_err"] = row["ratio"] * float(np.hypot(row["contacts_width_ref_err"] / row["contacts_width_ref"],
                                                             row["bonds_width_ref_err"] / row["bonds_width_ref"]))
            rows.append(row)
            print(f"P̂ = {pressure:g} {polarisation[0].upper()}: contacts n = {row['contacts_exponent']:.2f} ± "
                  f"{row['contacts_exponent_err']:.2f} ({row['contacts_n_lines']} lines), bonds n = "
                  f"{row['bonds_exponent']:.2f} ± {row['bonds_exponent_err']:.2f} ({row['bonds_n_lines']}); Γ at Ω̂ = "
                  f"{reference:.3f}: {row['contacts_width_ref']:.4f} against {row['bonds_width_ref']:.4f}, ratio "
                  f"{row['ratio']:.2f} ± {row['ratio_err']:.2f}")
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(pd.DataFrame(rows), args.out / "plane_wave_prestress.csv")
    plot(networks, args.out / "plane_wave_prestress.png")


def plot(networks: dict, figure: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pressures = sorted(set(networks["contacts"]["pressure"]))
    fig, axes = plt.subplots(1, len(pressures), figsize=(4.6 * len(pressures), 4.0), sharey=True, squeeze=False)
    for ax, pressure in zip(axes[0], pressures):
        for (name, frame), color in zip(networks.items(), ("k", "C1")):
            sel = frame[np.isclose(frame["pressure"], pressure) & frame["resolved"].astype(bool)]
            for polarisation, marker in (("longitudinal", "o"), ("transverse", "^")):
                part = sel[sel["polarisation"] == polarisation]
                ax.plot(part["center"], part["width"], marker, color=color, mfc="none" if name == "bonds" else color,
                        ms=5, label=f"{name}, {polarisation[0].upper()}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\Omega$")
        ax.set_title(rf"$\hat P$ = {pressure:g} (resolved lines, $\hat\gamma$ = 0)")
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].set_ylabel(r"$\Gamma$")
    axes[0, 0].legend(fontsize=7)
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=150, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
