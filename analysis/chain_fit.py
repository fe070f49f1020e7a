"""Attenuation α̂ and wavenumber k̂ from a driven chain's displacement signal.

Two analyses, one results object (:class:`WaveFit`):

* :class:`ContinuousDriveFit` — lock-in amplitude Z_j of every grain over
  whole periods of the steady state; α̂ = −d ln|Z_j|/dj and
  k̂ = d arg Z_j/dj (unwrapped), both per spacing.
* :class:`PulseDriveFit` — α̂ from the decay of each grain's peak envelope
  (thesis §4.1.1), k̂ from the phase of each grain's spectrum at the carrier
  ω̂ (so the reported speed ĉ = ω̂/k̂ is the *phase* speed); the group speed
  from the peak arrival times is reported separately.

The fit window is read off the signal: it starts clear of the driven grain
and ends at the first grain that is below the noise floor, not yet steady
(transient front still passing), or could be reached by the far-end
reflection.  The class interface follows MDAnalysis' analysis classes:
``__init__`` stores inputs, ``run()`` computes and returns ``self``, results
are in ``.results``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from analysis.signals import ChainSignal, lockin_windows

__all__ = ["WaveFit", "ContinuousDriveFit", "PulseDriveFit", "fit_chain", "line_fit"]

#: Skip the driven grain and its neighbour (j = 0, 1).
FIRST_GRAIN = 2
#: Minimum grains in a fit window.
MIN_FIT_GRAINS = 5
#: Lock-in amplitude must exceed this many standard errors (noise floor).
MIN_SNR = 1.0e4
#: Two consecutive lock-in windows must agree to this relative difference (steady state).
MAX_UNSTEADINESS = 1.0e-3
#: Steady-state far-end reflection allowed relative to the outgoing wave.
MAX_REFLECTION = 1.0e-4
#: Pulse: fit the peak decay over at most this many e-folds.  A pulse of fractional bandwidth
#: σ_ω/ω loses its upper frequencies first; the peak-decay rate then drifts by ≈ 4α̂ j (σ_ω/ω)²
#: (≈1 % at 3 e-folds for the thesis's 5-cycle pulse, σ_ω/ω ≈ 0.053).
PULSE_MAX_EFOLDS = 3.0
#: Pulse: a grain is usable once its envelope has fallen below this fraction of its peak.
PULSE_PASSED = 1.0e-3


@dataclass
class WaveFit:
    """Results of one extraction.

    Attributes
    ----------
    k_hat, alpha_hat : float
        Wavenumber k̂ = k a and attenuation α̂ = α a per grain spacing (NaN if no fit).
    c_hat : float
        Phase speed ĉ = ω̂/k̂ = c/c₀.
    n_fit : int
        Grains in the fit window; ``j_first``, ``j_last`` its ends (0 = driven grain).
    k_residual, alpha_residual : float
        rms residual of the phase (rad) and log-amplitude line fits.
    k_stderr, alpha_stderr : float
        Standard errors of the fitted slopes.
    method : str
        ``"lockin"`` or ``"pulse"``.
    status : str
        ``"ok"`` or why no fit was possible.
    group_speed_hat : float
        Pulse only: dx/dt of the envelope peak in units of c₀ (NaN otherwise).
    alpha_hat_spectral : float
        Pulse only: α̂ from the spectral amplitude at ω̂ (NaN otherwise).
    profile : dict of ndarray
        Per grain: ``amplitude`` (|Z_j| or peak envelope), ``phase`` (unwrapped),
        ``used`` (bool mask), plus method-specific diagnostics.
    """

    k_hat: float = math.nan
    alpha_hat: float = math.nan
    c_hat: float = math.nan
    n_fit: int = 0
    j_first: int = -1
    j_last: int = -1
    k_residual: float = math.nan
    alpha_residual: float = math.nan
    k_stderr: float = math.nan
    alpha_stderr: float = math.nan
    method: str = ""
    status: str = "not run"
    group_speed_hat: float = math.nan
    alpha_hat_spectral: float = math.nan
    profile: dict = field(default_factory=dict)

    def scalars(self) -> dict:
        """All scalar fields, for tables."""
        out = asdict(self)
        out.pop("profile")
        return out


def line_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """Least-squares line y = a + b x: returns (b, a, rms residual, stderr of b)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    design = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ coef
    dof = max(len(x) - 2, 1)
    s2 = float(resid @ resid) / dof
    var_b = s2 / float(np.sum((x - x.mean()) ** 2))
    return float(coef[1]), float(coef[0]), float(np.sqrt(np.mean(resid**2))), float(np.sqrt(var_b))


def _contiguous_window(ok: np.ndarray, start: int) -> tuple[int, int]:
    """[start, end) of the run of True values beginning at ``start``."""
    end = start
    while end < len(ok) and ok[end]:
        end += 1
    return start, end


def _front_reach(time: float, gamma_hat: float) -> float:
    """Farthest grain any disturbance can reach in ``time``: the lattice light cone c₀t plus a
    generous diffusive spread 4√(2γ̂t) of the dashpot coupling (overdamped chains)."""
    return time + 4.0 * math.sqrt(2.0 * gamma_hat * time)


def _reflection_free(signal: ChainSignal, alpha_estimate: float) -> np.ndarray:
    """Grains whose record cannot contain the far-end reflection at a relevant level."""
    j = np.arange(signal.n_grains)
    last = signal.n_grains - 1
    never_returned = _front_reach(signal.duration, signal.gamma_hat) < 2 * last - j
    if math.isfinite(alpha_estimate) and alpha_estimate > 0:
        weak = np.exp(-2.0 * alpha_estimate * (last - j)) < MAX_REFLECTION
    else:
        weak = np.zeros_like(never_returned)
    return never_returned | weak


class _ChainFitBase:
    def __init__(self, signal: ChainSignal):
        self.signal = signal
        self.results = WaveFit()

    def run(self):
        self.results = self._compute()
        return self

    def _compute(self) -> WaveFit:  # pragma: no cover - abstract
        raise NotImplementedError

    def _fit_profile(self, amplitude, phase, ok, method, extra) -> WaveFit:
        j = np.arange(self.signal.n_grains)
        first, end = _contiguous_window(ok, FIRST_GRAIN)
        used = np.zeros_like(ok)
        used[first:end] = True
        profile = {"amplitude": np.abs(amplitude), "phase": phase, "used": used, **extra}
        if end - first < MIN_FIT_GRAINS:
            return WaveFit(method=method, n_fit=end - first, profile=profile,
                           status=f"only {end - first} usable grains (need {MIN_FIT_GRAINS})")
        jj = j[first:end]
        slope_a, _, res_a, err_a = line_fit(jj, np.log(np.abs(amplitude[first:end])))
        slope_k, _, res_k, err_k = line_fit(jj, phase[first:end])
        k_hat, alpha_hat = slope_k, -slope_a
        return WaveFit(k_hat=k_hat, alpha_hat=alpha_hat, c_hat=self.signal.omega_hat / k_hat,
                       n_fit=end - first, j_first=first, j_last=end - 1, k_residual=res_k,
                       alpha_residual=res_a, k_stderr=err_k, alpha_stderr=err_a, method=method,
                       status="ok", profile=profile)


class ContinuousDriveFit(_ChainFitBase):
    """Lock-in analysis of a continuously driven chain.

    The recorded window (whole periods at the end of the run) is split in two
    halves; a grain counts as steady when both halves give the same complex
    amplitude to ``MAX_UNSTEADINESS``, and as above the noise floor when its
    amplitude exceeds ``MIN_SNR`` standard errors of the lock-in fit.

    Parameters
    ----------
    signal : ChainSignal
        Must be sampled uniformly over an even number of whole drive periods.
    """

    def _compute(self) -> WaveFit:
        s = self.signal
        period = 2 * math.pi / s.omega_hat
        n_frames = len(s.time)
        # Use whole periods only: the frames span [t0, t0 + n·T]; drop the closing frame.
        n_periods = int(round((s.time[-1] - s.time[0]) / period))
        per_period = int(round((n_frames - 1) / max(n_periods, 1)))
        n_use = n_periods * per_period
        t, u = s.time[:n_use], s.displacement[:n_use]
        half = (n_periods // 2) * per_period
        full, first_half, second_half = lockin_windows(t, u, s.omega_hat, [slice(0, n_use), slice(0, half),
                                                                           slice(half, 2 * half)])
        z = full.amplitude
        with np.errstate(divide="ignore", invalid="ignore"):
            unsteady = np.abs(first_half.amplitude - second_half.amplitude) / np.abs(z)
            snr = np.abs(z) / (full.residual_rms * math.sqrt(2.0 / full.n_samples) + 1e-300)
        phase = np.unwrap(np.angle(z))
        steady = (unsteady < MAX_UNSTEADINESS) & (snr > MIN_SNR)
        extra = {"unsteadiness": unsteady, "snr": snr}
        fit = self._fit_profile(z, phase, steady, "lockin", extra)
        reflection_ok = _reflection_free(s, fit.alpha_hat)
        if not reflection_ok[fit.j_first:fit.j_last + 1].all() and fit.status == "ok":
            fit = self._fit_profile(z, phase, steady & reflection_ok, "lockin", extra)
        fit.profile["reflection_free"] = reflection_ok
        return fit


class PulseDriveFit(_ChainFitBase):
    """Analysis of a Gaussian-pulse drive.

    α̂ is the decay rate of the peak of each grain's envelope (analytic
    signal); k̂ is the slope of the phase of each grain's Fourier component at
    the carrier ω̂ over the whole record (the exact transfer function of the
    chain at ω̂ when the record holds the whole pulse); the group speed is the
    inverse slope of the envelope-peak arrival time.
    """

    def _compute(self) -> WaveFit:
        s = self.signal
        u = s.displacement - s.displacement[:1]
        from scipy.signal import hilbert  # here, not at import: scipy.signal costs ~1 s of every job's start-up

        envelope = np.abs(hilbert(u, axis=0))
        i_peak = np.argmax(envelope, axis=0)
        peak = envelope[i_peak, np.arange(s.n_grains)]
        # Parabolic refinement of the peak time and height from the neighbouring frames.
        dt = s.time[1] - s.time[0]
        inner = (i_peak > 0) & (i_peak < len(s.time) - 1)
        i0 = np.clip(i_peak, 1, len(s.time) - 2)
        cols = np.arange(s.n_grains)
        ym, y0, yp = envelope[i0 - 1, cols], envelope[i0, cols], envelope[i0 + 1, cols]
        denom = ym - 2 * y0 + yp
        with np.errstate(divide="ignore", invalid="ignore"):
            shift = np.where(inner & (denom < 0), 0.5 * (ym - yp) / denom, 0.0)
        t_peak = s.time[i0] + shift * dt
        peak = np.where(inner & (denom < 0), y0 - 0.25 * (ym - yp) * shift, peak)
        passed = envelope[-1] < PULSE_PASSED * peak
        weight = np.exp(1j * s.omega_hat * s.time)
        spectrum = (weight @ u) * dt
        phase = np.unwrap(np.angle(spectrum))
        with np.errstate(divide="ignore"):
            efolds = np.log(peak[FIRST_GRAIN] / peak)
        within = efolds <= PULSE_MAX_EFOLDS
        ok = passed & within & np.isfinite(peak) & (peak > 0) & _reflection_free(s, math.nan)
        extra = {"t_peak": t_peak, "spectral_amplitude": np.abs(spectrum), "passed": passed}
        fit = self._fit_profile(peak, phase, ok, "pulse", extra)
        if fit.status == "ok":
            jj = np.arange(fit.j_first, fit.j_last + 1)
            slope_t, *_ = line_fit(jj, t_peak[jj])
            fit.group_speed_hat = 1.0 / slope_t
            slope_s, *_ = line_fit(jj, np.log(np.abs(spectrum[jj])))
            fit.alpha_hat_spectral = -slope_s
        return fit


def fit_chain(signal: ChainSignal) -> WaveFit:
    """Run the analysis that matches ``signal.mode`` and return its :class:`WaveFit`."""
    cls = {"continuous": ContinuousDriveFit, "pulse": PulseDriveFit}[signal.mode]
    return cls(signal).run().results
