"""Per-grain displacement signals in float64, and lock-in amplitudes.

The decks write LAMMPS text dumps with ``%.17g`` coordinates, which round-trip
doubles exactly.  MDAnalysis opens these dumps for inspection but stores
positions as float32, which cannot resolve a 10⁻⁴ d drive a few hundred
diameters down the chain (float32 spacing at x = 300 d is 3·10⁻⁵ d), so the
signal itself is read here with a round-trip float64 parser.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["ChainSignal", "read_dump_positions", "lockin", "LockIn"]


def read_dump_positions(path: str | Path, axes: str = "x") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a grainsound text dump (``id type x y z``, sorted by id).

    Returns
    -------
    steps : ndarray of int, shape (n_frames,)
    ids : ndarray of int, shape (n_atoms,)
    x : ndarray of float64, shape (n_frames, n_atoms)
        x coordinates, exactly as LAMMPS held them; with ``axes="xyz"`` (or ``"xy"``) the
        coordinates, shape (n_frames, n_atoms, len(axes)).
    """
    table = pd.read_csv(path, sep=" ", header=None, names=["a", "b", "x", "y", "z"], comment="I",
                        engine="c", skip_blank_lines=True)
    is_atom = table["z"].notna().to_numpy()
    singles = table.loc[table["b"].isna(), "a"].to_numpy()
    steps = singles[0::2].astype(np.int64)      # ITEM: TIMESTEP value, then ITEM: NUMBER OF ATOMS value
    n_atoms = int(singles[1])
    atoms = table.loc[is_atom]
    n_frames = len(atoms) // n_atoms
    if n_frames != len(steps) or n_frames * n_atoms != len(atoms):
        raise ValueError(f"{path}: truncated dump ({len(atoms)} atom lines for {len(steps)} frames "
                         f"of {n_atoms} atoms)")
    ids = atoms["a"].to_numpy()[:n_atoms].astype(np.int64)
    if axes != "x":
        xyz = np.stack([atoms[a].to_numpy(dtype=np.float64).reshape(n_frames, n_atoms) for a in axes], axis=-1)
        return steps, ids, xyz
    x = atoms["x"].to_numpy(dtype=np.float64).reshape(n_frames, n_atoms)
    return steps, ids, x


@dataclass
class ChainSignal:
    """Displacements u_j(t̂) of every grain of a driven chain.

    Attributes
    ----------
    time : ndarray, shape (n_frames,)
        Simulation time t̂ = t√(κ/m) of each frame.
    displacement : ndarray, shape (n_frames, n_grains)
        u_j = x_j − x_j(0) in grain diameters, float64.
    x0 : ndarray, shape (n_grains,)
        Rest positions (diameters).
    spacing : float
        Centre-to-centre spacing a (diameters).
    omega_hat, gamma_hat : float
        Drive frequency ω̂ and dashpot γ̂.
    mode : str
        ``"continuous"`` or ``"pulse"``.
    duration : float
        Simulated time of the whole run.
    """

    time: np.ndarray
    displacement: np.ndarray
    x0: np.ndarray
    spacing: float
    omega_hat: float
    gamma_hat: float
    mode: str
    duration: float
    meta: dict = field(default_factory=dict)

    @property
    def n_grains(self) -> int:
        return self.displacement.shape[1]

    @classmethod
    def from_run_folder(cls, folder: str | Path, params: dict, dt_hat: float, duration: float):
        """Build from the dumps of one run folder (``initial.dump``, ``signal.dump``)."""
        folder = Path(folder)
        _, _, x_initial = read_dump_positions(folder / "initial.dump")
        steps, _, x = read_dump_positions(folder / "signal.dump")
        return cls(time=steps * dt_hat, displacement=x - x_initial[0], x0=x_initial[0],
                   spacing=1.0 - params["overlap"], omega_hat=params["omega_hat"],
                   gamma_hat=params["gamma_hat"], mode=params["mode"], duration=duration)


@dataclass
class LockIn:
    """Complex amplitudes Z_j (u_j ≈ Re(Z_j e^{−iω̂t̂}) + drift) over whole periods."""

    amplitude: np.ndarray     # Z_j, complex
    residual_rms: np.ndarray  # rms of u_j minus the fitted sinusoid and drift
    n_samples: int


def lockin(time: np.ndarray, u: np.ndarray, omega_hat: float) -> LockIn:
    """Least-squares lock-in at ω̂ with a constant and a linear drift, for all grains at once.

    ``time`` must span whole periods sampled uniformly, so that the sinusoid is
    orthogonal to the drift terms and harmonics cannot leak in.
    """
    t = np.asarray(time, dtype=float)
    basis = np.column_stack([np.cos(omega_hat * t), np.sin(omega_hat * t), np.ones_like(t),
                             t - t.mean()])
    coef, *_ = np.linalg.lstsq(basis, u, rcond=None)
    resid = u - basis @ coef
    return LockIn(amplitude=coef[0] + 1j * coef[1], residual_rms=np.sqrt(np.mean(resid**2, axis=0)),
                  n_samples=len(t))
