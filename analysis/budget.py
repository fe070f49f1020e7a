"""The attenuation budget of the coherent wave: viscous with dispersion, scattering and pre-stress.

In this contact model the dashpot matrix of a network without pre-stress is C = (γ/κ) K, so its
damped response at (ω̂, γ̂) is its undamped response at the complex frequency Ω̂,
Ω̂² = ω̂²/(1 − iω̂γ̂/κ) (:func:`analysis.linear_response.complex_frequency`, exact).  Non-affine
motion raises the dissipated and the stored energy together, so by itself it cannot raise the
attenuation above that of the complex frequency.  What separates a packing from a 1D Kelvin–Voigt
medium with γ_eff = γ is then

* **dispersion**: the undamped network's k̂(ω̂) is not ∝ ω̂; continued to Ω̂ it gives
  α̂_visc = Im k̂(Ω̂) ≈ (k̂ω̂γ̂/2)(ĉ_phase/ĉ_group) (:func:`viscous_attenuation`);
* **scattering**: the undamped network's coherent wave decays at real ω̂ (α̂_scatt, the γ̂ → 0 limit);
* **pre-stress**: the contact network's geometric term −(f/r)(I − n nᵀ) is in K but not in C, so
  the identity holds only up to it (:func:`prestress_deviation`: contacts against bonds on the same
  packing, which is the whole of the deviation because the two networks differ only there and in
  the bonds at round-off overlaps).

The contact network's own dashpots act on the normal relative velocity only, C = (γ/κ) K_n, while
its stiffness is K = K_n + K_g (K_g the geometric term).  Its damped operator is therefore, exactly,

    K − iω̂γ̂C − ω̂²M = (1 − iω̂γ̂)(K − Ω̂²M) + iω̂γ̂ K_g,

the undamped *contact* network at Ω̂ plus iω̂γ̂ K_g (:func:`prestress_damping_correction` solves for
that term's whole effect on the field).  :func:`attenuation_budget` puts the measured α̂ (damped
contact network) next to α̂_pred, the undamped contact network's response at Ω̂ (scattering,
dispersion and the pre-stress's stiffness included; no dashpot matrix used), and splits the pre-stress
part into the stiffness share (contacts against bonds, both undamped at Ω̂) and the damping share
(α̂_meas − α̂_pred, the iω̂γ̂K_g term); the budget closes if α̂_pred reproduces α̂_meas.  The bonded
network's α̂ at Ω̂ is further split into the scattering at real ω̂ and the dispersive viscous part, an
additive approximation whose own closure is reported apart (it fails near jamming: docs/linear_response.md).
Units as in :mod:`analysis.linear_response` (κ = m_small = d_small = 1; α̂, k̂ per d_small).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.linear_response import (AbsorbingLayer, DrivenResponse, LinearSystem, complex_frequency,
                                      driven_response, forced_response, undamped_equivalent)
from analysis.coherent import (MIN_JACKKNIFE_SEEDS, coherent_wave, ensemble_fit, jackknife, jackknife_ensemble_fit,
                               leave_one_out_fits, slab_profile)
from analysis.lr_physics import copies_for_length
from analysis.waves import fit_slabs

__all__ = ["PrestressDeviation", "prestress_deviation", "prestress_damping_correction", "viscous_attenuation",
           "kelvin_voigt_attenuation", "BudgetPoint", "attenuation_budget", "zero_damping_limit", "channel_fits",
           "channel_profiles", "channel_edges", "closure_with_error", "NETWORK_SOLVES"]


@dataclass(frozen=True)
class PrestressDeviation:
    """The contact network against the bonded network of the same packing at one (ω̂, γ̂).

    Attributes
    ----------
    omega_hat, gamma_hat : float
    field_difference : float
        ‖û_contacts − û_bonds‖ / ‖û_bonds‖ of the complex x amplitudes over the window's grains.
    identity_residual : float
        ‖û_contacts(ω̂, γ̂) − û_contacts,undamped(Ω̂)‖ / ‖û_contacts(ω̂, γ̂)‖ over the same grains: how far
        the contact network itself is from the complex-frequency identity (0 to round-off for bonds).
    k_contacts, k_bonds, alpha_contacts, alpha_bonds : float
        Coherent slab fits (per d_small) of the two fields over the window.
    n_grains : int
        Grains in the window (bulk, not rattlers of the contact network).
    extra_bonds : int
        Pairs the bonded network bonds beyond the contact network's contacts (round-off overlaps).
    """

    omega_hat: float
    gamma_hat: float
    field_difference: float
    identity_residual: float
    k_contacts: float
    k_bonds: float
    alpha_contacts: float
    alpha_bonds: float
    n_grains: int
    extra_bonds: int

    @property
    def k_relative(self) -> float:
        """(k̂_contacts − k̂_bonds)/k̂_bonds."""
        return (self.k_contacts - self.k_bonds) / self.k_bonds

    @property
    def alpha_relative(self) -> float:
        """(α̂_contacts − α̂_bonds)/α̂_bonds."""
        return (self.alpha_contacts - self.alpha_bonds) / self.alpha_bonds


def prestress_deviation(contacts: LinearSystem, bonds: LinearSystem, omega_hat: float, gamma_hat: float,
                        x_min: float, x_max: float, layer: AbsorbingLayer | None = None,
                        slab_width: float = 2.0) -> PrestressDeviation:
    """Contacts against bonds on the same packing: the field and the fitted α̂, k̂ (:class:`PrestressDeviation`).

    Parameters
    ----------
    contacts, bonds : LinearSystem
        ``LinearSystem.from_packing(packing, ...)`` with ``network="contacts"`` and ``"bonds"``
        (same packing, same geometry and copies).
    omega_hat, gamma_hat : float
        ω̂ and γ̂ (γ̂ > 0, or a layer: an undamped closed channel has resonances).
    x_min, x_max : float
        The fit window in the systems' x (d_small).
    layer : AbsorbingLayer, optional
        The same layer on both.
    slab_width : float
        Slab width of the coherent fit, d_small.
    """
    if contacts.positions.shape != bonds.positions.shape or not np.array_equal(contacts.positions, bonds.positions):
        raise ValueError("contacts and bonds must be built from the same packing")
    if not contacts.prestress or bonds.prestress:
        raise ValueError("pass the contact network first and the bonded network (network='bonds') second")
    x = contacts.positions[:, 0]
    mask = (contacts.walls == 0) & ~contacts.rattler & (x >= x_min) & (x < x_max)
    if not mask.any():
        raise ValueError(f"no bulk grain in the window [{x_min:g}, {x_max:g})")
    u_c = driven_response(contacts, omega_hat, gamma_hat, layer).x_amplitude
    u_b = driven_response(bonds, omega_hat, gamma_hat, layer).x_amplitude
    u_eq = undamped_equivalent(contacts, omega_hat, gamma_hat, layer).x_amplitude
    fits = [fit_slabs(x, u, mask, slab_width=slab_width, x_min=x_min, x_max=x_max, omega_hat=omega_hat, clip=0.0,
                      average="coherent") for u in (u_c, u_b)]
    contact_pairs = {tuple(p) for p in contacts.network.pairs}
    return PrestressDeviation(
        omega_hat=float(omega_hat), gamma_hat=float(gamma_hat),
        field_difference=float(np.linalg.norm(u_c[mask] - u_b[mask]) / np.linalg.norm(u_b[mask])),
        identity_residual=float(np.linalg.norm(u_c[mask] - u_eq[mask]) / np.linalg.norm(u_c[mask])),
        k_contacts=fits[0].k_hat, k_bonds=fits[1].k_hat, alpha_contacts=fits[0].alpha_hat,
        alpha_bonds=fits[1].alpha_hat, n_grains=int(mask.sum()),
        extra_bonds=int(sum(tuple(p) not in contact_pairs for p in bonds.network.pairs)))


def prestress_damping_correction(contacts: LinearSystem, omega_hat: float, gamma_hat: float,
                                 layer: AbsorbingLayer | None = None) -> DrivenResponse:
    """The whole effect on the field of the dashpots' blindness to the pre-stress: δû with
    û(ω̂, γ̂) = û_undamped(Ω̂) + δû exactly.

    The damped operator is A = (1 − iω̂γ̂/κ)(K − Ω̂²M) + (iω̂γ̂/κ) K_g (K_g = K − κ C/γ, the geometric term;
    the layer's viscous term carried over as in :func:`undamped_equivalent`), and both fields have the
    same wall motion, so A_ff δû = −(iω̂γ̂/κ) (K_g û_undamped(Ω̂))_f with the walls at rest
    (:func:`forced_response`).  Zero for a network without pre-stress.

    Parameters
    ----------
    contacts : LinearSystem
        Any network (the contact network for a non-zero result).
    omega_hat, gamma_hat : float
        ω̂ and γ̂ (continuous time).
    layer : AbsorbingLayer, optional

    Returns
    -------
    DrivenResponse
        ``displacement`` is δû (the walls 0).
    """
    geometric = contacts.stiffness - contacts.kappa * contacts.dashpot
    at_omega = undamped_equivalent(contacts, omega_hat, gamma_hat, layer)
    # the layer's own η back from its carried-over η' = η Ω̂/ω̂
    eta = (at_omega.eta * omega_hat / at_omega.omega_hat).real if layer is not None else None
    force = -1j * omega_hat * gamma_hat / contacts.kappa * (geometric @ at_omega.displacement.ravel())
    return forced_response(contacts, force.reshape(contacts.n_grains, contacts.dimension), omega_hat, gamma_hat,
                           eta=eta)


def viscous_attenuation(k_hat: float, dispersion_exponent: float, omega_hat: float, gamma_hat: float,
                        kappa: float = 1.0) -> float:
    """α̂_visc = Im k̂(Ω̂) of a dispersive, non-scattering medium, per d_small.

    The undamped network's real k̂(ω) is taken locally as k̂ (ω/ω̂)^s with s = d ln k̂/d ln ω̂
    (= ĉ_phase/ĉ_group) and continued to the complex frequency Ω̂ of (ω̂, γ̂):
    α̂_visc = k̂ |Ω̂/ω̂|^s sin(s arg Ω̂).  To first order in ω̂γ̂ this is (k̂ω̂γ̂/2) s, the 1D viscous
    attenuation times the ratio of phase to group speed; s = 1 is the 1D Kelvin–Voigt medium with
    γ_eff = γ (:func:`kelvin_voigt_attenuation`).

    Parameters
    ----------
    k_hat : float
        The undamped network's coherent wavenumber at ω̂ (per d_small).
    dispersion_exponent : float
        s = d ln k̂ / d ln ω̂ of the undamped network.
    omega_hat, gamma_hat, kappa : float
        The drive, the dashpots and the stiffness (reduced units).
    """
    ratio = complex_frequency(omega_hat, gamma_hat, kappa) / omega_hat
    return float(k_hat * abs(ratio) ** dispersion_exponent * math.sin(dispersion_exponent * np.angle(ratio)))


def kelvin_voigt_attenuation(k_hat: float, omega_hat: float, gamma_hat: float, kappa: float = 1.0) -> float:
    """α̂ of a non-dispersive 1D Kelvin–Voigt medium with γ_eff = γ and the undamped wavenumber k̂:
    q̂ = k̂ Ω̂/ω̂, α̂ = k̂ Im Ω̂/ω̂ (first order: k̂ω̂γ̂/2)."""
    return viscous_attenuation(k_hat, 1.0, omega_hat, gamma_hat, kappa)


def zero_damping_limit(gammas: np.ndarray, values: np.ndarray) -> float:
    """The γ̂ → 0 limit of a quantity measured at the two smallest positive γ̂, linearly extrapolated
    (first order in γ̂, as ``scripts/studies/lr_attenuation_split.py`` defines α̂_scatt)."""
    gammas = np.asarray(gammas, float)
    values = np.asarray(values, float)
    order = np.argsort(gammas)
    positive = order[gammas[order] > 0][:2]
    if len(positive) < 2:
        raise ValueError("the γ̂ → 0 limit needs two positive γ̂")
    (g1, g2), (v1, v2) = gammas[positive], values[positive]
    return float(v1 - g1 / (g2 - g1) * (v2 - v1))


@dataclass(frozen=True)
class BudgetPoint:
    """The attenuation budget at one (P̂, ω̂, γ̂) (per d_small).

    Attributes
    ----------
    pressure, omega_hat, gamma_hat : float
    alpha_measured : float
        The damped contact network's coherent α̂ at (ω̂, γ̂).
    alpha_predicted : float
        The undamped contact network's α̂ at the complex frequency Ω̂: scattering, dispersion and the
        pre-stress's stiffness included, the dashpots only through Ω̂.
    alpha_bonds : float
        The undamped bonded network's α̂ at Ω̂ (equal to the damped bonded network's by the identity).
    alpha_scattering : float
        The undamped bonded network's α̂ at real ω̂ (γ̂ → 0 limit, :func:`zero_damping_limit`).
    alpha_viscous : float
        :func:`viscous_attenuation` with the undamped bonded network's k̂ and s.
    alpha_kelvin_voigt : float
        :func:`kelvin_voigt_attenuation`: what γ_eff = γ in a 1D medium gives.
    k_undamped, dispersion_exponent : float
        The bonded network's k̂ (γ̂ → 0 limit) and s = d ln k̂/d ln ω̂ (= ĉ_phase/ĉ_group).
    """

    pressure: float
    omega_hat: float
    gamma_hat: float
    alpha_measured: float
    alpha_predicted: float
    alpha_bonds: float
    alpha_scattering: float
    alpha_viscous: float
    alpha_kelvin_voigt: float
    k_undamped: float
    dispersion_exponent: float

    @property
    def alpha_prestress(self) -> float:
        """α̂_measured − α̂_bonds: the whole pre-stress part (stiffness and damping shares)."""
        return self.alpha_measured - self.alpha_bonds

    @property
    def alpha_prestress_stiffness(self) -> float:
        """α̂_predicted − α̂_bonds: what the geometric term K_g in the stiffness changes (both undamped at Ω̂)."""
        return self.alpha_predicted - self.alpha_bonds

    @property
    def alpha_prestress_damping(self) -> float:
        """α̂_measured − α̂_predicted: the iω̂γ̂K_g term (the dashpots do not see the pre-stress)."""
        return self.alpha_measured - self.alpha_predicted

    @property
    def alpha_dispersion(self) -> float:
        """α̂_visc − α̂_KV: the part of the viscous attenuation that phase over group speed adds."""
        return self.alpha_viscous - self.alpha_kelvin_voigt

    @property
    def closure(self) -> float:
        """(α̂_predicted − α̂_measured)/α̂_measured: how well the undamped packing at Ω̂ predicts the
        damped packing's attenuation."""
        return (self.alpha_predicted - self.alpha_measured) / self.alpha_measured

    @property
    def additive_closure(self) -> float:
        """(α̂_scatt + α̂_visc − α̂_bonds)/α̂_measured: how well scattering at ω̂ plus the dispersive
        viscous decay at Ω̂ add up to the bonded network's exact complex-frequency response."""
        return (self.alpha_scattering + self.alpha_viscous - self.alpha_bonds) / self.alpha_measured


def attenuation_budget(pressure: float, omegas: np.ndarray, gammas: np.ndarray, alpha_contacts: np.ndarray,
                       alpha_predicted: np.ndarray, alpha_bonds: np.ndarray, k_bonds: np.ndarray,
                       kappa: float = 1.0) -> list[BudgetPoint]:
    """The budget of every (ω̂, γ̂ > 0) of a grid (:class:`BudgetPoint`).

    Parameters
    ----------
    pressure : float
        P̂ (a label).
    omegas : (W,) array
        ω̂, ascending (≥ 2 values: the dispersion exponent is d ln k̂/d ln ω̂ across them,
        central differences inside, one-sided at the ends).
    gammas : (G,) array
        γ̂; the two smallest positive ones give the γ̂ → 0 limits.
    alpha_contacts : (W, G) array
        Measured α̂ of the damped contact network.
    alpha_predicted : (W, G) array
        α̂ of the undamped contact network at Ω̂(ω̂, γ̂).
    alpha_bonds, k_bonds : (W, G) arrays
        α̂, k̂ of the undamped bonded network at Ω̂(ω̂, γ̂).
    """
    omegas = np.asarray(omegas, float)
    gammas = np.asarray(gammas, float)
    if len(omegas) < 2 or np.any(np.diff(omegas) <= 0):
        raise ValueError("omegas must be at least 2 ascending values")
    alpha_scatt = np.array([zero_damping_limit(gammas, row) for row in np.asarray(alpha_bonds)])
    k0 = np.array([zero_damping_limit(gammas, row) for row in np.asarray(k_bonds)])
    slope = np.gradient(np.log(k0), np.log(omegas))
    points = []
    for i, w in enumerate(omegas):
        for j, g in enumerate(gammas):
            if g <= 0:
                continue
            points.append(BudgetPoint(
                pressure=float(pressure), omega_hat=float(w), gamma_hat=float(g),
                alpha_measured=float(alpha_contacts[i][j]), alpha_predicted=float(alpha_predicted[i][j]),
                alpha_bonds=float(alpha_bonds[i][j]), alpha_scattering=float(alpha_scatt[i]),
                alpha_viscous=viscous_attenuation(k0[i], slope[i], w, g, kappa),
                alpha_kelvin_voigt=kelvin_voigt_attenuation(k0[i], w, g, kappa),
                k_undamped=float(k0[i]), dispersion_exponent=float(slope[i])))
    return points


#: The solves of the budget: the damped contact network (the measurement), the undamped contact network at
#: Ω̂ (the prediction) and the undamped bonded network at Ω̂ (its damped response by the identity; the damped
#: bonded network is there to check that): network and solver of each.
NETWORK_SOLVES = {"damped_contacts": ("contacts", driven_response),
                  "undamped_contacts": ("contacts", undamped_equivalent),
                  "undamped_bonds": ("bonds", undamped_equivalent),
                  "damped_bonds": ("bonds", driven_response)}


def channel_edges(packings: list, slab_width: float = 2.0) -> np.ndarray:
    """Slab edges of the split's fit window: 3 d after the driven wall's inner face to 6 d before the end of
    the shortest packing (the first copy of each channel).

    Parameters
    ----------
    packings : list of PackingResult
    slab_width : float
        d_small.

    Returns
    -------
    (S + 1,) array
        Edges in d_small from the driven wall's inner face.
    """
    window = min(p.box_lengths[0] for p in packings) - 9.0
    return np.arange(3.0, 3.0 + window + 1e-9, slab_width)


def channel_profiles(packings: list, omega_hat: float, gammas: list[float], solve: str = "damped_contacts",
                     slab_width: float = 2.0, c_guess: float = 0.65, systems: dict | None = None) -> dict:
    """Per-packing slab profiles of one ω̂ at several γ̂ in the channels of the attenuation split.

    The geometry of ``scripts/studies/lr_attenuation_split.py`` (docs/linear_response.md, 'Attenuation:
    viscous and scattering parts'): each packing followed by periodic copies that hold a designed
    3 λ absorbing layer (λ from ``c_guess``), the fit window the first copy from 3 d after the driven
    wall to 6 d before its end (:func:`channel_edges`), slabs of ``slab_width``.  ``solve`` is a key of :data:`NETWORK_SOLVES`;
    the layer is the same for every solve (mapped to Ω̂ by :func:`undamped_equivalent`).

    Parameters
    ----------
    packings : list of PackingResult
    omega_hat : float
    gammas : list of float
    solve : str
        ``damped_contacts``, ``undamped_contacts`` or ``undamped_bonds``.
    slab_width, c_guess : float
        Slab width (d_small) and the speed that sizes the layer and the copies.
    systems : dict, optional
        Cache of built systems by (packing index, copies, network), shared between calls.

    The fitted grains are the contact network's bulk non-rattlers for every solve (the bonded
    network also bonds the round-off overlaps of rattlers, which would otherwise enter its fit).

    Returns
    -------
    dict
        γ̂ → list of :class:`analysis.coherent.SlabProfile`, one per packing, in the order given.
    """
    if solve not in NETWORK_SOLVES:
        raise ValueError(f"solve must be one of {sorted(NETWORK_SOLVES)}, got {solve!r}")
    network, solver = NETWORK_SOLVES[solve]
    systems = {} if systems is None else systems
    edges = channel_edges(packings, slab_width)
    wavelength = 2 * math.pi * c_guess / omega_hat
    profiles = {g: [] for g in gammas}
    for index, packing in enumerate(packings):
        n = copies_for_length(packing.box_lengths[0], packing.box_lengths[0] + 3 * wavelength + 10.0)
        for net in {"contacts", network}:
            if (index, n, net) not in systems:
                systems[(index, n, net)] = LinearSystem.from_packing(packing, copies=n, network=net)
        system = systems[(index, n, network)]
        x = system.positions[:, 0] - system.positions[system.walls == -1, 0].max()
        layer = AbsorbingLayer.designed(system, omega_hat, omega_hat / c_guess, 3.0)
        # the same grains for every solve: the contact network's bulk non-rattlers
        contacts = systems[(index, n, "contacts")]
        mask = (contacts.walls == 0) & ~contacts.rattler
        for gamma in gammas:
            try:
                response = solver(system, omega_hat, gamma, layer)
            except np.linalg.LinAlgError as error:
                raise np.linalg.LinAlgError(f"{solve} of packing {index} ({packing.path}) at ω̂ = {omega_hat:g}, "
                                            f"γ̂ = {gamma:g}: {error}") from error
            profiles[gamma].append(slab_profile(x, response.x_amplitude, mask, edges))
    return profiles


def closure_with_error(measured: list, predicted: list, omega_hat: float, slab_width: float,
                       n_slabs: int | None = None) -> tuple[float, float]:
    """(α̂_pred/α̂_meas − 1, its jackknife error) of two solves' per-packing profiles over the same slabs.

    Both fits of each replicate leave out the same packing (the two solves see the same grains, so their
    incoherent fields are correlated and their ratio is far better determined than either).  The error is
    NaN below :data:`analysis.coherent.MIN_JACKKNIFE_SEEDS` packings.

    Parameters
    ----------
    measured, predicted : list of SlabProfile
        One per packing, in the same order (:func:`channel_profiles` of two solves).
    omega_hat, slab_width : float
    n_slabs : int, optional
        The first slabs fitted (default all).
    """
    if len(measured) != len(predicted):
        raise ValueError(f"{len(measured)} measured against {len(predicted)} predicted profiles")
    closure = (ensemble_fit(predicted, omega_hat, slab_width, n_slabs).alpha_hat
               / ensemble_fit(measured, omega_hat, slab_width, n_slabs).alpha_hat - 1.0)
    if len(measured) < MIN_JACKKNIFE_SEEDS:
        return float(closure), math.nan
    pairs = zip(leave_one_out_fits(measured, omega_hat, slab_width, n_slabs),
                leave_one_out_fits(predicted, omega_hat, slab_width, n_slabs))
    return float(closure), jackknife([p.alpha_hat / m.alpha_hat - 1.0 for m, p in pairs])


def channel_fits(packings: list, omega_hat: float, gammas: list[float], solve: str = "damped_contacts",
                 slab_width: float = 2.0, c_guess: float = 0.65, systems: dict | None = None) -> dict:
    """Ensemble coherent fits of :func:`channel_profiles` (the coherent field averaged over slabs and
    packings, jackknife errors over packings).

    Returns
    -------
    dict
        γ̂ → (SlabFit, α̂ jackknife error, k̂ jackknife error).
    """
    profiles = channel_profiles(packings, omega_hat, gammas, solve, slab_width, c_guess, systems)
    return {g: jackknife_ensemble_fit(profiles[g], omega_hat, slab_width) for g in gammas}


#: The solves the budget table fits at every point (:data:`NETWORK_SOLVES` keys).
BUDGET_SOLVES = ("damped_contacts", "undamped_contacts", "undamped_bonds")


def budget_table(packings: list, pressure: float, omegas, gammas, slab_width: float = 2.0) -> tuple[list, list]:
    """The attenuation budget of one pressure's packings at every (ω̂, γ̂), as rows.

    At each point the measured coherent wave (the damped contact network's, :func:`analysis.coherent.coherent_wave`)
    sets the window: where its coherent intensity dominates the n-seed mean's incoherent remainder and its phase
    is followed; every solve of :data:`BUDGET_SOLVES` is fitted over the same slabs, the closure's jackknife error
    comes from :func:`closure_with_error`, and the point counts as resolved where the measured wave is reliable.

    Parameters
    ----------
    packings : list of PackingResult
        One pressure's packings (the channels of :func:`channel_profiles`).
    pressure : float
        P̂ (a label).
    omegas : sequence of float
        ω̂, ascending (≥ 2: :func:`attenuation_budget`).
    gammas : sequence of float
        γ̂; the two smallest positive give the γ̂ → 0 limits; γ̂ = 0 rows (the undamped channel at real ω̂) go to
        the second list only.
    slab_width : float
        d_small.

    Returns
    -------
    rows : list of dict
        One per (ω̂, γ̂ > 0): the :class:`BudgetPoint` fields and shares, ``closure``, ``closure_err``,
        ``alpha_measured_err``, ``alpha_predicted_err``, ``window`` (d), ``reliable``, ``additive_closure``.
    scattering_rows : list of dict
        One per ω̂ when γ̂ = 0 is in ``gammas``: the undamped contact network's coherent α̂, k̂ at real ω̂.
    """
    omegas, gammas = list(omegas), list(gammas)
    shape = (len(omegas), len(gammas))
    systems: dict = {}
    alpha = {solve: np.zeros(shape) for solve in BUDGET_SOLVES}
    k_bonds, k_contacts = np.zeros(shape), np.zeros(shape)
    closure_err, measured_err, predicted_err = (np.full(shape, np.nan) for _ in range(3))
    window, reliable = np.zeros(shape), np.zeros(shape, bool)
    edges = channel_edges(packings, slab_width)
    for i, omega in enumerate(omegas):
        profiles = {solve: channel_profiles(packings, omega, gammas, solve, slab_width, systems=systems)
                    for solve in BUDGET_SOLVES}
        for j, gamma in enumerate(gammas):
            measured = profiles["damped_contacts"][gamma]
            wave = coherent_wave(measured, edges, omega)
            n_slabs = wave.coherent_slabs
            window[i, j], reliable[i, j] = n_slabs * slab_width, wave.reliable
            fits = {solve: ensemble_fit(profiles[solve][gamma], omega, slab_width, n_slabs) for solve in BUDGET_SOLVES}
            for solve in BUDGET_SOLVES:
                alpha[solve][i, j] = fits[solve].alpha_hat
            k_bonds[i, j], k_contacts[i, j] = fits["undamped_bonds"].k_hat, fits["damped_contacts"].k_hat
            predicted = profiles["undamped_contacts"][gamma]
            _, closure_err[i, j] = closure_with_error(measured, predicted, omega, slab_width, n_slabs)
            if len(packings) >= MIN_JACKKNIFE_SEEDS:
                measured_err[i, j] = jackknife([f.alpha_hat for f in leave_one_out_fits(measured, omega, slab_width,
                                                                                        n_slabs)])
                predicted_err[i, j] = jackknife([f.alpha_hat for f in leave_one_out_fits(predicted, omega, slab_width,
                                                                                         n_slabs)])
    scattering_rows = [dict(pressure=pressure, omega_hat=omega, n_seeds=len(packings),
                            alpha_scattering=alpha["damped_contacts"][i, j], alpha_scattering_err=measured_err[i, j],
                            k_hat=k_contacts[i, j], window=window[i, j], reliable=bool(reliable[i, j]),
                            alpha_bonds=alpha["undamped_bonds"][i, j])
                       for j in np.flatnonzero(np.asarray(gammas) == 0.0) for i, omega in enumerate(omegas)]
    index = {(float(w), float(g)): (i, j) for i, w in enumerate(omegas) for j, g in enumerate(gammas)}
    rows = []
    for point in attenuation_budget(pressure, omegas, gammas, alpha["damped_contacts"], alpha["undamped_contacts"],
                                    alpha["undamped_bonds"], k_bonds):
        i, j = index[(point.omega_hat, point.gamma_hat)]
        rows.append(dict(pressure=pressure, omega_hat=point.omega_hat, gamma_hat=point.gamma_hat,
                         n_seeds=len(packings), alpha_measured=point.alpha_measured,
                         alpha_measured_err=measured_err[i, j], alpha_predicted=point.alpha_predicted,
                         alpha_predicted_err=predicted_err[i, j], alpha_bonds=point.alpha_bonds,
                         alpha_prestress=point.alpha_prestress,
                         alpha_prestress_stiffness=point.alpha_prestress_stiffness,
                         alpha_prestress_damping=point.alpha_prestress_damping,
                         alpha_scattering=point.alpha_scattering, alpha_viscous=point.alpha_viscous,
                         alpha_kelvin_voigt=point.alpha_kelvin_voigt, alpha_dispersion=point.alpha_dispersion,
                         k_undamped=point.k_undamped, phase_over_group_speed=point.dispersion_exponent,
                         prestress_share=point.alpha_prestress / point.alpha_measured,
                         closure=point.closure, closure_err=closure_err[i, j], window=window[i, j],
                         reliable=bool(reliable[i, j]), additive_closure=point.additive_closure))
    return rows, scattering_rows
