"""Contact network and jamming statistics of a static packing (2D discs or 3D spheres).

Everything here is computed from positions, diameters and the box alone, independently
of LAMMPS, so it doubles as a check of what LAMMPS reports (stress, forces).

Units follow the packing protocol: κ = 1, m_small = 1, d_small = 1.  The dimensionless
pressure is P̂ = P d^(D-2)/κ, i.e. P/κ in 2D (force per length) and P d/κ in 3D.

Definitions
-----------
contact
    a pair with overlap δ = (d_i + d_j)/2 − r > δ_min, where δ_min is a tiny fraction
    of the mean overlap (a minimiser leaves rattlers touching their cage at round-off
    overlaps, which carry no force and are not contacts);
rattler
    a grain with fewer than D + 1 contacts; removed iteratively, since removing one can
    leave a neighbour under-coordinated (O'Hern et al. 2003);
Z, Z_nr
    mean contacts per grain over all grains, and over non-rattlers counting only
    contacts between non-rattlers;
residual force
    |Σ_j F_ij| on a grain, with F_ij = κ δ_ij n_ij.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["JAMMING_PHI", "GEOMETRIES", "periodic_axes", "ContactNetwork", "contact_network", "rattler_mask", "PackingStats", "packing_stats",
           "grain_volume", "virial_stress"]

#: Jamming packing fractions φ_J (N → ∞) of frictionless 50:50 bidisperse (1:1.4) grains with
#: harmonic contacts, O'Hern, Silbert, Liu & Nagel, Phys. Rev. E 68, 011306 (2003); at jamming
#: the non-rattlers are isostatic, Z_iso = 2D.
JAMMING_PHI = {2: 0.842, 3: 0.648}

#: Packing geometries (config key ``packing.geometry``).  ``channel``: long in x (L_x ≈ N d / W^(D−1)),
#: the grains within the wall thickness of either x face become the rigid walls of the wave runs,
#: y (and z) periodic.  ``periodic``: a square (2D) or cubic (3D) box periodic in every direction,
#: no walls.  Both are jammed in a fully periodic box; the geometry says how the packing is used.
GEOMETRIES = ("channel", "periodic")


def periodic_axes(geometry: str, dimension: int) -> np.ndarray:
    """Which of the D directions of a packing of ``geometry`` are periodic where it is used.

    Parameters
    ----------
    geometry : str
        One of :data:`GEOMETRIES`.
    dimension : int
        D = 2 or 3.

    Returns
    -------
    (D,) bool array
        ``channel``: x open (bounded by its wall slabs), y (and z) periodic; ``periodic``: all True.
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry must be one of {GEOMETRIES}, got {geometry!r}")
    axes = np.ones(int(dimension), dtype=bool)
    axes[0] = geometry == "periodic"
    return axes


#: A pair is a contact if its overlap exceeds this fraction of the mean positive overlap.
CONTACT_OVERLAP_FRACTION = 1.0e-6


def grain_volume(diameters: np.ndarray, dimension: int) -> np.ndarray:
    """Area (2D, π d²/4) or volume (3D, π d³/6) of each grain."""
    d = np.asarray(diameters, dtype=float)
    if dimension == 2:
        return np.pi * d**2 / 4.0
    if dimension == 3:
        return np.pi * d**3 / 6.0
    raise ValueError(f"dimension must be 2 or 3, got {dimension}")


@dataclass(frozen=True)
class ContactNetwork:
    """The contacts of a packing.

    Attributes
    ----------
    pairs : (n_c, 2) int array
        Grain indices (0-based, positions order) of each contact, i < j.
    overlap : (n_c,) array
        δ = (d_i+d_j)/2 − r, in d_small.
    normal : (n_c, D) array
        Unit vector from i to j (minimum image).
    branch : (n_c, D) array
        r_j − r_i (minimum image), in d_small.
    force : (n_c,) array
        Normal force magnitude κ δ, in κ d_small.
    """

    pairs: np.ndarray
    overlap: np.ndarray
    normal: np.ndarray
    branch: np.ndarray
    force: np.ndarray

    @property
    def n_contacts(self) -> int:
        return int(len(self.pairs))


def contact_network(positions: np.ndarray, diameters: np.ndarray, box_lengths: np.ndarray,
                    kappa: float = 1.0) -> ContactNetwork:
    """Find all overlapping pairs in a fully periodic box (minimum image).

    Parameters
    ----------
    positions : (N, D) array
        Grain centres (any origin: they are wrapped into the box).
    diameters : (N,) array
    box_lengths : (D,) array
        Box edge lengths L_x, L_y (, L_z); each must exceed twice the largest diameter.
    kappa : float
        Contact stiffness κ.
    """
    pos = np.asarray(positions, dtype=float)
    d = np.asarray(diameters, dtype=float)
    lengths = np.asarray(box_lengths, dtype=float)
    dim = pos.shape[1]
    if np.any(lengths <= 2.0 * d.max()):
        # one pair could then touch through two periodic images; query_pairs finds only one
        raise ValueError(f"box lengths {lengths.tolist()} must exceed twice the largest diameter {d.max():g}")
    wrapped = np.mod(pos - pos.min(axis=0), lengths)
    tree = cKDTree(wrapped, boxsize=lengths)
    pairs = tree.query_pairs(r=float(d.max()), output_type="ndarray")
    if len(pairs) == 0:
        empty = np.zeros((0, dim))
        return ContactNetwork(np.zeros((0, 2), int), np.zeros(0), empty, empty, np.zeros(0))
    i, j = pairs[:, 0], pairs[:, 1]
    branch = wrapped[j] - wrapped[i]
    branch -= lengths * np.round(branch / lengths)
    dist = np.linalg.norm(branch, axis=1)
    overlap = 0.5 * (d[i] + d[j]) - dist
    positive = overlap > 0
    if positive.any():
        threshold = CONTACT_OVERLAP_FRACTION * overlap[positive].mean()
        keep = overlap > threshold
    else:
        keep = positive
    order = np.lexsort((j[keep], i[keep]))
    pairs = pairs[keep][order]
    branch = branch[keep][order]
    dist = dist[keep][order]
    overlap = overlap[keep][order]
    normal = branch / dist[:, None]
    return ContactNetwork(pairs=pairs, overlap=overlap, normal=normal, branch=branch,
                          force=kappa * overlap)


def rattler_mask(n_grains: int, pairs: np.ndarray, dimension: int) -> np.ndarray:
    """Boolean mask of rattlers: fewer than D+1 contacts, removed iteratively."""
    rattler = np.zeros(n_grains, bool)
    active = np.ones(len(pairs), bool)
    while True:
        counts = np.bincount(pairs[active].ravel(), minlength=n_grains)
        new = (~rattler) & (counts < dimension + 1)
        if not new.any():
            return rattler
        rattler |= new
        active &= ~(rattler[pairs[:, 0]] | rattler[pairs[:, 1]])


def net_forces(n_grains: int, network: ContactNetwork) -> np.ndarray:
    """(N, D) net contact force on each grain; F_ij = κ δ n_ij pushes j away from i."""
    dim = network.normal.shape[1] if network.n_contacts else 2
    force = np.zeros((n_grains, dim))
    vec = network.force[:, None] * network.normal
    np.add.at(force, network.pairs[:, 1], vec)
    np.add.at(force, network.pairs[:, 0], -vec)
    return force


def virial_stress(network: ContactNetwork, volume: float) -> np.ndarray:
    """Contact (virial) stress tensor, pressure-positive: σ_ab = (1/V) Σ_c f_a r_b.

    Parameters
    ----------
    network : ContactNetwork
    volume : float
        Box area (2D) or volume (3D).

    Returns
    -------
    (D, D) array
        In compression all diagonal components are positive; P = tr σ / D.
    """
    fvec = network.force[:, None] * network.normal
    return np.einsum("ca,cb->ab", fvec, network.branch) / volume


@dataclass(frozen=True)
class PackingStats:
    """Jamming statistics of one packing; see the module docstring for definitions.

    Attributes
    ----------
    phi : float
        Packing (area or volume) fraction.
    stress : (D, D) array
        Virial stress tensor (pressure-positive), in κ/d^(D-2).
    pressure : float
        P̂ = tr σ / D.
    pressure_periodic : float
        Mean of the diagonal stress over the directions that stay periodic where the packing is
        used (a channel: y in 2D, y and z in 3D; a fully periodic box: every direction, = pressure).
    pressure_rms_overlap : float
        The thesis's "pressure" √(2E_p/κ) = √((1/N) Σ_c δ²) (eq. 3.6): an rms overlap.
    z, z_no_rattlers : float
        Mean coordination with rattlers and without (non-rattler contacts only).
    rattler_fraction : float
    max_force_residual : float
        Largest |net force| on a non-rattler grain divided by the mean contact force.
    mean_contact_force : float
    n_contacts : int
    """

    phi: float
    stress: np.ndarray
    pressure: float
    pressure_periodic: float
    pressure_rms_overlap: float
    z: float
    z_no_rattlers: float
    rattler_fraction: float
    max_force_residual: float
    mean_contact_force: float
    n_contacts: int


def packing_stats(positions, diameters, box_lengths, kappa: float = 1.0,
                  network: ContactNetwork | None = None, periodic=None) -> tuple[PackingStats, ContactNetwork,
                                                                                 np.ndarray]:
    """Statistics of a packing jammed in a fully periodic box.

    ``periodic`` ((D,) bool, :func:`periodic_axes`; default a channel's: x open, the others periodic)
    only selects the directions averaged in ``pressure_periodic``; contacts are always found with
    the minimum image in every direction (the box the packing was jammed in).

    Returns
    -------
    stats : PackingStats
    network : ContactNetwork
    rattlers : (N,) bool array
    """
    pos = np.asarray(positions, dtype=float)
    n, dim = pos.shape
    lengths = np.asarray(box_lengths, dtype=float)
    volume = float(np.prod(lengths))
    if network is None:
        network = contact_network(pos, diameters, lengths, kappa=kappa)
    rattlers = rattler_mask(n, network.pairs, dim)
    stress = virial_stress(network, volume)
    in_use = periodic_axes("channel", dim) if periodic is None else np.asarray(periodic, dtype=bool)
    keep = ~(rattlers[network.pairs[:, 0]] | rattlers[network.pairs[:, 1]])
    n_backbone = int((~rattlers).sum())
    z_nr = 2.0 * keep.sum() / n_backbone if n_backbone else 0.0
    mean_force = float(network.force.mean()) if network.n_contacts else 0.0
    residual = np.linalg.norm(net_forces(n, network), axis=1)
    max_res = float(residual[~rattlers].max()) if n_backbone else float("nan")
    stats = PackingStats(
        phi=float(grain_volume(diameters, dim).sum() / volume),
        stress=stress,
        pressure=float(np.trace(stress) / dim),
        pressure_periodic=float(np.mean(np.diag(stress)[in_use])),
        pressure_rms_overlap=float(np.sqrt(np.sum(network.overlap**2) / n)),
        z=2.0 * network.n_contacts / n,
        z_no_rattlers=float(z_nr),
        rattler_fraction=float(rattlers.mean()),
        max_force_residual=max_res / mean_force if mean_force > 0 else float("inf"),
        mean_contact_force=mean_force,
        n_contacts=network.n_contacts,
    )
    return stats, network, rattlers


def jamming_scaling(table, dimension: int, n_grains: int, phi_fit_max_pressure: float = 1e-2,
                    max_excess_phi: float = 0.1) -> dict:
    """Fit the jamming scalings of harmonic packings to a packings table (one dimension).

    - φ(P̂) = φ_J + a P̂^b, all three free (scipy ``curve_fit``), over P̂ ≤ ``phi_fit_max_pressure``
      (harmonic contacts: P ∝ (φ − φ_J)^(α−1) with α = 2, i.e. b = 1);
    - Z_nr − 2D = z0 P̂^β over the scaling window P̂ N² ≥ 50 (Goodrich, Liu & Nagel 2012) and
      φ − φ_J < ``max_excess_phi`` (Zhao, Tian & Xu 2011); harmonic: β = 1/2.

    Seed means per pressure are fitted; the standard errors are the fits' (unscaled by seed
    scatter), so they understate the uncertainty when there are few seeds.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows of packings.csv.

    Returns
    -------
    dict with phi_j, phi_j_stderr, phi_exponent, phi_exponent_stderr, z_exponent, z_exponent_stderr,
    z0, fit_pressures.
    """
    from scipy.optimize import curve_fit

    sub = table[table["dimension"] == dimension]
    by_p = sub.groupby("pressure_target")
    p = np.array(sorted(by_p.groups))
    phi = by_p["phi"].mean().reindex(p).to_numpy()
    low = p <= phi_fit_max_pressure
    (phi_j, amp, b), cov = curve_fit(lambda x, pj, a, e: pj + a * x**e, p[low], phi[low],
                                     p0=(phi[low].min(), 3.0, 1.0), maxfev=20000)
    dz = by_p["z_no_rattlers"].mean().reindex(p).to_numpy() - 2 * dimension
    window = (p * n_grains**2 >= 50) & (phi - phi_j < max_excess_phi) & (dz > 0)
    (beta, log_z0), zcov = np.polyfit(np.log(p[window]), np.log(dz[window]), 1, cov=True)
    return {"phi_j": float(phi_j), "phi_j_stderr": float(np.sqrt(cov[0, 0])), "phi_exponent": float(b),
            "phi_exponent_stderr": float(np.sqrt(cov[2, 2])), "z_exponent": float(beta),
            "z_exponent_stderr": float(np.sqrt(zcov[0, 0])), "z0": float(np.exp(log_z0)),
            "fit_pressures": p[window].tolist()}
