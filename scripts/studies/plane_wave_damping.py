"""Plane-wave damping Γ(ω̂) at γ̂ = 0, the reduced DOS and ω̂* of square periodic 2D packings (docs/plane_waves.md).

    PYTHONPATH=. .venv/bin/python scripts/studies/plane_wave_damping.py \
        --packings results/plane_wave_packings/packings --large results/plane_wave_packings_large/packings

For every packing (fully periodic, rattlers removed: :func:`analysis.plane_waves.periodic_backbone`):

* the lines of the plane waves k = 2πn/L along x and along y (n = 1 … ``--modes``), longitudinal and
  transverse, at γ̂ = 0 with the regulariser ε = f·ω̂_aff (the plane wave's affine frequency) for f in ``--epsilon-fractions``
  (:func:`analysis.plane_waves.plane_wave_line`); the scattering width is Γ₀ = Γ(ε) − ε at the smallest ε
  (exact for a Lorentzian envelope: εM adds ε to every mode).  A line is *resolved* when Γ₀ > ε at the
  smallest ε and the ladder agrees on Γ₀ within ``--epsilon-tolerance``; otherwise Γ₀ is ε-limited
  (the plane wave sits on one or a few modes of the finite box) and is not used;
* for N ≤ ``--dense-limit`` every normal mode (dense eigenvalues), the reduced DOS D(ω̂)/ω̂ binned from
  the box's lowest transverse mode 2πc_T/L (c_T = Ω_T(k_min)/k_min of the n = 1 line) and ω̂* as its
  maximum (:func:`analysis.lr_physics.boson_peak_frequency`), ΔZ of the backbone.

Per pressure: ω̂* (mean ± jackknife over seeds) and its P̂ exponent, the Rayleigh exponent of Γ_L(Ω_L)
below ω̂*/3 (and, where the box resolves nothing there, below ω̂*) with its fit error and a
jackknife over packings, the Ioffe–Regel frequency (Γ = Ω/π), and the cost of one solve (time and the
memory of the SuperLU factors, per grain).  Writes ``lines.csv``, ``packings.csv``, ``summary.json`` and
the figures ``plane_wave_damping.png`` (Γ(ω̂) by pressure with the Rayleigh ω̂³ line) and
``reduced_dos.png`` under ``--out`` (default ``results/plane_wave_damping``).  Per-packing results are
cached as ``packing_<id>.json`` (delete them to recompute).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import time
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.atomic import atomic_write_csv, atomic_write_text
from analysis.linear_response import LinearSystem, debye_prefactor, mode_counts, normal_modes
from analysis.lr_physics import (boson_peak_counting_error, boson_peak_frequency, boson_peak_from_counts, excess_coordination,
                                 power_law_fit)
from analysis.plane_waves import (POLARISATIONS, ModalResolvent, Resolvent, affine_frequency, ioffe_regel_frequency, periodic_backbone,
                                  plane_wave, plane_wave_line)
from analysis.results import load_packing

ROOT = Path(__file__).resolve().parents[2]


def solve_cost(system: LinearSystem, modes, omega_hat: float, repeats: int = 2) -> dict:
    """Time of one sparse factorisation + solve (best of ``repeats``, wall and CPU), the memory of the
    complex SuperLU factors (L and U non-zeros × 16 bytes + 8-byte indices) per grain, and the relative
    difference of its χ to the modal χ at the same ω̂ (the two routes of analysis.plane_waves)."""
    epsilon = 0.02 * omega_hat
    resolvent = Resolvent(system, 0.0, epsilon)
    wave = plane_wave(system, 1, "longitudinal")
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        chi = resolvent.susceptibility([wave], omega_hat)[0]
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    modal = ModalResolvent(system, modes, 0.0, epsilon).susceptibility([wave], omega_hat)[0]
    factors = resolvent.factor(omega_hat)
    nnz = int(factors.L.nnz + factors.U.nnz)
    return dict(solve_wall_s=min(wall), solve_cpu_s=min(cpu), factor_nnz=nnz, sparse_vs_modal=float(abs(chi - modal) / abs(chi)),
                factor_bytes_per_grain=nnz * 24.0 / system.n_grains,
                solve_cpu_us_per_grain=1e6 * min(cpu) / system.n_grains)


def packing_result(path: Path, args) -> dict:
    packing = load_packing(path)
    system = periodic_backbone(LinearSystem.from_packing(packing, periodic=[True] * packing.dimension,
                                                         network=args.network))
    pressure = float(packing.parameters["pressure_target"])
    seed = int(packing.parameters["seed"])
    dense = system.n_grains <= args.dense_limit
    if system.n_grains > args.lines_limit:
        return counted_packing_result(path, system, pressure, seed, args)
    start = time.perf_counter()
    # the γ̂ = 0 lines come from the modes (exact, ModalResolvent): all of them (dense) for small
    # packings, the lowest by shift-invert for large ones; the sparse solve is timed and compared below
    modes = (normal_modes(system, exclude_rattlers=False) if dense
             else normal_modes(system, n_modes=args.lowest_modes, exclude_rattlers=False))
    eig_seconds = time.perf_counter() - start
    top_mode = float(np.sqrt(modes.eigenvalues.max()))
    lines = []
    start = time.perf_counter()
    n_solves = 0
    for axis in range(system.dimension):
        for polarisation in POLARISATIONS:
            for mode in range(1, args.modes + 1):
                wave = plane_wave(system, mode, polarisation, axis=axis)
                ladder = []
                for fraction in sorted(args.epsilon_fractions):
                    # ε relative to the affine frequency (known before the scan; it exceeds Ω by the
                    # non-affine relaxation, up to ~2× for transverse waves near jamming)
                    epsilon = fraction * affine_frequency(system, wave)
                    resolvent = ModalResolvent(system, modes, 0.0, epsilon)
                    line = None
                    # near jamming the longest transverse waves sit at ~0.2 × their affine frequency: a peak at
                    # the scan's lower edge is scanned again from 0.05 ×
                    for window in ((0.2, 1.3), (0.05, 1.3)):
                        try:
                            line = plane_wave_line(system, wave, 0.0, epsilon=epsilon, window=window,
                                                   n_coarse=args.n_coarse, resolvent=resolvent)
                            break
                        except ValueError as error:  # the peak outside the scan (or above the computed modes)
                            if "edge of the scan" not in str(error):
                                break
                    if line is None:
                        ladder = []
                        break
                    n_solves += line.n_solves
                    ladder.append((epsilon, line))
                if not ladder:
                    continue
                eps_small, small = ladder[0]
                captured = resolvent.captured_weight(wave)
                inside = bool(dense or (captured > 0.98 and small.omega_plus < 0.7 * top_mode))
                widths = np.array([line.width - eps for eps, line in ladder])
                spread = float(np.ptp(widths) / abs(widths[0])) if widths[0] != 0 else math.inf
                lines.append(dict(pressure=pressure, seed=seed, n_grains=system.n_grains, axis=axis,
                                  polarisation=polarisation, mode_number=mode, k_hat=wave.k_hat,
                                  center=small.center, width=float(widths[0]), epsilon=eps_small,
                                  width_raw=small.width, epsilon_spread=spread,
                                  captured_weight=captured, inside_spectrum=inside,
                                  resolved=bool(inside and widths[0] > eps_small and spread < args.epsilon_tolerance),
                                  fit_width=small.fit_width - eps_small, fit_width_stderr=small.fit_width_stderr,
                                  fit_relative_residual=small.fit_relative_residual))
    line_seconds = time.perf_counter() - start
    # the speeds from the n = 1 lines, along x where its line was found in the scan, else along y (near
    # jamming a transverse line can sit below the scan's 0.2 × the affine frequency on one axis)
    first = {p: next((r for axis in range(system.dimension) for r in lines
                      if r["polarisation"] == p and r["mode_number"] == 1 and r["axis"] == axis), None)
             for p in POLARISATIONS}
    missing = [p for p, r in first.items() if r is None]
    if missing:
        raise ValueError(f"{path}: no n = 1 {' or '.join(missing)} line inside the scan on any axis "
                         f"(0.05–1.3 × the affine frequency); the box speeds are undefined")
    c_l = first["longitudinal"]["center"] / first["longitudinal"]["k_hat"]
    c_t = first["transverse"]["center"] / first["transverse"]["k_hat"]
    box_mode = 2 * math.pi * c_t / float(max(system.box_lengths))
    result = dict(path=str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else path.name, pressure=pressure,
                  seed=seed, n_grains=system.n_grains, box_x=float(system.box_lengths[0]),
                  box_y=float(system.box_lengths[1]), c_l=c_l, c_t=c_t, box_lowest_transverse=box_mode,
                  line_seconds=line_seconds, n_chi_evaluations=n_solves, eig_seconds=eig_seconds, n_modes=len(modes.eigenvalues),
                  top_mode=top_mode, **solve_cost(system, modes, first["longitudinal"]["center"]))
    z, dz = excess_coordination(system)
    result.update(z=z, delta_z=dz)
    result["n_negative"] = modes.n_negative
    if dense:
        # below the second shell of box modes the spectrum is a few discrete, degenerate shells whose
        # reduced DOS is spikes, not a density: bin from 2 × 2πc_T/L
        peak = boson_peak_frequency(modes.omega_hat, system.dimension, bins_per_decade=args.bins_per_decade,
                                    omega_min=2 * box_mode)
        result.update(omega_star=peak.omega_star, dos_centres=peak.bin_centres.tolist(),
                      dos_reduced=peak.reduced.tolist(), omega_star_at_lower_edge=bool(peak.omega_star < 2.6 * box_mode),
                      debye_reduced=float(system.dimension * debye_prefactor(float(np.prod(system.box_lengths)),
                                                                        system.dimension, c_l, c_t)
                                          / len(modes.omega_hat)))
        np.save(args.out / f"modes_{path.parent.name}.npy", modes.omega_hat)
    result["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    result["lines"] = lines
    return result


def counted_packing_result(path: Path, system: LinearSystem, pressure: float, seed: int, args) -> dict:
    """The reduced DOS and ω̂* of a packing too large for its modes, from exact mode counts.

    The box's lowest mode ω̂₁ (the n = 1 transverse shell) comes from a few shift-invert modes; the
    counts (:func:`analysis.linear_response.mode_counts`, one sparse L D Lᵀ each) are taken at log-spaced
    edges from 2ω̂₁ upwards until the reduced DOS has fallen below ``--dos-fall`` of its maximum for two
    bins past it: ω̂* needs the peak and its flanks, not the whole band (the normalisation, the number of
    non-zero modes, is known).  The maximum is searched from the first bin with ``--min-bin-modes`` modes
    (:func:`counted_peak`): below it the spectrum is a few degenerate shells of plane waves, not a density."""
    start = time.perf_counter()
    lowest = normal_modes(system, n_modes=args.speed_modes, exclude_rattlers=False, vectors=True)
    box_mode = float(lowest.omega_hat[0])
    c_l, c_t, weight_l = _speeds(system, lowest)
    eig_seconds = time.perf_counter() - start
    del lowest
    ratio = 10.0 ** (1.0 / args.bins_per_decade)
    edges, below, seconds, nonzeros = [2.0 * box_mode], [], [], []
    first = mode_counts(system, edges)
    below.append(int(first.below[0]))
    seconds.append(float(first.seconds[0]))
    nonzeros.append(int(first.factor_nonzeros[0]))
    n_nonzero = first.n_nonzero
    peak = None
    while edges[-1] < args.dos_max:
        edges.append(edges[-1] * ratio)
        count = mode_counts(system, edges[-1:])
        below.append(int(count.below[0]))
        seconds.append(float(count.seconds[0]))
        nonzeros.append(int(count.factor_nonzeros[0]))
        if len(edges) >= 4:
            peak = boson_peak_from_counts(np.array(edges), np.array(below), n_nonzero, system.dimension,
                                          args.min_bin_modes)
            i = int(np.clip(np.searchsorted(edges, peak.omega_star) - 1, 0, len(peak.reduced) - 1))
            tail = peak.reduced[i + 1:]
            if len(tail) >= 2 and np.all(tail[-2:] < args.dos_fall * peak.reduced[i]):
                break
        print(f"  {path.parent.name}: N(ω̂ < {edges[-1]:.4f}) = {below[-1]} ({seconds[-1]:.0f} s)", flush=True)
    z, dz = excess_coordination(system)
    result = dict(path=str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else path.name, pressure=pressure,
                  seed=seed, n_grains=system.n_grains, dimension=system.dimension, box_x=float(system.box_lengths[0]),
                  box_y=float(system.box_lengths[1]), c_l=c_l, c_t=c_t, c_l_captured_weight=weight_l,
                  box_lowest_transverse=box_mode,
                  debye_reduced=float(system.dimension * debye_prefactor(float(np.prod(system.box_lengths)),
                                                                        system.dimension, c_l, c_t) / n_nonzero),
                  eig_seconds=eig_seconds, z=z, delta_z=dz, dos_edges=edges, dos_below=below, n_nonzero_modes=n_nonzero,
                  count_seconds=seconds, count_factor_bytes_per_grain=[12.0 * n / system.n_grains for n in nonzeros],
                  peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, lines=[])
    return counted_peak(result, args)


def counted_peak(result: dict, args) -> dict:
    """ω̂*, its counting error and the reduced DOS of a counted packing, from its stored counts (so a
    cached packing is re-estimated with the current ``--min-bin-modes`` without recounting)."""
    edges, below = np.array(result["dos_edges"]), np.array(result["dos_below"])
    n_nonzero = result["n_nonzero_modes"]
    dimension = int(result.get("dimension", 2))  # results cached before the key held 2D boxes only
    peak = boson_peak_from_counts(edges, below, n_nonzero, dimension, args.min_bin_modes)
    first = int(np.argmax(np.diff(below) >= args.min_bin_modes))
    spread, resampled = boson_peak_counting_error(edges, below, n_nonzero, dimension, min_modes=args.min_bin_modes)
    star = peak.omega_star
    return dict(result, omega_star=star, omega_star_over_lowest_mode=star / result["box_lowest_transverse"],
                omega_star_at_lower_edge=peak.at_lower_edge, min_bin_modes=args.min_bin_modes,
                dos_lowest_used=float(edges[first]), omega_star_counting_error=spread,
                omega_star_counting_interval=np.percentile(resampled, [16, 84]).tolist(),
                dos_centres=peak.bin_centres.tolist(), dos_reduced=peak.reduced.tolist())


def _speeds(system: LinearSystem, modes, fraction: float = 0.02) -> tuple[float, float, float]:
    """(c_L, c_T, the longitudinal wave's weight captured by the computed modes) from the centres Ω of
    the k = 2π/L lines along x at γ̂ = 0 (ε = ``fraction`` × the affine frequency, the modal route, as
    the lines of :func:`packing_result`); NaN for a line above the computed modes."""
    speeds = []
    for polarisation in ("longitudinal", "transverse"):
        wave = plane_wave(system, 1, polarisation, axis=0)
        resolvent = ModalResolvent(system, modes, 0.0, fraction * affine_frequency(system, wave))
        try:
            line = plane_wave_line(system, wave, 0.0, epsilon=resolvent.epsilon, resolvent=resolvent)
            speeds.append(line.center / wave.k_hat)
        except ValueError:
            speeds.append(math.nan)
        if polarisation == "longitudinal":
            captured = resolvent.captured_weight(wave)
    return speeds[0], speeds[1], float(captured)


def _n_grains(path: Path) -> int:
    """The packing's configured N (the cache key: the same folder name occurs in both packing sweeps)."""
    return int(load_packing(path).parameters["n_grains"])


def jackknife(values: np.ndarray, statistic) -> tuple[float, float]:
    """statistic(values) and its jackknife standard error over the leading axis (NaN for one value)."""
    full = float(statistic(values))
    n = len(values)
    if n < 2:
        return full, math.nan
    leave = np.array([statistic(np.delete(values, i, axis=0)) for i in range(n)])
    return full, float(math.sqrt((n - 1) / n * np.sum((leave - leave.mean()) ** 2)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "plane_wave_packings" / "packings")
    parser.add_argument("--large", type=Path, default=ROOT / "results" / "plane_wave_packings_large" / "packings",
                        help="extra, larger packings (lines only: no dense DOS)")
    parser.add_argument("--modes", type=int, default=4, help="n = 1 … modes of k = 2πn/L")
    parser.add_argument("--epsilon-fractions", type=float, nargs="+", default=[0.02, 0.04])
    parser.add_argument("--epsilon-tolerance", type=float, default=0.25)
    parser.add_argument("--select", default="*", help="glob of the packing folders to use (e.g. '*_s1')")
    parser.add_argument("--cached-only", action="store_true", help="only aggregate the packing_*.json already in --out")
    parser.add_argument("--n-coarse", type=int, default=30, help="points of each line's first scan")
    parser.add_argument("--dense-limit", type=int, default=3000, help="all modes (dense) up to this N")
    parser.add_argument("--bins-per-decade", type=int, default=8, help="log bins of the reduced DOS")
    parser.add_argument("--lowest-modes", type=int, default=400, help="modes by shift-invert above it")
    parser.add_argument("--lines-limit", type=int, default=20000,
                        help="above this N no lines; the reduced DOS from exact mode counts instead")
    parser.add_argument("--speed-modes", type=int, default=400,
                        help="lowest modes (with vectors) of a large packing, for c_L and c_T")
    parser.add_argument("--min-bin-modes", type=int, default=50,
                        help="large packings: ω̂* searched from the first bin with this many modes (box shells below)")
    parser.add_argument("--dos-max", type=float, default=3.0, help="highest edge counted (large packings)")
    parser.add_argument("--dos-fall", type=float, default=0.7,
                        help="stop counting when two bins past the peak are below this fraction of it")
    parser.add_argument("--network", choices=("contacts", "bonds"), default="contacts",
                        help="the contact network (pre-stress) or its unstressed bonded twin (give its own --out)")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "plane_wave_damping")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    results = []
    if args.cached_only:
        results = [json.loads(path.read_text()) for path in sorted(args.out.glob("packing_*.json"))]
        results = [counted_peak(r, args) if "dos_below" in r else r for r in results]
    else:
        folders = sorted(args.packings.glob(f"{args.select}/packing.h5"))
        if args.large is not None and args.large.exists():
            folders += sorted(args.large.glob(f"{args.select}/packing.h5"))
        for path in folders:
            cache = args.out / f"packing_{path.parent.name}_n{_n_grains(path)}.json"
            if cache.exists():
                cached = json.loads(cache.read_text())
                results.append(counted_peak(cached, args) if "dos_below" in cached else cached)
                continue
            result = packing_result(path, args)
            atomic_write_text(cache, json.dumps(result))
            results.append(result)
            print(describe(path, result), flush=True)
    lines = pd.DataFrame([row for r in results for row in r["lines"]])
    table = pd.DataFrame([{k: v for k, v in r.items() if k not in ("lines", "dos_centres", "dos_reduced")}
                          for r in results])
    atomic_write_csv(lines, args.out / "lines.csv")
    atomic_write_csv(table, args.out / "packings.csv")
    summary = summarise(lines, table)
    atomic_write_text(args.out / "summary.json", json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))
    plot(args, lines, results, summary)


def describe(path: Path, result: dict) -> str:
    """One line of progress per packing."""
    text = (f"{path.parent.name} N={result['n_grains']}: c_T={result['c_t']:.3f} ω̂*={result.get('omega_star', math.nan):.4f}"
            f" (lowest mode {result['box_lowest_transverse']:.4f}); modes {result['eig_seconds']:.0f} s")
    if "count_seconds" in result:
        return text + (f", {len(result['count_seconds'])} mode counts {sum(result['count_seconds']):.0f} s "
                       f"({max(result['count_factor_bytes_per_grain']):.0f} B factors per grain)")
    return text + (f", c_L={result['c_l']:.3f}; lines {result['line_seconds']:.0f} s; a sparse solve {result['solve_cpu_s']:.2f} s"
                   f" CPU ({result['factor_bytes_per_grain']:.0f} B factors per grain), vs modal {result['sparse_vs_modal']:.1e}")


def summarise(lines: pd.DataFrame, table: pd.DataFrame) -> dict:
    summary = {}
    for column in ("omega_star", "omega_star_at_lower_edge"):  # absent when no packing was small enough
        if column not in table:
            table[column] = math.nan
    dense = table[table["omega_star"].notna()]
    pressures = sorted(table["pressure"].unique())
    stars = {}
    for pressure in pressures:
        sel = dense[dense["pressure"] == pressure]
        star, star_err = jackknife(sel["omega_star"].to_numpy(), np.mean)
        error_kind = "jackknife over seeds"
        if len(sel) == 1 and "omega_star_counting_error" in sel and np.isfinite(sel["omega_star_counting_error"].iloc[0]):
            # one large packing: no seeds to resample, the Poisson redraw of its bin counts instead
            star_err = float(sel["omega_star_counting_error"].iloc[0])
            error_kind = "Poisson redraw of one packing's bin counts (conservative)"
        stars[pressure] = star
        entry = dict(omega_star=star, omega_star_jackknife=star_err, omega_star_error_kind=error_kind,
                     n_dense_packings=int(len(sel)),
                     delta_z=float(sel["delta_z"].mean()) if len(sel) else math.nan,
                     omega_star_at_lower_edge=int(sel["omega_star_at_lower_edge"].sum()) if len(sel) else 0)
        for polarisation in ("longitudinal", "transverse") if len(lines) else ():
            mine = lines[(lines["pressure"] == pressure) & (lines["polarisation"] == polarisation)]
            ok = mine[mine["resolved"]]
            key = polarisation[0].upper()
            entry[f"{key}_lines"] = int(len(mine))
            entry[f"{key}_resolved"] = int(len(ok))
            entry[f"{key}_lowest_center"] = float(mine["center"].min())
            entry[f"{key}_ioffe_regel"] = float(np.nanmean([ioffe_regel_frequency(g["center"].to_numpy(), g["width"].to_numpy())
                                                            for _, g in ok.groupby(["seed", "axis", "n_grains"])]
                                                           or [math.nan]))
            # ω̂* is an upper bound where it sits at the lowest bin (omega_star_at_lower_edge): then "all"
            for label, limit in (("below_third", star / 3), ("below_star", star), ("all", math.inf)):
                pts = ok[ok["center"] < limit]
                fit = power_law_fit(pts["center"].to_numpy(), pts["width"].to_numpy())
                packs = [g for _, g in pts.groupby(["seed", "n_grains"])]
                jack = math.nan
                if len(packs) > 1:
                    leave = [power_law_fit(pd.concat([p for j, p in enumerate(packs) if j != i])["center"].to_numpy(),
                                           pd.concat([p for j, p in enumerate(packs) if j != i])["width"].to_numpy()).exponent
                             for i in range(len(packs))]
                    leave = np.array(leave)
                    if np.all(np.isfinite(leave)):
                        jack = float(math.sqrt((len(leave) - 1) / len(leave) * np.sum((leave - leave.mean()) ** 2)))
                entry[f"{key}_exponent_{label}"] = dict(exponent=fit.exponent, fit_stderr=fit.exponent_stderr,
                                                       jackknife=jack, n_points=fit.n_points,
                                                       omega_range=[float(pts["center"].min()) if len(pts) else math.nan,
                                                                    float(pts["center"].max()) if len(pts) else math.nan])
        summary[f"{pressure:g}"] = entry
    p = np.array([x for x in pressures if np.isfinite(stars[x])])
    if len(p) >= 2:
        ws = np.array([stars[x] for x in p])
        errs = np.array([summary[f"{x:g}"]["omega_star_jackknife"] for x in p])
        fit = power_law_fit(p, ws, errs if np.all(np.isfinite(errs) & (errs > 0)) else None)
        dz = np.array([summary[f"{x:g}"]["delta_z"] for x in p])
        summary["omega_star_vs_P"] = dict(exponent=fit.exponent, stderr=fit.exponent_stderr)
        summary["delta_z_vs_P"] = dict(exponent=power_law_fit(p, dz).exponent, stderr=power_law_fit(p, dz).exponent_stderr)
        summary["omega_star_over_delta_z"] = (ws / dz).tolist()
    columns = [c for c in ("solve_cpu_s", "solve_wall_s", "solve_cpu_us_per_grain", "factor_bytes_per_grain") if c in table]
    cost = table.groupby("n_grains")[columns].median()
    summary["cost_per_solve"] = {int(n): row.to_dict() for n, row in cost.iterrows()}
    return summary


def plot(args, lines: pd.DataFrame, results: list[dict], summary: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from analysis.figures import save_figure

    pressures = sorted({r["pressure"] for r in results})
    colours = dict(zip(pressures, ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    for ax, polarisation in zip(axes, ("longitudinal", "transverse") if len(lines) else ()):
        for pressure in pressures:
            sel = lines[(lines["pressure"] == pressure) & (lines["polarisation"] == polarisation)]
            for resolved, marker in ((True, "o"), (False, "x")):
                pts = sel[sel["resolved"] == resolved]
                ax.plot(pts["center"], np.where(pts["width"] > 0, pts["width"], np.nan), marker, ms=4 if resolved else 3,
                        color=colours[pressure], alpha=0.8 if resolved else 0.4, ls="none",
                        label=rf"$\hat P$={pressure:g}" if resolved else None)
            star = summary[f"{pressure:g}"]["omega_star"]
            if np.isfinite(star):
                ax.axvline(star, color=colours[pressure], ls=":", lw=1)
                ax.axvline(star / 3, color=colours[pressure], ls="--", lw=0.7)
        w = np.geomspace(lines["center"].min(), lines["center"].max(), 20)
        ok = lines[lines["resolved"] & (lines["polarisation"] == polarisation)]
        if len(ok):
            anchor = ok.iloc[int(np.argmin(ok["center"]))]
            ax.plot(w, anchor["width"] * (w / anchor["center"]) ** 3, "k-", lw=0.8, label=r"$\propto\hat\omega^3$ (Rayleigh, 2D)")
        ax.plot(w, w / math.pi, "k--", lw=0.8, label=r"$\Gamma=\Omega/\pi$ (Ioffe–Regel)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\Omega$ ($\sqrt{\kappa/m}$)")
        ax.set_ylabel(r"$\Gamma$ at $\hat\gamma=0$ ($\sqrt{\kappa/m}$)")
        ax.set_title(f"{polarisation}: o resolved, x ε-limited; dotted ω̂*, dashed ω̂*/3", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle("Scattering width of plane waves, square periodic 2D packings", fontsize=10)
    if len(lines):
        save_figure(fig, args.out / "plane_wave_damping")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 4.3))
    for r in results:
        if "dos_reduced" in r:
            ax.plot(r["dos_centres"], r["dos_reduced"], "-", lw=0.9, color=colours[r["pressure"]],
                    label=rf"$\hat P$={r['pressure']:g}" if r["seed"] == 1 else None)
            ax.axvline(r["omega_star"], color=colours[r["pressure"]], ls=":", lw=0.8)
            ax.axvline(r["box_lowest_transverse"], color=colours[r["pressure"]], ls="-", lw=0.4, alpha=0.5)
            if np.isfinite(r.get("debye_reduced", math.nan)):
                ax.plot([r["dos_centres"][0], r["dos_centres"][-1]], [r["debye_reduced"]] * 2, "--", lw=0.7,
                        color=colours[r["pressure"]], alpha=0.7)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\hat\omega$")
    ax.set_ylabel(r"$D(\hat\omega)/\hat\omega$")
    ax.set_title("Reduced DOS; dotted: its maximum ω̂* (an upper bound when at the lowest bin),\n"
                 "thin: box's lowest mode; dashed: Debye level from c_L, c_T; bins from twice the lowest mode", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save_figure(fig, args.out / "reduced_dos")
    plt.close(fig)


if __name__ == "__main__":
    main()
