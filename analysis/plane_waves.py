"""Damping of plane waves from a periodic packing's own linear response: Ω(k), Γ(k), DOS, ω*.

A fully periodic packing (:class:`analysis.linear_response.LinearSystem`, every direction periodic,
rattlers removed) is driven by the body force of a plane wave of wavevector k = 2πn/L along one box
axis and polarisation ê (longitudinal ê ∥ k, transverse ê ⊥ k),

    f̂_i = m_i ê e^{ik·r_i},      (K − ω̂²M − iω̂(γ̂C + εM)) û = f̂,

and the response is projected back on the same plane wave,

    χ(k, ω̂) = Σ_i m_i ê·û_i e^{−ik·r_i} / Σ_i m_i        (units 1/ω̂², i.e. m_small/κ).

In the M-orthonormal modes φ_n of K (K φ_n = ω̂_n² M φ_n) with weights w_n = |φ_nᵀ M e|²/(eᴴ M e)
(Σ w_n = 1, e_i = ê e^{ik·r_i}), and a damping that is diagonal in them,

    χ(k, ω̂) = Σ_n w_n / (ω̂_n² − ω̂² − iω̂ Γ_n),

a sum of damped harmonic oscillators (DHO).  ε M is such a damping for every n (Γ_n += ε): the
regulariser of the undamped (γ̂ = 0) resolvent, a viscous rate ε on every grain.  For one DHO the
absorbed power ∝ ω̂ Im χ = w ω̂²Γ/((ω̂_0² − ω̂²)² + ω̂²Γ²) has its maximum at ω̂_0 and its half-maximum
points obey |ω̂_0² − ω̂²| = ω̂Γ, i.e. ω̂_± = √(ω̂_0² + Γ²/4) ± Γ/2, so exactly

    Γ = ω̂_+ − ω̂_−,       ω̂_0 = √(ω̂_+ ω̂_−).

:func:`plane_wave_line` uses these as the definitions of the line's width Γ(k) and centre Ω(k)
(FWHM of ω̂ Im χ, geometric mean of its half-power points); they are exact for a crystal, where the
plane wave is one mode, and well defined for any single-peaked line.  It also fits a DHO to the
complex χ over the line, with its covariance.

Exact identities used by the tests: for a damping C ∝ K (bonded network, C = (γ/κ)K) every mode is a
DHO of width Γ_n = γ̂ ω̂_n² (+ ε); the f-sum rule (2/π)∫_0^∞ ω̂ Im χ dω̂ = 1 for any passive damping
(χ → −1/ω̂² at high frequency, Kramers–Kronig); and χ from the driven solve equals the modal sum of a
dense eigen-decomposition.  Rayleigh scattering predicts Γ ∝ ω̂^(D+1) below the boson peak ω̂*
(the maximum of the reduced DOS D(ω̂)/ω̂^(D−1), :func:`analysis.lr_physics.boson_peak_frequency`);
the Ioffe–Regel frequency is where Γ = Ω/π (:func:`ioffe_regel_frequency`).

Units: κ = m_small = d_small = 1; ω̂, Γ, ε in √(κ/m_small), k̂ in 1/d_small, γ̂ = γ/√(κ m_small).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import brentq, least_squares, minimize_scalar

from analysis.linear_response import LinearSystem, forced_response

__all__ = ["POLARISATIONS", "periodic_backbone", "PlaneWave", "plane_wave", "Resolvent", "ModalResolvent", "susceptibility", "PlaneWaveLine",
           "affine_frequency", "plane_wave_line", "modal_susceptibility", "ioffe_regel_frequency",
           "LinewidthModel", "linewidth_model", "linewidth_model_of"]

#: Polarisations of :func:`plane_wave`: ê along k, or along the next box axis.
POLARISATIONS = ("longitudinal", "transverse")


def periodic_backbone(system: LinearSystem) -> LinearSystem:
    """The rattler-free backbone of a packing with every direction periodic and every grain free.

    Rattlers (and, with them, their contacts and their pre-stress) are removed as in
    :func:`analysis.linear_response.normal_modes`: a floppy rattler would add a free-mass response
    −1/ω̂² to χ.  The wave-run wall flags are dropped (walls = 0 everywhere).  Use a packing jammed in a
    fully periodic box (every packing of ``system: packing`` is; its "walls" are only flags), e.g.
    ``periodic_backbone(LinearSystem.from_packing(packing, periodic=[True] * D))``.
    """
    if not np.all(system.periodic):
        raise ValueError("plane waves need a fully periodic system (periodic=[True] * D)")
    keep = ~system.rattler & ~system.isolated
    rebuilt = LinearSystem.from_arrays(system.positions[keep], system.diameters[keep], system.masses[keep],
                                       np.zeros(int(keep.sum()), int), system.box_lengths, system.periodic,
                                       kappa=system.kappa, network="contacts" if system.prestress else "bonds")
    if rebuilt.rattler.any() or rebuilt.isolated.any():  # removal was iterated to convergence
        raise RuntimeError("the backbone still has rattlers: the contact network changed when rebuilt")
    return rebuilt


@dataclass(frozen=True)
class PlaneWave:
    """A plane wave e_i = ê e^{ik·r_i} on a periodic system.

    Attributes
    ----------
    mode_number : int
        n of k = 2πn/L_axis.
    axis : int
        Box axis of k.
    polarisation : str
        ``longitudinal`` or ``transverse`` (ê along the next axis, (axis + 1) mod D).
    wavevector : (D,) array
        k, in 1/d_small.
    field : (N, D) complex array
        e_i per grain.
    """

    mode_number: int
    axis: int
    polarisation: str
    wavevector: np.ndarray
    field: np.ndarray

    @property
    def k_hat(self) -> float:
        """|k|, 1/d_small."""
        return float(np.linalg.norm(self.wavevector))


def plane_wave(system: LinearSystem, mode_number: int, polarisation: str, axis: int = 0) -> PlaneWave:
    """The plane wave of k = 2π n/L_axis along ``axis`` with polarisation ``polarisation``
    (:data:`POLARISATIONS`); n ≥ 1, so k lies on the periodic box's reciprocal lattice."""
    if polarisation not in POLARISATIONS:
        raise ValueError(f"polarisation must be one of {POLARISATIONS}, got {polarisation!r}")
    if int(mode_number) < 1:
        raise ValueError(f"mode_number must be ≥ 1, got {mode_number}")
    dim = system.dimension
    k = np.zeros(dim)
    k[axis] = 2.0 * math.pi * int(mode_number) / float(system.box_lengths[axis])
    direction = np.zeros(dim)
    direction[axis if polarisation == "longitudinal" else (axis + 1) % dim] = 1.0
    phase = np.exp(1j * (system.positions @ k))
    return PlaneWave(mode_number=int(mode_number), axis=int(axis), polarisation=polarisation, wavevector=k,
                     field=phase[:, None] * direction[None, :])


class Resolvent:
    """(K − ω̂²M − iω̂(γ̂C + εM))⁻¹ of a system, assembled for many ω̂ on one sparsity pattern.

    The operator is :func:`analysis.linear_response.forced_response`'s with η = εM; the real K, C, M are
    restricted to the free dofs and aligned on their union pattern once, so each ω̂ costs one SuperLU
    factorisation (``scipy.sparse.linalg.splu``) that serves every right-hand side (both polarisations,
    every k) instead of a reassembly per solve.

    Parameters
    ----------
    system : LinearSystem
        Fully periodic backbone (:func:`periodic_backbone`): every grain free.
    gamma_hat, epsilon : float
        Dashpot γ̂ and regulariser ε (√(κ/m_small)).
    """

    def __init__(self, system: LinearSystem, gamma_hat: float, epsilon: float = 0.0):
        if (system.walls != 0).any() or system.isolated.any():
            raise ValueError("the resolvent needs every grain free and in contact (use periodic_backbone)")
        self.system, self.gamma_hat, self.epsilon = system, float(gamma_hat), float(epsilon)
        n_dofs = system.n_grains * system.dimension
        identity = sp.identity(n_dofs, format="csr")
        pattern = (abs(system.stiffness) + abs(system.dashpot) + identity).tocsc()
        pattern.sort_indices()
        rows = pattern.indices
        cols = np.repeat(np.arange(n_dofs), np.diff(pattern.indptr))
        self._pattern = pattern
        self._stiffness = np.asarray(system.stiffness.tocsr()[rows, cols]).ravel()
        self._dashpot = np.asarray(system.dashpot.tocsr()[rows, cols]).ravel()
        self._mass = np.where(rows == cols, system.mass_dofs[rows], 0.0)
        self.n_factorisations = 0

    def factor(self, omega_hat: float):
        """SuperLU factors of A(ω̂) (``splu`` object: ``.solve(rhs)``)."""
        w = float(omega_hat)
        data = (self._stiffness - 1j * w * self.gamma_hat * self._dashpot
                - (w * w + 1j * w * self.epsilon) * self._mass)
        matrix = sp.csc_matrix((data, self._pattern.indices, self._pattern.indptr), shape=self._pattern.shape)
        self.n_factorisations += 1
        # A is complex symmetric with a symmetric pattern: a minimum-degree ordering of AᵀA + A and
        # diagonal pivots halve the fill of the default COLAMD (measured on a 2000-disc packing: 3.7e5
        # against 7.0e5 factor non-zeros, 0.7 s against 1.0 s CPU); callers check the residual
        return spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))

    def susceptibility(self, waves: list[PlaneWave], omega_hat: float) -> np.ndarray:
        """χ(k, ω̂) of each plane wave in ``waves`` at one ω̂ (one factorisation)."""
        masses = self.system.masses
        fields = np.column_stack([w.field.ravel() for w in waves])
        rhs = np.repeat(masses, self.system.dimension)[:, None] * fields
        u = self.factor(omega_hat).solve(rhs)
        return np.sum(np.conj(rhs) * u, axis=0) / masses.sum()


class ModalResolvent:
    """χ(k, ω̂) from normal modes: Σ_n w_n / (ω̂_n² − ω̂² − iω̂(γ̂ω̂_n² + ε)), w_n = |φ_nᵀ M e|²/(eᴴMe).

    Exact for the undamped contact network (γ̂ = 0, any ε) and for the bonded network at any γ̂ (C = (γ/κ)K
    is then diagonal in the modes, Γ_n = γ̂ω̂_n²); the sparse :class:`Resolvent` is the general route.
    After one eigen-decomposition every ω̂ costs O(n_modes) instead of a factorisation, which is what
    makes the γ̂ = 0 scans of a few-thousand-grain packing affordable.  With the lowest modes only
    (shift-invert), ``captured_weight`` Σ w_n < 1 measures what the truncation leaves out: a line is
    exact to that weight if it lies well inside the computed spectrum.

    Parameters
    ----------
    system : LinearSystem
        Fully periodic backbone (:func:`periodic_backbone`).
    modes : NormalModes
        With vectors, from ``normal_modes(system, exclude_rattlers=False)`` (all or the lowest).
    gamma_hat, epsilon : float
    """

    def __init__(self, system: LinearSystem, modes, gamma_hat: float, epsilon: float = 0.0):
        if gamma_hat != 0 and system.prestress:
            raise ValueError("the dashpots of the contact network are not diagonal in its modes: use Resolvent")
        if modes.vectors.shape[1] != len(modes.eigenvalues) or len(modes.grains) != system.n_grains:
            raise ValueError("modes of every grain of the system, with vectors, are needed")
        self.system, self.modes, self.gamma_hat, self.epsilon = system, modes, float(gamma_hat), float(epsilon)
        self.frequencies = np.sqrt(np.clip(modes.eigenvalues, 0.0, None))

    def weights(self, wave: PlaneWave) -> np.ndarray:
        """w_n of every computed mode (Σ w_n = 1 over a complete set)."""
        e = wave.field.ravel()
        projection = self.modes.vectors.T @ (self.system.mass_dofs * e)
        return np.abs(projection) ** 2 / np.vdot(e, self.system.mass_dofs * e).real

    def captured_weight(self, wave: PlaneWave) -> float:
        return float(self.weights(wave).sum())

    def susceptibility(self, waves: list[PlaneWave], omega_hat: float) -> np.ndarray:
        widths = self.gamma_hat * self.frequencies**2 + self.epsilon
        return np.array([modal_susceptibility(self.frequencies, self._cached_weights(w), np.array([omega_hat]),
                                              widths)[0] for w in waves])

    def _cached_weights(self, wave: PlaneWave) -> np.ndarray:
        cache = self.__dict__.setdefault("_weights", {})
        if id(wave) not in cache:
            cache[id(wave)] = (wave, self.weights(wave))
        return cache[id(wave)][1]


def susceptibility(system: LinearSystem, wave: PlaneWave, omega_hat: float, gamma_hat: float,
                   epsilon: float = 0.0) -> complex:
    """χ(k, ω̂) = Σ m_i ê·û_i e^{−ik·r_i} / Σ m_i for the body force f̂_i = m_i e_i (one sparse solve
    through :func:`analysis.linear_response.forced_response`).

    ``epsilon`` ε is a viscous rate on every grain (η_i = ε m_i), the regulariser of an undamped
    system: it adds exactly ε to the width of every mode.  Units 1/ω̂² (m_small/κ).
    """
    masses = system.masses
    response = forced_response(system, masses[:, None] * wave.field, omega_hat, gamma_hat,
                               eta=epsilon * masses if epsilon > 0 else None)
    return complex(np.sum(masses[:, None] * np.conj(wave.field) * response.displacement) / masses.sum())


def modal_susceptibility(omega_modes: np.ndarray, weights: np.ndarray, omega_hat: np.ndarray,
                         widths: np.ndarray | float) -> np.ndarray:
    """Σ_n w_n / (ω̂_n² − ω̂² − iω̂ Γ_n): χ from modes ω̂_n, weights w_n and DHO widths Γ_n (the
    independent, eigen-decomposition route to :func:`susceptibility`)."""
    w = np.asarray(omega_hat, float)[:, None]
    return np.sum(np.asarray(weights)[None, :]
                  / (np.asarray(omega_modes)[None, :] ** 2 - w**2 - 1j * w * np.asarray(widths)), axis=1)


@dataclass
class PlaneWaveLine:
    """The line of one plane wave: centre, width and the DHO fit of χ(k, ω̂).

    Attributes
    ----------
    k_hat : float
        |k|, 1/d_small.
    polarisation : str
    gamma_hat, epsilon : float
        Dashpot γ̂ and the regulariser ε of the solves.
    omega_peak : float
        ω̂ of the maximum of ω̂ Im χ (refined by Brent's method).
    omega_minus, omega_plus : float
        Half-maximum points of ω̂ Im χ on either side of the maximum (first crossings outward).
    center : float
        Ω = √(ω̂_+ ω̂_−) (exact DHO centre).
    width : float
        Γ = ω̂_+ − ω̂_− (exact DHO width, the FWHM of ω̂ Im χ).
    fit_center, fit_width, fit_amplitude : float
        DHO fit A/(Ω² − ω̂² − iω̂Γ) to the complex χ samples within ω̂_− − Γ … ω̂_+ + Γ.
    fit_center_stderr, fit_width_stderr : float
        Their standard errors (least-squares covariance scaled by the residual variance: they measure
        the misfit of a single DHO, not noise; the solve itself is exact).
    fit_relative_residual : float
        rms |χ − fit| / rms |χ| over the fitted samples.
    n_solves : int
        Sparse solves used.
    samples : (n, 2) array
        (ω̂, χ) of every solve, sorted by ω̂ (χ complex).
    """

    k_hat: float
    polarisation: str
    gamma_hat: float
    epsilon: float
    omega_peak: float
    omega_minus: float
    omega_plus: float
    center: float
    width: float
    fit_center: float
    fit_width: float
    fit_amplitude: float
    fit_center_stderr: float
    fit_width_stderr: float
    fit_relative_residual: float
    n_solves: int
    samples: np.ndarray = field(repr=False)

    @property
    def quality(self) -> float:
        """Ω/Γ; the Ioffe–Regel limit is Ω/Γ = π."""
        return self.center / self.width


def affine_frequency(system: LinearSystem, wave: PlaneWave) -> float:
    """√(eᴴKe / eᴴMe): the Rayleigh quotient of the plane wave (its frequency if the response were affine;
    an upper bound of the line's centre in a disordered packing, exact in a crystal)."""
    e = wave.field.ravel()
    stiff = np.vdot(e, system.stiffness @ e).real
    mass = np.vdot(e, system.mass_dofs * e).real
    return math.sqrt(max(stiff, 0.0) / mass)


def plane_wave_line(system: LinearSystem, wave: PlaneWave, gamma_hat: float, epsilon: float = 0.0,
                    window: tuple[float, float] = (0.2, 1.3), n_coarse: int = 40, max_zoom: int = 12,
                    xtol: float = 1e-13, resolvent: "Resolvent | ModalResolvent | None" = None) -> PlaneWaveLine:
    """Scan ω̂ at fixed k, zoom in on the peak of ω̂ Im χ, and measure its centre Ω and width Γ.

    The scan starts on ``n_coarse`` points over ``window`` × the affine frequency
    (:func:`affine_frequency`, an upper bound of the centre in a disordered packing); while the peak is
    narrower than two grid steps the grid is refined around its maximum (at most ``max_zoom`` times,
    by n_coarse/4 each).  The maximum is refined by Brent's method, the half-maximum points by Brent
    root-finding (to ``xtol``) between the last grid point above and the first below half the maximum,
    walking outward from the maximum.  Γ = ω̂_+ − ω̂_− and Ω = √(ω̂_+ ω̂_−) (exact for a DHO; module
    docstring).  Needs γ̂ > 0 or ε > 0 (an undamped resolvent is singular at the modes).

    Parameters
    ----------
    system : LinearSystem
        Fully periodic backbone (:func:`periodic_backbone`).
    wave : PlaneWave
    gamma_hat : float
        Dashpot γ̂ (C = γ̂ × the unit dashpot matrix).
    epsilon : float
        Regulariser ε (rate on every grain), √(κ/m_small).
    window : (float, float)
        Scan range as fractions of the affine frequency.
    n_coarse : int
        Points of the first scan.
    resolvent : Resolvent or ModalResolvent, optional
        The χ evaluator (its γ̂ and ε must be ``gamma_hat`` and ``epsilon``); default: a sparse
        :class:`Resolvent` of ``system``.
    """
    if not (gamma_hat > 0 or epsilon > 0):
        raise ValueError("an undamped resolvent is singular at the modes: give gamma_hat > 0 or epsilon > 0")
    if resolvent is None:
        resolvent = Resolvent(system, gamma_hat, epsilon)
    elif (resolvent.gamma_hat, resolvent.epsilon) != (float(gamma_hat), float(epsilon)):
        raise ValueError("the resolvent's γ̂, ε differ from the line's")
    cache: dict[float, complex] = {}

    def chi(w: float) -> complex:
        w = float(w)
        if w not in cache:
            cache[w] = complex(resolvent.susceptibility([wave], w)[0])
        return cache[w]

    def absorbed(w: float) -> float:
        return float(w * chi(w).imag)

    scale = affine_frequency(system, wave)
    grid = np.linspace(window[0] * scale, window[1] * scale, n_coarse)
    for _ in range(max_zoom + 1):
        values = np.array([absorbed(w) for w in grid])
        top = int(np.argmax(values))
        if not 0 < top < len(grid) - 1:
            raise ValueError(f"the maximum of ω̂ Im χ lies at the edge of the scan {grid[0]:.4g}…{grid[-1]:.4g}: "
                             "widen the window")
        # resolved when both neighbours are above half the maximum (the line spans > 2 steps)
        if values[top - 1] > 0.5 * values[top] and values[top + 1] > 0.5 * values[top]:
            break
        grid = np.linspace(grid[top - 1], grid[top + 1], max(n_coarse // 4, 8))
    peak = minimize_scalar(lambda w: -absorbed(w), bracket=(grid[top - 1], grid[top], grid[top + 1]),
                           method="brent", options={"xtol": 1e-12})
    omega_peak = float(peak.x) if -peak.fun >= values[top] else float(grid[top])
    half = 0.5 * absorbed(omega_peak)
    step = float(grid[1] - grid[0])

    def crossing(direction: int) -> float:
        inside = omega_peak
        outside = omega_peak + direction * step
        while absorbed(outside) > half:
            inside, outside = outside, outside + direction * step
            if outside <= 0:
                raise ValueError("ω̂ Im χ does not fall to half its maximum above ω̂ = 0")
        return float(brentq(lambda w: absorbed(w) - half, min(inside, outside), max(inside, outside),
                            xtol=xtol, rtol=4 * np.finfo(float).eps))

    lower, upper = crossing(-1), crossing(+1)
    width = upper - lower
    fit = _dho_fit(chi, lower, upper, math.sqrt(lower * upper), width)
    samples = np.array(sorted(cache.items()), dtype=complex)
    return PlaneWaveLine(k_hat=wave.k_hat, polarisation=wave.polarisation, gamma_hat=float(gamma_hat),
                         epsilon=float(epsilon), omega_peak=omega_peak, omega_minus=lower, omega_plus=upper,
                         center=math.sqrt(lower * upper), width=width, n_solves=len(cache), samples=samples, **fit)


def _dho_fit(chi, lower: float, upper: float, center: float, width: float, n_points: int = 21) -> dict:
    """Least-squares fit of A/(Ω² − ω̂² − iω̂Γ) to χ on n_points over ω̂_− − Γ … ω̂_+ + Γ (real A, Ω, Γ)."""
    w = np.linspace(max(lower - width, 0.5 * lower), upper + width, n_points)
    data = np.array([chi(x) for x in w])

    def model(p):
        return p[2] / (p[0] ** 2 - w**2 - 1j * w * p[1])

    def residual(p):
        r = model(p) - data
        return np.concatenate([r.real, r.imag])

    amplitude = float(np.real(data[np.argmin(np.abs(w - center))] * (-1j * center * width)))
    sol = least_squares(residual, [center, width, amplitude], x_scale=[center, width, abs(amplitude) or 1.0])
    dof = max(2 * n_points - 3, 1)
    variance = float(np.sum(sol.fun**2) / dof)
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * variance
        errors = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        errors = np.full(3, math.nan)
    rms = float(np.sqrt(np.mean(np.abs(model(sol.x) - data) ** 2)) / np.sqrt(np.mean(np.abs(data) ** 2)))
    return dict(fit_center=float(abs(sol.x[0])), fit_width=float(sol.x[1]), fit_amplitude=float(sol.x[2]),
                fit_center_stderr=float(errors[0]), fit_width_stderr=float(errors[1]), fit_relative_residual=rms)


def ioffe_regel_frequency(centers: np.ndarray, widths: np.ndarray) -> float:
    """ω̂_IR where Γ(Ω) = Ω/π, by linear interpolation of ln(πΓ/Ω) against ln Ω between the first two
    successive lines that bracket it (lines sorted by Ω); NaN if no two lines bracket it."""
    order = np.argsort(centers)
    omega = np.asarray(centers, float)[order]
    ratio = np.log(math.pi * np.asarray(widths, float)[order] / omega)
    for a in range(len(omega) - 1):
        if np.isfinite(ratio[a]) and np.isfinite(ratio[a + 1]) and ratio[a] < 0 <= ratio[a + 1]:
            t = -ratio[a] / (ratio[a + 1] - ratio[a])
            return float(np.exp(np.log(omega[a]) + t * (np.log(omega[a + 1]) - np.log(omega[a]))))
    return math.nan


@dataclass(frozen=True)
class LinewidthModel:
    """Γ(Ω) and Ω(k) of a set of plane-wave lines, and the spatial attenuation they imply.

    Γ = A Ω^n (a power-law fit of the resolved lines, valid inside [omega_min, omega_max]) and the
    dispersion Ω = c₀k + c₁k³ (least squares on every line).  A wave driven at ω̂ that travels at the group
    speed ĉ_g = dΩ/dk loses its coherent intensity over ℓ̂ = ĉ_g/Γ: its coherent amplitude decays at
    α̂_s = Γ/(2ĉ_g) per d_small (:meth:`attenuation`).
    """

    exponent: float
    log_prefactor: float
    c0: float
    c1: float
    omega_min: float
    omega_max: float
    n_lines: int

    def width(self, omega_hat: float) -> float:
        """Γ(ω̂) of the power law; NaN outside the lines' range."""
        if not self.omega_min <= omega_hat <= self.omega_max:
            return math.nan
        return float(math.exp(self.log_prefactor) * omega_hat ** self.exponent)

    def group_speed(self, omega_hat: float) -> float:
        """ĉ_g = dΩ/dk at the k of Ω(k) = ω̂ (Newton from ω̂/c₀); NaN where Ω(k) does not reach ω̂ with a
        positive slope (a softening dispersion past its maximum)."""
        k = omega_hat / self.c0
        for _ in range(50):
            slope = self.c0 + 3 * self.c1 * k**2
            if not slope > 0:
                return math.nan  # past the maximum of a softening (c₁ < 0) dispersion: no group speed there
            step = (self.c0 * k + self.c1 * k**3 - omega_hat) / slope
            k -= step
            if abs(step) <= 1e-15 * abs(k):
                break
        slope = self.c0 + 3 * self.c1 * k**2
        return float(slope) if slope > 0 else math.nan

    def attenuation(self, omega_hat: float) -> float:
        """α̂_s = Γ/(2ĉ_g) (per d_small); NaN outside the lines' range."""
        return self.width(omega_hat) / (2.0 * self.group_speed(omega_hat))


def linewidth_model(center: np.ndarray, width: np.ndarray, k_hat: np.ndarray, resolved: np.ndarray) -> LinewidthModel:
    """:class:`LinewidthModel` of lines with centres Ω, widths Γ (Γ − ε of the ε ladder) at wavenumbers k̂.

    Parameters
    ----------
    center, width, k_hat : (L,) arrays
        Every line of one polarisation (all of them enter the dispersion fit).
    resolved : (L,) bool array
        The lines whose width is resolved: only they enter the Γ(Ω) fit (at least 2).
    """
    center, width, k_hat = (np.asarray(a, float) for a in (center, width, k_hat))
    resolved = np.asarray(resolved, bool)
    if resolved.sum() < 2:
        raise ValueError(f"a linewidth model needs at least 2 resolved lines, got {int(resolved.sum())}")
    exponent, log_prefactor = np.polyfit(np.log(center[resolved]), np.log(width[resolved]), 1)
    (c0, c1), *_ = np.linalg.lstsq(np.column_stack([k_hat, k_hat**3]), center, rcond=None)
    return LinewidthModel(exponent=float(exponent), log_prefactor=float(log_prefactor), c0=float(c0), c1=float(c1),
                          omega_min=float(center[resolved].min()), omega_max=float(center[resolved].max()),
                          n_lines=int(resolved.sum()))


def linewidth_model_of(lines) -> LinewidthModel:
    """:func:`linewidth_model` of a table of lines (``lines.csv`` of ``scripts/studies/plane_wave_damping.py``,
    or any mapping with the columns ``center``, ``width``, ``k_hat`` and ``resolved``), one polarisation."""
    return linewidth_model(lines["center"], lines["width"], lines["k_hat"], np.asarray(lines["resolved"], bool))
