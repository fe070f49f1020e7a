"""What an ensemble-coherent waves campaign shows: honest errors, the attenuation crossover, the must-show table.

Everything here is computed from the per-seed slab profiles of :mod:`analysis.coherent` with its one
estimator (:func:`analysis.coherent.coherent_wave`, its window and its jackknife):

* :func:`point_ensembles`: a sweep's runs grouped into one :class:`PointEnsemble` per (dimension,
  engine, P̂, ω̂, γ̂): the seeds' :class:`~analysis.coherent.SlabProfile` on the slabs they share;
* :func:`halves_agreement`: the seeds split into two disjoint halves, the coherent α̂ ± err (and k̂)
  of each, and whether they agree within two combined standard errors; :func:`expected_agreement`
  is the rate that correct errors give (Student t);
* :func:`slope_crossover`, :func:`crossover_table`: the crossover ω̂* of α̂(ω̂) at fixed γ̂, where
  the local slope d ln α̂/d ln ω̂ falls through :data:`analysis.theory.CROSSOVER_SLOPE` (halfway from
  the Kelvin–Voigt ω̂² to its ω̂^½), with a jackknife error over seeds, beside the Kelvin–Voigt
  continuum's and the exact lattice chain's values on the same definition;
* :func:`reason_category`, :func:`seeds_needed`, :func:`extinction_at_smallest_damping`,
  :func:`must_show`: the campaign's table (reliable points and why the others fail, the agreement
  rate, the crossover per pressure, ξ̂, ℓ̂ and k̂ℓ̂ at the smallest γ̂).

Units: κ = m_small = d_small = 1; x, ξ̂, ℓ̂ in d_small, α̂ and k̂ per d_small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from analysis.coherent import (MIN_JACKKNIFE_SEEDS, POINT_KEYS, Realisation, SlabProfile, coherent_wave,
                               common_edges, jackknife, jackknife_ensemble_fit, leave_one_out_fits, slab_profile)
from analysis.theory import CROSSOVER_SLOPE, slope_crossover_continuum, slope_crossover_lattice
from analysis.waves import MAX_ALPHA_REL_ERR, MAX_K_REL_ERR

__all__ = ["PointEnsemble", "point_ensembles", "seed_halves", "halves_agreement", "agreement_fraction",
           "expected_agreement", "AGREEMENT_SIGMAS", "SlopeCrossover", "attenuation_slopes", "slope_crossover",
           "crossover_table", "reason_category", "seeds_needed", "extinction_at_smallest_damping", "must_show"]

#: Two halves agree when their values differ by at most this many combined standard errors.
AGREEMENT_SIGMAS = 2.0


@dataclass
class PointEnsemble:
    """The seeds of one (dimension, engine, P̂, ω̂, γ̂) on their common slabs.

    Attributes
    ----------
    point : tuple
        The values of :data:`analysis.coherent.POINT_KEYS`.
    seeds : tuple of int
        Ascending; ``profiles[i]`` is seed ``seeds[i]``'s.
    edges : (S + 1,) array
        The shared slab edges (d_small from the driven face, :func:`analysis.coherent.common_edges`).
    profiles : list of SlabProfile
    """

    point: tuple
    seeds: tuple
    edges: np.ndarray
    profiles: list[SlabProfile]
    _full: object = field(default=None, repr=False, compare=False)

    @property
    def key(self) -> dict:
        return dict(zip(POINT_KEYS, self.point))

    @property
    def omega_hat(self) -> float:
        return float(self.point[3])

    def wave(self, members: list[int] | None = None):
        """:func:`analysis.coherent.coherent_wave` of all seeds (computed once), or of the seeds at ``members``."""
        if members is None:
            if self._full is None:
                self._full = coherent_wave(self.profiles, self.edges, self.omega_hat)
            return self._full
        return coherent_wave([self.profiles[i] for i in members], self.edges, self.omega_hat)


def point_ensembles(realisations: list[Realisation]) -> list[PointEnsemble]:
    """Group a sweep's runs by point and profile them on the slabs all its seeds share.

    The grouping, seed order and edges are those of :func:`analysis.coherent.coherent_table`, so
    :meth:`PointEnsemble.wave` reproduces a row of ``waves_coherent.csv``.  Points whose seeds share
    no slab are left out.
    """
    groups: dict[tuple, list[Realisation]] = {}
    for r in realisations:
        groups.setdefault(tuple(r.point), []).append(r)
    out = []
    for point in sorted(groups):
        runs = sorted(groups[point], key=lambda r: r.seed)
        edges = common_edges(runs)
        if len(edges) < 2:
            continue
        out.append(PointEnsemble(point, tuple(r.seed for r in runs), edges,
                                 [slab_profile(r.x, r.amplitude, r.mask, edges) for r in runs]))
    return out


# ------------------------------------------------------------------------------------ honest errors
def seed_halves(n: int) -> tuple[list[int], list[int]]:
    """Two disjoint halves of n seeds (indices): alternate ones, so that neither half is the early seeds."""
    return list(range(0, n, 2)), list(range(1, n, 2))


def expected_agreement(n_half: int, sigmas: float = AGREEMENT_SIGMAS) -> float:
    """The fraction of points at which two halves of ``n_half`` seeds each agree within ``sigmas``.

    For a statistic that is a mean over seeds of Gaussian scatter, the jackknife error of each half
    is its standard error s/√n exactly, and with equal halves Δ/√(e₁² + e₂²) is the pooled two-sample
    t statistic with 2(n − 1) degrees of freedom: P(|t| ≤ ``sigmas``).  (With known errors it would be
    P(|N(0,1)| ≤ 2) = 0.9545; the estimated errors widen the tails.)
    """
    from scipy.stats import t

    dof = 2 * (n_half - 1)
    return float(t.cdf(sigmas, dof) - t.cdf(-sigmas, dof))


def halves_agreement(ensembles: list[PointEnsemble], sigmas: float = AGREEMENT_SIGMAS, window: str = "own"):
    """Split each point's seeds in two halves (:func:`seed_halves`), fit each, and compare.

    With ``window="own"`` each half gets :meth:`PointEnsemble.wave` (its own window from its own
    coherent extent, its own jackknife error), so the comparison tests the whole estimator, window
    included.  With ``window="common"`` both halves are refitted over the shorter of their two
    windows (:func:`analysis.coherent.jackknife_ensemble_fit`): a disagreement that goes away there
    comes from α̂ depending on where the window ends (a coherent decay that is not one exponential),
    not from the errors.  A quantity is compared where both halves have a finite value and a finite
    positive error; it agrees when |a − b| ≤ ``sigmas`` √(err_a² + err_b²).

    Returns
    -------
    pandas.DataFrame
        One row per point with at least 2 × :data:`analysis.coherent.MIN_JACKKNIFE_SEEDS` seeds: the
        point's keys, ``n_a``, ``n_b``, and for q in (alpha, k) ``q_a``, ``q_a_err``, ``q_b``,
        ``q_b_err``, ``q_z`` (the difference in combined standard errors), ``q_compared``,
        ``q_agree``; ``window_a``, ``window_b`` (fit_x_max, d_small; NaN with a common window),
        ``reliable_a``, ``reliable_b`` (each half's own fit).
    """
    import pandas as pd

    rows = []
    for ensemble in ensembles:
        n = len(ensemble.profiles)
        if n < 2 * MIN_JACKKNIFE_SEEDS:
            continue
        first, second = seed_halves(n)
        wa, wb = ensemble.wave(first), ensemble.wave(second)
        if window == "common":
            slabs = min(wa.coherent_slabs, wb.coherent_slabs)
            width = float(np.min(np.diff(ensemble.edges)))
            wa, wb = (_CommonWindowFit(*jackknife_ensemble_fit([ensemble.profiles[i] for i in half], ensemble.omega_hat,
                                                               width, slabs), wave)
                      for half, wave in ((first, wa), (second, wb)))
        elif window != "own":
            raise ValueError(f"window must be 'own' or 'common', got {window!r}")
        row = {**ensemble.key, "n_a": len(first), "n_b": len(second)}
        for name in ("alpha", "k"):
            a, ea = getattr(wa, f"{name}_hat"), getattr(wa, f"{name}_hat_err")
            b, eb = getattr(wb, f"{name}_hat"), getattr(wb, f"{name}_hat_err")
            compared = all(math.isfinite(v) for v in (a, b, ea, eb)) and ea > 0 and eb > 0
            z = abs(a - b) / math.hypot(ea, eb) if compared else math.nan
            row.update({f"{name}_a": a, f"{name}_a_err": ea, f"{name}_b": b, f"{name}_b_err": eb,
                        f"{name}_z": z, f"{name}_compared": compared, f"{name}_agree": compared and z <= sigmas})
        row.update({"window_a": wa.fit_x_max, "window_b": wb.fit_x_max, "reliable_a": wa.reliable,
                    "reliable_b": wb.reliable})
        rows.append(row)
    columns = list(POINT_KEYS) + ["n_a", "n_b"] + [f"{q}_{part}" for q in ("alpha", "k") for part in (
        "a", "a_err", "b", "b_err", "z", "compared", "agree")] + ["window_a", "window_b", "reliable_a", "reliable_b"]
    return pd.DataFrame(rows, columns=columns)


class _CommonWindowFit:
    """A half's :func:`analysis.coherent.jackknife_ensemble_fit` over the common window, read like a CoherentWave."""

    def __init__(self, fit, alpha_err, k_err, own):
        self.alpha_hat, self.k_hat = fit.alpha_hat, fit.k_hat
        self.alpha_hat_err, self.k_hat_err = alpha_err, k_err
        self.fit_x_max = math.nan  # the window is the shorter own window, in slabs, not re-derived here
        self.reliable = own.reliable


def agreement_fraction(halves, quantity: str = "alpha", subset=None) -> tuple[int, int, float]:
    """(agreeing, compared, fraction) of a :func:`halves_agreement` table, optionally on a boolean ``subset``."""
    frame = halves if subset is None else halves[np.asarray(subset, bool)]
    compared = frame[frame[f"{quantity}_compared"].astype(bool)]
    agree = int(compared[f"{quantity}_agree"].astype(bool).sum())
    return agree, len(compared), agree / len(compared) if len(compared) else math.nan


# -------------------------------------------------------------------------------------- the crossover
class SlopeCrossover(NamedTuple):
    """The crossover of one α̂(ω̂) curve (:func:`slope_crossover`).

    Attributes
    ----------
    omega_star : float
        ω̂* (NaN when the slope does not fall through the target inside the curve).
    status : str
        ``ok`` or where the crossover lies instead (below or above the measured range).
    omega_mid, slopes : arrays
        The secant slopes and the geometric midpoints they are placed at.
    """

    omega_star: float
    status: str
    omega_mid: np.ndarray
    slopes: np.ndarray


def attenuation_slopes(omega_hat, alpha_hat) -> tuple[np.ndarray, np.ndarray]:
    """Secant slopes Δ ln α̂/Δ ln ω̂ of neighbouring points (ω̂ ascending) at their geometric midpoints.

    A secant over [ω̂₁, ω̂₂] equals the local slope at √(ω̂₁ω̂₂) to second order in h = ln(ω̂₂/ω̂₁)
    (the error is h²/24 times the slope's second log-derivative), which is why it is placed there.
    """
    w = np.asarray(omega_hat, float)
    a = np.asarray(alpha_hat, float)
    order = np.argsort(w)
    lw, la = np.log(w[order]), np.log(a[order])
    return np.exp(0.5 * (lw[1:] + lw[:-1])), np.diff(la) / np.diff(lw)


def slope_crossover(omega_hat, alpha_hat, target: float = CROSSOVER_SLOPE) -> SlopeCrossover:
    """The crossover ω̂* of one attenuation curve α̂(ω̂) at fixed γ̂.

    **Definition.** ω̂* is the frequency above which the local slope d ln α̂/d ln ω̂ stays below
    ``target`` (default :data:`analysis.theory.CROSSOVER_SLOPE` = 1.25, halfway from the low-frequency
    α̂ ∝ ω̂² to the high-frequency α̂ ∝ ω̂^½ of a Kelvin–Voigt medium).  The local slope is estimated by
    the secant slopes of neighbouring points placed at their geometric midpoints
    (:func:`attenuation_slopes`); ω̂* lies between the last secant ≥ ``target`` and the next one,
    interpolated linearly in ln ω̂.  For a slope that falls monotonically (the Kelvin–Voigt continuum,
    ω̂γ̂* = √(5 + 2√13)/3 = 1.1648, :func:`analysis.theory.slope_crossover_continuum`) this is the one
    crossing; where noise makes the secants cross more than once, the last downward crossing is taken
    and the status says how many there were.

    Points with a non-finite or non-positive α̂ are dropped first.  No crossover (NaN) when fewer than
    three points remain, when no secant reaches ``target`` (the crossover lies below the curve's lowest
    midpoint) or when the last one still does (above its highest).
    """
    w = np.asarray(omega_hat, float)
    a = np.asarray(alpha_hat, float)
    ok = np.isfinite(w) & np.isfinite(a) & (a > 0) & (w > 0)
    w, a = w[ok], a[ok]
    if len(w) < 3:
        return SlopeCrossover(math.nan, f"only {len(w)} points", np.zeros(0), np.zeros(0))
    mid, slopes = attenuation_slopes(w, a)
    above = np.flatnonzero(slopes >= target)
    if not len(above):
        return SlopeCrossover(math.nan, f"every slope < {target:g} (first {slopes[0]:.3g} at ω̂ = {mid[0]:.3g}): "
                                        "crossover lower", mid, slopes)
    i = int(above[-1])
    if i == len(slopes) - 1:
        return SlopeCrossover(math.nan, f"slope {slopes[-1]:.3g} ≥ {target:g} at ω̂ = {mid[-1]:.3g}: crossover higher",
                              mid, slopes)
    crossings = int(np.sum((slopes[:-1] >= target) & (slopes[1:] < target)))
    fraction = (slopes[i] - target) / (slopes[i] - slopes[i + 1])
    return SlopeCrossover(float(np.exp(np.log(mid[i]) + fraction * (np.log(mid[i + 1]) - np.log(mid[i])))),
                          "ok" if crossings == 1 else f"ok, the last of {crossings} crossings", mid, slopes)


def crossover_table(ensembles: list[PointEnsemble], target: float = CROSSOVER_SLOPE):
    """The crossover ω̂γ̂* of every (dimension, engine, P̂, γ̂) curve, with a jackknife error over seeds.

    Per curve the reliable points (:meth:`PointEnsemble.wave`, the one criterion) enter
    :func:`slope_crossover`.  The error: each seed is left out in turn, every point's α̂ refitted over
    that point's own (full-ensemble) window (:func:`analysis.coherent.leave_one_out_fits`), ω̂*
    recomputed from those α̂, and :func:`analysis.coherent.jackknife` applied to the replicates; NaN
    unless every replicate crosses (a crossover that appears only in some replicates is at the edge
    of the range).  The chain's values on the same definition are in the same row: the exact lattice
    (:func:`analysis.theory.slope_crossover_lattice`, at the curve's γ̂; at weak damping it sits above
    the band edge ω̂ = 2) and the Kelvin–Voigt continuum (a pure number in ω̂γ̂).

    Returns
    -------
    pandas.DataFrame
        ``dimension``, ``engine``, ``pressure``, ``gamma_hat``, ``n_points`` (reliable ω̂ used),
        ``omega_min``, ``omega_max``, ``coherent_slabs_min`` (the shortest window of those points, in
        slabs), ``slope_first``, ``slope_last`` (the end secant slopes),
        ``omega_star``, ``omega_star_err``, ``omega_gamma_star``, ``omega_gamma_star_err``,
        ``replicates_crossing`` (of ``n_seeds``), ``status``, ``chain_omega_gamma_star``,
        ``continuum_omega_gamma_star``.
    """
    import pandas as pd

    curves: dict[tuple, list[PointEnsemble]] = {}
    for e in ensembles:
        curves.setdefault((e.point[0], e.point[1], e.point[2], e.point[4]), []).append(e)
    continuum = slope_crossover_continuum(target)
    rows = []
    for (dimension, engine, pressure, gamma), members in sorted(curves.items()):
        members = sorted(members, key=lambda e: e.omega_hat)
        omegas, alphas, replicates, seed_sets, windows = [], [], [], set(), []
        for e in members:
            wave = e.wave()
            if not wave.reliable:
                continue
            slab_width = float(np.min(np.diff(e.edges)))
            omegas.append(e.omega_hat)
            alphas.append(wave.alpha_hat)
            replicates.append([s.alpha_hat for s in leave_one_out_fits(e.profiles, e.omega_hat, slab_width,
                                                                       wave.coherent_slabs)])
            seed_sets.add(e.seeds)
            windows.append(wave.coherent_slabs)
        full = slope_crossover(omegas, alphas, target)
        err, crossing, n_seeds = math.nan, 0, 0
        # the replicates need the same seeds at every point (one left out at a time, the same one everywhere)
        if len(seed_sets) == 1 and math.isfinite(full.omega_star):
            by_seed = np.array(replicates).T  # (n_seeds, n_points)
            n_seeds = len(by_seed)
            stars = np.array([slope_crossover(omegas, a, target).omega_star for a in by_seed])
            crossing = int(np.isfinite(stars).sum())
            if crossing == n_seeds:
                err = jackknife(stars)
        lattice = slope_crossover_lattice(gamma, target) * gamma if gamma > 0 else math.nan
        rows.append({"dimension": dimension, "engine": engine, "pressure": pressure, "gamma_hat": gamma,
                     "n_points": len(omegas), "omega_min": min(omegas, default=math.nan),
                     "omega_max": max(omegas, default=math.nan),
                     "slope_first": full.slopes[0] if len(full.slopes) else math.nan,
                     "slope_last": full.slopes[-1] if len(full.slopes) else math.nan,
                     "omega_star": full.omega_star, "omega_star_err": err,
                     "omega_gamma_star": full.omega_star * gamma, "omega_gamma_star_err": err * gamma,
                     "coherent_slabs_min": min(windows, default=0), "replicates_crossing": crossing,
                     "n_seeds": n_seeds, "status": full.status,
                     "chain_omega_gamma_star": lattice, "continuum_omega_gamma_star": continuum})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------------ the must-show table
def reason_category(reason: str) -> str:
    """The criterion a ``reason`` of :func:`analysis.waves.reliability` (or of the coherent window) names."""
    reason = str(reason)
    if reason == "ok":
        return "reliable"
    if "jackknife error needs" in reason:
        return f"fewer than {MIN_JACKKNIFE_SEEDS} seeds"
    if reason.startswith("no common window"):
        return "no common window"
    if reason.startswith("coherent window"):
        return "coherent window under 3 slabs"
    if reason.startswith("only"):
        return "fewer than 5 slabs"
    if reason.startswith("phase step"):
        return "phase step > π/2"
    if reason.startswith("k̂"):
        return f"k̂ relative error > {MAX_K_REL_ERR:g}"
    if reason.startswith("α̂ = -") or reason.startswith("α̂ = −"):
        return "α̂ ≤ 0"
    if reason.startswith("α̂"):
        return f"α̂ relative error > {MAX_ALPHA_REL_ERR:g}"
    if reason.startswith("window"):
        return "window < 1 wavelength and < 3 decay lengths"
    return reason


def seeds_needed(table) -> np.ndarray:
    """Per row of ``waves_coherent.csv``: the seeds at which its errors would meet the criterion.

    The jackknife errors scale as 1/√n_seeds, so n × max((e_α/α̂)/0.10, (e_k/k̂)/0.05)² seeds bring both
    relative errors to their limits (never fewer than the point has if it already meets them).  NaN
    where the point fails for another reason (window, phase step, α̂ ≤ 0, no fit), whose cure the
    scaling does not give.  An estimate from below and above at once: more seeds also lengthen the
    coherent window (the remainder falls as 1/n), which shortens the errors further.
    """
    n = np.asarray(table["n_seeds"], float)
    alpha, k = np.asarray(table["alpha_hat"], float), np.asarray(table["k_hat"], float)
    with np.errstate(invalid="ignore", divide="ignore"):
        ra = np.asarray(table["alpha_hat_err"], float) / alpha / MAX_ALPHA_REL_ERR
        rk = np.asarray(table["k_hat_err"], float) / k / MAX_K_REL_ERR
        need = n * np.maximum(np.maximum(ra, rk), 1.0) ** 2
    categories = [reason_category(r) for r in table["reason"]]
    scalable = np.array([c == "reliable" or "relative error" in c for c in categories]) & (alpha > 0) & (k > 0)
    return np.where(scalable & np.isfinite(need), np.ceil(need), np.nan)


def extinction_at_smallest_damping(table):
    """Per (dimension, engine, P̂, ω̂) at the smallest γ̂ of ``waves_coherent.csv``: ℓ̂ = 1/(2α̂), k̂ℓ̂.

    The coherent intensity decays as e^{−x/ℓ̂}; at the smallest γ̂ the absorption is smallest, so this ℓ̂
    bounds the scattering-only extinction length from below (the table's ``ell_hat`` is the γ̂ → 0
    intercept); NaN where α̂ ≤ 0.  Errors propagated from the jackknife errors: δℓ̂/ℓ̂ = δα̂/α̂, and k̂ℓ̂'s
    relative error
    the quadrature sum with δk̂/k̂ (α̂ and k̂ treated as independent).
    """
    import pandas as pd

    g_min = table["gamma_hat"].min()
    low = table[table["gamma_hat"] == g_min].copy()
    low["ell_smallest_gamma"] = np.where(low["alpha_hat"] > 0, 1.0 / (2.0 * low["alpha_hat"]), np.nan)
    low["ell_smallest_gamma_err"] = low["ell_smallest_gamma"] * low["alpha_hat_err"] / low["alpha_hat"]
    low["k_ell_smallest_gamma"] = low["k_hat"] * low["ell_smallest_gamma"]
    low["k_ell_smallest_gamma_err"] = low["k_ell_smallest_gamma"] * np.hypot(
        low["alpha_hat_err"] / low["alpha_hat"], low["k_hat_err"] / low["k_hat"])
    columns = ["dimension", "engine", "pressure", "omega_hat", "gamma_hat", "reliable", "alpha_hat", "alpha_hat_err",
               "k_hat", "ell_smallest_gamma", "ell_smallest_gamma_err", "k_ell_smallest_gamma",
               "k_ell_smallest_gamma_err", "ell_hat", "k_ell", "xi_hat"]
    return pd.DataFrame(low, columns=columns).reset_index(drop=True)


def _fmt(value: float, err: float | None = None, digits: int = 3) -> str:
    if value is None or not math.isfinite(value):
        return "—"
    if err is None or not math.isfinite(err):
        return f"{value:.{digits}g}"
    return f"{value:.{digits}g} ± {err:.2g}"


def must_show(table, halves, crossover, target_reliable: int = 75, halves_common=None) -> str:
    """The campaign's must-show table as markdown.

    Parameters
    ----------
    table : pandas.DataFrame
        ``waves_coherent.csv``.
    halves : pandas.DataFrame
        :func:`halves_agreement` (own windows).
    crossover : pandas.DataFrame
        :func:`crossover_table`.
    target_reliable : int
        The reliable count against which the seeds needed are estimated (:func:`seeds_needed`).
    halves_common : pandas.DataFrame, optional
        :func:`halves_agreement` with ``window="common"``, shown beside the own-window rows.
    """
    lines = []
    n_points = len(table)
    reliable = table["reliable"].astype(bool)
    lines.append(f"## Reliability: {int(reliable.sum())} of {n_points} (P̂, ω̂, γ̂) points\n")
    categories = table["reason"].map(reason_category)
    lines.append("| P̂ | γ̂ | reliable ω̂ | failing ω̂: criterion |")
    lines.append("|---|---|---|---|")
    for (p, g), sub in table.groupby(["pressure", "gamma_hat"]):
        sub = sub.sort_values("omega_hat")
        ok = sub[sub["reliable"].astype(bool)]
        bad = sub[~sub["reliable"].astype(bool)]
        failing = "; ".join(f"{w:g}: {reason_category(r)}" for w, r in zip(bad["omega_hat"], bad["reason"]))
        lines.append(f"| {p:g} | {g:g} | {' '.join(f'{w:g}' for w in ok['omega_hat']) or 'none'} | "
                     f"{failing or '—'} |")
    lines.append("\nFailures by criterion: " + ", ".join(
        f"{name}: {count}" for name, count in categories[~reliable].value_counts().items()) + "\n")
    need = seeds_needed(table)
    finite = np.sort(need[np.isfinite(need)])
    n_seeds = int(table["n_seeds"].max())
    reachable = ", ".join(f"{int(np.sum(finite <= factor * n_seeds))} with {factor * n_seeds} seeds"
                          for factor in (1, 2, 5, 10, 50))
    lines.append(f"Reliable points the 1/√n scaling of the errors predicts (points failing only on a relative "
                 f"error; window, phase-step and α̂ ≤ 0 failures are not cured by seeds): {reachable}; "
                 f"{len(finite)} at most.")
    if len(finite) >= target_reliable:
        lines.append(f"{target_reliable} reliable points need {int(finite[target_reliable - 1])} seeds "
                     f"(now {n_seeds}).\n")
    else:
        lines.append(f"{target_reliable} reliable points cannot be reached by seeds alone "
                     f"({n_points - len(finite)} points fail on another criterion).\n")
    expected = expected_agreement(int(min(halves["n_a"].min(), halves["n_b"].min()))) if len(halves) else math.nan
    lines.append("## Honest errors: two disjoint halves of the seeds\n")
    lines.append("| quantity | points compared | agree within 2σ | fraction | expected (t, 2(n/2 − 1) dof) |")
    lines.append("|---|---|---|---|---|")
    variants = [("own windows", halves)] + ([("common window", halves_common)] if halves_common is not None else [])
    for variant, frame in variants:
        keyed = frame.merge(table[list(POINT_KEYS) + ["reliable"]], on=list(POINT_KEYS), how="left")
        for quantity, label in (("alpha", "α̂"), ("k", "k̂")):
            for subset, name in ((None, "all"), (keyed["reliable"].astype(bool), "reliable points")):
                agree, compared, fraction = agreement_fraction(keyed, quantity, subset)
                lines.append(f"| {label} ({name}, {variant}) | {compared} | {agree} | {_fmt(fraction)} | "
                             f"{_fmt(expected)} |")
    lines.append("\n## Crossover ω̂γ̂* (slope d ln α̂/d ln ω̂ = 1.25, reliable points, jackknife error)\n")
    lines.append("| P̂ | γ̂ | reliable ω̂ | end slopes | ω̂γ̂* | chain (exact lattice) | Kelvin–Voigt | status |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for r in crossover.itertuples():
        lines.append(f"| {r.pressure:g} | {r.gamma_hat:g} | {r.n_points} ({_fmt(r.omega_min)}–{_fmt(r.omega_max)}) | "
                     f"{_fmt(r.slope_first)} → {_fmt(r.slope_last)} | "
                     f"{_fmt(r.omega_gamma_star, r.omega_gamma_star_err)} | "
                     f"{_fmt(r.chain_omega_gamma_star, digits=4)} | {_fmt(r.continuum_omega_gamma_star, digits=5)} | "
                     f"{r.status} ({r.replicates_crossing}/{r.n_seeds} replicates cross) |")
    lines.append("\n## ξ̂ (1/α̂_typical, d_small) per point\n")
    gammas = sorted(table["gamma_hat"].unique())
    lines.append("| P̂ | ω̂ | " + " | ".join(f"ξ̂ γ̂={g:g}" for g in gammas) + " |")
    lines.append("|---|---|" + "---|" * len(gammas))
    for (p, w), sub in table.groupby(["pressure", "omega_hat"]):
        by_g = {r.gamma_hat: r for r in sub.itertuples()}
        cells = []
        for g in gammas:
            r = by_g.get(g)
            err = r.xi_hat * r.alpha_typical_err / r.alpha_typical if r is not None else math.nan
            cells.append(_fmt(r.xi_hat, err) if r is not None else "—")
        lines.append(f"| {p:g} | {w:g} | " + " | ".join(cells) + " |")
    low = extinction_at_smallest_damping(table)
    lines.append(f"\n## Extinction at the smallest γ̂ = {low['gamma_hat'].min():g}: ℓ̂ = 1/(2α̂), k̂ℓ̂ "
                 "(γ̂ → 0 intercept ℓ̂₀ where two γ̂ are reliable)\n")
    lines.append("| P̂ | ω̂ | reliable | ℓ̂ | k̂ℓ̂ | ℓ̂₀ (intercept) | k̂ℓ̂₀ |")
    lines.append("|---|---|---|---|---|---|---|")
    for r in low.itertuples():
        lines.append(f"| {r.pressure:g} | {r.omega_hat:g} | {'yes' if r.reliable else 'no'} | "
                     f"{_fmt(r.ell_smallest_gamma, r.ell_smallest_gamma_err)} | "
                     f"{_fmt(r.k_ell_smallest_gamma, r.k_ell_smallest_gamma_err)} | {_fmt(r.ell_hat)} | "
                     f"{_fmt(r.k_ell)} |")
    return "\n".join(lines) + "\n"
