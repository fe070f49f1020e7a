"""Broadband q̂(ω̂) = k̂ + iα̂ from one pulse run: spectral ratios between positions along x.

A linear medium driven at its left end by a pulse u₀(t̂) answers at a position x with
U(x, ω̂) = H(x, ω̂) U₀(ω̂), and for a wave travelling to +x, H(x₂)/H(x₁) = exp(i q̂ (x₂ − x₁)).
So from the spectra U(x_r, ω̂) of one record at several positions x_r (grains of a chain,
slab-averaged displacements of a packing),

    α̂(ω̂) = −d ln|U(x, ω̂)|/dx,      k̂(ω̂) = d arg U(x, ω̂)/dx   (arg unwrapped along x),

each a straight line through the positions at every frequency of the band (:func:`spectral_ratio`).
On the chain this is exact: the semi-infinite lattice driven at grain 0 responds with
U_j = U₀ e^{iq̂j} at every grain (the time-discrete lattice of LAMMPS with its own
:func:`analysis.theory.q_hat_lattice_verlet`), as long as the record holds the whole response
of each receiver and none of the far-end reflection.

Sign convention (as :mod:`analysis.signals`): U(ω̂) = ∫ u(t̂) e^{+iω̂t̂} dt̂, so u = Re(Z e^{−iω̂t̂})
and a wave e^{i(q̂x − ω̂t̂)} has arg U growing as k̂x.

The window and the band (all read off the record, per receiver and per frequency):

* **reflection**: each receiver's record ends at ``window_end[r]``, chosen by the caller so that
  no reflection can have reached it (:func:`light_cone_window_end`: the far end at distance L
  sends it back along 2L − x_r, at most at the signal speed plus a diffusive spread of the
  dashpots);
* **taper**: the last ``taper`` fraction of each window is a half-cosine, so that a residue
  at the window end leaks little into the spectrum;
* **truncation**: the spectrum is computed a second time with the window ending one taper
  length earlier; where the two differ by more than ``max_truncation`` (relative), the
  receiver's response at that frequency had not passed (it arrives late, at a low group speed,
  or rings long), and the receiver is dropped there;
* **noise**: a receiver is used at ω̂ only where |U| exceeds ``min_snr`` times its noise floor,
  the median |U| over the top half of the frequency axis (float64 round-off of the positions;
  a pulse has no content there), and ``min_dynamic_range`` of its own spectral peak (the
  round-off of a long MD run is red, larger at low ω̂ than at the top of the axis);
* **receivers**: at each ω̂ the fit uses the receivers from the first one outward up to the
  first that fails (the far ones fall below the noise first), and needs ``min_receivers``;
  the phase is unwrapped along x from neighbour ratios, trusted while every step is below
  ``max_phase_step``;
* **certainty**: k̂ and α̂ must each be known to ``max_rel_err`` (relative standard error).

Uncertainties per frequency: the larger of the line fit's standard error from its residuals
(the scatter of a disordered medium) and the propagated noise and truncation estimates.

Units: ω̂ = ω√(m/κ), t̂ = t√(κ/m); x in the unit the caller uses (grain spacings for the chain,
so q̂ is per spacing as in :mod:`analysis.theory`; d_small for packings).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from analysis.waves import SlabFit, WavesFit, reliability

__all__ = ["SpectralRatioFit", "spectral_ratio", "chain_spectral_ratio", "packing_spectral_ratio", "fit_pulse_waves",
           "PACKING_MAX_REL_ERR", "light_cone_window_end", "slab_series",
           "MIN_SNR", "MIN_DYNAMIC_RANGE", "MAX_TRUNCATION", "TAPER", "PAD", "MIN_RECEIVERS", "MAX_PHASE_STEP",
           "MAX_REL_ERR"]

#: A receiver's spectral amplitude must exceed this many times its noise floor.
MIN_SNR = 1.0e3
#: ... and this fraction of its own spectral peak.
MIN_DYNAMIC_RANGE = 1.0e-6
#: Largest relative change of a spectrum when the window ends one taper length earlier.
MAX_TRUNCATION = 1.0e-4
#: Half-cosine taper at the window end, as a fraction of the window.
TAPER = 0.1
#: Zero padding: the FFT length is at least PAD × the record (a fine, smooth frequency grid).
PAD = 4
#: Fewest receivers at a frequency (3: the line fit has a residual, so an uncertainty).
MIN_RECEIVERS = 3
#: Largest phase change between neighbouring receivers trusted in the unwrapping (rad).
MAX_PHASE_STEP = 0.75 * math.pi
#: A frequency is in the band only if k̂ and α̂ are known to this relative standard error (0.5 %:
#: four standard errors inside the chain's 2 % validation target).
MAX_REL_ERR = 5.0e-3


@dataclass
class SpectralRatioFit:
    """q̂(ω̂) = k̂ + iα̂ on a frequency grid, with its band and uncertainties.

    Attributes
    ----------
    omega_hat : (n_ω,) array
        Frequencies ω̂.
    k_hat, alpha_hat : (n_ω,) arrays
        Wavenumber and attenuation per unit of ``positions`` (NaN outside the band).
    k_hat_err, alpha_hat_err : (n_ω,) arrays
        Standard errors: the larger of the residual-based and the propagated one.
    band : (n_ω,) bool array
        Frequencies with at least ``min_receivers`` usable receivers and a trusted unwrapping.
    n_receivers : (n_ω,) int array
        Receivers used at each frequency (a prefix of the receiver list).
    reason : (n_ω,) str array
        Why a frequency is outside the band (``ok`` inside): ``amplitude`` (too few receivers above
        the noise floor), ``truncation`` (the response had not passed within the window),
        ``phase step``, ``uncertain`` (k̂ or α̂ not known to ``max_rel_err``).
    spectrum : (n_ω, n_r) complex array
        U(x_r, ω̂) of the tapered windows.
    noise : (n_r,) array
        Noise floor of each receiver's |U|.
    positions : (n_r,) array
    window_end : (n_r,) array
        Where each receiver's window ends (t̂).
    """

    omega_hat: np.ndarray
    k_hat: np.ndarray
    alpha_hat: np.ndarray
    k_hat_err: np.ndarray
    alpha_hat_err: np.ndarray
    band: np.ndarray
    n_receivers: np.ndarray
    reason: np.ndarray
    spectrum: np.ndarray = field(repr=False)
    noise: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    window_end: np.ndarray = field(repr=False)

    @property
    def q_hat(self) -> np.ndarray:
        """k̂ + iα̂ (NaN outside the band)."""
        return self.k_hat + 1j * self.alpha_hat

    def band_edges(self) -> tuple[float, float]:
        """Lowest and highest ω̂ of the longest contiguous run of the band (NaN if empty)."""
        edges = np.flatnonzero(np.diff(np.concatenate([[0], self.band.astype(int), [0]])))
        if len(edges) == 0:
            return math.nan, math.nan
        starts, ends = edges[0::2], edges[1::2]
        i = int(np.argmax(ends - starts))
        return float(self.omega_hat[starts[i]]), float(self.omega_hat[ends[i] - 1])

    def at(self, omega_hat) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(k̂, α̂, k̂_err, α̂_err) linearly interpolated at ``omega_hat`` (NaN where a neighbouring
        grid point is outside the band)."""
        w = np.atleast_1d(np.asarray(omega_hat, float))
        i = np.clip(np.searchsorted(self.omega_hat, w) - 1, 0, len(self.omega_hat) - 2)
        f = (w - self.omega_hat[i]) / (self.omega_hat[i + 1] - self.omega_hat[i])
        inside = self.band[i] & self.band[i + 1] & (f >= 0) & (f <= 1)
        out = []
        for a in (self.k_hat, self.alpha_hat, self.k_hat_err, self.alpha_hat_err):
            v = (1 - f) * a[i] + f * a[i + 1]
            out.append(np.where(inside, v, np.nan))
        return tuple(out)


def light_cone_window_end(positions, reflector: float, speed: float = 1.0, gamma_hat: float = 0.0,
                          source: float = 0.0) -> np.ndarray:
    """Latest t̂ at which no reflection from ``reflector`` can have reached each position.

    A disturbance leaves the source at t̂ = 0 and reaches the reflector and back to x_r along
    the path D_r = (reflector − source) + (reflector − x_r).  It travels at most at ``speed``
    (the chain: one spacing per time unit, its largest group speed c₀) plus a diffusive spread
    4√(2γ̂t̂) of the dashpot coupling (as :func:`analysis.chain_fit._front_reach`), so the window
    ends at the t̂ where speed·t̂ + 4√(2γ̂t̂) = D_r.
    """
    x = np.asarray(positions, float)
    d = (reflector - source) + (reflector - x)
    b = 4.0 * math.sqrt(2.0 * gamma_hat)
    # speed·s² + b·s − d = 0 for s = √t̂
    s = (-b + np.sqrt(b * b + 4.0 * speed * np.maximum(d, 0.0))) / (2.0 * speed)
    return s * s


def slab_series(displacement: np.ndarray, x0: np.ndarray, mask: np.ndarray, slab_width: float, x_min: float,
                x_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Slab-averaged x-displacement series of a packing (the coherent wave's receivers).

    The slabs are those of :func:`analysis.waves.slab_medians` (``average="coherent"``):
    [x_min + n w, x_min + (n+1) w) with at least one masked grain, averaged over their grains at
    the mean x of the members.  By linearity the spectrum of a slab's mean series is the coherent
    mean of its grains' spectra, the quantity the linear solve's coherent slab fit uses.

    Returns
    -------
    series : (n_frames, n_slabs) array
    x : (n_slabs,) array
        Mean initial x of each slab's grains.
    count : (n_slabs,) int array
    x_lo : (n_slabs,) array
        Lower edge of each slab.
    """
    u = np.asarray(displacement, float)
    x0 = np.asarray(x0, float)
    ok = np.asarray(mask, bool) & (x0 >= x_min) & (x0 < x_max)
    index = np.floor((x0 - x_min) / slab_width).astype(int)
    n_bins = max(int(math.ceil((x_max - x_min) / slab_width - 1e-9)), 0)
    cols, xs, counts, lo = [], [], [], []
    for b in range(n_bins):
        members = ok & (index == b)
        if members.any():
            cols.append(u[:, members].mean(axis=1))
            xs.append(float(x0[members].mean()))
            counts.append(int(members.sum()))
            lo.append(x_min + b * slab_width)
    series = np.column_stack(cols) if cols else np.zeros((len(u), 0))
    return series, np.asarray(xs, float), np.asarray(counts, int), np.asarray(lo, float)


def _taper_windows(time: np.ndarray, end: np.ndarray, taper: float) -> np.ndarray:
    """(n_frames, n_r) windows: 1 up to end − taper·end', half-cosine to 0 at end (end' = end − t₀)."""
    t0 = time[0]
    length = np.maximum(end - t0, 0.0)
    width = np.maximum(taper * length, time[1] - time[0])
    s = (time[:, None] - (end - width)[None, :]) / width[None, :]
    return np.where(s <= 0, 1.0, np.where(s >= 1, 0.0, 0.5 * (1.0 + np.cos(np.pi * np.clip(s, 0, 1)))))


def _spectra(u: np.ndarray, time: np.ndarray, omega: np.ndarray | None, n_fft: int):
    """U(ω̂) = Σ u e^{iω̂t̂} Δt̂ on the FFT grid (omega None) or at the given ω̂."""
    dt = time[1] - time[0]
    if omega is None:
        spec = np.conj(np.fft.rfft(u, n=n_fft, axis=0)) * dt
        w = 2.0 * np.pi * np.fft.rfftfreq(n_fft, dt)
        return w, spec * np.exp(1j * w * time[0])[:, None]
    return omega, (np.exp(1j * np.outer(omega, time)) @ u) * dt


def _masked_lines(x: np.ndarray, y: np.ndarray, m: np.ndarray, sigma: np.ndarray, bias: np.ndarray):
    """Per row of y (n_ω, n_r): unweighted line fit over the receivers with m True.

    Returns the slope, its residual-based standard error (NaN with 2 points) and its propagated
    error: the random part from the per-point σ plus a worst-case bound from the per-point
    systematic ``bias`` (a truncated window errs the same way at neighbouring receivers, so its
    errors add up along x instead of averaging out)."""
    mf = m.astype(float)
    n = mf.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        xm = (mf * x[None, :]).sum(axis=1) / n
        ym = np.where(m, y, 0.0).sum(axis=1) / n
        dx = np.where(m, x[None, :] - xm[:, None], 0.0)
        sxx = (dx**2).sum(axis=1)
        slope = (dx * np.where(m, y - ym[:, None], 0.0)).sum(axis=1) / sxx
        resid = np.where(m, y - ym[:, None] - slope[:, None] * (x[None, :] - xm[:, None]), 0.0)
        s2 = (resid**2).sum(axis=1) / (n - 2)
        err_resid = np.where(n > 2, np.sqrt(s2 / sxx), np.nan)
        err_prop = (np.sqrt((dx**2 * np.where(m, sigma, 0.0) ** 2).sum(axis=1))
                    + (np.abs(dx) * np.where(m, bias, 0.0)).sum(axis=1)) / sxx
    return slope, err_resid, err_prop


def spectral_ratio(time, displacement, positions, *, window_end=None, omega_hat=None, taper: float = TAPER,
                   min_snr: float = MIN_SNR, min_dynamic_range: float = MIN_DYNAMIC_RANGE,
                   max_truncation: float = MAX_TRUNCATION, min_receivers: int = MIN_RECEIVERS,
                   max_phase_step: float = MAX_PHASE_STEP, max_rel_err: float = MAX_REL_ERR, pad: int = PAD,
                   omega_max: float | None = None) -> SpectralRatioFit:
    """q̂(ω̂) = k̂ + iα̂ over the band of one pulse record from spectral ratios between receivers.

    Parameters
    ----------
    time : (n_frames,) array
        t̂ of the frames, uniformly spaced, starting from rest (the medium at rest before the pulse).
    displacement : (n_frames, n_r) array
        x-displacement at each receiver (a grain, or a slab mean: :func:`slab_series`), ordered
        from the source outward.
    positions : (n_r,) array
        Receiver positions x_r along the propagation direction (increasing).
    window_end : float or (n_r,) array, optional
        Last t̂ usable at each receiver (reflection-free: :func:`light_cone_window_end`); default
        the record's end.
    omega_hat : array, optional
        Evaluate at these ω̂ (direct transform) instead of the zero-padded FFT grid.  The noise
        floors always come from the FFT grid.
    taper, min_snr, min_dynamic_range, max_truncation, min_receivers, max_phase_step, pad
        See the module docstring; defaults are the module constants.
    max_rel_err : float
        A frequency stays in the band only if both k̂ and α̂ have a relative standard error below
        this (``inf``: no such test; a disordered medium's slab scatter may need a looser value).
    omega_max : float, optional
        Drop grid frequencies above this (default: half the frame Nyquist frequency).

    Returns
    -------
    SpectralRatioFit
    """
    t = np.asarray(time, float)
    u = np.asarray(displacement, float)
    x = np.asarray(positions, float)
    if u.ndim != 2 or u.shape != (len(t), len(x)):
        raise ValueError(f"displacement must be (n_frames, n_receivers) = ({len(t)}, {len(x)}), got {u.shape}")
    if len(x) < 2 or np.any(np.diff(x) <= 0):
        raise ValueError("need at least two receivers with increasing positions")
    if len(t) < 8 or not np.allclose(np.diff(t), t[1] - t[0], rtol=1e-9, atol=0):
        raise ValueError("time must be uniformly spaced (at least 8 frames)")
    end = np.broadcast_to(np.asarray(t[-1] if window_end is None else window_end, float), x.shape).astype(float)
    end = np.minimum(end, t[-1])
    if np.any(end <= t[0] + 4 * (t[1] - t[0])):
        raise ValueError("every receiver needs a window of more than four frames")
    dt = t[1] - t[0]
    n_fft = 1 << int(math.ceil(math.log2(pad * len(t))))
    w1 = _taper_windows(t, end, taper)
    width = np.maximum(taper * (end - t[0]), dt)
    w2 = _taper_windows(t, end - width, taper)  # the truncation probe: one taper length earlier
    grid, s_grid = _spectra(u * w1, t, None, n_fft)
    nyquist = math.pi / dt
    top = grid >= 0.5 * nyquist
    noise = np.median(np.abs(s_grid[top]), axis=0)
    peak = np.abs(s_grid).max(axis=0)
    if omega_hat is None:
        keep = grid <= (0.5 * nyquist if omega_max is None else omega_max)
        keep[0] = False  # ω̂ = 0 carries no wave
        omega = grid[keep]
        s1 = s_grid[keep]
        s2 = _spectra(u * w2, t, None, n_fft)[1][keep]
    else:
        omega = np.asarray(omega_hat, float)
        s1 = _spectra(u * w1, t, omega, n_fft)[1]
        s2 = _spectra(u * w2, t, omega, n_fft)[1]
    amp = np.abs(s1)
    with np.errstate(invalid="ignore", divide="ignore"):
        trunc = np.abs(s1 - s2) / amp
        loud = (amp > min_snr * noise[None, :]) & (amp > min_dynamic_range * peak[None, :])
    passed = trunc < max_truncation
    ok = loud & passed
    used = np.cumprod(ok, axis=1).astype(bool)
    n_used = used.sum(axis=1)
    # unwrap along x from neighbour ratios (wrapped to (−π, π]) over the used prefix
    with np.errstate(invalid="ignore", divide="ignore"):
        step = np.angle(s1[:, 1:] / s1[:, :-1])
    phase = np.concatenate([np.angle(s1[:, :1]), np.angle(s1[:, :1]) + np.cumsum(step, axis=1)], axis=1)
    step_used = np.where(used[:, 1:], np.abs(step), 0.0)
    phase_ok = step_used.max(axis=1, initial=0.0) <= max_phase_step
    with np.errstate(divide="ignore", invalid="ignore"):
        log_amp = np.log(amp)
        rel_noise = noise[None, :] / amp  # σ of ln|U| and of arg U from the noise floor
    bias = np.where(np.isfinite(trunc), trunc, np.inf)
    slope_a, err_a_res, err_a_prop = _masked_lines(x, log_amp, used, rel_noise, bias)
    slope_k, err_k_res, err_k_prop = _masked_lines(x, phase, used, rel_noise, bias)
    err_k, err_a = np.fmax(err_k_res, err_k_prop), np.fmax(err_a_res, err_a_prop)
    with np.errstate(invalid="ignore"):
        certain = (err_k < max_rel_err * np.abs(slope_k)) & (err_a < max_rel_err * np.abs(slope_a))
    band = (n_used >= min_receivers) & phase_ok & certain
    # why a frequency is out: the first of the tests that fails
    few_loud = np.cumprod(loud, axis=1).sum(axis=1) < min_receivers
    reason = np.select([band, few_loud, n_used < min_receivers, ~phase_ok], ["ok", "amplitude", "truncation",
                                                                           "phase step"], "uncertain")
    nan = np.full(len(omega), np.nan)
    return SpectralRatioFit(
        omega_hat=omega, k_hat=np.where(band, slope_k, nan), alpha_hat=np.where(band, -slope_a, nan),
        k_hat_err=np.where(band, err_k, nan), alpha_hat_err=np.where(band, err_a, nan), band=band,
        n_receivers=n_used,
        reason=reason.astype(str), spectrum=s1, noise=noise, positions=x, window_end=end)


def chain_spectral_ratio(signal, first_grain: int = 2, every: int = 1, **options) -> SpectralRatioFit:
    """:func:`spectral_ratio` of a chain pulse record (:class:`analysis.signals.ChainSignal`).

    The receivers are grains ``first_grain``, ``first_grain + every``, … (grain 0 is driven; the
    first contact is skipped as in :mod:`analysis.chain_fit`), at positions j in spacings, so q̂ is
    per spacing as in :mod:`analysis.theory`.  Each window ends where the reflection from the fixed
    last grain could first reach it (:func:`light_cone_window_end` with c₀ = 1 spacing per time unit
    and the chain's γ̂); receivers whose window would be shorter than half the record are left out.
    ``options`` go to :func:`spectral_ratio`.
    """
    last = signal.n_grains - 1
    j = np.arange(first_grain, last, every)
    end = light_cone_window_end(j, last, 1.0, signal.gamma_hat)
    keep = end > 0.5 * signal.time[-1]
    if keep.sum() < 2:
        raise ValueError(f"chain of {signal.n_grains} grains: fewer than two reflection-free receivers")
    return spectral_ratio(signal.time, signal.displacement[:, j[keep]], j[keep].astype(float),
                          window_end=end[keep], **options)


def packing_spectral_ratio(time, displacement, x0, mask, *, slab_width: float, x_min: float, x_max: float,
                           reflection_free_length: float = math.inf, x_source: float = 0.0, c_max: float = math.inf,
                           **options) -> tuple[SpectralRatioFit, np.ndarray]:
    """:func:`spectral_ratio` of a packing pulse record over slab-averaged receivers.

    Parameters
    ----------
    time, displacement : arrays
        t̂ of the frames (from rest) and the x-displacement of every grain, (n_frames, N).
    x0, mask : (N,) arrays
        Initial x of the grains, and those that may enter (bulk non-rattlers).
    slab_width, x_min, x_max : float
        The slabs (:func:`slab_series`), in d_small.
    reflection_free_length, x_source, c_max : float
        The run plan's R: the right wall's reflection cannot have reached x − x_source < R by the
        record's end T (∞, the default, with an absorber).  A slab further out, at d > R from the
        driven face ``x_source``, may see it from T − (d − R)/``c_max`` on (c_max the signal-speed
        bound), and its window ends there.
    options
        Go to :func:`spectral_ratio`.

    Returns
    -------
    (SpectralRatioFit, x_lo)
        The fit over the slabs, and each slab's lower edge.
    """
    t = np.asarray(time, float)
    series, xs, _, lo = slab_series(displacement, x0, mask, slab_width, x_min, x_max)
    end = np.full(len(xs), t[-1])
    if math.isfinite(reflection_free_length) and math.isfinite(c_max):
        beyond = (xs - x_source) - reflection_free_length
        end = np.where(beyond > 0, t[-1] - beyond / c_max, end)
    return spectral_ratio(t, series, xs, window_end=end, **options), lo


#: Packings: the band admits k̂ and α̂ known to 5 % (the slab scatter of a disordered packing is part
#: of the standard error; the chain's 0.5 % would leave no band at 1 d slabs).
PACKING_MAX_REL_ERR = 5.0e-2


def fit_pulse_waves(time, displacement, x0, walls, rattler, omega_hat: float, *, x_left: float, x_right: float,
                    d_max: float, amplitude: float, slab_width: float = 1.0, wall_skip: float = 2.0,
                    absorber_length: float = 0.0, reflection_free_length: float = math.inf,
                    c_max: float = math.inf, max_rel_err: float = PACKING_MAX_REL_ERR):
    """A packing pulse run in the waves schema: q̂ at the carrier ω̂ plus the whole band.

    The slabs and the window are those of :func:`analysis.waves.fit_field` (from ``wall_skip``
    d_max past the driven face to two d_max before the right wall or the absorber); the receivers
    are the slab means (:func:`packing_spectral_ratio`), each window ending where the right wall's
    reflection could first reach it.  k̂ and α̂ at the carrier are read off the band
    (:meth:`SpectralRatioFit.at`); the per-grain "amplitude" is the grain's spectrum at the carrier
    over the wall's, times iA (the lock-in amplitude a continuous drive A sin ω̂t̂ would give), so the
    figures of a continuous run draw a pulse run too.  The reliability criteria are fit_field's, plus:
    the carrier is inside the band.

    Returns
    -------
    (WavesFit, SpectralRatioFit)
        The fit at the carrier, its slabs (with the band as ``spectral_*`` arrays), and the band.
    """
    t = np.asarray(time, float)
    u = np.asarray(displacement, float)
    x0 = np.asarray(x0, float)
    walls = np.asarray(walls)
    mask = (walls == 0) & ~np.asarray(rattler, bool)
    x_min = x_left + wall_skip * d_max
    limits = {"right_wall": x_right - 2.0 * d_max,
              "absorber": x_right - absorber_length - 2.0 * d_max if absorber_length > 0 else math.inf,
              "reflection": x_left + reflection_free_length}
    x_max = min(limits["right_wall"], limits["absorber"])
    band, lo = packing_spectral_ratio(t, u, x0, mask, slab_width=slab_width, x_min=x_min, x_max=x_max,
                                      reflection_free_length=reflection_free_length, x_source=x_left,
                                      c_max=c_max, max_rel_err=max_rel_err)
    limits["band_lo"], limits["band_hi"] = band.band_edges()
    k, a, ke, ae = (float(v[0]) for v in band.at([omega_hat]))
    frame = t[1] - t[0]
    phasor = np.exp(1j * omega_hat * t) * frame
    wall_spectrum = complex(phasor @ u[:, walls == -1].mean(axis=1))
    z = (phasor @ u) / wall_spectrum * 1j * amplitude
    i = int(np.argmin(np.abs(band.omega_hat - omega_hat)))
    n = int(band.n_receivers[i])
    series_z = band.spectrum[i] / wall_spectrum * 1j * amplitude
    with np.errstate(divide="ignore"):
        step = np.angle(series_z[1:] / series_z[:-1])
    phase = np.concatenate([[np.angle(series_z[0])], np.angle(series_z[0]) + np.cumsum(step)])
    used = np.arange(len(band.positions)) < n
    _, _, count, _ = slab_series(u[:1], x0, mask, slab_width, x_min, x_max)
    slabs = {"x": band.positions, "log_amplitude": np.log(np.abs(series_z)), "phase": phase, "count": count,
             "x_lo": lo, "used": used, "amplitude_real": series_z.real, "amplitude_imag": series_z.imag,
             **{f"spectral_{key}": np.asarray(getattr(band, key)) for key in
                ("omega_hat", "k_hat", "alpha_hat", "k_hat_err", "alpha_hat_err", "band", "n_receivers")}}
    in_window = mask & (x0 >= x_min) & (x0 < (lo[n - 1] + slab_width if n > 0 else x_min))
    grains = {"amplitude_real": z.real, "amplitude_imag": z.imag, "x0": x0, "used": in_window,
              "unsteadiness": np.zeros(len(x0)), "snr": np.full(len(x0), np.nan)}
    if not math.isfinite(k):
        reason = (f"carrier ω̂ = {omega_hat:g} outside the pulse's band "
                  f"[{limits['band_lo']:.3g}, {limits['band_hi']:.3g}] ({band.reason[i]})")
        return WavesFit(SlabFit(status=reason, slabs=slabs), False, reason, limits, grains), band
    c_hat = omega_hat / k
    fit = SlabFit(k_hat=k, k_hat_err=ke, alpha_hat=a, alpha_hat_err=ae, c_hat=c_hat, c_hat_err=c_hat * ke / k,
                  fit_x_min=float(lo[0]), fit_x_max=float(lo[n - 1] + slab_width), n_fit=int(count[:n].sum()),
                  n_slabs=n, max_phase_step=float(np.abs(step[: max(n - 1, 0)]).max(initial=0.0)), status="ok",
                  slabs=slabs)
    reason = reliability(k, ke, a, ae, fit.fit_x_max - fit.fit_x_min, n)
    return WavesFit(fit, reason == "ok", reason, limits, grains), band
