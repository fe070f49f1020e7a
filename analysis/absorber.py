"""The graded viscous absorber of a waves run: its exact reflection, its design, and the reflection
measured in a run's own steady state (no LAMMPS, no grainsound).

**The layer** (``lammps_inputs/waves.lmp``, :func:`grainsound.waves.plan.absorber_damping`): the bulk
grains whose initial x lies in the last L = ``absorber_length`` before the right wall, cut into n
slabs of width w = L/n, feel −η_s u̇ with η_s = S((s − ½)/n)², s = 1 … n (S = ``absorber_strength``,
in √(κ m_small)), growing towards the fixed wall.

**Its reflection in a 1D continuum** (the long-wavelength limit of the packing's longitudinal wave,
density ρ, complex modulus M' = M(1 − iω̂τ), τ the medium's dashpot time).  With u ∝ e^{−iω̂t̂} the
extra force density −ρν u̇, ν = η/m̄ the damping *rate* (m̄ the mean grain mass: η acts per grain,
so its density is η/m̄ times ρ), turns ρü = (M'u')' − ρνu̇ into u'' + q² u = 0 with

    q_s² = q₀² (1 + iν_s/ω̂),      q₀ = ω̂ / (c √(1 − iω̂τ))   (c = √(M/ρ)),

so each slab is a uniform medium of wavenumber q_s, and M' is the same in every slab: u and u' are
continuous at each slab edge.  The layer is then a stack of uniform slabs ended by a fixed wall, and
its amplitude reflection R = B/A at the entrance (u = A e^{iq₀x} + B e^{−iq₀x} in front of it) follows
exactly from the recursion of Γ(x) = (reflected/incident)(x) from the wall (u = 0: Γ = −1) towards
the entrance: across a slab Γ → Γ e^{2iq_s w}; at an edge, with y = q_right(1 − Γ_right)/(1 + Γ_right)/q_left
(u'/u continuous), Γ_left = (1 − y)/(1 + y) (:func:`staircase_reflection`).  It contains both
reflections of the WKB picture of :func:`analysis.linear_response.layer_reflection_estimate` (the
part that crosses the layer twice off the wall, e^{−2∫Im q}, and the part sent back by the ramp and
by its steps, first order in each step's (q_left − q_right)/(q_left + q_right)), and their interference.
The first step alone reflects ≈ (q_1 − q₀)/(2q₀) = iν_1/(4ω̂) = iS/(16n²m̄ω̂), so the steps need
n ≳ a few per wavelength; the smooth ramp's gradient term falls as 1/(q₀L)².

**Design** (:func:`design_absorber`): L = ``ABSORBER_WAVELENGTHS`` wavelengths 2π/Re q₀ of the 1D
Kelvin–Voigt estimate (c = the packing's quasi-static c_L, τ = γ̂: the contact's dashpot, a lower
bound of the packing's damping, which scattering and non-affine motion only raise), or, when the
medium alone brings the wall's echo below ``DESIGN_REFLECTION`` over a shorter length,
L = ln(1/DESIGN_REFLECTION)/(2 Im q₀) (the wave has decayed well before); at most ``max_length``
(the room the channel leaves for the fit).  ``SLABS_PER_WAVELENGTH`` slabs per wavelength (at least
``MIN_SLABS``; half a grain wide where λ/8 would be comparable to a grain).  S minimises the largest |R| over wave speeds c·[``SPEED_BAND``] (the packing's phase
speed departs from the estimate by dispersion and disorder; the band keeps the design off an
interference null that a 5 % error of c would undo).

**A run's reflection** (:func:`absorber_reflection`, both engines): the run's steady state with its
layer against a reference solve of the same packing whose layer reflects far less (the packing
replicated along x, a smooth layer from the same entrance several channel lengths long).  The
grains in front of the layer are the same in both, so the disorder's own back-scattering cancels
in the difference, which is the wave the layer sends back: fitted per slab as B e^{−iq(x − x_e)}
against the reference's A e^{iq(x − x_e)}, R = |B/A| (:func:`reflection_against_reference`).  A
standing-wave fit A e^{iqx} + B e^{−iqx} of the run's own field cannot separate the layer from the
disorder in these narrow channels: on the 400-disc demo packing at P̂ = 0.1, ω̂ = 0.5, γ̂ = 1 it
reads |B/A| = 0.32 with the designed layer and with the reference alike (the cross-section means
scatter by 7 % about the two-wave model), while the difference reads 5·10⁻⁴.

Units: κ = m_small = d_small = 1; ω̂, γ̂, η in the project's units; lengths and 1/q in d_small.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize_scalar

from analysis.effective_medium import effective_q
from analysis.linear_response import LinearSystem, driven_response
from analysis.waves import WavesFit

__all__ = ["ABSORBER_WAVELENGTHS", "DESIGN_REFLECTION", "MAX_REFLECTION", "SLABS_PER_WAVELENGTH", "MIN_SLABS",
           "MAX_SLABS", "FINE_SLAB_BELOW", "FINE_SLAB_WIDTH", "SPEED_BAND", "slab_damping", "staircase_reflection", "AbsorberDesign", "design_absorber",
           "REFERENCE_COPIES", "REFERENCE_SLABS", "ReflectionEstimate", "reflection_against_reference", "smooth_layer_damping",
           "MAX_ECHO_AT_WINDOW", "echo_at_window", "absorber_reflection", "with_reflection",
           "EnsembleReflection", "ensemble_reflection"]

#: The designed layer is at least this many wavelengths long (unless the wave has decayed before).
ABSORBER_WAVELENGTHS = 2.0
#: Target of the design: the medium's own round-trip decay over a decay-limited layer, and the
#: reflection the design must reach to be called sufficient (10× below :data:`MAX_REFLECTION`).
DESIGN_REFLECTION = 1.0e-3
#: A run whose measured reflection exceeds this is not reliable: a backward wave of relative
#: amplitude R modulates ln|Z| and the phase by up to R, a bias of the fitted α̂ of order R/(α̂ ℓ)
#: over a window ℓ, which at the campaign's smallest α̂ ℓ ~ 1 is R itself.
MAX_REFLECTION = 1.0e-2
#: Slabs of the staircase per wavelength (its first step reflects ∝ 1/n²).
SLABS_PER_WAVELENGTH = 8.0
#: Fewest and most slabs of a designed layer (8: the deck's former fixed count; 24: each slab is a
#: LAMMPS group, and a deck may hold 32 groups, 5 of them taken by all, the walls and the bulk).
MIN_SLABS = 8
MAX_SLABS = 24
#: Slabs narrower than this (d_small) become ``FINE_SLAB_WIDTH`` wide (see :func:`design_absorber`).
FINE_SLAB_BELOW = 2.0
FINE_SLAB_WIDTH = 0.5
#: The wave speeds, relative to the estimate, over which the design keeps |R| small.
SPEED_BAND = (0.8, 1.25)
_BAND_POINTS = 9


def slab_damping(strength: float, slabs: int) -> np.ndarray:
    """η_s = S((s − ½)/n)², s = 1 … n: the ``fix viscous`` coefficient of each slab (√(κ m_small))."""
    s = np.arange(1, int(slabs) + 1, dtype=float)
    return float(strength) * ((s - 0.5) / int(slabs)) ** 2


def staircase_reflection(q0, omega_hat: float, rates: np.ndarray, slab_width: float) -> np.ndarray:
    """Exact amplitude reflection R = B/A at the entrance of a stack of damped slabs on a fixed wall.

    Parameters
    ----------
    q0 : complex or array of complex
        Wavenumber q₀ = k̂ + iα̂ of the medium in front of the layer (per d_small).
    omega_hat : float
        ω̂.
    rates : (n,) array
        Damping rate ν_s = η_s/m̄ of each slab, from the entrance to the wall (√(κ/m_small)).
    slab_width : float
        w (d_small); the layer is n w long.

    Returns
    -------
    complex array of the shape of ``q0``: R referred to the entrance (see the module docstring).
    """
    q0 = np.asarray(q0, complex)
    rates = np.asarray(rates, float)
    gamma = -np.ones_like(q0)  # at the wall, inside the last slab
    q_right = None
    for nu in rates[::-1]:
        q = q0 * np.sqrt(1.0 + 1j * nu / omega_hat)
        if q_right is not None:
            y = q_right * (1.0 - gamma) / ((1.0 + gamma) * q)
            gamma = (1.0 - y) / (1.0 + y)
        gamma = gamma * np.exp(2j * q * slab_width)
        q_right = q
    y = q_right * (1.0 - gamma) / ((1.0 + gamma) * q0)
    return (1.0 - y) / (1.0 + y)


@dataclass(frozen=True)
class AbsorberDesign:
    """The layer chosen for one run, and why.

    Attributes
    ----------
    length : float
        L (d_small).
    strength : float
        S, the largest ``fix viscous`` coefficient (√(κ m_small)).
    slabs : int
        n.
    wavelength : float
        2π/Re q₀ of the estimate (d_small).
    decay_length : float
        1/Im q₀ (d_small).
    q_estimate_real, q_estimate_imag : float
        q₀ (per d_small).
    reflection : float
        |R| of :func:`staircase_reflection` at the estimated speed.
    reflection_band : float
        The largest |R| over the speed band :data:`SPEED_BAND`.
    limited_by : str
        What set L: ``wavelengths``, ``decay``, ``channel`` (capped by the room for the fit) or
        ``explicit`` (the config's number).
    """

    length: float
    strength: float
    slabs: int
    wavelength: float
    decay_length: float
    q_estimate_real: float
    q_estimate_imag: float
    reflection: float
    reflection_band: float
    limited_by: str

    def as_dict(self) -> dict:
        return asdict(self)


def _band_reflection(q0: complex, omega_hat: float, rates: np.ndarray, width: float) -> float:
    """The largest |R| over the speed band (q₀ scaled by 1/speed factor)."""
    factors = np.linspace(SPEED_BAND[0], SPEED_BAND[1], _BAND_POINTS)
    return float(np.abs(staircase_reflection(q0 / factors, omega_hat, rates, width)).max())


@lru_cache(maxsize=4096)  # pure; every run of a packing designs its layer twice (plan and solve)
def design_absorber(omega_hat: float, gamma_hat: float, c_hat: float, mean_mass: float, max_length: float,
                    length: float | None = None, strength: float | None = None,
                    slabs: int | None = None) -> AbsorberDesign:
    """Length, strength and slabs of the graded layer for a wave of speed ``c_hat`` at (ω̂, γ̂).

    Parameters
    ----------
    omega_hat, gamma_hat : float
        ω̂ and the contact dashpot γ̂ (the medium's τ of the estimate).
    c_hat : float
        Longitudinal speed c of the medium (d_small √(κ/m_small)), e.g. the packing's quasi-static c_L.
    mean_mass : float
        m̄, the mean mass of the grains the layer acts on (m_small): ν = η/m̄.
    max_length : float
        The longest layer the channel allows (d_small).
    length, strength, slabs : optional
        Values fixed by the config (None: designed).  A fixed length is used as it is; a fixed
        strength or slab count is kept and the rest designed around it.

    Returns
    -------
    AbsorberDesign
    """
    if not (omega_hat > 0 and c_hat > 0 and mean_mass > 0 and max_length > 0):
        raise ValueError(f"design_absorber needs ω̂, c, m̄, max_length > 0, got {omega_hat}, {c_hat}, {mean_mass}, "
                         f"{max_length}")
    q0 = complex(effective_q(omega_hat, c_hat, gamma_hat))
    wavelength, decay_length = 2.0 * math.pi / q0.real, 1.0 / q0.imag if q0.imag > 0 else math.inf
    if length is not None:
        chosen, limited_by = float(length), "explicit"
    else:
        candidates = {"wavelengths": ABSORBER_WAVELENGTHS * wavelength,
                      "decay": math.log(1.0 / DESIGN_REFLECTION) * decay_length / 2.0}
        limited_by = min(candidates, key=candidates.get)
        chosen = candidates[limited_by]
        if chosen > max_length:
            chosen, limited_by = float(max_length), "channel"
    if slabs is not None:
        n = int(slabs)
    else:
        # λ/8 slabs; where that is comparable to a grain, half a grain: slab edges spaced like the
        # grains alias with them (on the chain at ω̂ = 1, γ̂ = 0.1: 0.71 d slabs of 0.9 d spacing
        # reflect 1.8 %, 0.35 d slabs 0.2 %)
        width = wavelength / SLABS_PER_WAVELENGTH
        if width < FINE_SLAB_BELOW:
            width = FINE_SLAB_WIDTH
        n = int(min(MAX_SLABS, max(MIN_SLABS, math.ceil(chosen / width - 1e-9))))
    width = chosen / n
    shape = slab_damping(1.0, n) / mean_mass
    if strength is None:
        # S in units of m̄ω̂ (the rate that doubles q² at the wall); the optimum lies at a few
        scale = mean_mass * omega_hat
        best = minimize_scalar(lambda t: _band_reflection(q0, omega_hat, shape * scale * math.exp(t), width),
                               bounds=(math.log(1e-2), math.log(1e3)), method="bounded",
                               options={"xatol": 1e-3})
        strength = scale * math.exp(best.x)
    rates = shape * float(strength)
    return AbsorberDesign(length=chosen, strength=float(strength), slabs=n, wavelength=wavelength,
                          decay_length=decay_length, q_estimate_real=q0.real, q_estimate_imag=q0.imag,
                          reflection=float(abs(staircase_reflection(q0, omega_hat, rates, width))),
                          reflection_band=_band_reflection(q0, omega_hat, rates, width), limited_by=limited_by)


#: Length of the reference channel in copies of the packing (:func:`absorber_reflection`).
REFERENCE_COPIES = 3
#: Staircase the reference layer's strength is designed for (per grain it is smooth: finer still).
REFERENCE_SLABS = 200
#: Fewest slabs in the window of :func:`reflection_against_reference`.
MIN_REFLECTION_SLABS = 4
#: The largest echo a layer could send back to the fit window's end, relative to the forward wave
#: there, below which its reflection is not measured: a tenth of :data:`MAX_REFLECTION`, so even a
#: totally reflecting layer would bias the fit by less than the flag allows (:func:`echo_at_window`).
MAX_ECHO_AT_WINDOW = 1.0e-3


def echo_at_window(alpha_hat: float, x_entrance: float, x_window_end: float) -> float:
    """Bound of the layer's echo at the fit window's end, relative to the forward wave there.

    The wave decays as e^{−α̂x}: it reaches the layer at e^{−α̂(x_e − x_end)} of its amplitude at the
    window's end and, reflected with |R| ≤ 1, returns there at most e^{−2α̂(x_e − x_end)} of it.

    Parameters
    ----------
    alpha_hat : float
        The fitted decay rate α̂ (per d_small).
    x_entrance, x_window_end : float
        The layer's entrance x_e and the fit window's end (d_small, the same origin).

    Returns
    -------
    float
        The bound, in (0, 1]; 1 (no bound) when α̂ is not positive and finite.
    """
    if not (math.isfinite(alpha_hat) and alpha_hat > 0):
        return 1.0
    return float(math.exp(-2.0 * alpha_hat * max(x_entrance - x_window_end, 0.0)))


@dataclass(frozen=True)
class ReflectionEstimate:
    """What a run's layer sends back (:func:`reflection_against_reference`).

    Attributes
    ----------
    reflection : float
        |B/A| at the layer's entrance; NaN when it could not be estimated (``status`` says why).
    status : str
        ``ok`` or the reason.
    window_min, window_max : float
        The slabs compared (initial x, d_small).
    n_slabs : int
        Slabs compared.
    reference_reflection : float
        The reference layer's own |R| by :func:`staircase_reflection`.
    layer_reflection : float
        The run's layer's exact |R| in the effective medium (:func:`staircase_reflection` at the
        wave's q): its coherent reflection, without the disorder (see :func:`absorber_reflection`).
    """

    reflection: float
    status: str
    window_min: float
    window_max: float
    n_slabs: int
    reference_reflection: float = math.nan
    layer_reflection: float = math.nan

    def as_record(self) -> dict:
        """The ``absorber_reflection*`` entries of a run's fit."""
        return {"absorber_reflection": self.reflection, "absorber_reflection_status": self.status,
                "absorber_reflection_x_min": self.window_min, "absorber_reflection_x_max": self.window_max,
                "absorber_reflection_slabs": self.n_slabs,
                "absorber_reflection_reference": self.reference_reflection,
                "absorber_reflection_layer": self.layer_reflection}


def reflection_against_reference(z: np.ndarray, z_reference: np.ndarray, x0: np.ndarray, usable: np.ndarray,
                                 x_entrance: float, x_min: float, q: complex,
                                 slab_width: float = 1.0) -> ReflectionEstimate:
    """|R| of a layer from the field with it, Z, and with a (nearly) reflection-free reference, Z_ref.

    The grains in front of the layer are the same in both solves, so the disorder's own
    back-scattering cancels in δZ = Z − Z_ref, which is the wave the layer sends back (less the
    reference's, first order) plus its re-reflection off the driven wall (a forward wave): per slab
    of the last wavelength 2π/Re q before the entrance, the cross-section means δZ̄ and Z̄_ref; least
    squares δZ̄ = C e^{iq(x − x_e)} + B e^{−iq(x − x_e)} and Z̄_ref = A_ref e^{iq(x − x_e)} (q given),
    R = |B/(A_ref + C)|, the run's backward over its forward wave at the entrance.

    Parameters
    ----------
    z, z_reference : (N,) complex
        x-amplitudes of the same grains with the run's layer and with the reference.
    x0 : (N,) float
        Initial x.
    usable : (N,) bool
        Bulk, non-rattler grains.
    x_entrance : float
        The layer's start x_e.
    x_min : float
        The window does not reach below this (the driven wall's layer).
    q : complex
        The wave's k̂ + iα̂ (per d_small).
    slab_width : float
        Slab width (d_small).
    """
    z, z_reference, x0 = np.asarray(z, complex), np.asarray(z_reference, complex), np.asarray(x0, float)
    if not (np.isfinite(q) and q.real > 0):
        return ReflectionEstimate(math.nan, f"no wavenumber (q = {q})", math.nan, math.nan, 0)
    lo = max(x_min, x_entrance - 2.0 * math.pi / q.real)
    n_bins = int(math.floor((x_entrance - lo) / slab_width + 1e-9))
    lo = x_entrance - n_bins * slab_width
    ok = np.asarray(usable, bool) & np.isfinite(z) & np.isfinite(z_reference) & (x0 >= lo) & (x0 < x_entrance)
    index = np.floor((x0 - lo) / slab_width).astype(int)
    xs, dz, zr = [], [], []
    for b in range(n_bins):
        members = ok & (index == b)
        if members.any():
            xs.append(x0[members].mean())
            dz.append((z[members] - z_reference[members]).mean())
            zr.append(z_reference[members].mean())
    if len(xs) < MIN_REFLECTION_SLABS:
        return ReflectionEstimate(math.nan, f"{len(xs)} slabs in front of the layer (need {MIN_REFLECTION_SLABS})",
                                  lo, x_entrance, len(xs))
    xr = np.asarray(xs) - x_entrance
    forward, backward = np.exp(1j * q * xr), np.exp(-1j * q * xr)
    a_ref = np.vdot(forward, np.asarray(zr)) / np.vdot(forward, forward)
    # δZ also has a forward part: the driven wall sends what the layer reflects back again
    (c, b), *_ = np.linalg.lstsq(np.column_stack([forward, backward]), np.asarray(dz), rcond=None)
    a = a_ref + c
    if a == 0:
        return ReflectionEstimate(math.nan, "no wave reaches the layer", lo, x_entrance, len(xs))
    return ReflectionEstimate(float(abs(b / a)), "ok", lo, x_entrance, len(xs))


def smooth_layer_damping(x0: np.ndarray, bulk: np.ndarray, x_entrance: float, length: float,
                         strength: float) -> np.ndarray:
    """Per-grain η_i = S((x_i − x_e)/L)² on the bulk grains in [x_e, x_e + L] (no steps): the
    reference layer of :func:`absorber_reflection`."""
    s = (np.asarray(x0, float) - x_entrance) / length
    inside = np.asarray(bulk, bool) & (s >= 0)
    return np.where(inside, strength * np.clip(s, 0.0, 1.0) ** 2, 0.0)


def absorber_reflection(packing, omega_hat: float, gamma_hat: float, eta: np.ndarray, x_entrance: float,
                        q: complex, c_hat: float, mean_mass: float, x_min: float, slab_width: float = 1.0,
                        z: np.ndarray | None = None, network: str = "contacts", copies: int = 1,
                        system: LinearSystem | None = None, reference: LinearSystem | None = None) -> ReflectionEstimate:
    """The reflection of a run's layer on its packing, from two exact steady-state solves.

    The run's field Z (given, or solved here with the run's per-grain ``eta``) against the field of
    the same packing replicated ``REFERENCE_COPIES`` times along x (``LinearSystem.from_packing(copies=…)``:
    the first copy's grains and contacts in front of the layer are the run's) with a smooth
    quadratic layer from the same entrance to the far wall, ``REFERENCE_COPIES`` − 1 channel lengths
    longer, its strength designed by :func:`design_absorber` (its own |R|, the estimate's floor,
    ``reference_reflection``, is typically 10–50× below a two-wavelength layer's).  Continuous time:
    for a LAMMPS run this is the steady state of what it integrates to O(Δt̂²) (the engines agree to
    10⁻⁴, docs/waves.md).  :func:`reflection_against_reference` does the comparison.

    Parameters
    ----------
    packing : analysis.results.PackingResult
    omega_hat, gamma_hat : float
    eta : (N,) float
        The run's per-grain ``fix viscous`` η.
    x_entrance : float
        The layer's start.
    q : complex
        The wave's k̂ + iα̂ (the run's fit, or the design's estimate).
    c_hat, mean_mass : float
        For the reference layer's design (:func:`design_absorber`).
    x_min : float
        Lowest x of the comparison window.
    slab_width : float
    z : (N,) complex, optional
        The run's own continuous-time field (the linear engine's), to save its solve.
    network : str
        ``contacts`` or ``bonds`` (:meth:`analysis.linear_response.LinearSystem.from_packing`).
    copies : int
        The run's channel is the packing replicated this many times along x (1: the packing itself;
        more for a channel long enough for low frequencies, as ``scripts/studies/waves_low_frequency.py``).
    system, reference : LinearSystem, optional
        The run's channel and the reference channel (``REFERENCE_COPIES`` × ``copies`` copies) on
        ``network``, when the caller keeps them for several runs of the packing; built here otherwise.
    """
    if system is None:
        system = LinearSystem.from_packing(packing, network=network, copies=copies)
    if z is None:
        z = driven_response(system, omega_hat, gamma_hat, eta=eta).x_amplitude
    long = reference if reference is not None else LinearSystem.from_packing(
        packing, copies=REFERENCE_COPIES * copies, network=network)
    x_long = long.positions[:, 0]
    far_wall = float(x_long[long.walls == 1].min())
    length = far_wall - x_entrance
    # the reference layer is smooth grain by grain; its strength is the one best for a fine staircase
    design = design_absorber(omega_hat, gamma_hat, c_hat, mean_mass, length, length=length, slabs=REFERENCE_SLABS)
    eta_ref = smooth_layer_damping(x_long, long.walls == 0, x_entrance, length, design.strength)
    z_ref = driven_response(long, omega_hat, gamma_hat, eta=eta_ref).x_amplitude[:system.n_grains]
    x0 = system.positions[:, 0]
    estimate = reflection_against_reference(z, z_ref, x0, (system.walls == 0) & ~system.rattler, x_entrance, x_min,
                                            complex(q), slab_width)
    return replace(estimate, reference_reflection=design.reflection_band)


def with_reflection(fit: WavesFit, estimate: ReflectionEstimate) -> WavesFit:
    """``fit`` with the layer's reflection recorded and, when the layer's own (coherent) reflection
    ``layer_reflection`` exceeds :data:`MAX_REFLECTION`, not reliable (the reason says so).

    The flag is on the layer's exact effective-medium reflection, not on ``reflection``: in a
    disordered channel the latter also holds the back-scattering of the disorder beyond the
    entrance that a longer channel would add (random in phase from packing to packing; 3–9 % at
    ω̂ ≤ 0.2 on a 430 d, 7 d wide channel, docs/waves.md 'The absorber'), which no layer can remove
    and the window's own disorder produces alike.
    """
    reliable, reason = fit.reliable, fit.reason
    if estimate.layer_reflection > MAX_REFLECTION:
        note = (f"absorber reflection R = {estimate.layer_reflection:.2g} > {MAX_REFLECTION:g} (the layer's own, "
                f"effective medium; measured {estimate.reflection:.2g}): lengthen waves.absorber_length or leave "
                "it auto")
        reliable, reason = False, note if fit.reliable else f"{fit.reason}; {note}"
    return WavesFit(fit.fit, reliable, reason, fit.window_limits, fit.grains, estimate.as_record())


@dataclass(frozen=True)
class EnsembleReflection:
    """The layer's reflection measured on an ensemble of packings (:func:`ensemble_reflection`).

    Attributes
    ----------
    reflection : float
        |⟨B_s/A_s⟩|, the coherent reflection; NaN when not measured (``status`` says why).
    reflection_err : float
        Its jackknife standard error over the seeds.
    per_seed_median : float
        The median of |B_s/A_s|: one packing's reading, the layer's plus the disorder's back-scattering.
    n_seeds : int
        Seeds measured.
    status : str
        ``ok`` or the reason.
    """

    reflection: float
    reflection_err: float
    per_seed_median: float
    n_seeds: int
    status: str


def ensemble_reflection(fields: list[tuple[np.ndarray, np.ndarray, np.ndarray]], q: complex,
                        slab_width: float = 1.0) -> EnsembleReflection:
    """The coherent reflection of a layer from the steady fields of several packings in front of it.

    Per packing s, the grains' Z over the last wavelength 2π/Re q before its layer's entrance (at
    least ``MIN_REFLECTION_SLABS`` slabs; x measured from that entrance, ξ = x − x_e < 0) are fitted
    as A_s e^{iqξ} + B_s e^{−iqξ} (least squares, q given; grain by grain, since a slab mean of
    e^{iqξ} is not e^{iq ξ̄}); r_s = B_s/A_s is the layer's reflection plus what the disorder behind and in
    front of the window back-scatters, whose phase is random from packing to packing.  Its mean over
    the seeds keeps the layer's: R = |⟨r_s⟩| with its jackknife error over seeds.  The median of
    |r_s| is what one packing reads.

    Parameters
    ----------
    fields : list of (ξ, Z, mask)
        Per packing: grain x from its layer's entrance (d_small; the layer at ξ ≥ 0), the complex
        x-amplitudes and the grains to use (bulk, not rattlers).
    q : complex
        The coherent wave's k̂ + iα̂ (per d_small).
    slab_width : float
        d_small: a packing needs grains in ``MIN_REFLECTION_SLABS`` slabs of it.
    """
    if not (np.isfinite(q) and q.real > 0):
        return EnsembleReflection(math.nan, math.nan, math.nan, 0, f"no wavenumber (q = {q})")
    length = max(2.0 * math.pi / q.real, MIN_REFLECTION_SLABS * slab_width)
    ratios = []
    for xi, z, mask in fields:
        xi, z = np.asarray(xi, float), np.asarray(z, complex)
        use = np.asarray(mask, bool) & np.isfinite(z) & (xi >= -length) & (xi < 0.0)
        if len(np.unique(np.floor(xi[use] / slab_width))) < MIN_REFLECTION_SLABS:
            continue
        design = np.column_stack([np.exp(1j * q * xi[use]), np.exp(-1j * q * xi[use])])
        (a, b), *_ = np.linalg.lstsq(design, z[use], rcond=None)
        if a != 0:
            ratios.append(b / a)
    if len(ratios) < 2:
        return EnsembleReflection(math.nan, math.nan, math.nan, len(ratios),
                                  f"{len(ratios)} packings with {MIN_REFLECTION_SLABS} slabs before the layer")
    r = np.asarray(ratios)
    n = len(r)
    leave_one_out = np.abs((n * r.mean() - r) / (n - 1))
    error = math.sqrt((n - 1) / n * float(np.sum((leave_one_out - leave_one_out.mean()) ** 2)))
    return EnsembleReflection(float(abs(r.mean())), error, float(np.median(np.abs(r))), n, "ok")
