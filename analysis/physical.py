"""Physical units for the granular chain: SI parameters, Hertz stiffness, curves.

This module connects the dimensionless chain of :mod:`analysis.nondim` and
:mod:`analysis.theory` to the quantities ocean acousticians use (thesis §2.2,
Table 2.1): Hz, m/s, c/c_water, dB/m, dB/λ and dB/m/kHz.  It never defines a
hatted quantity itself; every ω̂, γ̂, k̂, α̂ goes through
:class:`analysis.nondim.ChainScales`, and every dispersion relation comes from
:mod:`analysis.theory`.

Symbols and units
-----------------
=============  =========  ===================================================
symbol         unit       meaning
=============  =========  ===================================================
κ              N/m        linearised contact stiffness
γ              N·s/m      normal dashpot coefficient
d              m          grain diameter
a              m          centre-to-centre spacing (default a = d, see below)
ρ              kg/m³      density used for the grain mass
m              kg         grain mass, m = ρ π d³ / 6
f*             Hz         crossover frequency, f* = κ / (2π γ)
c₀             m/s        long-wavelength speed, c₀ = a √(κ/m)
E, ν           Pa, –      Young's modulus and Poisson ratio of the grains
P₀             Pa         overburden (confining) pressure, P₀ = Δρ g h
=============  =========  ===================================================

Spacing convention
------------------
The thesis estimates c₀ ≈ d √(κ/m) in §2.2, i.e. it takes the spacing equal
to the diameter, and this module does the same by default (``spacing=None``
means a = d).  The LAMMPS chains overlap grains by 10 % (a = 0.9 d); pass
``spacing=0.9*d`` to map those.  Only c₀ and the wavenumbers per metre depend
on a; m, f*, ω̂ and γ̂ do not.

Mass density
------------
``rho_grain`` alone gives the bare grain mass.  With ``rho_fluid`` and
``porosity`` n (pore-volume fraction) the mass uses the mixture density
ρ = (1 − n) ρ_grain + n ρ_fluid, the "hybrid of grains and fluid" of thesis
§2.2 case 2 (ρ_grain = 2500, ρ_fluid = 1000, n = 0.4 give 1900 kg/m³).

Attenuation units
-----------------
α (Np/m) = Im q.  α in dB/m is 20 log₁₀(e) α = 8.686 α; in dB/λ it is that
times the wavelength λ = c/f; the "k" of the sediment-acoustics literature
(Hamilton's attenuation coefficient) is α_dB/m divided by f in kHz, in
dB/m/kHz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.nondim import ChainScales, crossover_frequency_hz
from analysis.theory import phase_speed_hat, q_hat_continuum, q_hat_lattice

__all__ = [
    "DB_PER_NEPER",
    "C_WATER_M_S",
    "G_M_S2",
    "grain_mass",
    "mixture_density",
    "overburden_pressure",
    "hertz_prefactor",
    "hertz_kappa",
    "kappa_from_c0",
    "PhysicalChain",
    "PhysicalCurves",
    "granular_wavenumber",
    "curves_from_wavenumber",
    "granular_curves",
    "dem_to_physical",
    "default_frequencies",
]

#: Decibels per neper for amplitude, 20 log₁₀(e) = 8.686 dB/Np.
DB_PER_NEPER = 20.0 / math.log(10.0)
#: Default sound speed of sea water (m/s) for c/c_water.
C_WATER_M_S = 1500.0
#: Standard gravity (m/s²).
G_M_S2 = 9.80665


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (value > 0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def mixture_density(rho_grain: float, rho_fluid: float, porosity: float) -> float:
    """Bulk density of a saturated sediment, ρ = (1 − n) ρ_grain + n ρ_fluid.

    Parameters
    ----------
    rho_grain : float
        Grain (mineral) density ρ_grain in kg/m³.
    rho_fluid : float
        Pore-fluid density ρ_fluid in kg/m³.
    porosity : float
        Porosity n, the pore-volume fraction, 0 ≤ n < 1 (the solid fraction
        φ of thesis §2.2 is 1 − n).

    Returns
    -------
    float
        ρ in kg/m³.
    """
    _positive("rho_grain", rho_grain)
    _positive("rho_fluid", rho_fluid)
    if not 0.0 <= porosity < 1.0:
        raise ValueError(f"porosity must be in [0, 1), got {porosity!r}")
    return (1.0 - porosity) * rho_grain + porosity * rho_fluid


def grain_mass(diameter: float, density: float) -> float:
    """Mass of a spherical grain, m = ρ π d³ / 6, in kg.

    Parameters
    ----------
    diameter : float
        Grain diameter d in m.
    density : float
        Density ρ in kg/m³ (grain or mixture density).
    """
    d = _positive("diameter", diameter)
    return _positive("density", density) * math.pi * d**3 / 6.0


def overburden_pressure(delta_rho: float, depth: float, g: float = G_M_S2) -> float:
    """Effective overburden pressure P₀ = Δρ g h in Pa.

    Parameters
    ----------
    delta_rho : float
        Buoyant density Δρ = ρ_s − ρ_l in kg/m³ (thesis: ≈ 1500).
    depth : float
        Depth h below the sediment surface in m.
    g : float, optional
        Gravitational acceleration in m/s² (default 9.80665).
    """
    return _positive("delta_rho", delta_rho) * _positive("depth", depth) * _positive("g", g)


def hertz_prefactor(poisson: float = 0.0) -> float:
    """Dimensionless C(ν) in κ = C(ν) E d (P₀/E)^(1/3); C(0) = (3/8)^(1/3) ≈ 0.7211.

    See :func:`hertz_kappa` for the derivation.

    Parameters
    ----------
    poisson : float, optional
        Poisson ratio ν of the grains, −1 < ν < 1/2 (default 0).
    """
    if not -1.0 < poisson < 0.5:
        raise ValueError(f"poisson ratio must be in (-1, 0.5), got {poisson!r}")
    return (3.0 / 8.0) ** (1.0 / 3.0) * (1.0 - poisson**2) ** (-2.0 / 3.0)


def hertz_kappa(
    youngs_modulus: float, diameter: float, pressure: float, poisson: float = 0.0
) -> float:
    """Linearised Hertz contact stiffness κ = dF/dδ at the static load, in N/m.

    Exact expression used (two identical spheres, diameter d = 2R):

    .. math::

        κ = (6 E^{*2} R_{eff} F_0)^{1/3}
          = \\Big(\\frac{3}{8}\\Big)^{1/3} (1-ν^2)^{-2/3}\\, E\\, d\\,
            \\Big(\\frac{P_0}{E}\\Big)^{1/3},

    derived as in thesis §2.2 but without its two approximations.  The Hertz
    force is F = (4/3) E* R_eff^(1/2) δ^(3/2) with the exact contact modulus
    1/E* = 2(1 − ν²)/E (so E* = E / (2(1 − ν²))) and R_eff = R/2 = d/4.  The
    static load per contact is F₀ = P₀ d² (thesis: P₀ = F₀/d²).  Then

    * κ = dF/dδ |_δ₀ = 2 E* R_eff^(1/2) δ₀^(1/2);
    * δ₀^(1/2) = (3 F₀ / (4 E* R_eff^(1/2)))^(1/3) from F(δ₀) = F₀;
    * so κ = 2 (3/4)^(1/3) E*^(2/3) R_eff^(1/3) F₀^(1/3) = (6 E*² R_eff F₀)^(1/3);
    * with R_eff = d/4 and F₀ = P₀ d²: κ = (3/2)^(1/3) E*^(2/3) d P₀^(1/3);
    * with E* = E/(2(1 − ν²)): κ = (3/8)^(1/3) (1 − ν²)^(−2/3) E d (P₀/E)^(1/3).

    Reduction to eq. 2.10: the thesis sets E* ≈ E/2, i.e. ν → 0, where the
    prefactor is (3/8)^(1/3) = 0.72112…, which it rounds to 0.72.  For ν = 0.25
    the exact prefactor is 0.7528 (4.4 % larger); for quartz (ν ≈ 0.08) 0.7242.

    Parameters
    ----------
    youngs_modulus : float
        Grain Young's modulus E in Pa (thesis: 5×10¹⁰).
    diameter : float
        Grain diameter d in m.
    pressure : float
        Confining pressure P₀ in Pa (see :func:`overburden_pressure`).
    poisson : float, optional
        Poisson ratio ν (default 0, the thesis's E* ≈ E/2).

    Returns
    -------
    float
        κ in N/m.
    """
    e = _positive("youngs_modulus", youngs_modulus)
    d = _positive("diameter", diameter)
    p = _positive("pressure", pressure)
    return hertz_prefactor(poisson) * e * d * (p / e) ** (1.0 / 3.0)


def kappa_from_c0(c0: float, mass: float, spacing: float) -> float:
    """Stiffness that gives a long-wave speed c₀: κ = m (c₀/a)², in N/m.

    Parameters
    ----------
    c0 : float
        Target long-wavelength speed c₀ in m/s.
    mass : float
        Grain mass m in kg.
    spacing : float
        Spacing a in m.
    """
    return _positive("mass", mass) * (_positive("c0", c0) / _positive("spacing", spacing)) ** 2


@dataclass(frozen=True)
class PhysicalChain:
    """A granular chain described by physical parameters (SI units).

    Parameters
    ----------
    kappa : float
        Contact stiffness κ in N/m.
    gamma : float
        Dashpot coefficient γ in N·s/m.
    diameter : float
        Grain diameter d in m.
    rho_grain : float
        Grain density ρ_grain in kg/m³.
    rho_fluid : float, optional
        Pore-fluid density in kg/m³; with ``porosity`` the mass uses the
        mixture density (:func:`mixture_density`).
    porosity : float, optional
        Porosity n (pore-volume fraction).
    spacing : float, optional
        Centre-to-centre spacing a in m; default a = d (thesis §2.2).
    """

    kappa: float
    gamma: float
    diameter: float
    rho_grain: float
    rho_fluid: float | None = None
    porosity: float | None = None
    spacing: float | None = None

    def __post_init__(self) -> None:
        for key in ("kappa", "gamma", "diameter", "rho_grain"):
            _positive(key, getattr(self, key))
        if (self.rho_fluid is None) != (self.porosity is None):
            raise ValueError("give both rho_fluid and porosity for a mixture density, or neither")
        if self.spacing is not None:
            _positive("spacing", self.spacing)

    @property
    def density(self) -> float:
        """Density ρ used for the mass (kg/m³): ρ_grain or the mixture density."""
        if self.rho_fluid is None:
            return float(self.rho_grain)
        return mixture_density(self.rho_grain, self.rho_fluid, self.porosity)

    @property
    def mass(self) -> float:
        """Grain mass m = ρ π d³ / 6 (kg)."""
        return grain_mass(self.diameter, self.density)

    @property
    def a(self) -> float:
        """Spacing a (m); the diameter unless ``spacing`` was given."""
        return float(self.diameter if self.spacing is None else self.spacing)

    @property
    def scales(self) -> ChainScales:
        """The reference scales (κ, m, a) of :mod:`analysis.nondim`."""
        return ChainScales(kappa=self.kappa, mass=self.mass, spacing=self.a)

    @property
    def f_star_hz(self) -> float:
        """Crossover frequency f* = κ / (2π γ) (Hz)."""
        return crossover_frequency_hz(self.kappa, self.gamma)

    @property
    def c0(self) -> float:
        """Long-wavelength speed c₀ = a √(κ/m) (m/s)."""
        return self.scales.c0

    @property
    def gamma_hat(self) -> float:
        """γ̂ = γ / √(κ m)."""
        return self.scales.gamma_hat(self.gamma)

    def omega_hat(self, frequency_hz):
        """ω̂ = 2π f √(m/κ) for frequencies f in Hz (array_like)."""
        return self.scales.omega_hat(2.0 * np.pi * np.asarray(frequency_hz, dtype=float))

    def curves(self, frequency_hz=None, model: str = "continuum", c_water: float = C_WATER_M_S):
        """Physical curves of the 1D theory (see :class:`PhysicalCurves`).

        Parameters
        ----------
        frequency_hz : array_like, optional
            Frequencies f in Hz; default :func:`default_frequencies` (10 Hz – 1 MHz).
        model : {"continuum", "lattice"}
            ``"continuum"``: long-wavelength relation (thesis eqs. 2.4/2.5);
            ``"lattice"``: exact discrete chain (needs ω̂ < 2 for propagation).
        c_water : float
            Water sound speed in m/s for the ratio c/c_water.
        """
        f = default_frequencies() if frequency_hz is None else np.asarray(frequency_hz, dtype=float)
        w_hat = self.omega_hat(f)
        if model == "continuum":
            q_hat = q_hat_continuum(w_hat, self.gamma_hat)
        elif model == "lattice":
            q_hat = q_hat_lattice(w_hat, self.gamma_hat)
        else:
            raise ValueError(f"model must be 'continuum' or 'lattice', got {model!r}")
        return dem_to_physical(w_hat, np.real(q_hat), np.imag(q_hat), self.scales, c_water)


@dataclass(frozen=True)
class PhysicalCurves:
    """Speed and attenuation versus frequency in physical units.

    Attributes
    ----------
    frequency_hz : numpy.ndarray
        f in Hz.
    speed_m_s : numpy.ndarray
        Phase speed c = ω / k in m/s.
    speed_ratio : numpy.ndarray
        c / c_water.
    alpha_np_per_m : numpy.ndarray
        Attenuation α in Np/m (amplitude).
    attenuation_db_per_m : numpy.ndarray
        8.686 α in dB/m.
    attenuation_db_per_wavelength : numpy.ndarray
        Attenuation per wavelength, 8.686 α λ with λ = c / f, in dB/λ.
    k_db_per_m_per_khz : numpy.ndarray
        Attenuation over frequency, (dB/m) / (f / 1 kHz), in dB/m/kHz.
    c_water : float
        Water sound speed (m/s) used for the ratio.
    """

    frequency_hz: np.ndarray
    speed_m_s: np.ndarray
    speed_ratio: np.ndarray
    alpha_np_per_m: np.ndarray
    attenuation_db_per_m: np.ndarray
    attenuation_db_per_wavelength: np.ndarray
    k_db_per_m_per_khz: np.ndarray
    c_water: float

    def to_dict(self) -> dict:
        """Columns as lists (for JSON / pandas)."""
        out = {key: np.asarray(getattr(self, key)).tolist() for key in self.__dataclass_fields__ if key != "c_water"}
        out["c_water"] = self.c_water
        return out


def default_frequencies(n: int = 401, f_min: float = 10.0, f_max: float = 1.0e6) -> np.ndarray:
    """Log-spaced frequencies in Hz, 10 Hz to 1 MHz by default."""
    return np.logspace(math.log10(f_min), math.log10(f_max), int(n))


def curves_from_wavenumber(frequency_hz, k_per_m, alpha_per_m, c_water: float = C_WATER_M_S) -> PhysicalCurves:
    """Build :class:`PhysicalCurves` from f (Hz), k (rad/m) and α (Np/m)."""
    f = np.asarray(frequency_hz, dtype=float)
    k = np.asarray(k_per_m, dtype=float)
    alpha = np.asarray(alpha_per_m, dtype=float)
    c_water = _positive("c_water", c_water)
    speed = 2.0 * np.pi * f / k
    db_m = DB_PER_NEPER * alpha
    return PhysicalCurves(
        frequency_hz=f,
        speed_m_s=speed,
        speed_ratio=speed / c_water,
        alpha_np_per_m=alpha,
        attenuation_db_per_m=db_m,
        attenuation_db_per_wavelength=db_m * speed / f,
        k_db_per_m_per_khz=db_m / (f / 1.0e3),
        c_water=c_water,
    )


def dem_to_physical(omega_hat, k_hat, alpha_hat, scales: ChainScales, c_water: float = C_WATER_M_S) -> PhysicalCurves:
    """Convert dimensionless (ω̂, k̂, α̂) — theory or a DEM sweep — to physical curves.

    Parameters
    ----------
    omega_hat, k_hat, alpha_hat : array_like
        ω̂, k̂ = k a and α̂ = α a (per spacing), as produced by
        :mod:`analysis.theory` or :mod:`analysis.chain_fit`.
    scales : ChainScales
        The (κ, m, a) that map the chain to physical units, e.g.
        ``PhysicalChain(...).scales``.
    c_water : float
        Water sound speed in m/s.
    """
    w = np.asarray(omega_hat, dtype=float)
    f = np.asarray(scales.omega(w)) / (2.0 * np.pi)
    # c = ĉ c₀ with ĉ = ω̂/k̂ (analysis.theory.phase_speed_hat); k from c so the two agree.
    speed = scales.speed(phase_speed_hat(w, np.asarray(k_hat, dtype=float)))
    k = 2.0 * np.pi * f / speed
    alpha = scales.wavenumber(np.asarray(alpha_hat, dtype=float))
    return curves_from_wavenumber(f, k, alpha, c_water)


#: Arbitrary reference length (m) for :func:`granular_wavenumber`; q is independent of it.
_UNIT_LENGTH_M = 1.0


def granular_wavenumber(frequency_hz, c0: float, f_star_hz: float) -> np.ndarray:
    """Long-wave granular wavenumber q = (ω/c₀) / √(1 − i f/f*), in 1/m (complex).

    Computed with :func:`analysis.theory.q_hat_continuum`: with any length L,
    ω̂ = ωL/c₀ and γ̂ = c₀/(2π f* L) give ω̂γ̂ = f/f* and q = q̂/L.

    Parameters
    ----------
    frequency_hz : array_like
        f in Hz (≥ 0).
    c0 : float
        Low-frequency sound speed c₀ in m/s.
    f_star_hz : float
        Crossover frequency f* in Hz.

    Returns
    -------
    numpy.ndarray of complex
        q = k + iα with k in rad/m and α in Np/m.
    """
    c0 = _positive("c0", c0)
    fs = _positive("f_star_hz", f_star_hz)
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    w_hat = omega * _UNIT_LENGTH_M / c0
    g_hat = c0 / (2.0 * np.pi * fs * _UNIT_LENGTH_M)
    return q_hat_continuum(w_hat, g_hat) / _UNIT_LENGTH_M


def granular_curves(frequency_hz, c0: float, f_star_hz: float, c_water: float = C_WATER_M_S) -> PhysicalCurves:
    """Physical curves of the long-wave granular model from (c₀, f*).

    Parameters
    ----------
    frequency_hz : array_like
        f in Hz (> 0).
    c0 : float
        c₀ in m/s.
    f_star_hz : float
        f* in Hz.
    c_water : float
        Water sound speed in m/s.
    """
    q = granular_wavenumber(frequency_hz, c0, f_star_hz)
    return curves_from_wavenumber(frequency_hz, np.real(q), np.imag(q), c_water)
