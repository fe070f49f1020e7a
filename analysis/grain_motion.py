"""Grain motion in time: the wall-driven packing integrated step by step, its spectrum, its envelope.

The steady state of :mod:`analysis.linear_response` is what the lock-in measures once the start-up
has died out.  The thesis's Fig. 5.1 shows grain x(t) over a whole run with a slow envelope on the
drive; this module gives what is needed to explain it:

* :func:`simulate_driven`: the packing's linearised equations M ü + C u̇ + K u = 0 with the left
  wall prescribed, integrated with the same velocity-Verlet recursion LAMMPS runs
  (``lammps_inputs/waves.lmp``: positions by the central second difference, the dashpot and the
  absorber's ``fix viscous`` on the half-step velocity (u_n − u_{n−1})/Δt), from rest, with the
  deck's drive u_w = A r(t) sin ω̂t̂ (r the sin² ramp);
* :func:`motion_spectrum` and :func:`spectral_peaks`: the windowed amplitude spectrum of grain
  motion, and its lines away from the drive;
* :func:`period_lockin`: lock-in amplitude |Z| and mean of every whole drive period (the envelope
  and the slow baseline a plot of x(t) shows), and :func:`envelope_modulation`;
* :func:`channel_modes`: the closed channel's normal modes (both walls held) with the weight of
  each in the longitudinal, y-uniform profiles sin(nπξ), ξ = (x − x_L)/L — the cavity's standing
  waves, the lines a start-up transient rings in.

Units: κ = m_small = d_small = 1; ω̂ = ω√(m_small/κ), γ̂ = γ/√(κ m_small), t̂ = t√(κ/m_small),
displacements in units of the drive amplitude A unless ``amplitude`` is given.  numpy/scipy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal
import scipy.sparse as sp

from analysis.linear_response import LinearSystem, normal_modes

__all__ = ["wall_displacement", "GrainMotion", "simulate_driven", "Spectrum", "motion_spectrum",
           "spectral_peaks", "PeriodLockIn", "period_lockin", "envelope_modulation", "ChannelModes",
           "channel_modes"]


def wall_displacement(time: np.ndarray, omega_hat: float, ramp_periods: float, amplitude: float = 1.0) -> np.ndarray:
    """The deck's drive u_w(t̂) = A r(t̂) sin ω̂t̂, r = sin²(πt̂/(2T_r)) for t̂ < T_r = ramp·2π/ω̂, then 1.

    ``ramp_periods`` = 0 is the abrupt start of the thesis (eq. 3.12): the wall's velocity jumps
    to Aω̂ at t̂ = 0.  u_w = 0 for t̂ ≤ 0.
    """
    t = np.asarray(time, dtype=float)
    t_ramp = ramp_periods * 2.0 * math.pi / omega_hat
    if t_ramp > 0:
        ramp = np.where(t >= t_ramp, 1.0, np.sin(math.pi * np.clip(t, 0.0, None) / (2.0 * t_ramp)) ** 2)
    else:
        ramp = np.ones_like(t)
    return np.where(t > 0, amplitude * ramp * np.sin(omega_hat * t), 0.0)


@dataclass(frozen=True)
class GrainMotion:
    """x-displacements of chosen grains over a run.

    Attributes
    ----------
    time : (n_frames,) array
        t̂ of each frame (frame 0 is t̂ = 0, the state at rest).
    grains : (n_probe,) int array
        Grain indices (rows of the packing) recorded.
    displacement : (n_frames, n_probe) array
        x-displacement u_x (units of d_small, for the given ``amplitude``).
    wall : (n_frames,) array
        The left wall's prescribed displacement.
    omega_hat, gamma_hat, dt_hat, ramp_periods, amplitude : float
    """

    time: np.ndarray
    grains: np.ndarray
    displacement: np.ndarray
    wall: np.ndarray
    omega_hat: float
    gamma_hat: float
    dt_hat: float
    ramp_periods: float
    amplitude: float


def simulate_driven(system: LinearSystem, omega_hat: float, gamma_hat: float, dt_hat: float, n_steps: int,
                    ramp_periods: float = 0.0, amplitude: float = 1.0, eta: np.ndarray | None = None,
                    grains: np.ndarray | None = None, record_every: int = 1) -> GrainMotion:
    """Integrate the linearised wall-driven packing from rest, exactly as ``waves.lmp`` steps it.

    u_{n+1} = 2u_n − u_{n−1} − Δt̂² M⁻¹ [K u_n + C_tot (u_n − u_{n−1})/Δt̂ + (wall terms)], with
    C_tot = γ̂ C + diag(η), u_{−1} = u_0 = 0, the left wall's x at u_w(nΔt̂) (:func:`wall_displacement`),
    the right wall and the left wall's y (z) held.  Grains without contacts stay at rest (exact).
    This is the recursion whose steady state is the time-discrete solve of
    :func:`analysis.linear_response.driven_response` with ``dt_hat``; a LAMMPS run differs from it by
    the contacts' geometric nonlinearity, O(A/δ̄).

    Parameters
    ----------
    system : LinearSystem
        The packing in the waves geometry (x open, walls at the x faces).
    omega_hat, gamma_hat, dt_hat : float
        ω̂, γ̂ and the timestep Δt̂ (stability is the caller's: the pipeline's plan).
    n_steps : int
        Steps to run (t̂ = n_steps·Δt̂ at the end).
    ramp_periods : float
        sin² ramp of the drive in periods, 0 = abrupt start.
    amplitude : float
        Drive amplitude A.
    eta : (N,) array, optional
        Per-grain viscous coefficient (the deck's absorber, :func:`grainsound.waves.plan.absorber_damping`).
    grains : int array, optional
        Grains to record (default: all).
    record_every : int
        Record every this many steps.

    Returns
    -------
    GrainMotion
    """
    dim, n = system.dimension, system.n_grains
    eta = np.zeros(n) if eta is None else np.asarray(eta, dtype=float)
    if eta.shape != (n,) or (eta < 0).any():
        raise ValueError(f"eta must be {n} non-negative values")
    if n_steps < 1 or record_every < 1:
        raise ValueError("n_steps and record_every must be >= 1")
    solved = (system.walls == 0) & ~system.isolated
    free = (np.flatnonzero(solved)[:, None] * dim + np.arange(dim)).ravel()
    left_x = np.flatnonzero(system.walls == -1) * dim
    damping = (gamma_hat * system.dashpot + sp.diags(np.repeat(eta, dim))).tocsr()
    k_ff = system.stiffness[free][:, free].tocsr()
    c_ff = damping[free][:, free].tocsr()
    # the rigid left wall's x column sums: its force on the free dofs per unit u_w and per unit u̇_w
    b_k = np.asarray(system.stiffness[free][:, left_x].sum(axis=1)).ravel()
    b_c = np.asarray(damping[free][:, left_x].sum(axis=1)).ravel()
    inv_m = 1.0 / system.mass_dofs[free]
    # u_{n+1} = 2u_n − u_{n−1} + Δt² M⁻¹[−(K + C/Δt) u_n + (C/Δt) u_{n−1} − wall terms], one stacked product
    step_matrix = (sp.diags(dt_hat * dt_hat * inv_m) @ sp.hstack([-(k_ff + c_ff / dt_hat), c_ff / dt_hat])).tocsr()
    b_k, b_c = dt_hat * dt_hat * inv_m * b_k, dt_hat * inv_m * b_c
    grains = np.arange(n) if grains is None else np.asarray(grains, dtype=int)
    position = np.full(n * dim, -1)
    position[free] = np.arange(len(free))
    rows = position[grains * dim]
    steps = np.arange(0, n_steps + 1, record_every)
    wall_all = wall_displacement(np.arange(n_steps + 1) * dt_hat, omega_hat, ramp_periods, amplitude)
    out = np.zeros((len(steps), len(grains)))
    state = np.zeros(2 * len(free))  # [u_n, u_{n−1}]
    nf = len(free)
    frame = 1
    for step in range(n_steps):
        w, w_old = wall_all[step], wall_all[step - 1] if step > 0 else 0.0
        u_new = 2.0 * state[:nf] - state[nf:] + step_matrix @ state - b_k * w - b_c * (w - w_old)
        state[nf:] = state[:nf]
        state[:nf] = u_new
        if frame < len(steps) and step + 1 == steps[frame]:
            out[frame] = np.where(rows >= 0, u_new[np.clip(rows, 0, None)], 0.0)
            frame += 1
    return GrainMotion(time=steps * dt_hat, grains=grains, displacement=out, wall=wall_all[steps],
                       omega_hat=float(omega_hat), gamma_hat=float(gamma_hat), dt_hat=float(dt_hat),
                       ramp_periods=float(ramp_periods), amplitude=float(amplitude))


@dataclass(frozen=True)
class Spectrum:
    """One-sided amplitude spectrum of uniformly sampled signals.

    Attributes
    ----------
    omega_hat : (n_freq,) array
        Angular frequencies ω̂.
    amplitude : (n_freq, n_signals) array
        Windowed |FFT|, scaled so that a sinusoid a cos(ω̂₀t̂) on a bin gives a peak a (Hann coherent gain).
    resolution : float
        2π/T of the record (the Hann main lobe is ±2 resolutions wide).
    """

    omega_hat: np.ndarray
    amplitude: np.ndarray
    resolution: float


def motion_spectrum(time: np.ndarray, signals: np.ndarray, t_min: float | None = None, pad: int = 8) -> Spectrum:
    """Hann-windowed amplitude spectrum of ``signals`` (n_frames, n_signals) over t̂ ≥ ``t_min``.

    The mean of each signal over the window is removed first (a static offset is not a line).
    ``pad`` zero-pads to ``pad`` × the record, which interpolates the line shape (it adds no resolution).
    """
    t = np.asarray(time, dtype=float)
    u = np.asarray(signals, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    keep = np.ones(len(t), bool) if t_min is None else t >= t_min
    t, u = t[keep], u[keep]
    if len(t) < 8:
        raise ValueError("need at least 8 samples for a spectrum")
    dt = float(np.median(np.diff(t)))
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-12 * max(1.0, abs(dt))):
        raise ValueError("the samples must be uniform in time")
    window = np.hanning(len(t))
    u = (u - u.mean(axis=0)) * window[:, None]
    n_fft = int(pad) * len(t)
    amp = np.abs(np.fft.rfft(u, n=n_fft, axis=0)) * 2.0 / window.sum()
    omega = 2.0 * math.pi * np.fft.rfftfreq(n_fft, d=dt)
    return Spectrum(omega_hat=omega, amplitude=amp, resolution=2.0 * math.pi / (len(t) * dt))


def spectral_peaks(spectrum: Spectrum, column: int = 0, omega_max: float | None = None,
                   exclude: tuple[float, float] | None = None, n_peaks: int = 5,
                   relative_height: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """The ``n_peaks`` largest local maxima of one column, strongest first.

    ``exclude`` = (ω̂₀, half-width) drops the band around a known line (the drive); ``omega_max``
    bounds the search; maxima below ``relative_height`` of the column's largest are ignored.

    Returns
    -------
    (omega_hat, amplitude) : arrays of the peaks, strongest first.
    """
    w = spectrum.omega_hat
    a = spectrum.amplitude[:, column]
    idx, _ = scipy.signal.find_peaks(a, height=relative_height * a.max())
    ok = w[idx] > 0
    if omega_max is not None:
        ok &= w[idx] <= omega_max
    if exclude is not None:
        ok &= np.abs(w[idx] - exclude[0]) > exclude[1]
    idx = idx[ok]
    idx = idx[np.argsort(a[idx])[::-1][:n_peaks]]
    return w[idx], a[idx]


@dataclass(frozen=True)
class PeriodLockIn:
    """Per whole drive period: lock-in amplitude Z_k at ω̂ and the period's mean (the slow baseline).

    Attributes
    ----------
    time : (n_periods,) array
        Centre t̂ of each period.
    amplitude : (n_periods, n_signals) complex array
        Z_k (u ≈ Re Z cos ω̂t̂ + Im Z sin ω̂t̂ over the period, as :func:`analysis.signals.lockin`).
    baseline : (n_periods, n_signals) array
        Mean u over the period.
    """

    time: np.ndarray
    amplitude: np.ndarray
    baseline: np.ndarray


def period_lockin(time: np.ndarray, signals: np.ndarray, omega_hat: float) -> PeriodLockIn:
    """Lock-in over each whole period (``time`` uniform with a whole number of samples per period,
    from t̂ = 0): the envelope |Z_k| and baseline a plot of x(t) shows."""
    t = np.asarray(time, dtype=float)
    u = np.asarray(signals, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    dt = float(t[1] - t[0])
    per = 2.0 * math.pi / omega_hat / dt
    n_per = int(round(per))
    if abs(per - n_per) > 1e-6 * per:
        raise ValueError(f"the sampling ({per:.6g} samples per period) must give whole periods")
    n_periods = (len(t) - 1) // n_per
    amps, base, centres = [], [], []
    for k in range(n_periods):
        sl = slice(k * n_per + 1, (k + 1) * n_per + 1)
        tt, uu = t[sl], u[sl]
        basis = np.column_stack([np.cos(omega_hat * tt), np.sin(omega_hat * tt), np.ones_like(tt)])
        coef, *_ = np.linalg.lstsq(basis, uu, rcond=None)
        amps.append(coef[0] + 1j * coef[1])
        base.append(coef[2])
        centres.append(tt.mean())
    return PeriodLockIn(time=np.array(centres), amplitude=np.array(amps), baseline=np.array(base))


def envelope_modulation(lockin: PeriodLockIn, t_min: float) -> np.ndarray:
    """Per signal, the rms departure of the envelope |Z_k| and of the baseline from their means over
    t̂ ≥ ``t_min``, relative to the mean |Z|: (envelope, baseline) rows, shape (2, n_signals).
    0 for a steady sinusoid; the thesis's Fig. 5.1 envelope is what makes these non-zero."""
    keep = lockin.time >= t_min
    mag = np.abs(lockin.amplitude[keep])
    mean = mag.mean(axis=0)
    env = mag.std(axis=0) / mean
    base = lockin.baseline[keep].std(axis=0) / mean
    return np.vstack([env, base])


@dataclass(frozen=True)
class ChannelModes:
    """Normal modes of the closed channel (both walls held).

    Attributes
    ----------
    omega_hat : (n,) array
        Mode frequencies ω̂, ascending.
    longitudinal : (n, n_profiles) array
        |⟨φ, M s_n⟩|² / (⟨s_n, M s_n⟩), the weight of profile s_n = sin(nπξ) x̂ (n = 1 … n_profiles,
        ξ = (x − x_L)/L, uniform across the channel) in each M-normalised mode: the cavity's n-th
        longitudinal standing wave is the mode (or the few modes) carrying profile n.
    length : float
        L = x_R − x_L between the walls' innermost grain centres.
    """

    omega_hat: np.ndarray
    longitudinal: np.ndarray
    length: float

    def longitudinal_frequency(self, n: int) -> float:
        """ω̂ of the mode with the largest weight in profile n (1-based)."""
        return float(self.omega_hat[int(np.argmax(self.longitudinal[:, n - 1]))])


def channel_modes(system: LinearSystem, n_modes: int = 60, n_profiles: int = 4) -> ChannelModes:
    """The lowest ``n_modes`` modes of the wave geometry with the walls clamped
    (:func:`analysis.linear_response.normal_modes`, rattlers removed), and their longitudinal weights."""
    modes = normal_modes(system, n_modes=n_modes, clamp_walls=True)
    keep = modes.eigenvalues > modes.zero_tolerance
    dim = system.dimension
    x = system.positions[:, 0]
    x_left, x_right = x[system.walls == -1].max(), x[system.walls == 1].min()
    length = float(x_right - x_left)
    xi = (x[modes.grains] - x_left) / length
    m = system.masses[modes.grains]
    vec_x = modes.vectors[0::dim, :][:, keep] if dim > 1 else modes.vectors[:, keep]
    weights = []
    for k in range(1, n_profiles + 1):
        s = np.sin(k * math.pi * xi)
        weights.append((s * m) @ vec_x / math.sqrt(np.sum(m * s * s)))
    return ChannelModes(omega_hat=np.sqrt(modes.eigenvalues[keep]), longitudinal=np.abs(np.array(weights).T) ** 2,
                        length=length)
