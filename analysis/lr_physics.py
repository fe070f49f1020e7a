"""Physics and cost studies built on the exact linear response (:mod:`analysis.linear_response`).

Pieces reused by ``scripts/studies/lr_attenuation_split.py``, ``scripts/studies/lr_table21.py``,
``scripts/studies/lr_boson_peak.py`` and ``scripts/benchmarks/lr_cost.py`` (the ensemble-coherent
field over slabs and seeds is :mod:`analysis.coherent`'s):

* :func:`power_law_fit`: a weighted log-log fit α̂ = A ω̂^n with the standard error of n;
* :func:`boson_peak_frequency`: ω* as the maximum of the reduced density of states
  D(ω)/ω^(D−1), and :func:`excess_coordination` (ΔZ = Z − 2D of the rattler-free backbone);
* :func:`copies_for_length`, :func:`physical_case` (thesis Table 2.1 in SI units) and
  :func:`lammps_cost_estimate` (the explicit-integrator cost of the same steady state).

Units as in :mod:`analysis.linear_response`: κ = m_small = d_small = 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.linear_response import LinearSystem
from analysis.physical import PhysicalChain, PhysicalCurves, dem_to_physical

__all__ = ["TABLE_2_1", "PowerLaw", "power_law_fit", "BosonPeak",
           "boson_peak_frequency", "boson_peak_from_counts", "boson_peak_counting_error", "excess_coordination", "copies_for_length", "physical_case",
           "LammpsCost", "lammps_cost_estimate"]

#: Thesis Table 2.1 (§2.2): κ (N/m), γ (N·s/m), d (m), ρ (kg/m³); case 2 with the mixture density
#: ρ = 0.6·2500 + 0.4·1000 = 1900 kg/m³ the table lists.
TABLE_2_1 = {
    "case 1": dict(kappa=5e3, gamma=0.1, diameter=1e-4, rho_grain=2500.0),
    "case 2": dict(kappa=3.3e5, gamma=10.0, diameter=1e-4, rho_grain=2500.0, rho_fluid=1000.0, porosity=0.4),
}


@dataclass(frozen=True)
class PowerLaw:
    """y = A xⁿ from a weighted least-squares line in log-log.

    Attributes
    ----------
    exponent, exponent_stderr : float
        n and its standard error (from the weights if given, else from the residual scatter).
    prefactor : float
        A.
    n_points : int
    """

    exponent: float
    exponent_stderr: float
    prefactor: float
    n_points: int


def power_law_fit(x: np.ndarray, y: np.ndarray, y_stderr: np.ndarray | None = None) -> PowerLaw:
    """Fit y = A xⁿ to positive (x, y) by least squares on ln y = ln A + n ln x.

    Parameters
    ----------
    x, y : arrays
        Points; non-positive or non-finite ones are dropped.
    y_stderr : array, optional
        Standard errors of y; the weights are (y/σ_y)², i.e. 1/σ² of ln y.  The exponent's error
        is then the larger of the weighted one and the one from the residual scatter (reduced χ²
        above 1 inflates it).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    sig = np.full_like(y, np.nan) if y_stderr is None else np.asarray(y_stderr, float)
    ok = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if y_stderr is not None:
        ok &= np.isfinite(sig) & (sig > 0)
    if ok.sum() < 2:
        return PowerLaw(math.nan, math.nan, math.nan, int(ok.sum()))
    lx, ly = np.log(x[ok]), np.log(y[ok])
    w = np.ones_like(lx) if y_stderr is None else (y[ok] / sig[ok]) ** 2
    design = np.column_stack([np.ones_like(lx), lx])
    cov = np.linalg.inv(design.T @ (w[:, None] * design))
    coef = cov @ design.T @ (w * ly)
    resid = ly - design @ coef
    dof = max(len(lx) - 2, 1)
    chi2 = float(np.sum(w * resid**2) / dof)
    scale = chi2 if y_stderr is None else max(chi2, 1.0)
    err = math.sqrt(cov[1, 1] * scale) if len(lx) > 2 or y_stderr is not None else math.nan
    return PowerLaw(exponent=float(coef[1]), exponent_stderr=err, prefactor=float(math.exp(coef[0])),
                    n_points=int(ok.sum()))


@dataclass(frozen=True)
class BosonPeak:
    """The maximum of the reduced density of states D(ω̂)/ω̂^(D−1).

    Attributes
    ----------
    omega_star : float
        ω̂* (the boson-peak frequency), from a parabola through the largest bin and its two
        neighbours in (ln ω̂, ln D/ω̂^(D−1)).
    bin_centres, reduced : arrays
        Geometric bin centres and D(ω̂)/ω̂^(D−1) (D normalised to ∫D dω̂ = 1).
    at_lower_edge : bool
        The largest bin is the lowest one searched: ω̂* is then only an upper bound.
    """

    omega_star: float
    bin_centres: np.ndarray
    reduced: np.ndarray
    at_lower_edge: bool = False


def boson_peak_frequency(omega_hat: np.ndarray, dimension: int, bins_per_decade: int = 12,
                         omega_min: float | None = None) -> BosonPeak:
    """ω̂* as the frequency of the maximum of D(ω̂)/ω̂^(D−1) ("boson peak").

    Debye scaling is D(ω) ∝ ω^(D−1); the reduced DOS is flat in a Debye solid and has a maximum
    where the excess (non-affine, "anomalous") modes set in.  Its position is the standard
    operational ω* of jammed packings: it tracks the crossover frequency of Silbert, Liu & Nagel
    (PRL 95, 098301, 2005), ω* ∝ ΔZ, and Wyart, Nagel & Witten's marginal-stability argument
    (EPL 72, 486, 2005).  Unlike a threshold on the cumulative count against a Debye prefactor,
    it needs no sound speeds, no fitted Debye level and no threshold, and it exists as soon as
    the spectrum is resolved around the peak (log bins: ``bins_per_decade``).

    Parameters
    ----------
    omega_hat : array
        Non-zero mode frequencies (all modes of a packing: dense eigensolve).
    dimension : int
        D.
    bins_per_decade : int
        Log-spaced bins.
    omega_min : float, optional
        Lowest frequency binned (default: the lowest mode): the discrete lowest shells of a
        small box give a noisy reduced DOS that must not be taken for the peak.
    """
    w = np.sort(np.asarray(omega_hat, float))
    w = w[w > 0]
    lo = w[0] if omega_min is None else omega_min
    n_bins = max(int(math.ceil(math.log10(w[-1] / lo) * bins_per_decade)), 3)
    edges = np.geomspace(lo, w[-1] * (1 + 1e-12), n_bins + 1)
    return boson_peak_from_counts(edges, np.searchsorted(w, edges, side="left"), len(w), dimension)


def boson_peak_from_counts(edges: np.ndarray, below: np.ndarray, n_modes: int, dimension: int,
                           min_modes: int = 0) -> BosonPeak:
    """ω̂* from cumulative mode counts N(ω̂) at bin edges (:func:`analysis.linear_response.mode_counts`).

    The same estimator as :func:`boson_peak_frequency` (which bins the frequencies themselves): D(ω̂) in
    each bin is ΔN/(n_modes Δω̂), reduced by ω̂^(D−1) at the bin's geometric centre, and ω̂* is the
    vertex of the parabola through the largest bin and its neighbours in (ln ω̂, ln D/ω̂^(D−1)).

    Parameters
    ----------
    edges : (m + 1,) array
        Ascending bin edges, √(κ/m_small).
    below : (m + 1,) int array
        Non-zero modes below each edge.
    n_modes : int
        All non-zero modes (the normalisation ∫ D dω̂ = 1).
    dimension : int
        D.
    min_modes : int
        The maximum is searched only from the first bin holding at least this many modes on: the
        lowest bins of a box hold a few degenerate shells of plane waves, whose reduced DOS is their
        discreteness (±1/√n), not a density.
    """
    edges = np.asarray(edges, float)
    count = np.diff(np.asarray(below, float))
    centres = np.sqrt(edges[1:] * edges[:-1])
    density = count / (n_modes * np.diff(edges))
    reduced = density / centres ** (dimension - 1)
    first = int(np.argmax(count >= min_modes)) if np.any(count >= min_modes) else len(count) - 1
    i = first + int(np.argmax(reduced[first:]))
    star = centres[i]
    if first < i < len(reduced) - 1 and np.all(reduced[i - 1:i + 2] > 0):
        lx = np.log(centres[i - 1:i + 2])
        ly = np.log(reduced[i - 1:i + 2])
        a, b, _ = np.polyfit(lx, ly, 2)
        if a < 0:
            star = float(np.exp(np.clip(-b / (2 * a), lx[0], lx[2])))
    return BosonPeak(omega_star=float(star), bin_centres=centres, reduced=reduced, at_lower_edge=bool(i == first))


def boson_peak_counting_error(edges: np.ndarray, below: np.ndarray, n_modes: int, dimension: int,
                              n_resamples: int = 2000, seed: int = 0, min_modes: int = 0) -> tuple[float, np.ndarray]:
    """Spread of ω̂* (:func:`boson_peak_from_counts`) when every bin's mode count is redrawn as Poisson.

    One packing has one spectrum, and a box's counts fluctuate less than Poisson between
    realisations (level repulsion makes spectra rigid), so this is a conservative stand-in for the
    realisation-to-realisation spread where only one large packing exists; compare it with the spread
    over seeds where there are several.

    Returns
    -------
    (standard deviation of ω̂*, the resampled ω̂* values) : (float, array)
    """
    rng = np.random.default_rng(seed)
    count = np.diff(np.asarray(below, float))
    stars = np.empty(n_resamples)
    for i in range(n_resamples):
        drawn = rng.poisson(count)
        stars[i] = boson_peak_from_counts(edges, np.concatenate([[0.0], np.cumsum(drawn)]), n_modes,
                                          dimension, min_modes).omega_star
    return float(np.std(stars, ddof=1)), stars


def excess_coordination(system: LinearSystem) -> tuple[float, float]:
    """(Z, ΔZ = Z − 2D) of the rattler-free backbone (isostatic Z_c = 2D for frictionless grains).

    Z = 2 n_contacts / n_grains over the non-rattler grains with contacts, counting only contacts
    between two such grains.  Use a fully periodic system (the packing as jammed).
    """
    net = system.network
    backbone = ~system.rattler & ~system.isolated
    keep = backbone[net.pairs[:, 0]] & backbone[net.pairs[:, 1]]
    z = 2.0 * keep.sum() / backbone.sum()
    return float(z), float(z - 2 * system.dimension)


def copies_for_length(base_length: float, length: float) -> int:
    """Fewest copies n of a channel of ``base_length`` with n·base_length ≥ ``length`` (at least 1)."""
    return max(1, int(math.ceil(length / base_length - 1e-12)))


def physical_case(case: str | dict, omega_hat, k_hat, alpha_hat) -> tuple[PhysicalChain, PhysicalCurves]:
    """Map slab-fitted (ω̂, k̂, α̂) of a packing (per d_small) to SI for a Table 2.1 case.

    The packing's small grain is given the case's κ, mass m = ρπd³/6 and diameter d (spacing
    a = d, so k̂, α̂ per d_small become per metre by 1/d); ĉ = ω̂/k̂ becomes c = ĉ d √(κ/m).
    A 2D disc packing stands in for the sediment: only the scales come from the case.
    """
    chain = PhysicalChain(**(TABLE_2_1[case] if isinstance(case, str) else case))
    return chain, dem_to_physical(omega_hat, k_hat, alpha_hat, chain.scales)


@dataclass(frozen=True)
class LammpsCost:
    """Estimated cost of an explicit (LAMMPS velocity-Verlet) run reaching the same steady state.

    Attributes
    ----------
    dt_hat : float
        Timestep from :func:`grainsound.common.timestep.plan_timestep`.
    limited_by : str
        What set Δt̂ (stability, accuracy or ceiling).
    duration : float
        Simulated time t̂: the wave front crosses the channel (L/ĉ) plus ramp, settling and
        lock-in periods.
    n_steps : int
    atom_steps : float
        n_grains × n_steps.
    seconds : float
        atom_steps / throughput.
    """

    dt_hat: float
    limited_by: str
    duration: float
    n_steps: int
    atom_steps: float
    seconds: float


def lammps_cost_estimate(omega_hat: float, dt_hat: float, n_grains: int, channel_length: float,
                         c_hat: float, atom_steps_per_second: float, limited_by: str = "",
                         ramp_periods: int = 3, lockin_periods: int = 4, settle_periods: int = 2) -> LammpsCost:
    """Explicit-integrator cost of one continuous-drive point, as the chain runs are scheduled.

    The chain schedule (``grainsound.chain.plan.plan_chain_run``) lasts ramp + 2 settling + lock-in
    periods and at least the time the front needs to reach the far end; here the run lasts
    ``channel_length / c_hat`` plus those periods (with an absorbing layer the far end must be
    reached before the field in front of it is steady), at the timestep ``dt_hat`` the caller takes
    from ``grainsound.common.timestep.plan_timestep`` (stable and accurate to its tolerance; analysis does
    not import the simulation side).  It is an estimate: the throughput is that of the chain
    deck, not of a 2D wave deck.
    """
    period = 2 * math.pi / omega_hat
    duration = channel_length / c_hat + (ramp_periods + settle_periods + lockin_periods) * period
    n_steps = int(math.ceil(duration / dt_hat))
    atom_steps = float(n_grains) * n_steps
    return LammpsCost(dt_hat=dt_hat, limited_by=limited_by, duration=duration, n_steps=n_steps,
                      atom_steps=atom_steps, seconds=atom_steps / atom_steps_per_second)
