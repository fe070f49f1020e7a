"""Attenuation α̂ and wavenumber k̂ of a wave through a disordered packing (no LAMMPS).

Each grain's x-displacement gets a lock-in complex amplitude Z_i at ω̂ over whole periods
(:func:`analysis.signals.lockin`, u ≈ Re(Z e^{−iω̂t̂}) + drift, so a wave travelling to +x has
arg Z growing as k̂x and |Z| falling as e^{−α̂x}).  Grains are grouped in slabs along their
initial x; each slab gives the median of ln|Z| and a robust phase (the phase of the mean unit
phasor plus the median deviation from it), the slab phases are unwrapped along x, and straight
lines through the slabs give α̂ = −d ln|Z|/dx and k̂ = d arg Z/dx, per d_small, with standard
errors (:func:`fit_slabs`).  Slabs whose residual is far off the line (more than ``clip``
robust standard deviations) are dropped once and the line refitted.

:func:`fit_slabs` takes plain numpy arrays, so any solver that yields complex amplitudes at
initial positions (the LAMMPS runs here, a frequency-domain linear solve) uses the same fit.
:func:`fit_waves` chooses the window from the signal: clear of the driven wall's layer, before
the right wall, the absorber and the region the wall's reflection can have reached, and only
as far as the slabs are steady (two halves of the lock-in agree) and above the noise floor.
:func:`amplitude_modulation` measures the dominant spatial modulation of ln|Z| about its straight
decay (the thesis's Fig. 5.2): 2k̂ for a wave and its reflection, |k̂₁ − k̂₂| for two beating waves.

Units: κ = m_small = d_small = 1, ω̂ = ω√(m_small/κ), α̂ and k̂ per d_small, ĉ = ω̂/k̂.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import least_squares

from analysis.chain_fit import line_fit
from analysis.signals import lockin_windows

__all__ = ["SlabFit", "slab_medians", "fit_slabs", "WavesFit", "fit_waves", "fit_field", "reliability", "MIN_SLABS",
           "MAX_UNSTEADINESS", "MIN_SNR", "MAX_PHASE_STEP", "MAX_K_REL_ERR", "MAX_ALPHA_REL_ERR", "MIN_WAVELENGTHS",
           "MIN_DECAY_LENGTHS", "AmplitudeModulation", "amplitude_modulation",
           "wavenumber_spectrum"]

#: Fewest slabs in a fit window.
MIN_SLABS = 5
#: A slab is steady when the median over its grains of |Z_1 − Z_2|/|Z| of the two lock-in halves is below this.
MAX_UNSTEADINESS = 1.0e-3
#: A slab is above the noise floor when the median over its grains of |Z|/σ_Z exceeds this.
MIN_SNR = 1.0e3
#: Largest phase change between neighbouring slabs for which the unwrapping is trusted.
MAX_PHASE_STEP = math.pi / 2
#: A fit is reliable only if k̂ is known to this relative standard error ...
MAX_K_REL_ERR = 0.05
#: ... and α̂ to this one: measured, never floored, so a small α̂ needs a small error (:func:`reliability`).
MAX_ALPHA_REL_ERR = 0.10
#: ... and its window holds this many wavelengths 2π/k̂ or ``MIN_DECAY_LENGTHS`` decay lengths 1/α̂,
#: whichever is shorter (a strongly damped wave cannot show a wavelength before it has gone).
MIN_WAVELENGTHS = 1.0
MIN_DECAY_LENGTHS = 3.0


@dataclass
class SlabFit:
    """Line fits of slab medians of ln|Z| and the unwrapped phase against x.

    Attributes
    ----------
    k_hat, alpha_hat, c_hat : float
        Slopes d arg Z/dx and −d ln|Z|/dx (per d_small), ĉ = ω̂/k̂ (NaN without ω̂).
    k_hat_err, alpha_hat_err, c_hat_err : float
        Standard errors (ĉ's propagated from k̂'s).
    fit_x_min, fit_x_max : float
        Ends of the fitted slabs (slab edges).
    n_fit, n_slabs : int
        Grains and slabs in the fit (after clipping).
    k_residual, alpha_residual : float
        rms residual of the phase (rad) and of ln|Z| about their lines.
    max_phase_step : float
        Largest |Δ phase| between neighbouring slabs (rad), over all slabs (the unwrapping's).
    status : str
        ``ok`` or why no fit was made.
    slabs : dict of ndarray
        ``x`` (median x of each slab's grains), ``log_amplitude``, ``phase`` (unwrapped),
        ``count``, ``used`` (kept after clipping).
    """

    k_hat: float = math.nan
    k_hat_err: float = math.nan
    alpha_hat: float = math.nan
    alpha_hat_err: float = math.nan
    c_hat: float = math.nan
    c_hat_err: float = math.nan
    fit_x_min: float = math.nan
    fit_x_max: float = math.nan
    n_fit: int = 0
    n_slabs: int = 0
    k_residual: float = math.nan
    alpha_residual: float = math.nan
    max_phase_step: float = math.nan
    status: str = "not run"
    slabs: dict = field(default_factory=dict)

    def scalars(self) -> dict:
        out = asdict(self)
        out.pop("slabs")
        return out


def _slab_medians(values: np.ndarray, slab: np.ndarray, starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The median of ``values`` in each slab (``slab`` its sorted slab number per value, ``starts`` and
    ``counts`` each slab's run): one sort for all slabs, and the mean of the two middle values as
    ``np.median`` takes it (the same number to the last bit)."""
    ordered = values[np.lexsort((values, slab))]
    return (ordered[starts + (counts - 1) // 2] + ordered[starts + counts // 2]) / 2


def slab_medians(x: np.ndarray, amplitude_complex: np.ndarray, mask: np.ndarray, slab_width: float,
                 x_min: float, x_max: float, average: str = "median") -> dict:
    """Per slab [x_min + n w, x_min + (n+1) w) with at least one masked grain: its ln|Z| and phase.

    ``average="median"`` (robust; the LAMMPS runs' default): the median of ln|Z| and the phase of the
    mean unit phasor plus the median deviation from it, at the median x.  ``average="coherent"``:
    the cross-section mean Z̄ of the complex amplitudes (the coherent wave; the incoherent,
    scattered part averages out), ln|Z̄| and arg Z̄ at the mean x.  Either way the phases are
    unwrapped along x, and ``amplitude`` = exp(ln|Z| + i phase) per slab.
    """
    if average not in ("median", "coherent"):
        raise ValueError(f"average must be 'median' or 'coherent', got {average!r}")
    x = np.asarray(x, float)
    z = np.asarray(amplitude_complex, complex)
    ok = np.asarray(mask, bool) & np.isfinite(z) & (np.abs(z) > 0) & (x >= x_min) & (x < x_max)
    n_bins = max(int(math.ceil((x_max - x_min) / slab_width - 1e-9)), 0)
    index = np.floor((x - x_min) / slab_width).astype(int)
    # the slabs' members, grouped once (ascending grain index within a slab, as a boolean mask selects
    # them), instead of one mask over every grain per slab
    chosen = np.flatnonzero(ok & (index >= 0) & (index < n_bins))
    grouped = chosen[np.argsort(index[chosen], kind="stable")]
    bins, starts, counts = np.unique(index[grouped], return_index=True, return_counts=True)
    xs, la, ph, cnt, lo = [], [], [], [], []
    if average == "coherent":
        for b, start, count in zip(bins, starts, counts):
            members = grouped[start:start + count]
            mean = z[members].mean()
            if mean == 0:
                continue
            xs.append(float(np.mean(x[members])))
            la.append(math.log(abs(mean)))
            ph.append(float(np.angle(mean)))
            cnt.append(int(count))
            lo.append(x_min + b * slab_width)
    elif len(bins):
        zg = z[grouped]
        unit = zg / np.abs(zg)
        ref = np.array([np.angle(np.sum(unit[start:start + count])) for start, count in zip(starts, counts)])
        slab = np.repeat(np.arange(len(bins)), counts)
        dev = np.angle(zg * np.exp(-1j * ref[slab]))
        xs = _slab_medians(x[grouped], slab, starts, counts)
        la = _slab_medians(np.log(np.abs(zg)), slab, starts, counts)
        ph = ref + _slab_medians(dev, slab, starts, counts)
        cnt = counts.astype(int)
        lo = x_min + bins * slab_width
    phase = np.unwrap(np.asarray(ph, float)) if len(ph) else np.zeros(0)
    log_amplitude = np.asarray(la, float)
    return {"x": np.asarray(xs, float), "log_amplitude": log_amplitude, "phase": phase,
            "count": np.asarray(cnt, int), "x_lo": np.asarray(lo, float),
            "amplitude": np.exp(log_amplitude + 1j * phase)}


def fit_slabs(x, amplitude_complex, mask, slab_width: float = 1.0, x_min: float | None = None,
              x_max: float | None = None, omega_hat: float | None = None, clip: float = 5.0,
              average: str = "median") -> SlabFit:
    """Slab fit of ln|Z| and unwrapped arg Z against x: the one extraction of every engine.

    The LAMMPS wave runs, the linear solve (``analysis.linear_response``), the chain's linear
    engine and the ensemble fits of ``analysis.lr_physics`` all fit with this function, so their
    α̂ and k̂ are comparable by construction (see the module docstring).

    Parameters
    ----------
    x : (N,) array
        Initial x of every grain (d_small).
    amplitude_complex : (N,) complex array
        Z_i, u_i ≈ Re(Z_i e^{−iω̂t̂}).
    mask : (N,) bool array
        Grains that may enter (e.g. bulk non-rattlers).
    slab_width : float
        Slab width w (d_small); k̂w must stay below π/2 for the unwrapping (checked: ``max_phase_step``).
    x_min, x_max : float, optional
        Window (default: the masked grains' range).
    omega_hat : float, optional
        For ĉ = ω̂/k̂.
    clip : float
        Slabs off both lines by more than ``clip`` robust σ (1.4826 MAD) are dropped once (≥ 8 slabs);
        0 keeps every slab.
    average : str
        ``median`` (robust) or ``coherent`` (cross-section mean): see :func:`slab_medians`.
    """
    x = np.asarray(x, float)
    mask = np.asarray(mask, bool)
    if not mask.any():
        return SlabFit(status="no grains in the mask")
    x_min = float(x[mask].min()) if x_min is None else float(x_min)
    x_max = float(x[mask].max()) + 1e-12 if x_max is None else float(x_max)
    slabs = slab_medians(x, amplitude_complex, mask, slab_width, x_min, x_max, average)
    n = len(slabs["x"])
    used = np.ones(n, bool)
    slabs["used"] = used
    if n < 3:
        return SlabFit(n_slabs=n, status=f"only {n} slabs in [{x_min:.4g}, {x_max:.4g})", slabs=slabs)

    def lines(keep):
        xs = slabs["x"][keep]
        sa, ia, ra, ea = line_fit(xs, slabs["log_amplitude"][keep])
        sk, ik, rk, ek = line_fit(xs, slabs["phase"][keep])
        return sa, ia, ra, ea, sk, ik, rk, ek

    sa, ia, ra, ea, sk, ik, rk, ek = lines(used)
    if n >= 8 and clip > 0:
        res_a = slabs["log_amplitude"] - (ia + sa * slabs["x"])
        res_k = slabs["phase"] - (ik + sk * slabs["x"])
        keep = np.ones(n, bool)
        for res in (res_a, res_k):
            # robust σ, floored at 1e-6 (rad, or in ln|Z|) so that exact data are not clipped at round-off
            sigma = max(1.4826 * float(np.median(np.abs(res - np.median(res)))), 1.0e-6)
            keep &= np.abs(res - np.median(res)) <= clip * sigma
        if 3 <= keep.sum() < n:
            used = keep
            slabs["used"] = used
            sa, ia, ra, ea, sk, ik, rk, ek = lines(used)
    # the unwrapping ran over every slab, so its trust is judged on neighbouring slabs before clipping
    steps = np.abs(np.diff(slabs["phase"]))
    k_hat, alpha_hat = sk, -sa
    c_hat = omega_hat / k_hat if omega_hat is not None and k_hat != 0 else math.nan
    c_err = abs(c_hat) * ek / abs(k_hat) if math.isfinite(c_hat) else math.nan
    lo = slabs["x_lo"][used]
    return SlabFit(k_hat=k_hat, k_hat_err=ek, alpha_hat=alpha_hat, alpha_hat_err=ea, c_hat=c_hat, c_hat_err=c_err,
                   fit_x_min=float(lo.min()), fit_x_max=float(lo.max() + slab_width),
                   n_fit=int(slabs["count"][used].sum()), n_slabs=int(used.sum()), k_residual=rk,
                   alpha_residual=ra, max_phase_step=float(steps.max()) if len(steps) else 0.0, status="ok",
                   slabs=slabs)


@dataclass
class WavesFit:
    """A :class:`SlabFit` with the window chosen from the signal, per-grain profiles and reliability;
    ``absorber`` holds the absorber's measured reflection when there is one
    (:func:`analysis.absorber.with_measured_reflection`)."""

    fit: SlabFit
    reliable: bool
    reason: str
    window_limits: dict
    grains: dict
    absorber: dict = field(default_factory=dict)

    def scalars(self) -> dict:
        out = self.fit.scalars()
        out.update({"reliable": self.reliable, "reliability": self.reason})
        out.update(self.absorber)
        out.update({f"limit_{k}": v for k, v in self.window_limits.items()})
        return out


def _lockins(time: np.ndarray, u: np.ndarray, omega_hat: float):
    period = 2 * math.pi / omega_hat
    n_periods = int(round((time[-1] - time[0]) / period))
    per_period = int(round((len(time) - 1) / max(n_periods, 1)))
    n_use = n_periods * per_period
    t, u = time[:n_use], u[:n_use]
    half = (n_periods // 2) * per_period
    full, first, second = lockin_windows(t, u, omega_hat, [slice(0, n_use), slice(0, half), slice(half, 2 * half)])
    z = full.amplitude
    with np.errstate(divide="ignore", invalid="ignore"):
        unsteady = np.abs(first.amplitude - second.amplitude) / np.abs(z)
        snr = np.abs(z) / (full.residual_rms * math.sqrt(2.0 / full.n_samples) + 1e-300)
    return z, unsteady, snr


def fit_waves(time: np.ndarray, displacement: np.ndarray, x0: np.ndarray, bulk: np.ndarray, rattler: np.ndarray,
              omega_hat: float, *, x_left: float, x_right: float, d_max: float, slab_width: float = 1.0,
              wall_skip: float = 2.0, absorber_length: float = 0.0,
              reflection_free_length: float = math.inf, average: str = "median") -> WavesFit:
    """Lock-in, window from the signal, slab fit and reliability of one continuously driven run.

    Parameters
    ----------
    time : (n_frames,) array
        t̂ of the frames; whole periods plus the closing frame (as the decks record).
    displacement : (n_frames, N) array
        x-displacement of every grain.
    x0, bulk, rattler : (N,) arrays
        Initial x; bulk grains (not walls); rattlers (excluded).
    x_left, x_right : float
        Inner faces of the walls (largest left-wall x, smallest right-wall x).
    d_max : float
        Largest diameter: the fit starts ``wall_skip`` d_max from the driven face and ends two
        d_max before the right wall or the absorber.
    reflection_free_length : float
        Distance from the driven face that the right wall's reflection cannot have reached
        by the end of the record (the run's plan; ∞ with an absorber).
    average : str
        ``median`` or ``coherent`` slabs (:func:`slab_medians`).
    """
    z, unsteady, snr = _lockins(np.asarray(time, float), np.asarray(displacement, float), omega_hat)
    return fit_field(z, x0, bulk, rattler, omega_hat, x_left=x_left, x_right=x_right, d_max=d_max,
                     slab_width=slab_width, wall_skip=wall_skip, absorber_length=absorber_length,
                     reflection_free_length=reflection_free_length, unsteady=unsteady, snr=snr,
                     average=average)


def _first_bad_slab(x0: np.ndarray, use: np.ndarray, unsteady: np.ndarray, snr: np.ndarray, x_min: float,
                    x_hi: float, slab_width: float) -> int:
    """Index of the first slab [x_min + b w, x_min + (b+1) w) below ``x_hi`` whose grains' median
    unsteadiness is not below ``MAX_UNSTEADINESS`` or median SNR not above ``MIN_SNR`` (a NaN in the
    slab counts as bad: ``np.median`` would return NaN); slabs without grains pass; the slab count
    when none fails.  One sort for all slabs (:func:`_slab_medians`)."""
    n_bins = max(int(math.floor((x_hi - x_min) / slab_width)), 0)
    index = np.floor((x0 - x_min) / slab_width).astype(int)
    inside = use & (index >= 0) & (index < n_bins)
    slab = index[inside]
    if not len(slab):
        return n_bins
    present, counts = np.unique(slab, return_counts=True)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    u, r = unsteady[inside], snr[inside]
    good = (_slab_medians(u, slab, starts, counts) < MAX_UNSTEADINESS) & (_slab_medians(r, slab, starts, counts) > MIN_SNR)
    not_finite = np.bincount(slab, weights=(np.isnan(u) | np.isnan(r)).astype(float), minlength=n_bins)
    good &= not_finite[present] == 0
    bad = present[~good]
    return int(bad[0]) if len(bad) else n_bins


def fit_field(z: np.ndarray, x0: np.ndarray, bulk: np.ndarray, rattler: np.ndarray, omega_hat: float, *,
              x_left: float, x_right: float, d_max: float, slab_width: float = 1.0, wall_skip: float = 2.0,
              absorber_length: float = 0.0, reflection_free_length: float = math.inf,
              unsteady: np.ndarray | None = None, snr: np.ndarray | None = None,
              average: str = "median") -> WavesFit:
    """Window, slab fit and reliability of a complex x-amplitude field Z (any engine).

    :func:`fit_waves` passes the lock-in's unsteadiness and SNR per grain; a steady-state solve
    passes none (unsteadiness 0) and an SNR against its round-off.  Everything else, the window
    from the walls and the absorber, the slabs, the fit and the reliability criteria, is the same
    for both engines, so their α̂ and k̂ are comparable by construction.  ``average`` chooses the
    slabs' median or coherent (cross-section mean) amplitude and phase (:func:`slab_medians`); the
    window's steadiness and noise tests are per-grain medians either way.
    """
    z = np.asarray(z, complex)
    unsteady = np.zeros(len(z)) if unsteady is None else np.asarray(unsteady, float)
    snr = np.full(len(z), np.inf) if snr is None else np.asarray(snr, float)
    x0 = np.asarray(x0, float)
    base = np.asarray(bulk, bool) & ~np.asarray(rattler, bool) & np.isfinite(z)
    x_min = x_left + wall_skip * d_max
    limits = {"right_wall": x_right - 2.0 * d_max,
              "absorber": x_right - absorber_length - 2.0 * d_max if absorber_length > 0 else math.inf,
              "reflection": x_left + reflection_free_length}
    x_hi = min(limits.values())
    # steadiness and the noise floor, slab by slab from the driven side: the window ends before the first bad slab
    limits["steady"] = x_min + _first_bad_slab(x0, base, unsteady, snr, x_min, x_hi, slab_width) * slab_width
    x_max = min(x_hi, limits["steady"])
    grains = {"amplitude_real": z.real, "amplitude_imag": z.imag, "unsteadiness": unsteady, "snr": snr,
              "x0": x0, "used": base & (x0 >= x_min) & (x0 < x_max)}
    fit = fit_slabs(x0, z, base, slab_width, x_min, x_max, omega_hat=omega_hat, average=average)
    if fit.status != "ok":
        return WavesFit(fit, False, fit.status, limits, grains)
    reason = reliability(fit.k_hat, fit.k_hat_err, fit.alpha_hat, fit.alpha_hat_err, fit.fit_x_max - fit.fit_x_min,
                         fit.n_slabs, fit.max_phase_step)
    return WavesFit(fit, reason == "ok", reason, limits, grains)


def reliability(k_hat: float, k_hat_err: float, alpha_hat: float, alpha_hat_err: float, window_length: float,
                n_slabs: int, max_phase_step: float | None = None) -> str:
    """Why a fitted (k̂, α̂) is not reliable, or ``"ok"``: the one criterion of every fit.

    A point is reliable when it has at least :data:`MIN_SLABS` slabs, neighbouring slab phases
    differ by less than :data:`MAX_PHASE_STEP` (when given: the unwrapping is trusted), k̂ > 0 with
    a relative standard error of at most :data:`MAX_K_REL_ERR`, α̂ > 0 with one of at most
    :data:`MAX_ALPHA_REL_ERR` (no absolute floor: the error is measured, and a small α̂ needs a
    small error), and its window holds at least :data:`MIN_WAVELENGTHS` wavelengths 2π/k̂ or
    :data:`MIN_DECAY_LENGTHS` decay lengths 1/α̂, whichever is shorter.

    Parameters
    ----------
    k_hat, k_hat_err, alpha_hat, alpha_hat_err : float
        The fit and its standard errors (per d_small); the errors may come from the line fit or
        from resampling (:mod:`analysis.coherent`).
    window_length : float
        Length of the fitted window (d_small).
    n_slabs : int
        Slabs in the fit.
    max_phase_step : float, optional
        Largest phase change between neighbouring slabs (rad); None skips the test (a spectral fit).
    """
    if n_slabs < MIN_SLABS:
        return f"only {n_slabs} slabs (need {MIN_SLABS})"
    if max_phase_step is not None and not max_phase_step <= MAX_PHASE_STEP:
        return f"phase step {max_phase_step:.3g} rad between slabs > π/2 (slabs too wide for k̂)"
    if not (k_hat > 0 and k_hat_err <= MAX_K_REL_ERR * k_hat):
        return f"k̂ = {k_hat:.4g} ± {k_hat_err:.2g}: relative error above {MAX_K_REL_ERR:g}"
    if not (alpha_hat > 0 and alpha_hat_err <= MAX_ALPHA_REL_ERR * alpha_hat):
        return f"α̂ = {alpha_hat:.4g} ± {alpha_hat_err:.2g}: relative error above {MAX_ALPHA_REL_ERR:g}"
    needed = min(MIN_WAVELENGTHS * 2 * math.pi / k_hat, MIN_DECAY_LENGTHS / alpha_hat)
    if not window_length >= needed:
        return (f"window {window_length:.3g} d holds less than {MIN_WAVELENGTHS:g} wavelength (2π/k̂ = "
                f"{2 * math.pi / k_hat:.3g} d) and {MIN_DECAY_LENGTHS:g} decay lengths (1/α̂ = {1 / alpha_hat:.3g} d)")
    return "ok"


@dataclass(frozen=True)
class AmplitudeModulation:
    """The dominant spatial modulation of an amplitude profile about its exponential decay.

    The model fitted to y = ln|Z| over the window, ξ = x − x_ref:
    y = c₀ + c₁ξ + e^{βξ} [a cos k_m ξ + b sin k_m ξ] (β = 0 unless ``growth`` was fitted).
    A wave Z = e^{iq̂x} (q̂ = k̂ + iα̂) and its reflection r e^{iq̂(2L−x)} from a wall at x = L give
    ln|Z| = −α̂x + ln|1 + r e^{2iq̂(L−x)}|: k_m = 2k̂ and β = 2α̂ (the depth |r| e^{−2α̂(L−x)} grows
    towards the wall).  Two forward waves e^{iq̂₁x} + b e^{iq̂₂x} beat: k_m = |k̂₁ − k̂₂|, β = α̂₁ − α̂₂
    (the weaker one's decay relative to the stronger one's; the sign of β depends on which dominates).

    Attributes
    ----------
    wavenumber : float
        k_m, rad per d_small.
    wavenumber_err : float
        Its standard error from the least-squares covariance with the residual taken as white; the
        rest of a disordered profile (the scattered field) is correlated over a few d, so for a
        packing this is a lower bound and ``resolution`` the honest scale.
    resolution : float
        2π/X, X = ``x_max`` − ``x_min``: the window's Rayleigh resolution (lines closer than this are
        not separated; the Hann main lobe is ±2 resolutions wide).
    depth : float
        √(a² + b²): the modulation's amplitude in ln|Z| (nepers) at ``x_ref``: |Z| swings by the
        factor e^{±depth} about its decay there.
    growth, growth_err : float
        β (per d_small) and its standard error (0, NaN when not fitted).
    slope : float
        c₁ (per d_small): −α̂ of the decay, fitted together with the sinusoid.
    x_ref, x_min, x_max : float
        Window centre and ends (d_small).
    residual_rms : float
        rms of y about the straight line alone (before the sinusoid).
    explained : float
        Fraction of that detrended variance the sinusoid removes (1: a pure modulation; ~0: none).
    peak_wavenumber : float
        Maximum of the periodogram (the refinement's start, on the grid).
    peak_to_median : float
        ρ: that maximum over the periodogram's median in the band.
    false_alarm : float
        Probability that white noise gives a maximum this far above its median somewhere in the band:
        1 − (1 − 2^{−ρ²})^M, M = band / resolution independent bins, each a Rayleigh-distributed
        amplitude (median s√(2 ln 2)); on white noise 1.5 % of profiles fall below 0.01 and 10 % below
        0.05 (the Hann window's correlated bins).  A red background (a scattered field correlated over
        a few d) lifts the low-k end above the median, so a small value is necessary for a line, not
        sufficient: the line's dependence on the physics (ω̂, an absorber) decides.
    periodogram_k, periodogram : arrays
        Grid of k (spacing resolution / ``pad``) and the Hann-windowed amplitude periodogram of the
        line-detrended y, scaled so that a sinusoid of amplitude a on a uniform grid peaks at ≈ a.
    n_points : int
    """

    wavenumber: float
    wavenumber_err: float
    resolution: float
    depth: float
    growth: float
    growth_err: float
    slope: float
    x_ref: float
    x_min: float
    x_max: float
    residual_rms: float
    explained: float
    peak_wavenumber: float
    peak_to_median: float
    false_alarm: float
    periodogram_k: np.ndarray
    periodogram: np.ndarray
    n_points: int

    def depth_at(self, x) -> np.ndarray:
        """The modulation's amplitude in ln|Z| at x: depth · e^{β(x − x_ref)}."""
        return self.depth * np.exp(self.growth * (np.asarray(x, float) - self.x_ref))

    def scalars(self) -> dict:
        out = asdict(self)
        out.pop("periodogram_k")
        out.pop("periodogram")
        return out


def amplitude_modulation(x, amplitude, k_min: float | None = None, k_max: float | None = None, pad: int = 8,
                         growth: bool = True) -> AmplitudeModulation:
    """The dominant modulation wavenumber of ln|Z(x)| about a straight decay (:class:`AmplitudeModulation`).

    1. y = ln|Z| is detrended by a least-squares line in x;
    2. the Hann-windowed amplitude periodogram P(k) = 2|Σ_j w_j r_j e^{−ikx_j}| / Σ_j w_j of the
       residual r, zero-padded (k on a grid ``pad`` times finer than the resolution 2π/X), gives the
       strongest line in [``k_min``, ``k_max``];
    3. from there y = c₀ + c₁ξ + e^{βξ}(a cos kξ + b sin kξ) is fitted by least squares (c₀, c₁, a,
       b eliminated: variable projection; k kept within one resolution of the peak, |β| ≤ 20/X), so
       k is not limited to the grid and the decay line is refitted with the sinusoid.

    Parameters
    ----------
    x : (n,) array
        Positions (d_small), e.g. slab centres or grains' initial x; any order, not necessarily uniform.
    amplitude : (n,) array
        |Z| or complex Z at x (only the modulus is used); must be non-zero.
    k_min, k_max : float, optional
        Search band (rad per d_small).  Default: 2 resolutions (below, the line and the window take
        the line apart) to the Nyquist wavenumber π/Δx of the median spacing.
    pad : int
        Grid refinement of the periodogram (it interpolates the line shape, it adds no resolution).
    growth : bool
        Fit the depth's exponential change β (a reflection's depth grows as e^{2α̂x}); False: β = 0.

    Returns
    -------
    AmplitudeModulation
    """
    x = np.asarray(x, float)
    z = np.abs(np.asarray(amplitude))
    if x.shape != z.shape or x.ndim != 1:
        raise ValueError("x and amplitude must be 1D arrays of the same length")
    if len(x) < 16:
        raise ValueError(f"need at least 16 points for a modulation, got {len(x)}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z)) and np.all(z > 0)):
        raise ValueError("x must be finite and |Z| finite and positive")
    order = np.argsort(x)
    x, y = x[order], np.log(z[order])
    x_min, x_max = float(x[0]), float(x[-1])
    length = x_max - x_min
    resolution = 2.0 * math.pi / length
    x_ref = 0.5 * (x_min + x_max)
    xi = x - x_ref
    k_lo = 2.0 * resolution if k_min is None else float(k_min)
    k_hi = math.pi / float(np.median(np.diff(x))) if k_max is None else float(k_max)
    if not 0 < k_lo < k_hi:
        raise ValueError(f"empty search band [{k_lo:.4g}, {k_hi:.4g}] (resolution {resolution:.4g})")
    slope, intercept, _, _ = line_fit(xi, y)
    detrended = y - intercept - slope * xi
    residual_rms = float(np.sqrt(np.mean(detrended**2)))
    window = np.sin(math.pi * (x - x_min) / length) ** 2  # Hann over the window
    ks = np.arange(k_lo, k_hi + 0.5 * resolution / pad, resolution / pad)
    periodogram = 2.0 * np.abs(np.exp(-1j * np.outer(ks, xi)) @ (window * detrended)) / window.sum()
    peak = float(ks[int(np.argmax(periodogram))])
    rho = float(periodogram.max() / np.median(periodogram))
    n_bins = max((k_hi - k_lo) / resolution, 1.0)
    false_alarm = float(-np.expm1(n_bins * np.log1p(-2.0 ** (-rho * rho))))

    def design(k, beta):
        env = np.exp(beta * xi)
        return np.column_stack([np.ones_like(xi), xi, env * np.cos(k * xi), env * np.sin(k * xi)])

    def residual(p):
        a = design(p[0], p[1] if growth else 0.0)
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        return a @ coef - y

    beta_max = 20.0 / length
    lower = [max(peak - resolution, 0.5 * k_lo), -beta_max]
    upper = [peak + resolution, beta_max]
    start = [peak, 0.0]
    n_par = 2 if growth else 1
    sol = least_squares(residual, start[:n_par],
                        bounds=(lower[:n_par], upper[:n_par]), x_scale=[resolution, 1.0 / length][:n_par],
                        xtol=1e-14, ftol=1e-14, gtol=1e-14)
    k_fit = float(sol.x[0])
    beta = float(sol.x[1]) if growth else 0.0
    coef, *_ = np.linalg.lstsq(design(k_fit, beta), y, rcond=None)
    rss = float(sol.fun @ sol.fun)
    dof = max(len(x) - 4 - n_par, 1)
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * rss / dof
        errs = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        errs = np.full(n_par, math.nan)
    # the variance the sinusoid removes, against the line alone
    explained = 1.0 - rss / float(detrended @ detrended) if residual_rms > 0 else 0.0
    return AmplitudeModulation(wavenumber=k_fit, wavenumber_err=float(errs[0]), resolution=resolution,
                               depth=float(math.hypot(coef[2], coef[3])), growth=beta,
                               growth_err=float(errs[1]) if growth else math.nan, slope=float(coef[1]),
                               x_ref=x_ref, x_min=x_min, x_max=x_max, residual_rms=residual_rms,
                               explained=float(explained), peak_wavenumber=peak, peak_to_median=rho,
                               false_alarm=false_alarm, periodogram_k=ks,
                               periodogram=periodogram, n_points=len(x))


def wavenumber_spectrum(x, amplitude_complex, k, alpha_hat: float = 0.0, x_ref: float = 0.0) -> np.ndarray:
    """|(1/n) Σ_j Z_j e^{α̂(x_j − x_ref)} e^{−ik(x_j − x_ref)}| on the wavenumbers ``k``: the spatial spectrum
    of a complex field along x with its decay e^{−α̂x} taken out.

    A forward wave Z = e^{i(k̂ + iα̂)x} peaks at k = k̂, a backward one (a reflection) at −k̂; grains
    carry the field at their own x (non-uniform sampling, so this is a direct sum, not an FFT).
    The peak's width is the window's resolution 2π/X.

    Parameters
    ----------
    x : (n,) array
        Positions (d_small).
    amplitude_complex : (n,) complex array
        Z at x, u ≈ Re(Z e^{−iω̂t̂}).
    k : (m,) array
        Wavenumbers (rad per d_small), of either sign.
    alpha_hat, x_ref : float
        Decay to compensate (per d_small) and the position where the compensation is 1.
    """
    xr = np.asarray(x, float) - x_ref
    z = np.asarray(amplitude_complex, complex) * np.exp(alpha_hat * xr)
    return np.abs(np.exp(-1j * np.outer(np.asarray(k, float), xr)) @ z) / len(xr)
