"""Exact theory for a 1D chain of grains with Hookean contacts and normal dashpots.

All quantities are dimensionless (see :mod:`analysis.nondim`): ω̂ = ω√(m/κ),
γ̂ = γ/√(κm), and the complex wavenumber q̂ = k̂ + iα̂ is per grain spacing a.
A displacement wave is u_j(t) = A exp(i q̂ j − i ω̂ t̂), so k̂ is the phase
advance and α̂ the log-amplitude loss from one grain to the next.

Two dispersion relations are provided:

* the **continuum (long-wavelength) limit** of the chain, thesis eqs. 2.2–2.5,
  q̂ = ω̂ / √(1 − iω̂γ̂);
* the **exact lattice** relation of the discrete chain, thesis eq. 2.1 with a
  plane wave inserted, ω̂² = 4 (1 − iω̂γ̂) sin²(q̂/2), on the branch that decays
  away from the source (α̂ ≥ 0, 0 ≤ k̂ ≤ π).  At small ω̂ it tends to the
  continuum form; the undamped lattice has a cut-off at ω̂ = 2 above which
  waves are evanescent (k̂ = π).  The "slight dip" of the phase speed the
  thesis reports near the top of its frequency range is this lattice effect.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "q_hat_continuum",
    "q_hat_lattice",
    "alpha_hat_closed_form",
    "k_hat_closed_form",
    "phase_speed_hat",
    "group_speed_hat_lattice",
    "crossover_omega_hat",
    "CROSSOVER_SLOPE",
    "attenuation_slope_continuum",
    "attenuation_slope_lattice",
    "slope_crossover_continuum",
    "slope_crossover_lattice",
    "q_hat_lattice_verlet",
    "corrected_contact",
    "LATTICE_CUTOFF_OMEGA_HAT",
]

#: Upper band edge of the undamped chain, ω̂ = 2 (ω = 2√(κ/m)).
LATTICE_CUTOFF_OMEGA_HAT = 2.0


def _as_arrays(omega_hat, gamma_hat):
    w = np.asarray(omega_hat, dtype=float)
    g = np.asarray(gamma_hat, dtype=float)
    if np.any(w < 0) or np.any(g < 0):
        raise ValueError("omega_hat and gamma_hat must be non-negative")
    return w, g


def q_hat_continuum(omega_hat, gamma_hat):
    """Long-wavelength complex wavenumber q̂ = ω̂ / √(1 − iω̂γ̂) (eqs. 2.4/2.5).

    Parameters
    ----------
    omega_hat : array_like
        Dimensionless angular frequency ω̂ = ω√(m/κ).
    gamma_hat : array_like
        Dimensionless dashpot γ̂ = γ/√(κm).

    Returns
    -------
    numpy.ndarray of complex
        q̂ = k̂ + iα̂, with k̂ = k a and α̂ = α a (a the grain spacing).
    """
    w, g = _as_arrays(omega_hat, gamma_hat)
    return w / np.sqrt(1.0 - 1j * w * g)


def q_hat_lattice(omega_hat, gamma_hat):
    """Exact complex wavenumber of the discrete chain, decaying branch.

    Solves ω̂² = 4(1 − iω̂γ̂) sin²(q̂/2) for q̂ = k̂ + iα̂ with α̂ ≥ 0 and
    0 ≤ k̂ ≤ π.  Above the undamped cut-off (γ̂ = 0, ω̂ > 2) the result is the
    evanescent zone-boundary wave k̂ = π, α̂ = 2 arccosh(ω̂/2).

    Parameters
    ----------
    omega_hat : array_like
        Dimensionless angular frequency ω̂.
    gamma_hat : array_like
        Dimensionless dashpot γ̂.

    Returns
    -------
    numpy.ndarray of complex
        q̂ per grain spacing.
    """
    w, g = _as_arrays(omega_hat, gamma_hat)
    z = w / (2.0 * np.sqrt(1.0 - 1j * w * g))
    # arcsin maps the first quadrant (where z lies for γ̂ > 0) onto
    # 0 < Re < π/2, Im > 0.  For γ̂ = 0 and ω̂ > 2, z is real > 1 and lies on
    # the branch cut; the limit γ̂ → 0⁺ approaches it from above (Im z > 0).
    z = np.where(np.imag(z) == 0, np.real(z) + 0j, z)
    half = np.arcsin(z)
    half = np.where(np.imag(half) < 0, np.conj(half), half)
    return 2.0 * half


def alpha_hat_closed_form(omega_hat, gamma_hat):
    """Continuum attenuation α̂ as written in thesis eq. 2.4."""
    w, g = _as_arrays(omega_hat, gamma_hat)
    x2 = (w * g) ** 2
    return w**2 * g / np.sqrt(2.0) * ((1.0 + x2) * (1.0 + np.sqrt(1.0 + x2))) ** -0.5


def k_hat_closed_form(omega_hat, gamma_hat):
    """Continuum wavenumber k̂ as written in thesis eq. 2.5."""
    w, g = _as_arrays(omega_hat, gamma_hat)
    x2 = (w * g) ** 2
    return w / np.sqrt(2.0) * ((1.0 + x2) * (1.0 + np.sqrt(1.0 + x2))) ** 0.5 / (1.0 + x2)


def phase_speed_hat(omega_hat, q_hat):
    """Phase speed ĉ = c/c₀ = ω̂ / k̂, with c₀ = a√(κ/m)."""
    return np.asarray(omega_hat, dtype=float) / np.real(q_hat)


def group_speed_hat_lattice(omega_hat, gamma_hat, rel_step=1e-6):
    """Group speed dω̂/dk̂ of the lattice (central difference of k̂(ω̂)), in units of c₀."""
    w, g = _as_arrays(omega_hat, gamma_hat)
    h = rel_step * np.maximum(w, 1e-12)
    dk = np.real(q_hat_lattice(w + h, g) - q_hat_lattice(np.maximum(w - h, 0), g))
    return (w + h - np.maximum(w - h, 0)) / dk


def crossover_omega_hat(gamma_hat):
    """ω̂ at the crossover f = f*, i.e. ω̂γ̂ = 1 (f* = κ/(2πγ))."""
    g = np.asarray(gamma_hat, dtype=float)
    if np.any(g <= 0):
        raise ValueError("gamma_hat must be positive for a crossover to exist")
    return 1.0 / g


#: The attenuation slope d ln α̂/d ln ω̂ that defines the crossover: halfway from the Kelvin–Voigt
#: low-frequency law α̂ ∝ ω̂² (slope 2) to its high-frequency law α̂ ∝ ω̂^½ (slope ½).
CROSSOVER_SLOPE = 1.25


def attenuation_slope_continuum(omega_gamma):
    """Local slope d ln α̂/d ln ω̂ at fixed γ̂ of the Kelvin–Voigt continuum q̂ = ω̂/√(1 − iω̂γ̂).

    From eq. 2.4, α̂ = (ω̂²γ̂/√2) [(1 + x²)(1 + s)]^{−½} with x = ω̂γ̂ and s = √(1 + x²), so
    α̂γ̂ is a function of x alone and

        d ln α̂/d ln ω̂ = 2 − x²/(1 + x²) − ½ x²/(s(1 + s)) = ½ + 1/(2s) + 1/s²,

    which falls monotonically from 2 (x → 0) to ½ (x → ∞): a pure function of ω̂γ̂ (and of ωτ for
    any wave speed, since c only scales α̂).

    Parameters
    ----------
    omega_gamma : array_like
        x = ω̂γ̂ = ωγ/κ ≥ 0.
    """
    x = np.asarray(omega_gamma, dtype=float)
    s = np.sqrt(1.0 + x * x)
    return 0.5 + 0.5 / s + 1.0 / s ** 2


def slope_crossover_continuum(target: float = CROSSOVER_SLOPE) -> float:
    """The ω̂γ̂ at which the Kelvin–Voigt continuum's attenuation slope equals ``target``.

    With u = 1/s, :func:`attenuation_slope_continuum` = ``target`` is u² + u/2 + ½ − target = 0, whose
    positive root is u = (√(4·target − 7/4) − ½)/2, and ω̂γ̂ = √(1/u² − 1).  For the halfway slope
    :data:`CROSSOVER_SLOPE` = 5/4: s = (1 + √13)/3 and ω̂γ̂* = √(5 + 2√13)/3 = 1.16481..., above the
    ω̂γ̂ = 1 of :func:`crossover_omega_hat` (where the slope is 0.5 + 1/(2√2) + ½ = 1.354).

    Parameters
    ----------
    target : float
        A slope strictly between ½ and 2.
    """
    if not 0.5 < target < 2.0:
        raise ValueError(f"the continuum's slope runs from 2 down to 1/2; no crossing at {target}")
    u = (np.sqrt(4.0 * target - 1.75) - 0.5) / 2.0
    return float(np.sqrt(1.0 / u ** 2 - 1.0))


def attenuation_slope_lattice(omega_hat, gamma_hat):
    """Local slope d ln α̂/d ln ω̂ at fixed γ̂ of the exact lattice (:func:`q_hat_lattice`).

    With z = ω̂/(2√(1 − iω̂γ̂)) and q̂ = 2 arcsin z, d ln z/d ln ω̂ = 1 + iω̂γ̂/(2(1 − iω̂γ̂)), so
    dq̂/d ln ω̂ = 2z/√(1 − z²) · d ln z/d ln ω̂ and the slope is Im(dq̂/d ln ω̂)/Im q̂ (γ̂ > 0: the
    principal branches, as :func:`q_hat_lattice` takes them).
    """
    w, g = _as_arrays(omega_hat, gamma_hat)
    if np.any(g <= 0):
        raise ValueError("the lattice's attenuation slope needs γ̂ > 0")
    damped = 1.0 - 1j * w * g
    z = w / (2.0 * np.sqrt(damped))
    dq = 2.0 * z / np.sqrt(1.0 - z * z) * (1.0 + 0.5j * w * g / damped)
    return np.imag(dq) / np.imag(q_hat_lattice(w, g))


def slope_crossover_lattice(gamma_hat: float, target: float = CROSSOVER_SLOPE,
                            omega_range: tuple[float, float] = (1.0e-3, 1.0e3)) -> float:
    """The first ω̂ (from below) at which the exact lattice's attenuation slope falls through ``target``.

    At fixed γ̂ the slope (:func:`attenuation_slope_lattice`) starts at 2; for ω̂γ̂ ≳ 1 it falls as in
    the continuum, but at weak damping it first rises (the band edge ω̂ = 2 steepens α̂) and falls
    through ``target`` only above the band edge, where the decay is the lattice's evanescence, not
    the dashpot's crossover.  Returned as ω̂ (multiply by γ̂ for ω̂γ̂*); NaN if the slope does not
    cross in ``omega_range``.  A scan on a log grid (400 points per decade) brackets the first
    downward crossing, Brent's method refines it to 1e-12 relative.
    """
    from scipy.optimize import brentq

    grid = np.geomspace(omega_range[0], omega_range[1], int(400 * np.log10(omega_range[1] / omega_range[0])) + 1)
    excess = attenuation_slope_lattice(grid, gamma_hat) - target
    down = np.flatnonzero((excess[:-1] >= 0) & (excess[1:] < 0))
    if not len(down):
        return float("nan")
    i = int(down[0])
    return float(brentq(lambda w: float(attenuation_slope_lattice(w, gamma_hat)) - target, grid[i], grid[i + 1],
                        xtol=1e-14, rtol=1e-12))


def q_hat_lattice_verlet(omega_hat, gamma_hat, dt_hat, kappa_hat=1.0):
    """Exact wavenumber of the chain *as integrated by LAMMPS* (velocity Verlet).

    LAMMPS' velocity Verlet evaluates the dashpot with the half-step velocity
    v_{n-1/2} = (u_n - u_{n-1})/Δt, so the time-discrete chain with deck
    coefficients κ̂ (``kappa_hat``, units of κ) and γ̂ obeys

        4 sin²(q̂/2) = Ω̂² / (κ̂ + γ̂ ŝ),
        Ω̂ = (2/Δt̂) sin(ω̂Δt̂/2),   ŝ = (1 - exp(iω̂Δt̂)) / Δt̂.

    As Δt̂ → 0, Ω̂ → ω̂ and ŝ → −iω̂, recovering :func:`q_hat_lattice` (κ̂ = 1).  With the
    deck's own coefficients (κ̂ = 1, γ̂ the physical one) the leading error is first order, a
    relative change of about ω̂Δt̂/2 in the dashpot term, plus the second-order (ω̂Δt̂)²/24 of
    undamped Verlet.  With the coefficients of :func:`corrected_contact` the relation equals
    :func:`q_hat_lattice` at the drive frequency exactly.  The timestep rule
    (:mod:`grainsound.common.timestep`) uses this relation to bound the integrator error; the
    validation tests use it to separate integrator error from extraction error.

    Parameters
    ----------
    omega_hat, gamma_hat : array_like
        ω̂ and the deck's γ̂ (units √(κm)).
    dt_hat : float
        Timestep Δt̂ = Δt √(κ/m).
    kappa_hat : float
        The deck's contact stiffness in units of κ (1 unless the dashpot is corrected).
    """
    w, g = _as_arrays(omega_hat, gamma_hat)
    dt = float(dt_hat)
    if not dt > 0:
        raise ValueError("dt_hat must be positive")
    big_omega = 2.0 / dt * np.sin(w * dt / 2.0)
    # ŝ = (1 − e^{iθ})/Δt̂ written as (2 sin²(θ/2) − i sin θ)/Δt̂: no cancellation at small θ
    s = (2.0 * np.sin(w * dt / 2.0) ** 2 - 1j * np.sin(w * dt)) / dt
    z = big_omega / (2.0 * np.sqrt(kappa_hat + g * s))
    z = np.where(np.imag(z) == 0, np.real(z) + 0j, z)
    half = np.arcsin(z)
    half = np.where(np.imag(half) < 0, np.conj(half), half)
    return 2.0 * half


def corrected_contact(omega_hat, gamma_hat, dt_hat):
    """Deck coefficients (κ̂', γ̂') that make velocity Verlet exact at the drive frequency.

    Per contact the time-discrete steady state at ω̂ obeys −Ω̂² u = −(κ̂' + γ̂'ŝ) L u
    (:func:`q_hat_lattice_verlet`), the continuous one −ω̂² u = −(1 − iω̂γ̂) L u.  Both are the
    same equation if κ̂' + γ̂'ŝ = (Ω̂²/ω̂²)(1 − iω̂γ̂); with θ = ω̂Δt̂, Re ŝ = (1 − cos θ)/Δt̂ and
    Im ŝ = −sin θ/Δt̂ this is

        γ̂' = γ̂ (Ω̂²/ω̂²) θ / sin θ,      κ̂' = Ω̂²/ω̂² − γ̂' (1 − cos θ)/Δt̂,

    both real, so they go straight into ``pair_coeff ... hooke κ̂' γ̂'``.  For small θ,
    γ̂' ≈ γ̂(1 + θ²/12) and κ̂' ≈ 1 − θ²/12 − ω̂γ̂ θ/2: the first-order dashpot error is moved
    into a slightly softer spring.  Exact for any network whose stiffness is κ L (a chain, a
    square lattice); a pre-stressed packing keeps a residual, see docs/timestep.md.

    Parameters
    ----------
    omega_hat : float
        Drive frequency ω̂ > 0; θ = ω̂Δt̂ must be below π.
    gamma_hat : float
        Physical dashpot γ̂ ≥ 0.
    dt_hat : float
        Timestep Δt̂ > 0.

    Returns
    -------
    (float, float)
        κ̂' (units of κ) and γ̂' (units of √(κm)).  κ̂' may be ≤ 0 at a coarse Δt̂; the
        timestep rule never picks such a step (it is unstable).
    """
    w, g, dt = float(omega_hat), float(gamma_hat), float(dt_hat)
    theta = w * dt
    if not (w > 0 and dt > 0 and g >= 0 and theta < np.pi):
        raise ValueError(f"corrected_contact needs ω̂ > 0, γ̂ ≥ 0, Δt̂ > 0 and ω̂Δt̂ < π, "
                         f"got ω̂={w}, γ̂={g}, Δt̂={dt}")
    ratio = (np.sin(theta / 2.0) / (theta / 2.0)) ** 2          # Ω̂²/ω̂²
    gamma_c = g * ratio * theta / np.sin(theta)
    # 1 − cos θ = 2 sin²(θ/2): no cancellation at small θ
    kappa_c = ratio - gamma_c * 2.0 * np.sin(theta / 2.0) ** 2 / dt
    return float(kappa_c), float(gamma_c)
