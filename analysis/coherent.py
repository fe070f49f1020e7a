"""The ensemble-coherent wave: the configurational average ⟨Z(x)⟩ over packings (no LAMMPS).

One realisation's cross-section mean (``waves.slab_average: coherent``) is the projection of its
field on k_y = 0; below a channel's transverse cut-on the channel is quasi-1D and forward- and
back-scattered longitudinal waves pass straight through that projection.  Averaging the complex
lock-in amplitude over independent packings (seeds) as well removes them: what survives is the
coherent wave, whose decay is the extinction (absorption + scattering out of the coherent beam),
not the typical decay of one realisation (docs/waves.md, "The ensemble-coherent wave").

* :func:`slab_profile`: one packing's per-slab sums on fixed slab edges (count, x, Z, |Z|², ln|Z|);
* :func:`ensemble_profile`: the profiles of several packings combined slab by slab: the coherent
  field ⟨Z⟩ (grains of every seed pooled), the coherent intensity |⟨Z⟩|², the total ⟨|Z|²⟩, the
  incoherent remainder of the n-seed mean and the typical log-amplitude ⟨ln|Z|⟩;
* :func:`coherent_extent`: how far from the driven side the coherent intensity dominates that
  remainder, and :func:`tracked_phase`: how far its phase can be followed slab by slab (the fit
  window ends at the nearer of the two);
* :func:`ensemble_fit`, :func:`jackknife_ensemble_fit`, :func:`leave_one_out_fits`: the line fit of ⟨Z⟩
  (:func:`analysis.waves.fit_slabs`, one point per slab), its leave-one-seed-out errors and replicates;
* :func:`coherent_wave`: all of it for one (P̂, ω̂, γ̂): window, α̂, k̂, ĉ with jackknife errors (no
  floor), the typical decay rate and ξ̂, and the reliability of :func:`analysis.waves.reliability`;
* :func:`extinction`: the γ̂ → 0 limit of the coherent α̂ per (P̂, ω̂), the extinction length ℓ̂;
* :func:`point_reflection`: the absorbers' reflection, estimated per run and measured on the ensemble;
* :func:`coherent_table`: a sweep's ``waves_coherent.csv`` and its slab profiles from its runs' fields
  (:class:`Realisation`, made by ``grainsound.waves.summary``).

Units: κ = m_small = d_small = 1; x, ξ̂, ℓ̂ in d_small, α̂ and k̂ per d_small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from analysis.absorber import MAX_ECHO_AT_WINDOW, echo_at_window, ensemble_reflection
from analysis.chain_fit import line_fit
from analysis.waves import MAX_PHASE_STEP, SlabFit, fit_slabs, reliability

__all__ = ["SlabProfile", "slab_profile", "ensemble_profile", "coherent_extent", "ensemble_fit",
           "jackknife_ensemble_fit", "leave_one_out_fits", "jackknife", "CoherentWave", "coherent_wave",
           "extinction", "Realisation", "point_reflection", "coherent_table", "common_edges", "tracked_phase", "phase_extent", "POINT_KEYS",
           "COHERENT_DOMINANCE", "COHERENT_POOL_SLABS", "PHASE_MEMORY_SLABS", "MIN_JACKKNIFE_SEEDS", "WAVES_COHERENT_COLUMNS", "WAVES_COHERENT_PROFILE_COLUMNS"]

#: The window ends before the first slab from which the coherent intensity |⟨Z⟩|² of the next
#: ``COHERENT_POOL_SLABS`` slabs falls below this multiple of their incoherent remainder of the
#: n-seed mean (amplitude noise of the mean ≲ 1/√4 = 50 % per slab) ...
COHERENT_DOMINANCE = 4.0
#: ... pooled over this many slabs: the remainder is estimated from n seeds (2(n − 1) degrees of
#: freedom per slab: with 3 seeds a single slab overestimates it threefold once in 60), and one
#: unlucky slab must not end the window.
COHERENT_POOL_SLABS = 3
#: Fewest seeds for a leave-one-out error: with two, each leave-one-out mean is one packing.
MIN_JACKKNIFE_SEEDS = 3
#: :func:`tracked_phase` predicts each slab's phase from the secant slope of the previous this many
#: slabs: long enough that one noisy slab barely moves the prediction, short enough to follow a k̂
#: that drifts along the channel (near the driven wall).
PHASE_MEMORY_SLABS = 8


def _wrapped(angle: np.ndarray | float):
    """An angle (rad) brought into [−π, π)."""
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


def tracked_phase(x: np.ndarray, amplitude: np.ndarray, memory: int = PHASE_MEMORY_SLABS) -> tuple[np.ndarray, np.ndarray]:
    """Unwrap arg Z of one value per slab by following the wave along x.

    The phase of the first two slabs is unwrapped as usual (their step taken in [−π, π)); from then on
    each slab's phase is the one within π of what the wave predicts there, the last phase plus the
    secant slope of the previous ``memory`` slabs times the distance.  A fixed step rule (|Δφ| ≤ π/2
    between slabs) refuses a well-sampled short wave (k̂w = 2 rad between 1 d slabs is a step of
    2 rad with no ambiguity); the prediction's deviation is what measures the trust: the unwrapping
    is ambiguous only where noise moves a slab's phase by ~π from the prediction.

    Parameters
    ----------
    x : (S,) array
        Slab positions, ascending (d_small).
    amplitude : (S,) complex array
        One complex value per slab (e.g. the coherent field ⟨Z⟩).
    memory : int
        :data:`PHASE_MEMORY_SLABS`.

    Returns
    -------
    phase : (S,) array
        The unwrapped phase (rad).
    deviation : (S,) array
        |phase − predicted| per slab (rad; 0 for the first two, which have no prediction).
    """
    x = np.asarray(x, float)
    angle = np.angle(np.asarray(amplitude, complex))
    n = len(x)
    phase, deviation = np.zeros(n), np.zeros(n)
    if n == 0:
        return phase, deviation
    phase[0] = angle[0]
    if n > 1:
        phase[1] = phase[0] + _wrapped(angle[1] - angle[0])
    for i in range(2, n):
        lo = max(0, i - 1 - memory)
        slope = (phase[i - 1] - phase[lo]) / (x[i - 1] - x[lo])
        predicted = phase[i - 1] + slope * (x[i] - x[i - 1])
        step = float(_wrapped(angle[i] - predicted))
        phase[i] = predicted + step
        deviation[i] = abs(step)
    return phase, deviation


def phase_extent(x: np.ndarray, amplitude: np.ndarray, max_deviation: float = MAX_PHASE_STEP) -> int:
    """How many slabs, from the first, :func:`tracked_phase` follows within ``max_deviation`` of its prediction.

    The first slab whose phase is further than ``max_deviation`` (π/2: half-way to the ambiguity) from
    the wave's prediction ends the count: from there on noise can have moved the phase by a whole turn.
    """
    _, deviation = tracked_phase(x, amplitude)
    jumps = np.flatnonzero(deviation > max_deviation)
    return int(jumps[0]) if len(jumps) else len(deviation)


class SlabProfile(NamedTuple):
    """One packing's per-slab sums on fixed edges (sums, so that packings add before dividing).

    Attributes
    ----------
    count : (S,) int array
        Grains per slab.
    x_sum : (S,) array
        Σ x.
    u_sum : (S,) complex array
        Σ Z.
    intensity_sum : (S,) array
        Σ |Z|².
    log_sum : (S,) array
        Σ ln|Z| (grains with Z ≠ 0).
    """

    count: np.ndarray
    x_sum: np.ndarray
    u_sum: np.ndarray
    intensity_sum: np.ndarray
    log_sum: np.ndarray


def slab_profile(x: np.ndarray, amplitude: np.ndarray, mask: np.ndarray, edges: np.ndarray) -> SlabProfile:
    """Per-slab grain count and sums of x, Z, |Z|² and ln|Z| on fixed slab ``edges``.

    Parameters
    ----------
    x : (N,) array
        Grain x, measured from a common origin (e.g. the inner face of the driven wall), d_small.
    amplitude : (N,) complex array
        Complex x amplitudes Z.
    mask : (N,) bool array
        Grains to use (bulk, not rattlers); grains with a non-finite or zero Z are left out.
    edges : (S + 1,) array
        Slab edges, ascending.
    """
    x = np.asarray(x, float)
    z = np.asarray(amplitude, complex)
    edges = np.asarray(edges, float)
    use = np.asarray(mask, bool) & np.isfinite(z) & (np.abs(z) > 0) & (x >= edges[0]) & (x < edges[-1])
    index = np.searchsorted(edges, x[use], side="right") - 1
    n = len(edges) - 1
    zu = z[use]

    def total(weights):
        return np.bincount(index, weights=weights, minlength=n)

    return SlabProfile(np.bincount(index, minlength=n), total(x[use]), total(zu.real) + 1j * total(zu.imag),
                       total(np.abs(zu) ** 2), total(np.log(np.abs(zu))))


def ensemble_profile(profiles: list[SlabProfile]) -> dict:
    """The coherent field and the intensities of several packings' profiles (same edges), per slab.

    Only slabs with grains in every packing are kept.  Per kept slab, with c_s the count and Z̄_s
    the cross-section mean of packing s and w_s = c_s/Σc the pooled weights:

    * ``x``: the pooled mean x; ``amplitude``: ⟨Z⟩ = Σ_s c_s Z̄_s / Σ c_s (the coherent field);
    * ``coherent_intensity`` |⟨Z⟩|², ``total_intensity`` ⟨|Z|²⟩ over every grain of every packing;
    * ``incoherent_of_mean``: the variance of ⟨Z⟩ from packing to packing, Σw_s² · σ̂², with
      σ̂² = Σ w_s |Z̄_s − ⟨Z⟩|² / (1 − Σw_s²) the unbiased spread of the cross-section means (for
      equal counts (⟨|Z̄|²⟩ − |⟨Z⟩|²)/(n − 1)): the incoherent part an n-seed mean still carries;
      NaN for one packing;
    * ``log_amplitude_typical``: ⟨ln|Z|⟩ over every grain (the typical, not the mean, amplitude);
    * ``per_seed``: (n, S) the Z̄_s; ``index``: the kept slabs' indices into the edges.
    """
    count = np.array([p.count for p in profiles], float)
    present = (count > 0).all(axis=0)
    c = count[:, present]
    total = c.sum(axis=0)
    per_seed = np.array([p.u_sum for p in profiles])[:, present] / c
    weights = c / total
    mean = (weights * per_seed).sum(axis=0)
    w2 = (weights ** 2).sum(axis=0)
    n = len(profiles)
    with np.errstate(invalid="ignore", divide="ignore"):
        spread = (weights * np.abs(per_seed - mean) ** 2).sum(axis=0) / (1.0 - w2)
        incoherent = w2 * spread if n > 1 else np.full(len(mean), np.nan)
    return {"index": np.flatnonzero(present), "x": sum(p.x_sum for p in profiles)[present] / total,
            "amplitude": mean, "coherent_intensity": np.abs(mean) ** 2,
            "total_intensity": sum(p.intensity_sum for p in profiles)[present] / total,
            "incoherent_of_mean": incoherent,
            "log_amplitude_typical": sum(p.log_sum for p in profiles)[present] / total,
            "count": total.astype(int), "per_seed": per_seed, "n_seeds": n}


def coherent_extent(profile: dict, dominance: float = COHERENT_DOMINANCE, pool: int = COHERENT_POOL_SLABS) -> int:
    """How many slabs, from the driven side, the coherent intensity dominates.

    Returns the first slab ``m`` of :func:`ensemble_profile` from which the summed coherent intensity
    |⟨Z⟩|² of slabs m … m + ``pool`` − 1 (fewer at the end) is below ``dominance`` × their summed
    incoherent remainder of the mean; the number of slabs if there is none.  All of them for one
    packing (no remainder can be measured; such a point is never reliable, :func:`coherent_wave`).
    """
    coherent = profile["coherent_intensity"]
    n = len(coherent)
    if profile["n_seeds"] < 2:
        return n
    incoherent = profile["incoherent_of_mean"]
    for m in range(n):
        window = slice(m, min(m + pool, n))
        if coherent[window].sum() < dominance * incoherent[window].sum():
            return m
    return n


def _line_fit_slabs(xs: np.ndarray, values: np.ndarray, omega_hat: float, slab_width: float) -> SlabFit:
    """:func:`analysis.waves.fit_slabs` of one complex value per slab (coherent, no clipping).

    The values are first demodulated by the reference wave e^{ik̂_ref x}, k̂_ref the slope of their
    :func:`tracked_phase`, so that fit_slabs' own unwrapping and its ``max_phase_step`` see only the
    departure from that wave; k̂_ref is added back to k̂ and to the slabs' phases.
    """
    if len(xs) < 3:
        return SlabFit(n_slabs=len(xs), status=f"only {len(xs)} slabs")
    phase, _ = tracked_phase(xs, values)
    k_reference = float(line_fit(xs, phase)[0])
    carrier = np.exp(1j * k_reference * xs)
    # one point per slab: re-binning the slab means at their own spacing could merge two of them
    width = 0.5 * float(np.min(np.diff(xs)))
    fit = fit_slabs(xs, values / carrier, np.ones(len(xs), bool), slab_width=width, x_min=float(xs[0]) - 0.5 * width,
                    x_max=float(xs[-1]) + 0.5 * width, omega_hat=omega_hat, clip=0.0, average="coherent")
    if fit.status == "ok":
        fit.k_hat += k_reference
        fit.c_hat = omega_hat / fit.k_hat if omega_hat is not None and fit.k_hat != 0 else math.nan
        fit.c_hat_err = abs(fit.c_hat) * fit.k_hat_err / abs(fit.k_hat) if math.isfinite(fit.c_hat) else math.nan
        fit.slabs["phase"] = fit.slabs["phase"] + k_reference * fit.slabs["x"]
        fit.slabs["amplitude"] = fit.slabs["amplitude"] * np.exp(1j * k_reference * fit.slabs["x"])
    return fit


def ensemble_fit(profiles: list[SlabProfile], omega_hat: float, slab_width: float,
                 n_slabs: int | None = None) -> SlabFit:
    """Fit the ensemble coherent field ⟨Z⟩ of several :func:`slab_profile` results (same edges).

    ln|⟨Z⟩| and arg⟨Z⟩ of the first ``n_slabs`` kept slabs (default all) are line-fitted by
    :func:`analysis.waves.fit_slabs` (coherent, no clipping) with one point per slab.  The standard
    errors are the line fit's, from the residual scatter of the slab means; the incoherent field an
    n-seed mean still carries is correlated along x over ~1/α̂, so they are lower bounds — the
    resampled errors are :func:`jackknife_ensemble_fit`'s.
    """
    profile = ensemble_profile(profiles)
    end = len(profile["x"]) if n_slabs is None else n_slabs
    fit = _line_fit_slabs(profile["x"][:end], profile["amplitude"][:end], omega_hat, slab_width)
    fit.slabs["count"] = profile["count"][:end]
    return fit


def jackknife(values: np.ndarray) -> float:
    """Jackknife standard error √((n−1)/n Σ(θ_(i) − θ̄)²) of leave-one-out estimates θ_(i)."""
    values = np.asarray(values, float)
    n = len(values)
    return float(math.sqrt((n - 1) / n * np.sum((values - values.mean()) ** 2)))


def jackknife_ensemble_fit(profiles: list[SlabProfile], omega_hat: float, slab_width: float,
                           n_slabs: int | None = None) -> tuple[SlabFit, float, float]:
    """:func:`ensemble_fit` of all packings plus leave-one-out (jackknife) standard errors.

    Returns (fit, α̂ stderr, k̂ stderr), every fit over the same first ``n_slabs`` slabs.  The
    jackknife error measures how much the result depends on which packings were drawn: it includes
    the incoherent field that the line fit's own error treats as independent slab noise.  NaN for
    fewer than :data:`MIN_JACKKNIFE_SEEDS` packings.
    """
    full = ensemble_fit(profiles, omega_hat, slab_width, n_slabs)
    if len(profiles) < MIN_JACKKNIFE_SEEDS:
        return full, math.nan, math.nan
    subs = leave_one_out_fits(profiles, omega_hat, slab_width, n_slabs)
    return full, jackknife([s.alpha_hat for s in subs]), jackknife([s.k_hat for s in subs])


def leave_one_out_fits(profiles: list[SlabProfile], omega_hat: float, slab_width: float,
                       n_slabs: int | None = None) -> list[SlabFit]:
    """The :func:`ensemble_fit` of the packings without packing i, for each i, over the same first ``n_slabs``.

    The jackknife's replicates: :func:`jackknife_ensemble_fit` takes the errors of α̂ and k̂ from them,
    and a statistic of several points (``analysis.coherent_campaign``: the crossover of α̂(ω̂)) is
    recomputed on replicate i of every point to get its own jackknife error.
    """
    return [ensemble_fit(profiles[:i] + profiles[i + 1:], omega_hat, slab_width, n_slabs)
            for i in range(len(profiles))]


def _typical_rate(profile: dict) -> float:
    """−d⟨ln|Z|⟩/dx over every kept slab (the typical decay rate; NaN below 3 slabs)."""
    if len(profile["x"]) < 3:
        return math.nan
    return -line_fit(profile["x"], profile["log_amplitude_typical"])[0]


@dataclass
class CoherentWave:
    """The ensemble-coherent wave of one (P̂, ω̂, γ̂) and its typical decay.

    Attributes
    ----------
    n_seeds : int
        Packings averaged.
    alpha_hat, k_hat, c_hat : float
        Line fit of ln|⟨Z⟩| and arg⟨Z⟩ over the window (per d_small; ĉ = ω̂/k̂).
    alpha_hat_err, k_hat_err, c_hat_err : float
        Jackknife standard errors over seeds (NaN below :data:`MIN_JACKKNIFE_SEEDS`), never floored.
    alpha_hat_fit_err, k_hat_fit_err : float
        The line fit's own standard errors (lower bounds, for comparison).
    fit_x_min, fit_x_max : float
        The window: slab edges, from the common origin of the profiles.
    n_slabs : int
        Slabs in the window; the window is the first ``coherent_slabs`` of ``slabs_available`` kept slabs.
    window_end : str
        What ended the window: ``coherent intensity`` (no longer dominant, :func:`coherent_extent`),
        ``phase`` (no longer followed, :func:`phase_extent`) or ``common slabs`` (the seeds' shared range).
    max_phase_step : float
        Largest phase change between neighbouring slabs of the window once the fitted wave is taken
        out (rad; the unwrapping is trusted below π/2).
    alpha_typical, alpha_typical_err : float
        −d⟨ln|Z|⟩/dx over every kept slab and its jackknife error: the typical decay rate.
    xi_hat : float
        1/α̂_typical: in a quasi-1D channel at γ̂ → 0, the localisation length.
    reliable, reason : bool, str
        :func:`analysis.waves.reliability` with the jackknife errors; fewer seeds than the jackknife
        needs are never reliable.
    profile : dict
        :func:`ensemble_profile` of every kept slab, with ``edges_lo`` (each slab's lower edge).
    """

    n_seeds: int
    alpha_hat: float = math.nan
    alpha_hat_err: float = math.nan
    k_hat: float = math.nan
    k_hat_err: float = math.nan
    c_hat: float = math.nan
    c_hat_err: float = math.nan
    alpha_hat_fit_err: float = math.nan
    k_hat_fit_err: float = math.nan
    fit_x_min: float = math.nan
    fit_x_max: float = math.nan
    n_slabs: int = 0
    coherent_slabs: int = 0
    slabs_available: int = 0
    window_end: str = ""
    max_phase_step: float = math.nan
    alpha_typical: float = math.nan
    alpha_typical_err: float = math.nan
    xi_hat: float = math.nan
    reliable: bool = False
    reason: str = "not run"
    profile: dict = field(default_factory=dict)

    def scalars(self) -> dict:
        out = {key: value for key, value in self.__dict__.items() if key != "profile"}
        return out


def coherent_wave(profiles: list[SlabProfile], edges: np.ndarray, omega_hat: float,
                  dominance: float = COHERENT_DOMINANCE) -> CoherentWave:
    """The ensemble-coherent wave of several packings' :func:`slab_profile` on the same ``edges``.

    The window runs from the first kept slab to the last slab where the coherent intensity
    dominates the incoherent remainder of the n-seed mean (:func:`coherent_extent`) and the phase
    of ⟨Z⟩ is still followed within π/2 of the wave's prediction (:func:`phase_extent`); α̂, k̂ are the
    line fit of ⟨Z⟩ over it (:func:`ensemble_fit`), their errors the jackknife over seeds with the
    window held fixed (:func:`jackknife_ensemble_fit`).  The typical decay rate is fitted to
    ⟨ln|Z|⟩ over every kept slab (it goes on long after the coherent wave is lost), with its own
    jackknife error.  Reliability: :func:`analysis.waves.reliability` with the jackknife errors.

    Parameters
    ----------
    profiles : list of SlabProfile
        One per packing (seed), all on ``edges``.
    edges : (S + 1,) array
        The slab edges (d_small from the common origin).
    omega_hat : float
        Drive frequency, for ĉ.
    dominance : float
        :data:`COHERENT_DOMINANCE`.
    """
    edges = np.asarray(edges, float)
    n = len(profiles)
    out = CoherentWave(n_seeds=n)
    if n == 0:
        out.reason = "no seeds"
        return out
    profile = ensemble_profile(profiles)
    profile["edges_lo"] = edges[profile["index"]]
    out.profile = profile
    out.slabs_available = len(profile["x"])
    end = coherent_extent(profile, dominance)
    out.window_end = "coherent intensity" if end < out.slabs_available else "common slabs"
    followed = phase_extent(profile["x"][:end], profile["amplitude"][:end])
    if followed < end:
        end, out.window_end = followed, "phase"
    out.coherent_slabs = end
    slab_width = float(np.min(np.diff(edges)))
    fit, a_err, k_err = jackknife_ensemble_fit(profiles, omega_hat, slab_width, end)
    typical = _typical_rate(profile)
    if n >= MIN_JACKKNIFE_SEEDS:
        subs = [ensemble_profile(profiles[:i] + profiles[i + 1:]) for i in range(n)]
        out.alpha_typical_err = jackknife([_typical_rate(s) for s in subs])
    out.alpha_typical = typical
    out.xi_hat = 1.0 / typical if typical > 0 else math.nan
    if fit.status != "ok":
        out.n_slabs = fit.n_slabs
        out.reason = f"coherent window: {fit.status} (of {out.slabs_available} common slabs)"
        return out
    lo = profile["edges_lo"][:end]
    hi = edges[profile["index"][end - 1] + 1]
    out.alpha_hat, out.k_hat, out.c_hat = fit.alpha_hat, fit.k_hat, fit.c_hat
    out.alpha_hat_err, out.k_hat_err = a_err, k_err
    out.c_hat_err = abs(fit.c_hat) * k_err / abs(fit.k_hat) if fit.k_hat != 0 else math.nan
    out.alpha_hat_fit_err, out.k_hat_fit_err = fit.alpha_hat_err, fit.k_hat_err
    out.fit_x_min, out.fit_x_max = float(lo[0]), float(hi)
    out.n_slabs, out.max_phase_step = fit.n_slabs, fit.max_phase_step
    if n < MIN_JACKKNIFE_SEEDS:
        out.reason = f"{n} seeds: the jackknife error needs at least {MIN_JACKKNIFE_SEEDS}"
    else:
        out.reason = reliability(out.k_hat, k_err, out.alpha_hat, a_err, out.fit_x_max - out.fit_x_min,
                                 out.n_slabs, out.max_phase_step)
    out.reliable = out.reason == "ok"
    return out


def extinction(gamma_hat: np.ndarray, alpha_hat: np.ndarray, alpha_hat_err: np.ndarray) -> tuple[float, float]:
    """The γ̂ → 0 limit α̂₀ of the coherent α̂ at one (P̂, ω̂), and its standard error.

    Kelvin–Voigt absorption grows as γ̂ at ω̂γ̂ ≪ 1, so the coherent α̂(γ̂) = α̂₀ + bγ̂ to first
    order; α̂₀ is what scattering alone takes out of the coherent wave, the extinction length is
    ℓ̂ = 1/(2α̂₀) (the coherent *intensity* decays as e^{−x/ℓ̂}).  A weighted (1/σ²) line through the
    given points, its intercept α̂₀; with a single point at γ̂ = 0, that point.  NaN with fewer than
    two distinct γ̂ (and no γ̂ = 0 point) or non-finite errors.
    """
    g = np.asarray(gamma_hat, float)
    a = np.asarray(alpha_hat, float)
    e = np.asarray(alpha_hat_err, float)
    ok = np.isfinite(g) & np.isfinite(a) & np.isfinite(e) & (e > 0)
    g, a, e = g[ok], a[ok], e[ok]
    if len(g) and (g == 0).any() and len(np.unique(g)) == 1:
        return float(a.mean()), float(e.mean() / math.sqrt(len(e)))
    if len(np.unique(g)) < 2:
        return math.nan, math.nan
    w = 1.0 / e ** 2
    design = np.column_stack([np.ones_like(g), g])
    cov = np.linalg.inv(design.T @ (design * w[:, None]))
    intercept = float((cov @ (design.T @ (w * a)))[0])
    return intercept, float(math.sqrt(cov[0, 0]))


# ------------------------------------------------------------------------------ a sweep's table
#: Columns of a waves sweep's waves_coherent.csv, one row per (dimension, engine, P̂, ω̂, γ̂).
WAVES_COHERENT_COLUMNS = [
    "dimension", "engine", "pressure", "omega_hat", "gamma_hat", "omega_gamma", "n_seeds", "seeds",
    "alpha_hat", "alpha_hat_err", "k_hat", "k_hat_err", "c_hat", "c_hat_err", "alpha_hat_fit_err", "k_hat_fit_err",
    "fit_x_min", "fit_x_max", "n_slabs", "coherent_slabs", "slabs_available", "window_end", "reliable", "reason",
    "alpha_typical", "alpha_typical_err", "xi_hat", "alpha_scattering", "alpha_scattering_err", "ell_hat", "k_ell",
    "reflection_layer", "reflection_coherent", "reflection_coherent_err", "reflection_per_seed", "reflection_status",
]
#: Columns of waves_coherent_profiles.csv, one row per slab of every point.
WAVES_COHERENT_PROFILE_COLUMNS = [
    "dimension", "engine", "pressure", "omega_hat", "gamma_hat", "x_lo", "x", "count", "in_window",
    "amplitude_real", "amplitude_imag", "coherent_intensity", "total_intensity", "incoherent_of_mean",
    "log_amplitude_typical",
]
#: What a point of the table is keyed by.
POINT_KEYS = ("dimension", "engine", "pressure", "omega_hat", "gamma_hat")


@dataclass(frozen=True)
class Realisation:
    """One run's field for the ensemble: a packing (seed) at one (dimension, engine, P̂, ω̂, γ̂).

    Attributes
    ----------
    point : tuple
        (dimension, engine, P̂, ω̂, γ̂): the runs of one point are averaged together.
    seed : int
    x : (N,) array
        Initial x of every grain from the driven wall's inner face (d_small): packings differ in
        where their wall sits, so they share this origin.
    amplitude : (N,) complex array
        The lock-in (or solved) amplitude Z.
    mask : (N,) bool array
        Grains that may enter (bulk, not rattlers).
    x_start, x_end : float
        The run's own window limits from the same origin (clear of the driven wall; before the right
        wall, the absorber, the reflection and the unsteady or noisy far field).
    slab_width : float
        d_small.
    x_entrance : float
        The absorber's entrance from the same origin (NaN: no layer).
    layer_reflection : float
        The run's estimate of its layer's reflection (the exact effective-medium |R|).
    """

    point: tuple
    seed: int
    x: np.ndarray
    amplitude: np.ndarray
    mask: np.ndarray
    x_start: float
    x_end: float
    slab_width: float
    x_entrance: float = math.nan
    layer_reflection: float = math.nan


def point_reflection(runs: list[Realisation], wave: CoherentWave) -> dict:
    """The layer's reflection at one point: the runs' own estimate (the largest, ``reflection_layer``)
    and, measured, the coherent reflection of the ensemble in front of the layers
    (:func:`analysis.absorber.ensemble_reflection` at the coherent q = k̂ + iα̂, with its jackknife
    error and one packing's median reading, ``reflection_per_seed``).  Not measured where the
    coherent wave reaches the nearest entrance so weak that even total reflection would return less
    than ``MAX_ECHO_AT_WINDOW`` of it to the window's end (:func:`analysis.absorber.echo_at_window`)."""
    out = {"reflection_layer": max((r.layer_reflection for r in runs), default=math.nan),
           "reflection_coherent": math.nan, "reflection_coherent_err": math.nan, "reflection_per_seed": math.nan}
    entrances = [r.x_entrance for r in runs if math.isfinite(r.x_entrance)]
    if not entrances:
        return {**out, "reflection_status": "no layer"}
    if not (math.isfinite(wave.k_hat) and wave.k_hat > 0):
        return {**out, "reflection_status": "no coherent wave"}
    echo = echo_at_window(wave.alpha_hat, min(entrances), wave.fit_x_max)
    if echo < MAX_ECHO_AT_WINDOW:
        return {**out, "reflection_status": f"not measured: echo bound {echo:.1e} at the window's end"}
    measured = ensemble_reflection([(r.x - r.x_entrance, r.amplitude, r.mask) for r in runs
                                    if math.isfinite(r.x_entrance)],
                                   complex(wave.k_hat, max(wave.alpha_hat, 0.0)), runs[0].slab_width)
    return {**out, "reflection_coherent": measured.reflection, "reflection_coherent_err": measured.reflection_err,
            "reflection_per_seed": measured.per_seed_median, "reflection_status": measured.status}


def common_edges(runs: list[Realisation]) -> np.ndarray:
    """Slab edges of the runs' slab width from the largest ``x_start`` to the smallest ``x_end``.

    The window every seed of a point shares (d_small from the driven face); fewer than two edges
    when there is none.
    """
    width = runs[0].slab_width
    start, end = max(r.x_start for r in runs), min(r.x_end for r in runs)
    return start + width * np.arange(max(int(math.floor((end - start) / width + 1e-9)), 0) + 1)


def coherent_table(realisations: list[Realisation]):
    """The ensemble-coherent wave of every point of a sweep: (waves_coherent table, profiles table).

    Per point: slabs of the runs' slab width from the largest ``x_start`` to the smallest ``x_end``
    of its seeds (the window every seed shares), :func:`coherent_wave` on them; then, per
    (dimension, engine, P̂, ω̂), :func:`extinction` over the reliable γ̂ points: α̂₀ =
    ``alpha_scattering``, ℓ̂ = 1/(2α̂₀) (``ell_hat``) and k̂ℓ̂ (``k_ell``, k̂ of the smallest reliable
    γ̂), the same on every row of that (P̂, ω̂).
    """
    import pandas as pd

    groups: dict[tuple, list[Realisation]] = {}
    for r in realisations:
        groups.setdefault(tuple(r.point), []).append(r)
    rows, profile_rows = [], []
    for point in sorted(groups):
        runs = sorted(groups[point], key=lambda r: r.seed)
        edges = common_edges(runs)
        key = dict(zip(POINT_KEYS, point))
        if len(edges) < 2:
            start, end = max(r.x_start for r in runs), min(r.x_end for r in runs)
            wave = CoherentWave(n_seeds=len(runs), reason=f"no common window ([{start:.4g}, {end:.4g}))")
        else:
            profiles = [slab_profile(r.x, r.amplitude, r.mask, edges) for r in runs]
            wave = coherent_wave(profiles, edges, point[3])
        rows.append({**key, "omega_gamma": point[3] * point[4], "seeds": " ".join(str(r.seed) for r in runs),
                     **wave.scalars(), **point_reflection(runs, wave)})
        p = wave.profile
        for i in range(len(p.get("x", ()))):
            profile_rows.append({**key, "x_lo": p["edges_lo"][i], "x": p["x"][i], "count": p["count"][i],
                                 "in_window": i < wave.coherent_slabs, "amplitude_real": p["amplitude"][i].real,
                                 "amplitude_imag": p["amplitude"][i].imag,
                                 **{name: p[name][i] for name in ("coherent_intensity", "total_intensity",
                                                                  "incoherent_of_mean", "log_amplitude_typical")}})
    table = pd.DataFrame(rows)
    for name in ("alpha_scattering", "alpha_scattering_err", "ell_hat", "k_ell"):
        table[name] = math.nan
    if len(table):
        for _, group in table.groupby(["dimension", "engine", "pressure", "omega_hat"]):
            good = group[group["reliable"].astype(bool)]
            a0, a0_err = extinction(good["gamma_hat"], good["alpha_hat"], good["alpha_hat_err"])
            table.loc[group.index, ["alpha_scattering", "alpha_scattering_err"]] = [a0, a0_err]
            if a0 > 0:
                ell = 1.0 / (2.0 * a0)
                k_low = float(good.sort_values("gamma_hat")["k_hat"].iloc[0])
                table.loc[group.index, ["ell_hat", "k_ell"]] = [ell, k_low * ell]
    table = pd.DataFrame(table, columns=WAVES_COHERENT_COLUMNS)
    profiles = pd.DataFrame(profile_rows, columns=WAVES_COHERENT_PROFILE_COLUMNS)
    return table, profiles
