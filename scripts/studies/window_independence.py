"""Window independence: the ensemble-coherent α̂ of short and long channels at the same pressure.

    PYTHONPATH=$PWD .venv/bin/python scripts/studies/window_independence.py \
        --short results/thesis_2d_subset_coherent --long results/thesis_2d --pressure 0.001

Two finished linear waves sweeps with the same settings and different channel lengths (by default the
3000-disc ensemble, ≈ 300 d, and the thesis-scale 10,000-disc one, ≈ 1000 d: different packings, so
independent realisations).  For every (ω̂, γ̂) of ``--pressure`` both sweeps' coherent waves
(:func:`analysis.coherent.coherent_table`, each over its own window, jackknife errors over its own seeds)
and z = (α̂_long − α̂_short)/√(σ_long² + σ_short²); and the long channels' ensemble refitted over the short
one's window (:func:`analysis.coherent.coherent_wave` on the long runs' slabs up to the short window's
end), with its z against the short channels: if the coherent wave decays as one exponential, both z
scatter as unit normals; if the long window's α̂ differs only there, the decay is not one exponential
and the long channel sees a slower (or faster) tail.  Writes ``window_independence.csv`` under ``--out``
(``results/window_independence``) and prints the table.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from analysis.coherent import coherent_table, coherent_wave, common_edges, slab_profile
from analysis.results import load_waves_run
from grainsound.waves.summary import realisation

ROOT = Path(__file__).resolve().parents[2]


def _runs(folder: Path, pressure: float):
    """The realisations of one pressure of a finished linear sweep (its run files)."""
    runs = []
    for path in sorted((folder / "waves").glob("*/linear.h5")):
        result = load_waves_run(path)
        if math.isclose(float(result.parameters["pressure"]), pressure, rel_tol=1e-9):
            runs.append(realisation(result))
    if not runs:
        raise SystemExit(f"{folder}: no linear runs at P̂ = {pressure:g}")
    return runs


def _z(a: float, a_err: float, b: float, b_err: float) -> float:
    return (a - b) / math.hypot(a_err, b_err) if a_err > 0 and b_err > 0 else math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--short", type=Path, default=ROOT / "results" / "thesis_2d_subset_coherent")
    parser.add_argument("--long", type=Path, default=ROOT / "results" / "thesis_2d")
    parser.add_argument("--pressure", type=float, default=0.001)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "window_independence")
    args = parser.parse_args()
    start = time.perf_counter()
    import pandas as pd

    short_runs, long_runs = _runs(args.short, args.pressure), _runs(args.long, args.pressure)
    short, _ = coherent_table(short_runs)
    long_, _ = coherent_table(long_runs)
    by_point = {}
    for r in long_runs:
        by_point.setdefault(tuple(r.point), []).append(r)
    rows = []
    for _, s in short.iterrows():
        point = (int(s["dimension"]), s["engine"], float(s["pressure"]), float(s["omega_hat"]), float(s["gamma_hat"]))
        match = long_[(long_["omega_hat"] == s["omega_hat"]) & (long_["gamma_hat"] == s["gamma_hat"])]
        if match.empty or point not in by_point:
            continue
        lo = match.iloc[0]
        runs = sorted(by_point[point], key=lambda r: r.seed)
        edges = common_edges(runs)
        edges = edges[edges <= s["fit_x_max"] + 1e-9]
        restricted = (coherent_wave([slab_profile(r.x, r.amplitude, r.mask, edges) for r in runs], edges,
                                    point[3]) if len(edges) >= 2 else None)
        row = {"pressure": args.pressure, "omega_hat": s["omega_hat"], "gamma_hat": s["gamma_hat"],
               "short_seeds": int(s["n_seeds"]), "long_seeds": int(lo["n_seeds"]),
               "short_alpha": s["alpha_hat"], "short_alpha_err": s["alpha_hat_err"], "short_window": s["fit_x_max"],
               "short_reliable": bool(s["reliable"]),
               "long_alpha": lo["alpha_hat"], "long_alpha_err": lo["alpha_hat_err"], "long_window": lo["fit_x_max"],
               "long_reliable": bool(lo["reliable"]),
               "z_own_windows": _z(lo["alpha_hat"], lo["alpha_hat_err"], s["alpha_hat"], s["alpha_hat_err"])}
        if restricted is not None:
            row.update({"long_alpha_short_window": restricted.alpha_hat,
                        "long_alpha_short_window_err": restricted.alpha_hat_err,
                        "long_short_window_end": restricted.fit_x_max,
                        "z_short_window": _z(restricted.alpha_hat, restricted.alpha_hat_err, s["alpha_hat"],
                                             s["alpha_hat_err"])})
        rows.append(row)
    table = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "window_independence.csv", index=False)
    print(f"P̂ = {args.pressure:g}: {args.short.name} ({len(short_runs)} runs) against {args.long.name} "
          f"({len(long_runs)} runs)\n")
    print("| ω̂ | γ̂ | short α̂ (window end) | long α̂ (window end) | z | long α̂ over the short window | z |")
    print("|---|---|---|---|---|---|---|")
    for _, r in table.iterrows():
        print(f"| {r['omega_hat']:g} | {r['gamma_hat']:g} | {r['short_alpha']:.4g} ± {r['short_alpha_err']:.2g} "
              f"({r['short_window']:.0f} d) | {r['long_alpha']:.4g} ± {r['long_alpha_err']:.2g} ({r['long_window']:.0f} d) "
              f"| {r['z_own_windows']:+.2f} | {r.get('long_alpha_short_window', math.nan):.4g} ± "
              f"{r.get('long_alpha_short_window_err', math.nan):.2g} | {r.get('z_short_window', math.nan):+.2f} |")
    for name in ("z_own_windows", "z_short_window"):
        z = np.abs(table[name].dropna().to_numpy())
        print(f"{name}: |z| ≤ 1 at {np.sum(z <= 1)}/{len(z)} ({np.mean(z <= 1):.2f}; unit normal 0.68), |z| ≤ 2 at "
              f"{np.sum(z <= 2)}/{len(z)} ({np.mean(z <= 2):.2f}; 0.95)")
    print(f"written to {args.out} in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
