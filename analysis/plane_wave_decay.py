"""Free decay of a plane wave in a periodic packing: the time-domain counterpart of Γ(k).

A fully periodic backbone (:func:`analysis.plane_waves.periodic_backbone`) starts at its static
positions (u = 0) with the velocity of a plane wave, v_i(0) = A e_i, e_i = ê e^{ik·r_i}, and evolves
freely under the linear equations

    M ü = −K u − γ̂ C u̇.

That initial velocity is the impulse of the body force f_i = m_i A e_i δ(t) that
:mod:`analysis.plane_waves` drives harmonically, so the projections

    V(t) = Σ_i m_i ê·v_i(t) e^{−ik·r_i} / (A Σ_i m_i),     X(t) = Σ_i m_i ê·u_i(t) e^{−ik·r_i} / (A Σ_i m_i)

(V(0) = 1, V = dX/dt) are the impulse response whose Fourier transform is the susceptibility,
χ(k, ω̂) = ∫_0^∞ X(t) e^{iω̂t} dt.  In the modes (Γ_n = γ̂ω̂_n² for the bonded network),

    V(t) = Σ_n w_n e^{−Γ_n t/2} (cos ω̂_dn t − Γ_n/(2ω̂_dn) sin ω̂_dn t),    ω̂_dn² = ω̂_n² − Γ_n²/4,

so a line that is one damped harmonic oscillator (DHO) of width Γ decays as a single damped cosine
A e^{−Γt/2} cos(ω̂_d t + φ), and for a Lorentzian envelope of the weights the decay rate of the
amplitude is Γ/2, Γ the full width at half power of ω̂ Im χ (:func:`analysis.plane_waves.plane_wave_line`).

A complex initial velocity is two real runs: v(0) = A ê cos(k·r) (phase 0) and A ê sin(k·r) (phase
π/2); :func:`combine_phases` builds V and X from their cosine and sine projections.

* :func:`linear_time_series` integrates the linear equations with LAMMPS's velocity Verlet (``fix nve``,
  dashpot at the half-step velocity, the step-0 force at v(0)), step for step what a LAMMPS run of
  ``lammps_inputs/plane_wave.lmp`` integrates for a small amplitude;
* :func:`damped_cosine_fit` is the estimator of Γ applied to both.

Units: κ = m_small = d_small = 1; t̂ in √(m_small/κ), ω̂, Γ in √(κ/m_small), k̂ in 1/d_small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from analysis.linear_response import LinearSystem
from analysis.plane_waves import PlaneWave, plane_wave_line

__all__ = ["PlaneWaveSeries", "combine_phases", "linear_time_series", "DampedCosineFit", "damped_cosine_fit",
           "SeriesSusceptibility", "series_line", "check_stability",
           "stability_frequency"]


@dataclass
class PlaneWaveSeries:
    """The projections of a freely decaying plane wave on itself.

    Attributes
    ----------
    times : (n,) array
        t̂ of the records (t̂ = 0 first).
    velocity : (n,) complex array
        V(t) = Σ m_i ê·v_i e^{−ik·r_i}/(A Σ m_i); V(0) = 1.
    displacement : (n,) complex array
        X(t) = Σ m_i ê·u_i e^{−ik·r_i}/(A Σ m_i), in units t̂ (1/√(κ/m_small)); X(0) = 0.
    """

    times: np.ndarray
    velocity: np.ndarray
    displacement: np.ndarray


def combine_phases(cosine_run: np.ndarray, sine_run: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """V and X of the complex initial condition from the two real runs.

    Parameters
    ----------
    cosine_run, sine_run : (n, 4) arrays
        Columns (vc, vs, uc, us): Σ m ê·v cos(k·r), Σ m ê·v sin(k·r), and the same for u, divided by
        A Σ m, of the runs started with v = A ê cos(k·r) and v = A ê sin(k·r).

    Returns
    -------
    velocity, displacement : (n,) complex arrays
        With v = v_c + i v_s and e^{−ik·r} = cos − i sin: V = (vc_c + vs_s) + i(vc_s − vs_c).
    """
    c, s = np.asarray(cosine_run, float), np.asarray(sine_run, float)
    velocity = (c[:, 0] + s[:, 1]) + 1j * (s[:, 0] - c[:, 1])
    displacement = (c[:, 2] + s[:, 3]) + 1j * (s[:, 2] - c[:, 3])
    return velocity, displacement


def stability_frequency(system: LinearSystem) -> float:
    """An upper bound of the highest normal-mode frequency: √(max_i Σ_j |K_ij| / m_i) (Gershgorin).

    Velocity Verlet with the half-step dashpot is stable for μΔt² + 2Γ_μΔt < 4 on every mode μ = ω̂_n²
    (Jury criterion of λ² + (μΔt² + Γ_μΔt − 2)λ + 1 − Γ_μΔt = 0); with Γ_μ = γ̂μ (bonds) that is
    ω̂_max²(Δt² + 2γ̂Δt) < 4 (:func:`check_stability`).
    """
    row_sums = np.asarray(abs(system.stiffness).sum(axis=1)).ravel()
    return float(math.sqrt(np.max(row_sums / system.mass_dofs)))


def check_stability(system: LinearSystem, gamma_hat: float, dt: float, safety: float = 1.0) -> float:
    """ω̂_max²(Δt² + 2γ̂Δt)/4 with the Gershgorin bound of ω̂_max (:func:`stability_frequency`); raises
    ValueError above ``safety`` (the scheme diverges where the true ratio reaches 1, and the bound is above the
    true ratio, so 1 is safe; strongly damped stiff modes need Δt ≲ 2/(γ̂ω̂_max²)).
    For the contact network C ≈ K/κ up to the pre-stress, so the same bound applies."""
    ratio = stability_frequency(system) ** 2 * (dt * dt + 2.0 * gamma_hat * dt) / 4.0
    if ratio > safety:
        raise ValueError(f"Δt̂ = {dt} is too long at γ̂ = {gamma_hat}: ω̂_max²(Δt² + 2γ̂Δt)/4 = {ratio:.3f} > {safety} "
                         f"(take Δt̂ < {2.0 * safety / (gamma_hat * stability_frequency(system) ** 2):.3g})")
    return ratio


def linear_time_series(system: LinearSystem, wave: PlaneWave, gamma_hat: float, dt: float, n_steps: int,
                       sample_every: int) -> PlaneWaveSeries:
    """Integrate M ü = −K u − γ̂ C u̇ from u = 0, v = e (both phases at once) with LAMMPS's velocity Verlet.

    The scheme of ``fix nve`` with a velocity-dependent force evaluated at the half-step velocity (what
    ``pair granular … damping velocity`` and ``bond_style bpm/spring`` see):

        f⁰ = −γ̂ C v⁰ (setup: the force at the initial velocity),
        v^{n+½} = vⁿ + ½Δt fⁿ/m,  u^{n+1} = uⁿ + Δt v^{n+½},
        f^{n+1} = −K u^{n+1} − γ̂ C v^{n+½},  v^{n+1} = v^{n+½} + ½Δt f^{n+1}/m,

    so a LAMMPS run of the same system, Δt and initial velocity follows it to the run's nonlinearity
    (O(amplitude)) and round-off.

    Parameters
    ----------
    system : LinearSystem
        Fully periodic backbone (K = ``system.stiffness``, C = ``system.dashpot``, M = ``system.masses``).
    wave : PlaneWave
        The initial velocity field e (complex: its real and imaginary parts are two runs).
    gamma_hat : float
        Dashpot γ̂.
    dt : float
        Δt̂.
    n_steps, sample_every : int
        Steps, and steps between records (t̂ = 0 recorded first).
    """
    if n_steps % sample_every:
        raise ValueError("n_steps must be a multiple of sample_every")
    check_stability(system, gamma_hat, dt)
    mass = system.mass_dofs[:, None]
    e = wave.field.reshape(-1)
    v = np.column_stack([e.real, e.imag])
    u = np.zeros_like(v)
    stiffness = system.stiffness.tocsr()
    dashpot = (gamma_hat * system.dashpot).tocsr()
    direction = np.zeros(system.dimension)
    direction[wave.axis if wave.polarisation == "longitudinal" else (wave.axis + 1) % system.dimension] = 1.0
    phase = system.positions @ wave.wavevector
    # projection weights m_i ê cos(k·r_i), m_i ê sin(k·r_i) on the dofs, divided by Σ m (A = 1)
    weights = np.column_stack([((system.masses * np.cos(phase))[:, None] * direction[None, :]).ravel(),
                               ((system.masses * np.sin(phase))[:, None] * direction[None, :]).ravel()])
    weights = weights / system.masses.sum()
    n_records = n_steps // sample_every + 1
    records = np.empty((n_records, 2, 4))  # record, run (cos, sin), (vc, vs, uc, us)

    def record(index: int) -> None:
        records[index, :, 0:2] = (weights.T @ v).T
        records[index, :, 2:4] = (weights.T @ u).T

    force = -(dashpot @ v)
    record(0)
    half = 0.5 * dt
    for step in range(1, n_steps + 1):
        v += half * force / mass
        u += dt * v
        force = -(stiffness @ u) - dashpot @ v
        v += half * force / mass
        if step % sample_every == 0:
            record(step // sample_every)
    velocity, displacement = combine_phases(records[:, 0, :], records[:, 1, :])
    return PlaneWaveSeries(times=dt * sample_every * np.arange(n_records), velocity=velocity,
                           displacement=displacement)


@dataclass
class DampedCosineFit:
    """Least-squares fit of a e^{−Γt/2} cos(ω̂_d t + φ) to Re V(t) over a window.

    Attributes
    ----------
    width : float
        Γ, the energy decay rate (the amplitude decays at Γ/2), √(κ/m_small).
    damped_frequency : float
        ω̂_d.
    center : float
        Ω = √(ω̂_d² + Γ²/4), the DHO's undamped frequency (comparable with the line's centre).
    amplitude, phase : float
        a, φ.
    window : (float, float)
        Fitted t̂ range.
    relative_residual : float
        rms of the misfit over rms of the data in the window (0 for one DHO).
    width_stderr : float
        Standard error of Γ from the fit covariance scaled by the residual variance (a misfit measure:
        the series has no noise).
    """

    width: float
    damped_frequency: float
    center: float
    amplitude: float
    phase: float
    window: tuple[float, float]
    relative_residual: float
    width_stderr: float


def damped_cosine_fit(series: PlaneWaveSeries, t_end: float, center_guess: float, width_guess: float,
                      t_start: float = 0.0) -> DampedCosineFit:
    """Fit a e^{−Γt/2} cos(ω̂_d t + φ) to Re V(t) on t_start ≤ t ≤ t_end.

    Parameters
    ----------
    series : PlaneWaveSeries
    t_end, t_start : float
        The window (t̂); e.g. t_end = 4/Γ (the amplitude falls to e^{−2}).
    center_guess, width_guess : float
        Starting Ω and Γ (e.g. the linear engine's line); the fit is local.
    """
    inside = (series.times >= t_start) & (series.times <= t_end)
    t, y = series.times[inside], series.velocity.real[inside]
    if len(t) < 8:
        raise ValueError("fewer than 8 records in the fit window")

    def model(p):
        return p[2] * np.exp(-0.5 * p[1] * t) * np.cos(p[0] * t + p[3])

    omega_d0 = math.sqrt(max(center_guess**2 - 0.25 * width_guess**2, 0.25 * center_guess**2))
    start = [omega_d0, width_guess, 1.0, 0.0]
    solution = least_squares(lambda p: model(p) - y, start, x_scale=[omega_d0, width_guess, 1.0, 1.0],
                             xtol=1e-14, ftol=1e-14, gtol=1e-14)
    omega_d, width, amplitude, phase = solution.x
    if amplitude < 0:
        amplitude, phase = -amplitude, phase + math.pi
    dof = max(len(t) - 4, 1)
    variance = float(np.sum(solution.fun**2) / dof)
    try:
        stderr = float(math.sqrt(max(np.linalg.inv(solution.jac.T @ solution.jac)[1, 1] * variance, 0.0)))
    except np.linalg.LinAlgError:
        stderr = math.nan
    residual = float(np.sqrt(np.mean(solution.fun**2)) / np.sqrt(np.mean(y**2)))
    omega_d = abs(float(omega_d))
    return DampedCosineFit(width=float(width), damped_frequency=omega_d,
                           center=math.sqrt(omega_d**2 + 0.25 * width**2), amplitude=float(amplitude),
                           phase=float(math.remainder(phase, 2 * math.pi)), window=(float(t[0]), float(t[-1])),
                           relative_residual=residual, width_stderr=stderr)


class SeriesSusceptibility:
    """χ(k, ω̂) of a recorded decay: ∫_0^T X(t) e^{iω̂t} dt by the trapezoid rule on the records.

    X(0) = 0 and X(t) is sampled far above its line (τ ω̂ ≪ π), so the sum is the continuous transform
    up to aliasing of the −1/ω̂² tail (relative ~ (τ/2π)² Ω Γ) and the truncation at T (relative
    ~ e^{−ΓT/2}: record to T ≳ 12/Γ).  Has the interface :func:`analysis.plane_waves.plane_wave_line`
    expects of a resolvent, so the line of a time series is measured exactly as the engine's.

    Parameters
    ----------
    series : PlaneWaveSeries
    gamma_hat : float
        The run's γ̂ (recorded only, to match the line's).
    """

    def __init__(self, series: PlaneWaveSeries, gamma_hat: float):
        self.series, self.gamma_hat, self.epsilon = series, float(gamma_hat), 0.0
        t = series.times
        self._weights = np.full(len(t), t[1] - t[0])
        self._weights[[0, -1]] *= 0.5

    def susceptibility(self, waves, omega_hat: float) -> np.ndarray:
        value = np.sum(self._weights * self.series.displacement * np.exp(1j * omega_hat * self.series.times))
        return np.full(len(waves), value)


def series_line(system: LinearSystem, wave: PlaneWave, gamma_hat: float, series: PlaneWaveSeries):
    """The line (Ω, Γ: :class:`analysis.plane_waves.PlaneWaveLine`) of a recorded decay, from the Fourier
    transform of its X(t) (:class:`SeriesSusceptibility`), by :func:`analysis.plane_waves.plane_wave_line`."""
    return plane_wave_line(system, wave, gamma_hat, resolvent=SeriesSusceptibility(series, gamma_hat))
