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

Units: κ = m_small = d_small = 1, ω̂ = ω√(m_small/κ), α̂ and k̂ per d_small, ĉ = ω̂/k̂.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from analysis.chain_fit import line_fit
from analysis.signals import lockin_windows

__all__ = ["SlabFit", "slab_medians", "fit_slabs", "WavesFit", "fit_waves", "fit_field", "reliability", "MIN_SLABS",
           "MAX_UNSTEADINESS", "MIN_SNR", "MAX_PHASE_STEP", "MAX_K_REL_ERR", "MAX_ALPHA_REL_ERR", "MIN_WAVELENGTHS",
           "MIN_DECAY_LENGTHS"]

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
    n_bins = max(int(math.floor((x_hi - x_min) / slab_width)), 0)
    index = np.floor((x0 - x_min) / slab_width).astype(int)
    x_steady = x_min
    for b in range(n_bins):
        members = base & (index == b)
        if not members.any():
            x_steady = x_min + (b + 1) * slab_width
            continue
        if np.median(unsteady[members]) < MAX_UNSTEADINESS and np.median(snr[members]) > MIN_SNR:
            x_steady = x_min + (b + 1) * slab_width
        else:
            break
    limits["steady"] = x_steady
    x_max = min(x_hi, x_steady)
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
