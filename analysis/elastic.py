"""Quasi-static longitudinal modulus M and speed c_L = √(M/ρ) of a packing (no LAMMPS).

The independent speed of docs/waves.md, 'Independent speed c_L': the ω → 0 limit of exactly the operator the waves
runs drive.  The packing's linearised stiffness K (:class:`analysis.linear_response.LinearSystem`:
normal springs plus the pre-stress term, x open with the wall grains at the ends, y (and z)
periodic) is loaded by a small uniform displacement u_w of the left wall along x (rigid: zero in
y and z), the right wall held fixed, and the bulk relaxes non-affinely to its static equilibrium

    K_ff u_f = −K_fw u_w.

The periodic lateral directions keep the lateral strain zero, so this is uniaxial strain and
M is the P-wave (longitudinal) modulus, the one a plane longitudinal wave along x feels.

* **Stress**: σ_xx = F_x/A, F_x the x force the network exerts on the driven wall (the agent's
  force, [K u]_wall summed over the wall's x dofs), A the cross-section (L_y in 2D, L_y L_z in 3D,
  1 in 1D).  The right wall's force must balance it (checked: ``force_balance``).
* **Strain**: ε = −du_x/dx, the slope of a least-squares line through the x displacements of the
  non-rattler bulk grains with x ∈ [x_left + skip, x_right − skip] (skip = ``wall_skip`` d_max, as
  the wave fits).  The bulk gradient, not u_w/L, so the compliance of the layered grains next to
  the flat walls does not enter (``end_to_end_strain`` gives u_w/L for comparison).
* **Density**: ρ = Σm/V over the box (the bulk density), and ``density_coupled`` = the
  mass of the grains with at least one contact over V.  Grains without any contact (rattlers
  whose overlaps are round-off) are not coupled to the network in the linear model, so they do
  not move with a wave of the linear engine (nor in LAMMPS at amplitudes small against the
  overlaps); the wave's inertia is the coupled mass.  ``c_longitudinal`` = √(M/ρ_coupled) is
  the speed to compare with the waves runs; ``c_all`` = √(M/ρ).

Rattlers (iteratively fewer than D + 1 contacts, walls anchored) and their contacts are left
out of the static solve (a grain with one or two contacts has a zero or negative static
stiffness in some direction, K_ff would be singular); their mass still counts in ρ_coupled if
they touch something (at ω > 0 they follow their cage).

Why not an affine strain plus relaxation of the fully periodic packing: it describes the same
bulk, but needs the D rigid translations projected out and the periodic image shift of every
contact across the x face, and it is not the geometry the waves runs use; the wall-driven solve
is the linear engine's own operator at ω = 0, so ĉ(ω̂ → 0) and c_L can differ only by physics
(dispersion, scattering), never by boundary conditions.

Exact cases (tested): the square lattice of spacing a (contacts along the axes, overlap 1 − a):
each row is a chain, σ_xx = κε (force κaε per row, rows a apart), ρ = m/a², so M = κ and
c_L = a√(κ/m) in d per time; a 1D chain of spacing a: M = κa (force per unit strain), ρ = m/a,
c_L = a√(κ/m).  Units κ = m_small = d_small = 1 (M in κ/d^(D−2), ĉ in d√(κ/m)).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import scipy.sparse.linalg as spla

from analysis.linear_response import LinearSystem, stiffness_matrix
from analysis.packing import ContactNetwork

__all__ = ["LongitudinalModulus", "longitudinal_modulus", "packing_longitudinal_speed"]

#: The wall's displacement of the static solve (d_small); the problem is linear, so it only sets
#: the scale of the reported displacements.
WALL_DISPLACEMENT = 1.0e-6


@dataclass(frozen=True)
class LongitudinalModulus:
    """Result of :func:`longitudinal_modulus` (units κ = m_small = d_small = 1).

    Attributes
    ----------
    modulus : float
        M = σ_xx/ε with the bulk strain (κ/d^(D−2)).
    stress : float
        σ_xx from the driven wall's force per cross-section.
    strain : float
        ε from the bulk displacement gradient.
    end_to_end_strain : float
        u_w / (x_right − x_left) (walls' innermost centres): the strain if the walls' layers were
        as stiff as the bulk.
    force_balance : float
        |F_left + F_right| / |F_left| (round-off of the solve).
    strain_residual : float
        rms of the bulk displacements about the fitted line over rms of the line's change across
        the window: the non-affine part of the relaxed field.
    density, density_coupled : float
        Σm/V over all grains, and over the grains with a contact.
    c_longitudinal : float
        √(M/ρ_coupled) (d√(κ/m)): the speed to compare with ĉ(ω̂ → 0).
    c_all : float
        √(M/ρ).
    fit_x_min, fit_x_max : float
        The strain window.
    n_fit : int
        Grains in it.
    n_rattlers_excluded : int
    residual : float
        Relative residual of the sparse solve.
    """

    modulus: float
    stress: float
    strain: float
    end_to_end_strain: float
    force_balance: float
    strain_residual: float
    density: float
    density_coupled: float
    c_longitudinal: float
    c_all: float
    fit_x_min: float
    fit_x_max: float
    n_fit: int
    n_rattlers_excluded: int
    residual: float

    def as_dict(self) -> dict:
        return asdict(self)


def _backbone(system: LinearSystem):
    net = system.network
    keep = ~(system.rattler[net.pairs[:, 0]] | system.rattler[net.pairs[:, 1]])
    sub = ContactNetwork(net.pairs[keep], net.overlap[keep], net.normal[keep], net.branch[keep], net.force[keep])
    return sub, stiffness_matrix(system.n_grains, sub, system.kappa)


def longitudinal_modulus(system: LinearSystem, wall_skip: float = 2.0,
                         wall_displacement: float = WALL_DISPLACEMENT) -> LongitudinalModulus:
    """M, ρ and c_L of a wall-bounded packing from the static, non-affinely relaxed uniaxial strain.

    Parameters
    ----------
    system : LinearSystem
        x open with walls (walls = −1 left, driven; +1 right, fixed), the other directions periodic
        (the waves geometry, ``LinearSystem.from_packing(packing)``).
    wall_skip : float
        The strain window starts and ends this many largest diameters inside the walls' innermost
        centres.
    wall_displacement : float
        u_w of the left wall along x (d_small, compressive).
    """
    if system.periodic[0]:
        raise ValueError("longitudinal_modulus needs x open with walls (periodic[0] = False)")
    walls = system.walls
    if not ((walls == -1).any() and (walls == 1).any()):
        raise ValueError("longitudinal_modulus needs a left (−1) and a right (+1) wall")
    dim, n = system.dimension, system.n_grains
    net, k = _backbone(system)
    has_backbone = np.bincount(net.pairs.ravel(), minlength=n) > 0
    free_grains = np.flatnonzero((walls == 0) & has_backbone)
    x = system.positions[:, 0]
    free_grains = free_grains[np.argsort(x[free_grains], kind="stable")]
    wall_grains = np.flatnonzero(walls != 0)
    free = (free_grains[:, None] * dim + np.arange(dim)).ravel()
    fixed = (wall_grains[:, None] * dim + np.arange(dim)).ravel()
    u = np.zeros(n * dim)
    left = np.flatnonzero(walls == -1)
    right = np.flatnonzero(walls == 1)
    u[left * dim] = wall_displacement
    k = k.tocsr()
    rhs = -(k[free][:, fixed] @ u[fixed])
    k_ff = k[free][:, free].tocsc()
    u_free = spla.spsolve(k_ff, rhs)
    if not np.all(np.isfinite(u_free)):
        raise np.linalg.LinAlgError("the static solve is singular (a bulk grain held by nothing)")
    residual = float(np.linalg.norm(k_ff @ u_free - rhs) / np.linalg.norm(rhs))
    u[free] = u_free
    force = k @ u  # the agent's force on each dof (zero on the solved bulk dofs)
    f_left = float(force[left * dim].sum())
    f_right = float(force[right * dim].sum())
    area = float(np.prod(system.box_lengths[1:])) if dim > 1 else 1.0
    stress = f_left / area
    d_max = float(system.diameters.max())
    x_left, x_right = float(x[left].max()), float(x[right].min())
    lo, hi = x_left + wall_skip * d_max, x_right - wall_skip * d_max
    ux = u.reshape(n, dim)[:, 0]
    window = (walls == 0) & has_backbone & ~system.rattler & (x >= lo) & (x <= hi)
    if window.sum() < 3:
        raise ValueError(f"only {int(window.sum())} bulk grains in the strain window [{lo:.4g}, {hi:.4g}]")
    slope, intercept = np.polyfit(x[window], ux[window], 1)
    strain = -float(slope)
    line = slope * x[window] + intercept
    change = abs(slope) * (x[window].max() - x[window].min())
    strain_residual = float(np.sqrt(np.mean((ux[window] - line) ** 2)) / change) if change > 0 else math.nan
    modulus = stress / strain
    volume = float(np.prod(system.box_lengths))
    coupled = np.bincount(system.network.pairs.ravel(), minlength=n) > 0
    density = float(system.masses.sum()) / volume
    density_coupled = float(system.masses[coupled].sum()) / volume
    return LongitudinalModulus(
        modulus=float(modulus), stress=float(stress), strain=strain,
        end_to_end_strain=wall_displacement / (x_right - x_left),
        force_balance=abs(f_left + f_right) / abs(f_left), strain_residual=strain_residual,
        density=density, density_coupled=density_coupled,
        c_longitudinal=math.sqrt(modulus / density_coupled) if modulus > 0 else math.nan,
        c_all=math.sqrt(modulus / density) if modulus > 0 else math.nan,
        fit_x_min=lo, fit_x_max=hi, n_fit=int(window.sum()),
        n_rattlers_excluded=int((system.rattler & (walls == 0)).sum()), residual=residual)


def packing_longitudinal_speed(packing, wall_skip: float = 2.0) -> LongitudinalModulus:
    """:func:`longitudinal_modulus` of a loaded packing (:class:`analysis.results.PackingResult`)
    in the waves geometry (x open between its wall grains, the other directions periodic): a channel
    packing; a fully periodic one (``geometry = periodic``) has no walls to load and is refused."""
    if packing.geometry != "channel":
        raise ValueError(f"{packing.path}: the wall-driven uniaxial strain needs a channel packing with walls, "
                         f"this one is {packing.geometry!r}")
    return longitudinal_modulus(LinearSystem.from_packing(packing), wall_skip=wall_skip)
