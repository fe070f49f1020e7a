"""An effective 1D medium per pressure: κ_eff and γ_eff fitted to a packing's α̂(ω̂), k̂(ω̂) (docs/waves.md).

The thesis's hypothesis (Swartz 2023, ch. 5): a packing behaves like the 1D Kelvin–Voigt chain of
its contacts with an effective stiffness and an effective, larger dashpot, more so at lower
pressure.  The 1D relation is that of :mod:`analysis.theory` for a chain of unit mass and unit
spacing (one d_small) with spring κ_eff and dashpot γ_eff:

* ``continuum``: q̂ = ω̂ / (c_eff √(1 − iω̂τ_eff)) (eqs. 2.4/2.5),
* ``lattice``: the exact chain dispersion :func:`analysis.theory.q_hat_lattice` at ω̂/c_eff, τ_eff c_eff,

with c_eff = √κ_eff (the long-wavelength speed) and τ_eff = γ_eff/κ_eff (the medium's relaxation
time, η/M of a Kelvin–Voigt continuum of modulus M and viscosity η).  For the chain itself
τ = γ̂ (κ = 1), so **γ_eff/γ := τ_eff/γ̂**, the dashpot time of the medium in units of the contact's
γ/κ, is the ratio the hypothesis is about (it is independent of how κ_eff and the mass are split);
``gamma_eff`` = τ_eff κ_eff is also reported.

The fit is a weighted least squares of k̂ and α̂ jointly (scipy ``least_squares``, log-parameters so
both stay positive), each point weighted by its uncertainty (the std over seeds, floored at
``floor`` of the value so that one tight point cannot dominate).  The scatter of a disordered packing
(its own attenuation, growing as ω̂⁴…ω̂³ towards ω̂*) is not in the model: a fit over a range where
scattering matters puts it into τ_eff, which then depends on γ̂ (fit per γ̂ to see it).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import least_squares

from analysis.theory import q_hat_continuum, q_hat_lattice

__all__ = ["EffectiveMedium", "effective_q", "fit_effective_medium"]


def effective_q(omega_hat, c_eff: float, tau_eff: float, model: str = "continuum") -> np.ndarray:
    """q̂ = k̂ + iα̂ (per d_small) of the effective chain (see the module docstring)."""
    w = np.asarray(omega_hat, float) / c_eff
    if model == "continuum":
        return np.asarray(q_hat_continuum(w, tau_eff * c_eff), complex)
    if model == "lattice":
        return np.asarray(q_hat_lattice(w, tau_eff * c_eff), complex)
    raise ValueError(f"model must be 'continuum' or 'lattice', got {model!r}")


@dataclass(frozen=True)
class EffectiveMedium:
    """Fitted effective chain of one pressure (and γ̂).

    Attributes
    ----------
    c_eff, c_eff_err : float
        √κ_eff, d√(κ/m).
    tau_eff, tau_eff_err : float
        γ_eff/κ_eff (time units √(m/κ)).
    kappa_eff, gamma_eff : float
        c_eff² and τ_eff c_eff² (unit mass and spacing).
    gamma_ratio, gamma_ratio_err : float
        γ_eff/γ := τ_eff/γ̂.
    rms_k, rms_alpha : float
        rms relative misfit of k̂ and α̂ (how well the curve collapses onto the 1D relation).
    n_points : int
    model : str
    """

    c_eff: float
    c_eff_err: float
    tau_eff: float
    tau_eff_err: float
    kappa_eff: float
    gamma_eff: float
    gamma_ratio: float
    gamma_ratio_err: float
    rms_k: float
    rms_alpha: float
    n_points: int
    model: str

    def as_dict(self) -> dict:
        return asdict(self)


def fit_effective_medium(omega_hat, k_hat, alpha_hat, gamma_hat: float, k_err=None, alpha_err=None,
                         model: str = "continuum", floor: float = 0.01) -> EffectiveMedium:
    """Fit c_eff, τ_eff of the effective chain to k̂(ω̂), α̂(ω̂) at one contact γ̂.

    Parameters
    ----------
    omega_hat, k_hat, alpha_hat : arrays
        The measured (reliable) points.
    gamma_hat : float
        The contacts' γ̂ (for γ_eff/γ).
    k_err, alpha_err : arrays, optional
        Uncertainties (std over seeds); floored at ``floor`` × the value.  Default: ``floor`` × value.
    """
    w = np.asarray(omega_hat, float)
    k = np.asarray(k_hat, float)
    a = np.asarray(alpha_hat, float)
    if len(w) < 2:
        raise ValueError(f"need at least 2 points for 2 parameters, got {len(w)}")
    sk = np.maximum(np.nan_to_num(np.asarray(k_err, float), nan=0.0) if k_err is not None else 0.0, floor * np.abs(k))
    sa = np.maximum(np.nan_to_num(np.asarray(alpha_err, float), nan=0.0) if alpha_err is not None else 0.0,
                    floor * np.abs(a))

    def residual(p):
        q = effective_q(w, math.exp(p[0]), math.exp(p[1]), model)
        return np.concatenate([(q.real - k) / sk, (q.imag - a) / sa])

    c0 = float(np.median(w / k))
    tau0 = float(np.median(2 * a / np.maximum(k * w, 1e-12)))  # α ≈ kωτ/2 at small ωτ
    sol = least_squares(residual, [math.log(c0), math.log(max(tau0, 1e-6))], method="lm")
    c_eff, tau_eff = math.exp(sol.x[0]), math.exp(sol.x[1])
    try:
        dof = max(2 * len(w) - 2, 1)
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * max(float(np.sum(sol.fun**2)) / dof, 1.0)
        c_err, tau_err = c_eff * math.sqrt(cov[0, 0]), tau_eff * math.sqrt(cov[1, 1])
    except np.linalg.LinAlgError:
        c_err = tau_err = math.nan
    q = effective_q(w, c_eff, tau_eff, model)
    return EffectiveMedium(c_eff=c_eff, c_eff_err=c_err, tau_eff=tau_eff, tau_eff_err=tau_err, kappa_eff=c_eff**2,
                           gamma_eff=tau_eff * c_eff**2, gamma_ratio=tau_eff / gamma_hat,
                           gamma_ratio_err=tau_err / gamma_hat,
                           rms_k=float(np.sqrt(np.mean((q.real / k - 1) ** 2))),
                           rms_alpha=float(np.sqrt(np.mean((q.imag / a - 1) ** 2))), n_points=len(w), model=model)
