"""Exact linear response of a packing of Hookean grains with normal dashpots (2D and 3D).

At drive amplitudes small against the contact overlaps the contact network is fixed (as in
the thesis, §3.2.2) and a packing is a linear system,

    M ü + C u̇ + K u = f(t),

with u the (N·D) grain displacements from the static packing, M the masses, K the Hessian of
the Hookean contact energy (pre-stress term included) and C the normal-dashpot matrix.  Its
steady state at angular frequency ω, u = Re(û e^{−iωt}), is one sparse complex solve,

    (K − iωC − ω²M) û = f̂,

exact at any γ̂ and ω̂.  This module builds K, C, M from a packing file
(:func:`analysis.results.load_packing`) or from arrays, solves the wall-driven steady state
(optionally with an absorbing layer in front of the fixed right wall), fits α̂ and k̂ from the
per-grain complex amplitudes in slabs along x (:func:`analysis.waves.fit_slabs`, the one
extraction that the LAMMPS wave runs' lock-in amplitudes go through too), checks the energy balance, and computes the
normal modes, the density of states and the frequency ω* at which it departs from Debye.
It imports no LAMMPS: numpy and scipy only.

Units and conventions
---------------------
κ = m_small = d_small = 1: ω̂ = ω√(m/κ), γ̂ = γ/√(κm), lengths in d_small, α̂ and k̂ per d_small
(for a chain of spacing a the per-grain q̂ of :mod:`analysis.theory` is a·(k̂ + iα̂)).  The
complex amplitude û is the lock-in amplitude of :func:`analysis.signals.lockin` (u = Re û cos ωt
+ Im û sin ωt); a wave travelling to +x is û ∝ exp(i(k̂ + iα̂)x), so k̂ = +d arg û/dx.

Contact law (``pair granular`` hooke κ γ, damping velocity, no tangential force; see
``lammps_inputs/packing_check.lmp``): for a contact i–j with unit normal n from i to j, centre
distance r and overlap δ = (d_i + d_j)/2 − r, the force on j is F = (κδ − γ v_n) n with
v_n = n·(v_j − v_i).  Linearised about the static packing (force magnitude f = κδ):

    K-block  B = κ n nᵀ − (f/r)(I − n nᵀ),      C-block  γ n nᵀ,

entering K as [[B, −B], [−B, B]] on the (i, j) pair.  K is the Hessian of the energy
U = Σ κδ²/2, so the restoring force is −K u and K is positive semi-definite at a stable
minimum (the compressive pre-stress f > 0 softens the transverse directions; rattlers and the
D rigid translations of a periodic packing give zero or negative directions).

Time-discrete variant (LAMMPS velocity Verlet): the positions obey the central second
difference u_{n+1} − 2u_n + u_{n−1} = Δt² M⁻¹ F_n, and the dashpot (and the absorbing layer's
viscous force, applied in ``post_force``) sees the half-step velocity v_{n−1/2} =
(u_n − u_{n−1})/Δt.  With u_n = û e^{−iωnΔt} this is exactly

    (K + ŝ C − Ω̂² M) û = f̂,    Ω̂ = (2/Δt̂) sin(ω̂Δt̂/2),   ŝ = (1 − e^{iω̂Δt̂})/Δt̂,

i.e. ω² → Ω̂² and −iω → ŝ, the mapping of :func:`analysis.theory.q_hat_lattice_verlet`.

Performance: a channel (x open) is solved by a checkpointed block-tridiagonal sweep along x
(:func:`driven_response`): the complex matrix is never assembled and the solve adds a few vectors to
the system's own memory, ≈ 1.2 kB per grain at 10⁶ grains in 2D, linear in N
(``scripts/benchmarks/linear_scale.py``, ``docs/performance.md`` "Linear engine at scale").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import least_squares
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits

from analysis.packing import CONTACT_OVERLAP_FRACTION, ContactNetwork

__all__ = ["NETWORKS", "bonded_pairs", "find_contacts", "stiffness_matrix", "dashpot_matrix", "anchored_rattlers", "LinearSystem",
           "chain_system", "time_discrete_factors", "complex_frequency", "AbsorbingLayer", "layer_reflection_estimate",
           "DrivenResponse", "driven_response", "forced_response", "undamped_equivalent", "EnergyBalance", "energy_balance", "power_beyond", "LayerReflection",
           "layer_reflection", "StandingWaveFit", "standing_wave_fit", "NormalModes", "normal_modes",
           "DensityOfStates", "density_of_states", "ModeCount", "mode_counts", "plane_wave_speeds", "debye_prefactor",
           "debye_departure_frequency"]

#: The contact laws a packing's linear system can represent: the contact network (Hookean contacts
#: with their pre-stress) or the fixed bonded network of unstressed springs (waves.network).
NETWORKS = ("contacts", "bonds")
#: How :func:`driven_response` solves: the channel sweep where possible, the sweep, or SuperLU.
SOLVERS = ("auto", "channel", "sparse")
#: Shift σ (in κ/m_small) of the shift-invert eigen-solver: just below the zero modes, so that
#: K − σM is non-singular and the lowest modes (zero modes included) converge first.
EIGEN_SHIFT = -1.0e-6
#: Eigenvalues |ω̂²| below this fraction of the largest diagonal element of M^{-1/2} K M^{-1/2}
#: count as zero modes (round-off of a rigid translation is ~1e-15 of it).
ZERO_MODE_TOLERANCE = 1.0e-10


# ------------------------------------------------------------------------------------------
# Contacts and operators
# ------------------------------------------------------------------------------------------


def find_contacts(positions: np.ndarray, diameters: np.ndarray, box_lengths: np.ndarray,
                  periodic: np.ndarray, kappa: float = 1.0,
                  overlap_fraction: float = CONTACT_OVERLAP_FRACTION) -> ContactNetwork:
    """All overlapping pairs, with the minimum image in the periodic directions only.

    Parameters
    ----------
    positions : (N, D) array
        Grain centres, in d_small.
    diameters : (N,) array
        Grain diameters d_i, in d_small.
    box_lengths : (D,) array
        Box edges L_a; a periodic edge must exceed twice the largest diameter.
    periodic : (D,) bool array
        Which directions are periodic (a wave run: x not, y and z periodic).
    kappa : float
        Contact stiffness κ; the contact force magnitude is f = κδ.
    overlap_fraction : float
        A pair is a contact if δ exceeds this fraction of the mean positive overlap (as in
        :func:`analysis.packing.contact_network`: round-off overlaps of rattlers are not contacts).

    Returns
    -------
    ContactNetwork
        ``pairs`` (i < j), ``overlap`` δ, ``normal`` n (from i to j), ``branch`` r_j − r_i
        (minimum image) and ``force`` κδ.
    """
    pos = np.asarray(positions, dtype=float)
    d = np.asarray(diameters, dtype=float)
    lengths = np.asarray(box_lengths, dtype=float)
    periodic = np.asarray(periodic, dtype=bool)
    dim = pos.shape[1]
    if np.any(lengths[periodic] <= 2.0 * d.max()):
        raise ValueError(f"periodic box lengths {lengths[periodic].tolist()} must exceed twice the largest "
                         f"diameter {d.max():g}")
    # Candidate pairs from a fully periodic tree: a periodic distance is never longer than the
    # open one, so this finds a superset; the exact branch vectors are computed below.
    span = np.maximum(lengths, np.ptp(pos, axis=0) + 2.0 * d.max() + 1.0)
    span = np.where(periodic, lengths, span)
    wrapped = np.mod(pos - pos.min(axis=0), span)
    tree = cKDTree(wrapped, boxsize=span)
    pairs = tree.query_pairs(r=float(d.max()), output_type="ndarray")
    if len(pairs) == 0:
        empty = np.zeros((0, dim))
        return ContactNetwork(np.zeros((0, 2), int), np.zeros(0), empty, empty, np.zeros(0))
    i, j = pairs[:, 0], pairs[:, 1]
    branch = pos[j] - pos[i]
    branch[:, periodic] -= lengths[periodic] * np.round(branch[:, periodic] / lengths[periodic])
    dist = np.linalg.norm(branch, axis=1)
    overlap = 0.5 * (d[i] + d[j]) - dist
    positive = overlap > 0
    keep = overlap > overlap_fraction * overlap[positive].mean() if positive.any() else positive
    order = np.lexsort((j[keep], i[keep]))
    pairs, branch, dist, overlap = pairs[keep][order], branch[keep][order], dist[keep][order], overlap[keep][order]
    return ContactNetwork(pairs=pairs, overlap=overlap, normal=branch / dist[:, None], branch=branch,
                          force=kappa * overlap)


def bonded_pairs(system: "LinearSystem") -> np.ndarray:
    """The (i, j) pairs, i < j (0-based), that the bonded variant bonds: ``system.network.pairs`` of a
    ``network="bonds"`` system (every pair with a positive overlap, minimum image in y/z)."""
    if system.prestress:
        raise ValueError("bonded_pairs needs a LinearSystem built with network='bonds'")
    return np.asarray(system.network.pairs, int)


def _pair_blocks_to_sparse(n_grains: int, pairs: np.ndarray, blocks: np.ndarray) -> sp.csr_matrix:
    """Assemble Σ_c [[B, −B], [−B, B]] on the dofs (i·D + a) of each pair into a CSR matrix.

    Written straight into CSR order from the grain-level pattern (each grain's own block and one
    block per contact partner): no COO triplets, and no duplicate entries whose summed-away slack
    the CSR conversion would keep allocated.  A pair listed twice falls back to the COO sum.
    """
    n_c, dim, _ = blocks.shape
    n = n_grains * dim
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    # grain-level pattern: (i, j) and (j, i) per contact, (g, g) per grain with a contact
    touching = np.flatnonzero(np.bincount(pairs.ravel(), minlength=n_grains))
    block_row = np.concatenate([pairs[:, 0], pairs[:, 1], touching])
    block_col = np.concatenate([pairs[:, 1], pairs[:, 0], touching])
    order = np.lexsort((block_col, block_row))
    block_row, block_col = block_row[order], block_col[order]
    if n_c and np.any((np.diff(block_row) == 0) & (np.diff(block_col) == 0)):
        a, b = np.meshgrid(np.arange(dim), np.arange(dim), indexing="ij")
        i = pairs[:, 0][:, None, None] * dim
        j = pairs[:, 1][:, None, None] * dim
        rows = np.concatenate([(i + a).ravel(), (j + a).ravel(), (i + a).ravel(), (j + a).ravel()])
        cols = np.concatenate([(i + b).ravel(), (j + b).ravel(), (j + b).ravel(), (i + b).ravel()])
        vals = np.concatenate([blocks.ravel(), blocks.ravel(), -blocks.ravel(), -blocks.ravel()])
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
    diagonal = np.zeros((n_grains, dim, dim))
    np.add.at(diagonal, pairs[:, 0], blocks)
    np.add.at(diagonal, pairs[:, 1], blocks)
    block_values = np.concatenate([-blocks, -blocks, diagonal[touching]])[order]
    del diagonal
    per_row = np.bincount(block_row, minlength=n_grains)
    block_ptr = np.concatenate([[0], np.cumsum(per_row)])
    # entry (a, b) of block k in grain row g goes to dof row g·D + a, after the a earlier dof rows
    # of g (m_g·D entries each) and the earlier blocks of that dof row
    index_type = np.int32 if dim * dim * len(block_row) < np.iinfo(np.int32).max else np.int64
    start = (dim * dim * block_ptr[block_row] + dim * (np.arange(len(block_row)) - block_ptr[block_row])).astype(index_type)
    stride = (dim * per_row[block_row]).astype(index_type)
    a = np.arange(dim, dtype=index_type)
    target = start[:, None, None] + stride[:, None, None] * a[None, :, None] + a[None, None, :]
    del start, stride
    data = np.empty(dim * dim * len(block_row))
    data[target.ravel()] = block_values.ravel()
    del block_values
    indices = np.empty(len(data), dtype=index_type)
    indices[target.ravel()] = np.broadcast_to((block_col.astype(index_type) * dim)[:, None, None] + a[None, None, :],
                                              target.shape).ravel()
    del target
    indptr = np.zeros(n + 1, dtype=index_type)
    indptr[1:] = np.cumsum(np.repeat(dim * per_row, dim))
    matrix = sp.csr_matrix((data, indices, indptr), shape=(n, n))
    matrix.has_sorted_indices = True
    return matrix


def stiffness_matrix(n_grains: int, network: ContactNetwork, kappa: float = 1.0,
                     prestress: bool = True) -> sp.csr_matrix:
    """Hessian K of the Hookean contact energy U = Σ_c κδ_c²/2 (units κ).

    Per contact the block is B = κ n nᵀ − (f/r)(I − n nᵀ) with f = κδ the compressive force
    and r the centre distance; the restoring force on the displacements u is −K u.
    ``prestress=False`` drops the geometric term −(f/r)(I − n nᵀ): the Hessian of a network of
    unstressed springs (rest length = the static distance), i.e. the bonded network of
    ``lammps_inputs/waves.lmp`` (``network = bonds``: ``bond_style bpm/spring``, r0 = the initial length).

    Parameters
    ----------
    n_grains : int
        N; K is (N·D) × (N·D) with dof index i·D + a.
    network : ContactNetwork
        Contacts (``normal``, ``branch``, ``force``).
    kappa : float
        Normal stiffness κ.
    prestress : bool
        Keep the geometric (pre-stress) term (the contact network; default) or drop it (bonds).
    """
    dim = network.normal.shape[1]
    n = network.normal
    nn = n[:, :, None] * n[:, None, :]
    tension = (network.force / np.linalg.norm(network.branch, axis=1))[:, None, None]
    blocks = kappa * nn - (tension * (np.eye(dim)[None] - nn) if prestress else 0.0)
    return _pair_blocks_to_sparse(n_grains, network.pairs, blocks)


def dashpot_matrix(n_grains: int, network: ContactNetwork, gamma: float = 1.0) -> sp.csr_matrix:
    """Normal-dashpot matrix C (units γ): block γ n nᵀ per contact; the dashpot force is −C u̇."""
    n = network.normal
    return _pair_blocks_to_sparse(n_grains, network.pairs, gamma * n[:, :, None] * n[:, None, :])


def anchored_rattlers(n_grains: int, pairs: np.ndarray, dimension: int,
                      anchored: np.ndarray | None = None) -> np.ndarray:
    """Rattlers: grains with fewer than D + 1 contacts, removed iteratively (as
    :func:`analysis.packing.rattler_mask`), except that ``anchored`` grains (rigid walls) are
    never removed and keep holding the grains that touch them."""
    anchored = np.zeros(n_grains, bool) if anchored is None else np.asarray(anchored, bool)
    rattler = np.zeros(n_grains, bool)
    active = np.ones(len(pairs), bool)
    while True:
        counts = np.bincount(pairs[active].ravel(), minlength=n_grains)
        new = (~rattler) & (~anchored) & (counts < dimension + 1)
        if not new.any():
            return rattler
        rattler |= new
        active &= ~(rattler[pairs[:, 0]] | rattler[pairs[:, 1]])


@dataclass(frozen=True)
class LinearSystem:
    """The linearised packing: geometry, contacts and the operators K, C (per unit γ) and M.

    Attributes
    ----------
    positions : (N, D) array
        Static grain centres (the "initial x" of the extraction is ``positions[:, 0]``), d_small.
    diameters : (N,) array
        Grain diameters, d_small.
    masses : (N,) array
        Grain masses, m_small.
    walls : (N,) int array
        −1 left wall (driven along x), +1 right wall (fixed), 0 bulk.
    periodic : (D,) bool array
        Periodic directions used for the contacts.
    box_lengths : (D,) array
    network : ContactNetwork
        The contacts the operators were built from.
    stiffness : (N·D, N·D) CSR
        K, units κ.
    dashpot : (N·D, N·D) CSR
        C/γ (the dashpot matrix for γ̂ = 1).
    rattler : (N,) bool array
        Rattlers (fewer than D + 1 contacts, iteratively; walls anchored when x is not periodic):
        kept in the dynamics if they have contacts, excluded from fits and normal modes.
    kappa : float
    """

    positions: np.ndarray
    diameters: np.ndarray
    masses: np.ndarray
    walls: np.ndarray
    periodic: np.ndarray
    box_lengths: np.ndarray
    network: ContactNetwork
    stiffness: sp.csr_matrix
    dashpot: sp.csr_matrix
    rattler: np.ndarray
    kappa: float = 1.0
    prestress: bool = True

    @property
    def dimension(self) -> int:
        return int(self.positions.shape[1])

    @property
    def n_grains(self) -> int:
        return int(self.positions.shape[0])

    @property
    def isolated(self) -> np.ndarray:
        """Grains without any contact (removed from the solves: their response is exactly 0)."""
        return np.bincount(self.network.pairs.ravel(), minlength=self.n_grains) == 0

    @property
    def mass_dofs(self) -> np.ndarray:
        """Diagonal of M, (N·D,)."""
        return np.repeat(self.masses, self.dimension)

    @classmethod
    def from_arrays(cls, positions, diameters, masses, walls, box_lengths, periodic,
                    kappa: float = 1.0, network: str = "contacts") -> "LinearSystem":
        """Build the contacts and operators from arrays (see :func:`find_contacts`).

        ``network="bonds"``: the fixed bonded network of ``lammps_inputs/waves.lmp`` instead of the
        contact network: a bond at every pair with a positive overlap (no round-off threshold:
        the deck bonds exactly these pairs, :func:`bonded_pairs`), each an unstressed spring κ
        with the normal dashpot, so K has no pre-stress term.
        """
        if network not in NETWORKS:
            raise ValueError(f"network must be one of {NETWORKS}, got {network!r}")
        bonds = network == "bonds"
        pos = np.asarray(positions, dtype=float)
        periodic = np.asarray(periodic, dtype=bool)
        walls = np.asarray(walls, dtype=int)
        net = find_contacts(pos, diameters, box_lengths, periodic, kappa=kappa,
                            overlap_fraction=0.0 if bonds else CONTACT_OVERLAP_FRACTION)
        anchored = (walls != 0) if not periodic[0] else None
        return cls(positions=pos, diameters=np.asarray(diameters, dtype=float),
                   masses=np.asarray(masses, dtype=float), walls=walls, periodic=periodic,
                   box_lengths=np.asarray(box_lengths, dtype=float), network=net,
                   stiffness=stiffness_matrix(len(pos), net, kappa, prestress=not bonds),
                   dashpot=dashpot_matrix(len(pos), net),
                   rattler=anchored_rattlers(len(pos), net.pairs, pos.shape[1], anchored), kappa=kappa,
                   prestress=not bonds)

    @classmethod
    def from_packing(cls, packing, periodic=None, kappa: float | None = None, copies: int = 1,
                     network: str = "contacts") -> "LinearSystem":
        """From a loaded packing (:class:`analysis.results.PackingResult`).

        Parameters
        ----------
        packing : PackingResult
        periodic : sequence of bool, optional
            Default: the packing's own (``packing.periodic``): a channel in the wave-run geometry,
            x open (walls at the x faces), y (and z) periodic; a ``periodic`` packing periodic in
            every direction.  Pass all True for a channel packing as it was jammed (normal modes).
            x open needs walls: a periodic packing has none, so it is refused.
        kappa : float, optional
            Default: the packing's κ.
        copies : int
            Replicate the packing ``copies`` times along x (a long channel for low frequencies).
            The packing was jammed periodic in x, so the copies fit together force-balanced: the
            contacts across the periodic x face become contacts between neighbouring copies.
            Only the first copy's left wall and the last copy's right wall stay walls; x must
            then be open.
        network : str
            ``contacts`` (default) or ``bonds`` (:meth:`from_arrays`).
        """
        g = packing.grains
        dim = packing.dimension
        if periodic is None:
            periodic = packing.periodic
        if not periodic[0] and not np.any(g["walls"]):
            raise ValueError(f"{packing.path}: x open needs the walls of a channel packing, but this packing "
                             f"(geometry {packing.geometry!r}) has none; use periodic = all True (the default "
                             "for it)")
        kappa = float(packing.parameters.get("kappa", 1.0)) if kappa is None else kappa
        positions, lengths, walls = g["positions"], np.asarray(packing.box_lengths, float), g["walls"]
        if copies > 1:
            if periodic[0]:
                raise ValueError("copies along x need an open x direction (periodic[0] = False)")
            shift = np.zeros(dim)
            shift[0] = lengths[0]
            # wrap x into the box first, so that the copies tile it without gaps or overlaps
            base = positions.copy()
            base[:, 0] = packing.box_lo[0] + np.mod(base[:, 0] - packing.box_lo[0], lengths[0])
            positions = np.concatenate([base + c * shift for c in range(copies)])
            walls = np.concatenate([np.where(walls == -1, -1, 0)]
                                   + [np.zeros_like(walls)] * (copies - 2)
                                   + [np.where(walls == 1, 1, 0)])
            lengths = lengths * np.where(np.arange(dim) == 0, copies, 1)
        rep = max(copies, 1)
        return cls.from_arrays(positions, np.tile(g["diameters"], rep), np.tile(g["masses"], rep), walls,
                               lengths, periodic, kappa=kappa, network=network)


def chain_system(n_grains: int, overlap: float = 0.1, dimension: int = 1, mass: float = 1.0,
                 kappa: float = 1.0) -> LinearSystem:
    """The thesis chain as a packing: N equal grains (d = 1) on the x axis at spacing a = 1 − δ0.

    Grain 0 is the driven (left) wall, grain N−1 the fixed (right) wall.  In 2D or 3D the chain
    lies at y = z = 0 in a box periodic in y (and z) with edge 3 d (no contacts between images).
    """
    a = 1.0 - overlap
    pos = np.zeros((n_grains, dimension))
    pos[:, 0] = a * np.arange(n_grains)
    walls = np.zeros(n_grains, int)
    walls[0], walls[-1] = -1, 1
    lengths = np.array([a * n_grains + 2.0] + [3.0] * (dimension - 1))
    return LinearSystem.from_arrays(pos, np.ones(n_grains), np.full(n_grains, mass), walls, lengths,
                                    [False] + [True] * (dimension - 1), kappa=kappa)


# ------------------------------------------------------------------------------------------
# Driven steady state
# ------------------------------------------------------------------------------------------


def time_discrete_factors(omega_hat: float, dt_hat: float | None) -> tuple[float, complex]:
    """(Ω̂², ŝ) replacing (ω̂², −iω̂) for velocity Verlet with the dashpot on v_{n−1/2}.

    Ω̂ = (2/Δt̂) sin(ω̂Δt̂/2) from the central second difference of the positions and
    ŝ = (1 − e^{iω̂Δt̂})/Δt̂ from the backward-difference velocity (u_n − u_{n−1})/Δt̂
    (:func:`analysis.theory.q_hat_lattice_verlet`).  ``dt_hat=None`` gives the continuous-time
    (ω̂², −iω̂).
    """
    w = float(omega_hat)
    if dt_hat is None:
        return w * w, -1j * w
    dt = float(dt_hat)
    if not dt > 0:
        raise ValueError("dt_hat must be positive")
    big_omega = 2.0 / dt * math.sin(w * dt / 2.0)
    # (1 − e^{iθ}) = 2 sin²(θ/2) − i sin θ, without the cancellation of 1 − cos θ at small θ
    return big_omega**2, complex(2.0 * math.sin(w * dt / 2.0) ** 2, -math.sin(w * dt)) / dt


def complex_frequency(omega_hat: float, gamma_hat: float, kappa: float = 1.0,
                      dt_hat: float | None = None) -> complex:
    """Ω̂ at which the undamped bonded network responds as the damped one does at (ω̂, γ̂).

    Without pre-stress every contact block of K is κ n nᵀ and every block of C is γ n nᵀ, so
    C = (γ/κ) K and

        K − iω̂ C − ω̂² M = (1 − iω̂γ̂/κ) (K − Ω̂² M),      Ω̂² = ω̂² / (1 − iω̂γ̂/κ).

    The wall drive's right-hand side −A_fw û_w carries the same factor (M is diagonal, so its
    bulk–wall block is (1 − iω̂γ̂/κ) K_fw), hence the bulk response at (ω̂, γ̂) *is* the undamped
    response at the complex frequency Ω̂, exactly (:func:`undamped_equivalent`).  The contact
    network's pre-stress term −(f/r)(I − n nᵀ) is in K but not in C, which breaks the factorisation
    by O(f/(κr)) ~ O(δ/d): the pre-stress deviation (:mod:`analysis.budget`).  Principal root:
    Re Ω̂ > 0 and 0 ≤ arg Ω̂ < π/4, i.e. Im Ω̂ ≥ 0 (e^{−iΩ̂t} grows in time, so the steady field at
    fixed drive decays in space).

    Parameters
    ----------
    omega_hat, gamma_hat : float
        ω̂ = ω√(m/κ) and γ̂ = γ/√(κm) of the damped system.
    kappa : float
        κ in the system's units (1 in reduced units).
    dt_hat : float, optional
        Velocity-Verlet timestep: then (K + ŝ C − Ω̂_d² M) = (1 + ŝγ̂/κ)(K − Ω̂² M) with the
        factors of :func:`time_discrete_factors`, Ω̂² = Ω̂_d²/(1 + ŝγ̂/κ); Ω̂ is then the
        frequency whose *continuous-time* undamped response equals the time-discrete damped one.
    """
    omega2, s = time_discrete_factors(omega_hat, dt_hat)
    return complex(np.sqrt(omega2 / (1.0 + s * gamma_hat / kappa)))


@dataclass(frozen=True)
class AbsorbingLayer:
    """Graded viscous damping to ground on the bulk grains in front of the right wall.

    A bulk grain at x feels the extra force −η_i u̇_i (all components) with
    η_i = m_i ν(x), ν(x) = ν_max ((x − x_start)/(x_end − x_start))^p for x_start < x, capped at
    ν_max beyond x_end.  Making η proportional to the mass gives every grain the same damping
    rate ν, so the layer does not add an impedance contrast between small and large grains.

    Attributes
    ----------
    start_x, end_x : float
        Where the ramp starts and where it reaches ν_max, in d_small.
    rate_max : float
        ν_max, in √(κ/m_small) (a rate: η/m).
    exponent : float
        p (2: quadratic ramp).
    """

    start_x: float
    end_x: float
    rate_max: float
    exponent: float = 2.0

    def __post_init__(self):
        values = (self.start_x, self.end_x, self.rate_max, self.exponent)
        if not all(math.isfinite(v) for v in values) or not self.end_x > self.start_x or self.rate_max < 0:
            raise ValueError(f"absorbing layer needs finite start_x < end_x and rate_max >= 0, got {self}")

    @classmethod
    def before_right_wall(cls, system: LinearSystem, length: float, rate_max: float,
                          exponent: float = 2.0) -> "AbsorbingLayer":
        """A layer of ``length`` (d_small) ending at the innermost right-wall grain."""
        x = system.positions[:, 0]
        end = float(x[system.walls == 1].min())
        return cls(start_x=end - length, end_x=end, rate_max=float(rate_max), exponent=exponent)

    @classmethod
    def designed(cls, system: LinearSystem, omega_hat: float, k_hat: float,
                 n_wavelengths: float = 3.0) -> "AbsorbingLayer":
        """A quadratic layer of ``n_wavelengths`` wavelengths 2π/k̂ with the ν_max that minimises
        :func:`layer_reflection_estimate` (the optimum ν_max/ω̂ = ln(8β(k̂L)²)/β, β = k̂L/3).

        Use the k̂ of the slowest wave to be absorbed that matters (the longitudinal k̂ of the
        fitted wave); a larger k̂ (shorter wavelength) sees a smoother, longer layer.
        """
        length = n_wavelengths * 2.0 * math.pi / k_hat
        kl = k_hat * length
        beta = kl / 3.0
        return cls.before_right_wall(system, length, omega_hat * math.log(8.0 * beta * kl**2) / beta)

    def rate(self, x: np.ndarray) -> np.ndarray:
        """ν(x), in √(κ/m)."""
        s = np.clip((np.asarray(x, float) - self.start_x) / (self.end_x - self.start_x), 0.0, 1.0)
        return self.rate_max * s**self.exponent


def layer_reflection_estimate(kl: float, rate_over_omega: float) -> tuple[float, float]:
    """The two reflections of a quadratic absorbing layer in a weakly damped medium (amplitudes).

    A viscous rate ν adds iν/ω̂ to the local k²/k₀², so the wave decays with α(x) ≈ k ν(x)/(2ω̂):

    * the part that crosses the layer, is reflected by the fixed wall and crosses it again:
      exp(−2∫α dx) = exp(−k̂L ν_max/(3ω̂)) for the quadratic ramp;
    * the part reflected by the gradient of the layer: a ramp ν_max (x/L)² has a jump of its second
      derivative at the entrance, which reflects (WKB, first order in the jump)
      |Δ(k²)''| / (16 k⁴) = (ν_max/ω̂) / (8 (k̂L)²).

    Returns the two amplitudes (wall, gradient); their phases differ, so the total lies between
    their difference and their sum.  Valid for k̂L ≫ 1 and ν_max ≲ a few ω̂ (WKB).
    """
    return math.exp(-kl * rate_over_omega / 3.0), rate_over_omega / (8.0 * kl**2)


#: Blocks of the channel solve hold at least this many unknowns: slabs one contact wide are merged
#: along x until they do (fewer, larger dense blocks: less Python per grain, cost ∝ block size).
MIN_BLOCK_UNKNOWNS = 16


@dataclass(frozen=True)
class _ChannelBlocks:
    """The free dofs cut into slabs along x that only touch their neighbours (block tridiagonal).

    ``dofs[start[b]:start[b + 1]]`` are the global dof indices of block b; ``position_of_dof`` maps a
    global dof to its index in ``dofs`` (−1: not an unknown).
    """

    dofs: np.ndarray
    start: np.ndarray
    position_of_dof: np.ndarray

    @property
    def n_blocks(self) -> int:
        return len(self.start) - 1


def _channel_blocks(system: LinearSystem, free_grains: np.ndarray) -> _ChannelBlocks | None:
    """Slabs of the free grains along x, each at least one contact reach wide, so that a contact
    joins grains of the same or of neighbouring slabs; None when the network does not allow it
    (a contact across a periodic x face)."""
    dim, x = system.dimension, system.positions[:, 0]
    pairs = system.network.pairs
    grain_block = np.full(system.n_grains, -1, dtype=np.int64)
    if len(free_grains) == 0:
        return None
    is_free = np.zeros(system.n_grains, bool)
    is_free[free_grains] = True
    inner = is_free[pairs[:, 0]] & is_free[pairs[:, 1]]
    # the reach of a contact is its branch (minimum image): a contact across a periodic x face then
    # joins the first and the last slab, and the check below refuses the network
    reach = float(np.abs(system.network.branch[inner, 0]).max()) if inner.any() else 1.0
    reach = max(reach, 1e-12)
    slab = np.floor((x[free_grains] - x[free_grains].min()) / reach).astype(np.int64)
    order = np.argsort(slab, kind="stable")  # free_grains arrive sorted by x: stays sorted
    free_grains, slab = free_grains[order], slab[order]
    # merge consecutive slabs until a block holds MIN_BLOCK_UNKNOWNS dofs (still tridiagonal)
    _, first, counts = np.unique(slab, return_index=True, return_counts=True)
    block_start, filled = [0], 0
    for index, count in zip(first, counts):
        filled += count * dim
        if filled >= MIN_BLOCK_UNKNOWNS:
            block_start.append(int(index + count))
            filled = 0
    if filled:
        block_start.append(len(free_grains))
    block_start = np.asarray(block_start, dtype=np.int64)
    grain_block[free_grains] = np.repeat(np.arange(len(block_start) - 1), np.diff(block_start))
    touching = (grain_block[pairs[:, 0]] >= 0) & (grain_block[pairs[:, 1]] >= 0)
    if np.any(np.abs(grain_block[pairs[touching, 0]] - grain_block[pairs[touching, 1]]) > 1):
        return None
    dofs = (free_grains[:, None] * dim + np.arange(dim)).ravel()
    position_of_dof = np.full(system.n_grains * dim, -1, dtype=np.int64)
    position_of_dof[dofs] = np.arange(len(dofs))
    return _ChannelBlocks(dofs=dofs, start=block_start * dim, position_of_dof=position_of_dof)


def _row_entries(matrix: sp.csr_matrix, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(local row, index into ``data``/``indices``) of the stored entries of ``rows`` of a CSR matrix."""
    begin, end = matrix.indptr[rows], matrix.indptr[rows + 1]
    counts = end - begin
    entry = np.repeat(begin - (np.cumsum(counts) - counts), counts) + np.arange(int(counts.sum()))
    return np.repeat(np.arange(len(rows)), counts), entry


class _ChannelOperator:
    """Blocks of A = K + ŝ C_tot − Ω̂² M on the channel's slabs, built on demand from the real K and C
    (the complex matrix of the whole channel is never formed)."""

    def __init__(self, system: LinearSystem, blocks: _ChannelBlocks, coefficients: "_Coefficients",
                 rhs: np.ndarray):
        self.system, self.blocks, self.coefficients, self.rhs = system, blocks, coefficients, rhs
        self.mass_dofs = system.mass_dofs  # a property that repeats the masses: once, not per block
        k, c = system.stiffness, system.dashpot
        self.same_pattern = (k.has_canonical_format and c.has_canonical_format
                             and np.array_equal(k.indptr, c.indptr) and np.array_equal(k.indices, c.indices))

    def block(self, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A_{b,b−1}, A_{b,b}, A_{b,b+1}, f_b): the dense couplings of block b and its right-hand side."""
        blocks, system, terms = self.blocks, self.system, self.coefficients
        start = blocks.start
        rows = blocks.dofs[start[b]:start[b + 1]]
        # the columns of blocks b − 1, b, b + 1 are contiguous in the blocks' dof order
        low, high = start[max(b - 1, 0)], start[min(b + 2, blocks.n_blocks)]
        dense = np.zeros((len(rows), high - low), complex)
        if self.same_pattern:  # K and C share one sparsity pattern (as assembled): one scatter
            local_row, entry = _row_entries(system.stiffness, rows)
            parts = [(local_row, system.stiffness.indices[entry],
                      system.stiffness.data[entry] + terms.dashpot * system.dashpot.data[entry])]
        else:
            parts = []
            for matrix, factor in ((system.stiffness, 1.0), (system.dashpot, terms.dashpot)):
                local_row, entry = _row_entries(matrix, rows)
                parts.append((local_row, matrix.indices[entry], factor * matrix.data[entry]))
        for local_row, column, value in parts:
            position = blocks.position_of_dof[column]
            unknown = position >= 0  # the other columns are walls, whose part is in the right-hand side
            if len(parts) == 1:  # canonical CSR: every (row, column) once
                dense[local_row[unknown], position[unknown] - low] = value[unknown]
            else:
                np.add.at(dense, (local_row[unknown], position[unknown] - low), value[unknown])
        diagonal = np.arange(len(rows))
        dense[diagonal, start[b] - low + diagonal] += (terms.viscous * terms.eta_dofs[rows]
                                                       - terms.mass * self.mass_dofs[rows])
        return (dense[:, :start[b] - low], dense[:, start[b] - low:start[b + 1] - low],
                dense[:, start[b + 1] - low:], self.rhs[rows])


def _block_tridiagonal_solve(operator: _ChannelOperator) -> np.ndarray:
    """Block LU along the channel (the recursive Green's function sweep), checkpointed.

    Forward: S_0 = A_00, S_b = A_bb − A_{b,b−1} S_{b−1}⁻¹ A_{b−1,b}, y_b = f_b − A_{b,b−1} S_{b−1}⁻¹ y_{b−1};
    backward: û_b = S_b⁻¹ (y_b − A_{b,b+1} û_{b+1}).  Keeping every S_b⁻¹ for the backward sweep would
    cost a dense block per slab; instead the forward sweep keeps (S_b, y_b) only every √n_blocks
    blocks and each segment is swept again, last first, right before its back-substitution, so the
    memory is O(√n_blocks) blocks for twice the forward work.  The small dense S_b are inverted by
    numpy's LAPACK (pivoted LU; scipy's getrs adds milliseconds of per-call overhead on a loaded
    machine).  The caller's residual checks the result.
    """
    n_blocks = operator.blocks.n_blocks
    segment = max(1, math.isqrt(n_blocks))
    checkpoints = {}
    inverse, y, upper_prev = None, None, None
    for b in range(n_blocks):
        lower, diag, upper, forcing = operator.block(b)
        if b > 0:
            diag = diag - lower @ (inverse @ upper_prev)
            forcing = forcing - lower @ (inverse @ y)
        if b % segment == 0:
            checkpoints[b] = (diag, forcing)
        inverse, y, upper_prev = np.linalg.inv(diag), forcing, upper
    u = np.zeros(len(operator.blocks.dofs), complex)
    start = operator.blocks.start
    following = np.zeros(0, complex)
    for first in sorted(checkpoints, reverse=True):
        last = min(first + segment, n_blocks)
        stored = []
        for b in range(first, last):
            lower, diag, upper, forcing = operator.block(b)
            if b == first:
                diag, forcing = checkpoints.pop(first)
            else:
                inverse, y, upper_prev = stored[-1]
                diag = diag - lower @ (inverse @ upper_prev)
                forcing = forcing - lower @ (inverse @ y)
            stored.append((np.linalg.inv(diag), forcing, upper))
        for b in range(last - 1, first - 1, -1):
            inverse, y, upper = stored.pop()
            following = inverse @ (y - upper @ following)
            u[start[b]:start[b + 1]] = following
    return u


@dataclass(frozen=True)
class _Coefficients:
    """A = K + ``dashpot`` C + diag(``viscous`` η − ``mass`` m) per dof: ``dashpot`` = ŝγ̂, ``viscous`` = ŝ,
    ``mass`` = Ω̂² (ω̂² and −iω̂ in continuous time)."""

    dashpot: complex
    viscous: complex
    mass: complex
    eta_dofs: np.ndarray

    def apply(self, system: LinearSystem, u: np.ndarray) -> np.ndarray:
        """A u for a complex u on every dof, with the real K and C (no complex copy of either)."""
        out = system.stiffness @ u.real + 1j * (system.stiffness @ u.imag)
        out += self.dashpot * (system.dashpot @ u.real + 1j * (system.dashpot @ u.imag))
        out += (self.viscous * self.eta_dofs - self.mass * system.mass_dofs) * u
        return out


@dataclass
class DrivenResponse:
    """Steady state of the wall-driven packing.

    Attributes
    ----------
    omega_hat, gamma_hat : float
        The drive's ω̂ and the dashpots' γ̂; complex Ω̂ and γ̂ = 0 for :func:`undamped_equivalent`.
    dt_hat : float or None
        Timestep of the time-discrete (velocity Verlet) variant; None: continuous time.
    displacement : (N, D) complex array
        û per grain and component (walls: the prescribed motion; isolated grains: 0, exact).
        The left wall moves with unit amplitude along x.
    eta : (N,) array
        Absorbing-layer viscous coefficient η_i of each grain (0 outside the layer), κ-units
        √(κm)·ν.
    solved : (N,) bool array
        Grains whose dofs were unknowns of the solve (bulk grains with contacts).
    residual : float
        ‖A û_f − f̂‖ / ‖f̂‖ of the sparse solve.
    solve_seconds : float
        Wall time of building the complex matrix and solving it.
    n_unknowns : int
    """

    omega_hat: float
    gamma_hat: float
    dt_hat: float | None
    displacement: np.ndarray
    eta: np.ndarray
    solved: np.ndarray
    residual: float
    solve_seconds: float
    n_unknowns: int

    @property
    def x_amplitude(self) -> np.ndarray:
        """Complex x amplitude of every grain, (N,)."""
        return self.displacement[:, 0]


def driven_response(system: LinearSystem, omega_hat: float, gamma_hat: float,
                    layer: AbsorbingLayer | None = None, dt_hat: float | None = None,
                    eta: np.ndarray | None = None, solver: str = "auto") -> DrivenResponse:
    """Solve (K − iω̂ C_tot − ω̂² M) û = f̂ for the bulk grains with the walls prescribed.

    The left wall (walls = −1) moves rigidly with û = (1, 0, 0) (unit x amplitude, rigid in
    y and z), the right wall (walls = +1) is fixed; their dofs are eliminated, f̂ = −A_fw û_w.
    C_tot = γ̂ C + diag(η) with η from ``layer`` on the bulk grains.  Grains without contacts
    are left out (û = 0 is their exact response).  With ``dt_hat`` the time-discrete operator
    K + ŝ C_tot − Ω̂² M is solved instead (:func:`time_discrete_factors`).

    A channel (x open) is cut into slabs along x, each one contact reach wide, so that the matrix is
    block tridiagonal, and solved by a checkpointed block-LU sweep (:func:`_block_tridiagonal_solve`):
    the complex matrix is never assembled and the solve adds a few vectors to the memory of the
    system (``docs/performance.md``, "Linear engine at scale").  A network that is no channel (x
    periodic) goes to SuperLU on the assembled matrix, unknowns ordered by x.

    Parameters
    ----------
    system : LinearSystem
    omega_hat, gamma_hat : float
        ω̂ and γ̂.
    layer : AbsorbingLayer, optional
    dt_hat : float, optional
        Δt̂ of the velocity-Verlet run to reproduce exactly.
    eta : (N,) array, optional
        Extra viscous coefficient η_i per grain instead of ``layer`` (force −η_i u̇_i on every
        component), e.g. the piecewise-constant ``fix viscous`` slabs of a LAMMPS deck's absorber.
    solver : str
        ``auto`` (the channel sweep where the network allows it, else SuperLU), ``channel`` (the
        sweep; an error for a network that is no channel) or ``sparse`` (SuperLU).
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    start = time.perf_counter()
    eta = _layer_damping(system, layer, eta)
    omega2, s = time_discrete_factors(omega_hat, dt_hat)
    terms = _Coefficients(dashpot=s * gamma_hat, viscous=s, mass=omega2, eta_dofs=np.repeat(eta, system.dimension))
    return _steady_state(system, terms, float(omega_hat), float(gamma_hat), dt_hat, eta, start, solver)


def undamped_equivalent(system: LinearSystem, omega_hat: float, gamma_hat: float,
                        layer: AbsorbingLayer | None = None, eta: np.ndarray | None = None,
                        dt_hat: float | None = None, solver: str = "auto") -> DrivenResponse:
    """The undamped (γ̂ = 0) steady state at the complex frequency Ω̂ = :func:`complex_frequency`.

    Solves (K − iΩ̂ diag(η') − Ω̂² M) û = f̂ with the same wall drive as :func:`driven_response`.
    For a bonded network (no pre-stress, C = (γ/κ) K) this equals ``driven_response(system,
    omega_hat, gamma_hat, layer, eta=eta)`` exactly.  The absorbing layer's viscous term does not
    factor like the dashpots (diag(η) is not ∝ K): dividing −iω̂η by (1 − iω̂γ̂/κ) gives
    −iΩ̂ (ηΩ̂/ω̂), so the layer is carried over as η' = η Ω̂/ω̂ (its damping per radian, ν/ω̂, is
    kept); an undamped solve with the layer's own η at Ω̂ is a different system.

    With ``dt_hat`` the damped system is the time-discrete one (K + ŝ C_tot − Ω̂_d² M) and the
    undamped equivalent is still solved in continuous time, at Ω̂ = ``complex_frequency(..., dt_hat)``
    with η' = η ŝ / ((1 + ŝγ̂/κ)(−iΩ̂)) (which is η Ω̂/ω̂ for ŝ = −iω̂).

    On the contact network (pre-stress) the result differs from the damped solve by the pre-stress
    deviation.  ``DrivenResponse.omega_hat`` is the complex Ω̂, ``gamma_hat`` 0, ``dt_hat`` None;
    ``eta`` holds the complex η'.
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    start = time.perf_counter()
    big_omega = complex_frequency(omega_hat, gamma_hat, system.kappa, dt_hat)
    _, s = time_discrete_factors(omega_hat, dt_hat)
    mapped = _layer_damping(system, layer, eta) * (s / ((1.0 + s * gamma_hat / system.kappa) * (-1j * big_omega)))
    terms = _Coefficients(dashpot=0.0, viscous=-1j * big_omega, mass=big_omega**2,
                          eta_dofs=np.repeat(mapped, system.dimension))
    return _steady_state(system, terms, big_omega, 0.0, None, mapped, start, solver)


def forced_response(system: LinearSystem, force: np.ndarray, omega_hat: float, gamma_hat: float,
                    eta: np.ndarray | None = None) -> DrivenResponse:
    """Solve (K − iω̂ C_tot − ω̂² M) û = f̂ for a prescribed body force on the grains (walls held fixed).

    The counterpart of :func:`driven_response` for a force applied to every grain instead of a
    moving wall (e.g. a plane wave f̂_i = m_i ê e^{ik·r_i}, :mod:`analysis.plane_waves`): same
    operator, C_tot = γ̂ C + diag(η), same SuperLU path on the assembled matrix (a body force on a
    fully periodic network is no channel).  Wall grains (walls ≠ 0) stay fixed (û = 0) and isolated
    grains are left out (a free mass would respond −f̂/(m ω̂²); a plane-wave study removes rattlers
    first).  With γ̂ = 0 and η = 0 the operator is singular at every mode frequency: a uniform
    η_i = ε m_i (damping rate ε on every grain, diagonal in the mode basis) regularises it.

    Parameters
    ----------
    system : LinearSystem
    force : (N, D) complex array
        f̂ per grain and component, in κ d_small.
    omega_hat, gamma_hat : float
        ω̂ and γ̂.
    eta : (N,) array, optional
        Viscous coefficient η_i to ground per grain (force −η_i u̇_i on every component).
    """
    start = time.perf_counter()
    eta = _layer_damping(system, None, eta)
    dim, n = system.dimension, system.n_grains
    force = np.asarray(force, complex)
    if force.shape != (n, dim):
        raise ValueError(f"force must be ({n}, {dim}), got {force.shape}")
    omega2, s = time_discrete_factors(omega_hat, None)
    terms = _Coefficients(dashpot=s * gamma_hat, viscous=s, mass=omega2, eta_dofs=np.repeat(eta, dim))
    solved = (system.walls == 0) & ~system.isolated
    free = (np.flatnonzero(solved)[:, None] * dim + np.arange(dim)).ravel()
    rhs = force.ravel()
    u = np.zeros(n * dim, complex)
    u[free] = _sparse_solve(system, terms, free, rhs[free])
    if not np.all(np.isfinite(u)):
        raise np.linalg.LinAlgError(f"the forced solve at ω̂ = {omega_hat:g}, γ̂ = {gamma_hat:g} is singular")
    norm = np.linalg.norm(rhs[free])
    misfit = terms.apply(system, u)[free] - rhs[free]
    return DrivenResponse(omega_hat=float(omega_hat), gamma_hat=float(gamma_hat), dt_hat=None,
                          displacement=u.reshape(n, dim), eta=eta, solved=solved,
                          residual=float(np.linalg.norm(misfit) / norm) if norm > 0 else 0.0,
                          solve_seconds=time.perf_counter() - start, n_unknowns=int(len(free)))


def _layer_damping(system: LinearSystem, layer: AbsorbingLayer | None, eta: np.ndarray | None) -> np.ndarray:
    """Per-grain viscous coefficient η_i (real, ≥ 0) from ``layer`` on the bulk grains, or ``eta`` as given."""
    n = system.n_grains
    if eta is not None and layer is not None:
        raise ValueError("give either an absorbing layer or per-grain eta, not both")
    if eta is not None:
        eta = np.asarray(eta, dtype=float).copy()
        if eta.shape != (n,) or not np.all(np.isfinite(eta)) or (eta < 0).any():
            raise ValueError(f"eta must be {n} finite non-negative values")
        return eta
    eta = np.zeros(n)
    if layer is not None:
        bulk = system.walls == 0
        eta[bulk] = system.masses[bulk] * layer.rate(system.positions[bulk, 0])
    return eta


def _steady_state(system: LinearSystem, terms: _Coefficients, omega_hat, gamma_hat: float, dt_hat: float | None,
                  eta: np.ndarray, start: float, solver: str) -> DrivenResponse:
    """Solve A û = f̂ (A of ``terms``) with the walls prescribed (see :func:`driven_response`)."""
    dim, n = system.dimension, system.n_grains
    x = system.positions[:, 0]
    solved = (system.walls == 0) & ~system.isolated
    free_grains = np.flatnonzero(solved)
    free_grains = free_grains[np.argsort(x[free_grains], kind="stable")]
    free = (free_grains[:, None] * dim + np.arange(dim)).ravel()
    u = np.zeros(n * dim, complex)
    left = np.flatnonzero(system.walls == -1)
    u[left * dim] = 1.0
    rhs = -terms.apply(system, u)  # f̂ = −A_fw û_w on the free dofs
    rhs[np.repeat(system.walls != 0, dim)] = 0.0
    norm = np.linalg.norm(rhs)
    blocks = None if solver == "sparse" else _channel_blocks(system, free_grains)
    if blocks is None and solver == "channel":
        raise ValueError("solver='channel' needs a channel: x open, contacts only between neighbouring slabs")
    if blocks is None:
        u[free] = _sparse_solve(system, terms, free, rhs[free])
    else:
        # the blocks are tens of unknowns: BLAS threads only add their start-up (and contention)
        with threadpool_limits(limits=1, user_api="blas"):
            try:
                u[blocks.dofs] = _block_tridiagonal_solve(_ChannelOperator(system, blocks, terms, rhs))
            except np.linalg.LinAlgError:
                u[:] = np.nan  # a singular block: reported as the singular solve below
    if not np.all(np.isfinite(u)):
        raise np.linalg.LinAlgError(f"the driven solve at ω̂ = {omega_hat:g}, γ̂ = {gamma_hat:g} is singular "
                                    "(an undamped resonance, or a bulk grain held by nothing)")
    misfit = terms.apply(system, u)[free]  # A_ff û_f + A_fw û_w = A_ff û_f − f̂
    residual = float(np.linalg.norm(misfit) / norm) if norm > 0 else 0.0
    return DrivenResponse(omega_hat=omega_hat, gamma_hat=gamma_hat, dt_hat=dt_hat,
                          displacement=u.reshape(n, dim), eta=eta, solved=solved, residual=residual,
                          solve_seconds=time.perf_counter() - start, n_unknowns=int(len(free)))


def _sparse_solve(system: LinearSystem, terms: _Coefficients, free: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """A_ff û_f = f̂ by SuperLU on the assembled complex matrix (networks that are no channel)."""
    damping = terms.dashpot * system.dashpot + sp.diags(terms.viscous * terms.eta_dofs)
    matrix = (system.stiffness.astype(complex) + damping - terms.mass * sp.diags(system.mass_dofs)).tocsr()
    return spla.spsolve(matrix[free][:, free].tocsc(), rhs)


@dataclass(frozen=True)
class EnergyBalance:
    """Time-averaged power budget of a continuous-time steady state (units κ d² √(κ/m)).

    Attributes
    ----------
    power_in : float
        ⟨F_ext · v⟩ of the agent that moves the left wall.
    dashpot_loss : float
        Σ_c (ω̂²/2) γ̂ |n·(û_j − û_i)|² over every contact (wall contacts included).
    layer_loss : float
        Σ_i (ω̂²/2) η_i |û_i|², the power that leaves through the absorbing layer.
    relative_residual : float
        (power_in − dashpot_loss − layer_loss) / power_in.
    """

    power_in: float
    dashpot_loss: float
    layer_loss: float
    relative_residual: float


def energy_balance(system: LinearSystem, response: DrivenResponse) -> EnergyBalance:
    """Power injected by the wall against the dashpot and layer losses, computed independently.

    The wall's power is computed from the network force on the wall dofs,
    F̂_ext = [(K − iω̂ C_tot) û]_wall (the inertia of a rigidly driven wall averages to zero),
    P_in = ½ Re(F̂_ext · conj(−iω̂ û_wall)); the losses are contact-by-contact and grain-by-grain
    sums.  They agree when the bulk equations hold, so the residual measures the solve.
    """
    if response.dt_hat is not None or isinstance(response.omega_hat, complex):
        raise ValueError("the energy balance is that of the continuous-time solve at a real ω̂")
    w, g, dim = response.omega_hat, response.gamma_hat, system.dimension
    u = response.displacement.ravel()
    # (K − iω̂ C_tot) û: the operator of the continuous-time solve without its mass term
    force_ext = _Coefficients(dashpot=-1j * w * g, viscous=-1j * w, mass=0.0,
                              eta_dofs=np.repeat(response.eta, dim)).apply(system, u)
    driven = np.flatnonzero(np.repeat(system.walls == -1, dim))
    power_in = 0.5 * float(np.real(np.sum(force_ext[driven] * np.conj(-1j * w * u[driven]))))
    net = system.network
    rel = response.displacement[net.pairs[:, 1]] - response.displacement[net.pairs[:, 0]]
    normal_rel = np.einsum("ca,ca->c", rel, net.normal)
    dashpot_loss = 0.5 * w**2 * g * float(np.sum(np.abs(normal_rel) ** 2))
    layer_loss = 0.5 * w**2 * float(np.sum(response.eta * np.sum(np.abs(response.displacement) ** 2, axis=1)))
    return EnergyBalance(power_in=power_in, dashpot_loss=dashpot_loss, layer_loss=layer_loss,
                         relative_residual=((power_in - dashpot_loss - layer_loss) / power_in if power_in != 0
                                            else math.nan))  # nothing dissipates: no balance to close


def power_beyond(system: LinearSystem, response: DrivenResponse, x_cut: float) -> float:
    """Time-averaged power dissipated to the right of ``x_cut`` (dashpots and layer).

    In the steady state this is the power that crosses the plane x = x_cut towards the right
    wall (a contact straddling the plane is counted half on each side, an O(1/width) ambiguity
    of one contact layer).  power_beyond(x_end − w)/power_beyond(x_start) is the fraction of the
    power entering an absorbing layer that reaches the wall: the amplitude of the wave that
    crosses the layer twice is about that fraction (it is exp(−2∫α dx) for a uniform wave).
    """
    if response.dt_hat is not None or isinstance(response.omega_hat, complex):
        raise ValueError("power_beyond needs the continuous-time solve at a real ω̂")
    w, g = response.omega_hat, response.gamma_hat
    x = system.positions[:, 0]
    net = system.network
    rel = response.displacement[net.pairs[:, 1]] - response.displacement[net.pairs[:, 0]]
    contact_loss = 0.5 * w**2 * g * np.abs(np.einsum("ca,ca->c", rel, net.normal)) ** 2
    share = 0.5 * ((x[net.pairs[:, 0]] > x_cut).astype(float) + (x[net.pairs[:, 1]] > x_cut))
    grain_loss = 0.5 * w**2 * response.eta * np.sum(np.abs(response.displacement) ** 2, axis=1)
    return float(np.sum(contact_loss * share) + np.sum(grain_loss[x > x_cut]))


@dataclass(frozen=True)
class LayerReflection:
    """How much an absorbing layer reflects, measured against a smoother reference layer.

    Attributes
    ----------
    reflection : float
        ‖u_layer − u_reference‖ / ‖u_reference‖ over the x amplitudes of the non-rattler bulk
        grains in the half wavelength in front of the layer: the field the layer sends back,
        relative to the field arriving (on the chain this is 1.4–1.5 times the amplitude
        reflection coefficient |R| of a standing-wave fit; it needs no wave model, so it also
        works where several coherent waves and the scattered field coexist, as in 2D).
    reference : AbsorbingLayer
        The same extent with a cubic ramp (its gradient reflection is a factor ~k̂L smaller)
        and 1.5 × ν_max (so that less crosses it twice).
    n_grains : int
        Grains in the comparison window.
    """

    reflection: float
    reference: AbsorbingLayer
    n_grains: int


def layer_reflection(system: LinearSystem, omega_hat: float, gamma_hat: float, layer: AbsorbingLayer,
                     k_hat: float) -> LayerReflection:
    """Reflection of ``layer`` at ω̂, γ̂ from the difference to a smoother reference layer
    (:class:`LayerReflection`); ``k_hat`` sets the window (half a wavelength π/k̂)."""
    reference = AbsorbingLayer(layer.start_x, layer.end_x, 1.5 * layer.rate_max, exponent=3.0)
    u = driven_response(system, omega_hat, gamma_hat, layer).x_amplitude
    u_ref = driven_response(system, omega_hat, gamma_hat, reference).x_amplitude
    x = system.positions[:, 0]
    window = ((system.walls == 0) & ~system.rattler & (x < layer.start_x)
              & (x >= layer.start_x - math.pi / k_hat))
    if not window.any():
        raise ValueError(f"no bulk grain within half a wavelength π/k̂ = {math.pi / k_hat:.3g} in front of the layer")
    return LayerReflection(reflection=float(np.linalg.norm(u[window] - u_ref[window])
                                            / np.linalg.norm(u_ref[window])),
                           reference=reference, n_grains=int(window.sum()))


# ------------------------------------------------------------------------------------------
# Extraction: slabs along x
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StandingWaveFit:
    """U(x) = A e^{iqx} + B e^{−iqx} fitted to slab amplitudes (q = k̂ + iα̂ per d_small).

    Attributes
    ----------
    q : complex
        Fitted complex wavenumber.
    incident, reflected : complex
        A and B.
    reflection : float
        |B e^{−iq x_ref}| / |A e^{iq x_ref}|: the reflected over the incident amplitude at
        ``x_ref`` (the absorbing layer's entrance).
    relative_residual : float
        rms misfit over rms |U|.
    """

    q: complex
    incident: complex
    reflected: complex
    reflection: float
    relative_residual: float


def standing_wave_fit(x: np.ndarray, amplitude: np.ndarray, q_guess: complex, x_ref: float) -> StandingWaveFit:
    """Least-squares fit of an incident plus a reflected wave with a common complex q.

    A and B enter linearly and are eliminated (variable projection); q is found by
    ``scipy.optimize.least_squares`` from ``q_guess`` (e.g. the :func:`analysis.waves.fit_slabs` k̂ + iα̂).
    Positions are taken relative to ``x_ref`` to keep the exponentials bounded.
    """
    if not np.isfinite(q_guess):
        raise ValueError(f"q_guess must be finite, got {q_guess}")
    xr = np.asarray(x, float) - x_ref
    z = np.asarray(amplitude, complex)

    def design(q):
        return np.column_stack([np.exp(1j * q * xr), np.exp(-1j * q * xr)])

    def residual(p):
        a = design(p[0] + 1j * p[1])
        coef, *_ = np.linalg.lstsq(a, z, rcond=None)
        r = a @ coef - z
        return np.concatenate([r.real, r.imag])

    sol = least_squares(residual, [q_guess.real, q_guess.imag], xtol=1e-15, ftol=1e-15, gtol=1e-15)
    q = sol.x[0] + 1j * sol.x[1]
    coef, *_ = np.linalg.lstsq(design(q), z, rcond=None)
    rms = float(np.sqrt(np.mean(sol.fun**2) * 2) / np.sqrt(np.mean(np.abs(z) ** 2)))
    return StandingWaveFit(q=complex(q), incident=complex(coef[0]), reflected=complex(coef[1]),
                           reflection=float(abs(coef[1]) / abs(coef[0])), relative_residual=rms)


# ------------------------------------------------------------------------------------------
# Normal modes, density of states, ω*
# ------------------------------------------------------------------------------------------


@dataclass
class NormalModes:
    """Eigenpairs K φ = ω̂² M φ of the (rattler-free) packing.

    Attributes
    ----------
    eigenvalues : (n,) array
        ω̂², ascending (may be slightly negative for zero modes, or negative for an unstable direction).
    vectors : (n_dof, n) array
        M-orthonormal displacement eigenvectors φ on the dofs of ``grains`` (no columns when computed
        without vectors).
    grains : (n_kept,) int array
        The grains whose dofs were kept (rattlers removed, walls removed if clamped).
    n_zero : int
        Modes with |ω̂²| below the zero-mode tolerance.
    n_negative : int
        Modes below −tolerance (a mechanically unstable direction).
    zero_tolerance : float
        The tolerance on ω̂² used.
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    grains: np.ndarray
    n_zero: int
    n_negative: int
    zero_tolerance: float

    @property
    def omega_hat(self) -> np.ndarray:
        """ω̂ of the non-zero, stable modes, ascending."""
        lam = self.eigenvalues[self.eigenvalues > self.zero_tolerance]
        return np.sqrt(lam)


def _mass_weighted_hessian(system: LinearSystem, clamp_walls: bool,
                           exclude_rattlers: bool) -> tuple[np.ndarray, np.ndarray, sp.csc_matrix]:
    """(kept grains, M^(-1/2) on their dofs, M^(-1/2) K M^(-1/2)) of the modes' eigenproblem."""
    dim = system.dimension
    keep = ~system.isolated
    if exclude_rattlers:
        keep &= ~system.rattler
    if clamp_walls:
        keep &= system.walls == 0
    grains = np.flatnonzero(keep)
    dofs = (grains[:, None] * dim + np.arange(dim)).ravel()
    k = system.stiffness
    if exclude_rattlers and system.rattler.any():
        # drop the rattlers' contacts from the backbone's Hessian (their pre-stress included)
        net = system.network
        backbone = ~(system.rattler[net.pairs[:, 0]] | system.rattler[net.pairs[:, 1]])
        sub = ContactNetwork(net.pairs[backbone], net.overlap[backbone], net.normal[backbone],
                             net.branch[backbone], net.force[backbone])
        k = stiffness_matrix(system.n_grains, sub, system.kappa)
    scale = 1.0 / np.sqrt(system.mass_dofs[dofs])
    return grains, scale, (sp.diags(scale) @ k[dofs][:, dofs] @ sp.diags(scale)).tocsc()


def normal_modes(system: LinearSystem, n_modes: int | None = None, clamp_walls: bool = False,
                 exclude_rattlers: bool = True, shift: float = EIGEN_SHIFT, vectors: bool = True) -> NormalModes:
    """Lowest eigenpairs of (K, M).

    Parameters
    ----------
    system : LinearSystem
        Usually built with all directions periodic (the packing as it was jammed).
    n_modes : int, optional
        Number of lowest modes, by ``scipy.sparse.linalg.eigsh`` in shift-invert mode about
        ``shift``.  None: all modes (dense ``scipy.linalg.eigh``, for small packings).
    clamp_walls : bool
        Remove the wall grains' dofs (fixed walls) instead of keeping them as grains.
    exclude_rattlers : bool
        Remove rattlers and their contacts (the backbone's modes; rattlers only add zero or
        spurious modes).
    shift : float
        σ of the shift-invert, in κ/m_small: just below zero.
    vectors : bool
        False: eigenvalues only (``NormalModes.vectors`` has no columns), a few times cheaper for the
        dense solve (a density of states needs no vectors).
    """
    grains, scale, kt = _mass_weighted_hessian(system, clamp_walls, exclude_rattlers)
    n_dofs = kt.shape[0]
    tol = ZERO_MODE_TOLERANCE * float(np.abs(kt.diagonal()).max())
    if n_modes is None or n_modes >= n_dofs - 1:
        if vectors:
            lam, vec = scipy.linalg.eigh(kt.toarray())
        else:
            lam, vec = scipy.linalg.eigh(kt.toarray(), eigvals_only=True), np.zeros((n_dofs, 0))
    else:
        # a seeded start vector: ARPACK's own is random, so the same call could return another set
        # where a requested window cuts through a degenerate cluster
        start = np.random.default_rng(0).standard_normal(n_dofs)
        if vectors:
            lam, vec = spla.eigsh(kt, k=n_modes, sigma=shift, which="LM", v0=start)
        else:
            lam, vec = (spla.eigsh(kt, k=n_modes, sigma=shift, which="LM", v0=start, return_eigenvectors=False),
                        np.zeros((n_dofs, 0)))
        order = np.argsort(lam)
        lam = lam[order]
        vec = vec[:, order] if vectors else vec
    return NormalModes(eigenvalues=lam, vectors=scale[:, None] * vec, grains=grains,
                       n_zero=int(np.sum(np.abs(lam) <= tol)), n_negative=int(np.sum(lam < -tol)),
                       zero_tolerance=tol)


@dataclass(frozen=True)
class DensityOfStates:
    """Histogram density of states D(ω̂), normalised to ∫ D dω̂ = 1 over the non-zero modes.

    Attributes
    ----------
    bin_edges, bin_centres, density : arrays
        Bins in ω̂ and D(ω̂) in 1/ω̂.
    n_modes : int
        Non-zero modes counted.
    """

    bin_edges: np.ndarray
    bin_centres: np.ndarray
    density: np.ndarray
    n_modes: int


def density_of_states(omega_hat: np.ndarray, bins: int | np.ndarray = 40) -> DensityOfStates:
    """D(ω̂) from the non-zero mode frequencies (``NormalModes.omega_hat``)."""
    w = np.asarray(omega_hat, float)
    density, edges = np.histogram(w, bins=bins, density=True)
    return DensityOfStates(bin_edges=edges, bin_centres=0.5 * (edges[1:] + edges[:-1]), density=density,
                           n_modes=len(w))


@dataclass(frozen=True)
class ModeCount:
    """Cumulative mode counts N(ω̂) of the (rattler-free) packing, exact, from matrix inertia.

    Attributes
    ----------
    omega_hat : (m,) array
        The frequencies counted at, ascending, √(κ/m_small).
    below : (m,) int array
        Non-zero stable modes with ω̂_n < ω̂ (the zero and unstable modes, counted at
        ω̂ → 0⁺, are subtracted).
    n_zero : int
        Modes at or below ω̂² = zero tolerance (global translations, floppy modes) and unstable ones.
    n_modes : int
        All modes of the kept dofs (D × kept grains), zero modes included.
    grains : (n_kept,) int array
        The grains whose dofs were kept.
    seconds : (m,) array
        Wall time of each count (one sparse factorisation).
    factor_nonzeros : (m,) int array
        Non-zeros of L + U of each factorisation (its memory is ≈ 12 bytes each: value and index).
    """

    omega_hat: np.ndarray
    below: np.ndarray
    n_zero: int
    n_modes: int
    grains: np.ndarray
    seconds: np.ndarray
    factor_nonzeros: np.ndarray

    @property
    def n_nonzero(self) -> int:
        """Non-zero stable modes: the normalisation of the density of states."""
        return self.n_modes - self.n_zero


def _negative_pivots(matrix: sp.csc_matrix) -> tuple[int, int]:
    """(negative eigenvalues, factor non-zeros) of a real symmetric sparse matrix by Sylvester's law of
    inertia: the symmetric-mode SuperLU factorisation P A Pᵀ = L U without row pivoting is L D Lᵀ with
    D = diag(U), and the signs of D are the signs of A's eigenvalues, counted."""
    lu = spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options=dict(SymmetricMode=True))
    if not np.array_equal(lu.perm_r, lu.perm_c):
        # a row pivot breaks the congruence (the count would be meaningless): fail loudly
        raise RuntimeError("SuperLU pivoted off the diagonal; the inertia count needs a symmetric factorisation")
    pivots = lu.U.diagonal()
    if not np.all(np.isfinite(pivots)) or np.any(pivots == 0.0):
        raise RuntimeError("singular or non-finite pivot: move the count frequency off the eigenvalue")
    return int(np.sum(pivots < 0.0)), int(lu.L.nnz + lu.U.nnz)


def mode_counts(system: LinearSystem, omega_hat, clamp_walls: bool = False,
                exclude_rattlers: bool = True) -> ModeCount:
    """The number of normal modes below each ω̂, exactly, without computing any mode.

    The count of eigenvalues of K φ = ω̂² M φ below σ = ω̂² is the number of negative eigenvalues of
    M^(-1/2) K M^(-1/2) − σ I (Sylvester), read off the pivots of one sparse L D Lᵀ factorisation
    (:func:`_negative_pivots`).  Differences of counts give the density of states at any resolution
    over a packing far too large for an eigen-decomposition (memory: the factors, not 2N vectors);
    the counts are integers, with no statistical or truncation error.  The same kept dofs as
    :func:`normal_modes` (rattlers out by default).

    Parameters
    ----------
    system : LinearSystem
        Usually the fully periodic packing.
    omega_hat : array_like
        Frequencies (> 0) to count below, √(κ/m_small).
    clamp_walls, exclude_rattlers : bool
        As :func:`normal_modes`.
    """
    w = np.sort(np.atleast_1d(np.asarray(omega_hat, float)))
    if not np.all(w > 0):
        raise ValueError("mode_counts: every omega_hat must be > 0")
    grains, _, kt = _mass_weighted_hessian(system, clamp_walls, exclude_rattlers)
    identity = sp.identity(kt.shape[0], format="csc")
    tol = ZERO_MODE_TOLERANCE * float(np.abs(kt.diagonal()).max())
    n_zero, _ = _negative_pivots((kt - tol * identity).tocsc())
    below, seconds, nonzeros = [], [], []
    for value in w:
        start = time.perf_counter()
        n, nnz = _negative_pivots((kt - value * value * identity).tocsc())
        below.append(n - n_zero)
        seconds.append(time.perf_counter() - start)
        nonzeros.append(nnz)
    return ModeCount(omega_hat=w, below=np.asarray(below, int), n_zero=n_zero, n_modes=int(kt.shape[0]),
                     grains=grains, seconds=np.asarray(seconds), factor_nonzeros=np.asarray(nonzeros, int))


def plane_wave_speeds(system: LinearSystem, modes: NormalModes, axis: int = 0) -> tuple[float, float]:
    """Longitudinal and transverse sound speeds from the modes' projections on the longest plane wave.

    The plane wave e^{iq·r} ê with the smallest wavevector of the periodic box along ``axis``,
    q = 2π/L_axis, is projected (mass-weighted) on every mode, and its frequency ω̂_q is the
    frequency of the mode that carries the largest projection; ĉ = ω̂_q / q for ê along the axis
    (longitudinal) and the mean over the D − 1 perpendicular axes (transverse).  (The weighted
    mean of ω̂² would be the affine Rayleigh quotient ⟨e|K|e⟩/⟨e|M|e⟩, which overestimates the
    speeds of a disordered packing by its non-affine relaxation, by a factor 2 for c_T near
    jamming.)  In a crystal the plane wave is itself a mode and the result is exact.

    Returns
    -------
    (c_longitudinal, c_transverse) : float
        In d_small √(κ/m_small).
    """
    dim = system.dimension
    grains = modes.grains
    q = 2.0 * math.pi / system.box_lengths[axis]
    phase = np.exp(1j * q * system.positions[grains, axis])
    mass = system.mass_dofs.reshape(-1, dim)[grains].ravel()
    stable = modes.eigenvalues > modes.zero_tolerance
    speeds = []
    for polar in range(dim):
        wave = np.zeros((len(grains), dim), complex)
        wave[:, polar] = phase
        weight = np.abs(modes.vectors[:, stable].T @ (mass * wave.ravel())) ** 2
        speeds.append(math.sqrt(float(modes.eigenvalues[stable][np.argmax(weight)])) / q)
    transverse = [c for i, c in enumerate(speeds) if i != axis]
    return speeds[axis], float(np.mean(transverse))


def debye_prefactor(volume: float, dimension: int, c_longitudinal: float, c_transverse: float) -> float:
    """B of the Debye count N_D(ω̂) = B ω̂^D of an isotropic elastic body of volume V (area in 2D):
    B = V Ω_D / (D (2π)^D) (1/c_L^D + (D − 1)/c_T^D), Ω_D = 2π (2D), 4π (3D) the unit sphere."""
    surface = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}[dimension]
    return (volume * surface / (dimension * (2.0 * math.pi) ** dimension)
            * (c_longitudinal**-dimension + (dimension - 1) * c_transverse**-dimension))


def debye_departure_frequency(omega_hat: np.ndarray, dimension: int, excess: float = 1.0,
                              n_debye_modes: int = 8, debye_prefactor: float | None = None) -> float:
    """ω̂* at which the mode count leaves Debye scaling.

    Debye: D(ω) ∝ ω^(D−1), so the cumulative count of modes below ω is N_D(ω) = B ω^D.  B is
    ``debye_prefactor`` if given (from the sound speeds: B = V (1/c_L^D + (D−1)/c_T^D) × Ω_D/(D (2π)^D)
    with Ω_D the unit sphere's surface), else the least-squares fit of n = B ω_n^D over the
    ``n_debye_modes`` lowest modes.  ω̂* is the lowest mode frequency at which the actual count
    N(ω) exceeds (1 + ``excess``) N_D(ω): excess = 1 is an excess of as many modes as Debye
    predicts, the "boson peak" of jammed packings (Silbert, Liu & Nagel, PRL 95, 098301 (2005)).
    The cumulative count is used rather than the histogram because it needs no bins.

    Parameters
    ----------
    omega_hat : array
        Non-zero mode frequencies.
    dimension : int
        D (Debye exponent).

    Returns
    -------
    float
        ω̂*, NaN if the count never departs by that much.
    """
    w = np.sort(np.asarray(omega_hat, float))
    count = np.arange(1, len(w) + 1, dtype=float)
    if debye_prefactor is None:
        low = w[:n_debye_modes] ** dimension
        debye_prefactor = float(np.dot(low, count[:n_debye_modes]) / np.dot(low, low))
    ratio = count / (debye_prefactor * w**dimension)
    above = np.flatnonzero(ratio >= 1.0 + excess)
    return float(w[above[0]]) if len(above) else math.nan
