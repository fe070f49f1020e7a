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

from analysis import layout

__all__ = ["ChainSignal", "read_dump_positions", "lockin", "lockin_windows", "LockIn"]


#: Lines per block when a dump is parsed: bounds the parser's temporary memory (≈ 20 MB).
DUMP_BLOCK_LINES = 1 << 18


def _count_frames(path: Path) -> int:
    """Number of ``ITEM: TIMESTEP`` headers in a dump, from a byte scan (no parsing)."""
    marker, count, tail = b"ITEM: TIMESTEP", 0, b""
    with open(path, "rb") as fh:
        while block := fh.read(1 << 24):
            data = tail + block
            count += data.count(marker)
            tail = data[-(len(marker) - 1):]  # a marker split across blocks is counted once, with the next
    return count


def read_dump_positions(path: str | Path, axes: str = "x") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a grainsound text dump (``id type x y z``, sorted by id).

    The file is parsed in blocks of :data:`DUMP_BLOCK_LINES` lines straight into the returned
    array (its frames counted first by a byte scan), so reading holds one copy of the signal plus
    one block, whatever the dump's size.

    Returns
    -------
    steps : ndarray of int, shape (n_frames,)
    ids : ndarray of int, shape (n_atoms,)
    x : ndarray of float64, shape (n_frames, n_atoms)
        x coordinates, exactly as LAMMPS held them; with ``axes="xyz"`` (or ``"xy"``) the
        coordinates, shape (n_frames, n_atoms, len(axes)).
    """
    path = Path(path)
    n_headers = _count_frames(path)
    singles: list[np.ndarray] = []
    x = None
    ids: list[np.ndarray] = []
    filled = n_ids = 0
    if not axes or any(a not in "xyz" for a in axes):
        raise ValueError(f"axes must be a combination of x, y, z, not {axes!r}")
    columns = sorted(set("abz") | set(axes), key="abxyz".index)
    import pandas as pd  # here, not at import: pandas costs ~0.5 s of the start-up of every job importing this module

    reader = pd.read_csv(path, sep=" ", header=None, names=["a", "b", "x", "y", "z"], usecols=columns,
                         comment="I", engine="c", skip_blank_lines=True, chunksize=DUMP_BLOCK_LINES)
    for block in reader:
        is_atom = block["z"].notna().to_numpy()  # five fields (a NaN x is still an atom line)
        singles.append(block.loc[block["b"].isna(), "a"].to_numpy())
        values = block[list(axes)].to_numpy(dtype=np.float64)[is_atom].reshape(-1)  # atom-major, as x below
        if x is None:
            head = np.concatenate(singles)
            if len(head) < 2:
                if len(values):
                    raise ValueError(f"{path}: atom lines before a complete frame header")
                continue
            n_atoms = int(head[1])
            x = np.empty((n_headers, n_atoms, len(axes)))
        if n_ids < x.shape[1]:  # the first frame's ids, possibly over several blocks
            ids.append(block["a"].to_numpy()[is_atom][:x.shape[1] - n_ids].astype(np.int64))
            n_ids += len(ids[-1])
        flat = x.reshape(-1)
        if filled + len(values) > flat.size:  # (values counts coordinates: atoms × len(axes))
            raise ValueError(f"{path}: more atom lines than {n_headers} frames of {x.shape[1]} atoms")
        flat[filled:filled + len(values)] = values
        filled += len(values)
    if x is None:
        raise ValueError(f"{path}: empty dump")
    head = np.concatenate(singles)
    steps = head[0::2].astype(np.int64)      # ITEM: TIMESTEP value, then ITEM: NUMBER OF ATOMS value
    n_atoms = x.shape[1]
    ids = np.concatenate(ids)
    if filled != x.size or len(steps) != n_headers or len(ids) != n_atoms:
        raise ValueError(f"{path}: truncated dump ({filled // len(axes)} atom lines for {len(steps)} frames "
                         f"of {n_atoms} atoms)")
    if len(axes) == 1:
        x = x[..., 0]  # a view: (n_frames, n_atoms)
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
    def from_dumps(cls, initial: str | Path, signal: str | Path, params: dict, dt_hat: float, duration: float):
        """Build from a run's reference dump ``initial`` and its ``signal`` dump."""
        _, _, x_initial = read_dump_positions(initial)
        steps, _, x = read_dump_positions(signal)
        x -= x_initial[0]  # in place: one copy of the signal
        return cls(time=steps * dt_hat, displacement=x, x0=x_initial[0],
                   spacing=1.0 - params["overlap"], omega_hat=params["omega_hat"],
                   gamma_hat=params["gamma_hat"], mode=params["mode"], duration=duration)

    @classmethod
    def from_run_folder(cls, folder: str | Path, params: dict, dt_hat: float, duration: float):
        """:meth:`from_dumps` of a run folder under the layout's names (a notebook's or a test's
        folder; the pipeline's jobs pass their declared paths)."""
        folder = Path(folder)
        return cls.from_dumps(folder / layout.INITIAL_DUMP, folder / layout.SIGNAL_DUMP, params, dt_hat, duration)


@dataclass
class LockIn:
    """Complex amplitudes Z_j (u_j ≈ Re(Z_j e^{−iω̂t̂}) + drift) over whole periods."""

    amplitude: np.ndarray     # Z_j, complex
    residual_rms: np.ndarray  # rms of u_j minus the fitted sinusoid and drift
    n_samples: int


#: Grains per block when the lock-in residuals are formed: bounds the temporary memory to
#: n_frames × LOCKIN_BLOCK doubles (2.6 MB at 5000 frames), whatever the number of grains.
LOCKIN_BLOCK = 64


def _basis(t: np.ndarray, omega_hat: float) -> np.ndarray:
    return np.column_stack([np.cos(omega_hat * t), np.sin(omega_hat * t), np.ones_like(t), t - t.mean()])


def lockin(time: np.ndarray, u: np.ndarray, omega_hat: float) -> LockIn:
    """Least-squares lock-in at ω̂ with a constant and a linear drift, for all grains at once.

    ``time`` must span whole periods sampled uniformly, so that the sinusoid is
    orthogonal to the drift terms and harmonics cannot leak in.

    The fit is the projection c = B⁺u with the pseudo-inverse B⁺ of the (n_frames × 4) basis
    (the same least-squares solution as ``np.linalg.lstsq(B, u)``, to rounding), and the residual
    rms is formed per block of :data:`LOCKIN_BLOCK` grains: besides ``u`` itself, which is only
    read (a view or a memory map is fine), the lock-in holds O(n_frames × block + n_grains) numbers,
    never a second copy of the signal.
    """
    return lockin_windows(time, u, omega_hat, [slice(0, len(time))])[0]


def lockin_windows(time: np.ndarray, u: np.ndarray, omega_hat: float, windows: list[slice]) -> list[LockIn]:
    """:func:`lockin` over several frame windows of one signal in one pass over ``u``.

    ``windows[0]`` gets its residual rms; the others (e.g. the two halves of the steadiness test)
    only their amplitudes (``residual_rms`` NaN).  All projections of a block of grains are one
    product with the stacked pseudo-inverses, so the signal is read once, block by block.
    """
    t = np.asarray(time, dtype=float)
    n_frames, n_grains = u.shape
    rows, spans = [], []
    for w in windows:
        start, stop, _ = w.indices(n_frames)
        proj = np.zeros((4, n_frames))
        proj[:, start:stop] = np.linalg.pinv(_basis(t[start:stop], omega_hat))
        rows.append(proj)
        spans.append((start, stop))
    projector = np.vstack(rows)  # (4 × windows, n_frames)
    s0, e0 = spans[0]
    basis0 = _basis(t[s0:e0], omega_hat)
    coef = np.empty((len(projector), n_grains))
    sumsq = np.empty(n_grains)
    for start in range(0, n_grains, LOCKIN_BLOCK):
        block = np.asarray(u[:, start:start + LOCKIN_BLOCK], dtype=float)
        c = projector @ block
        coef[:, start:start + block.shape[1]] = c
        resid = block[s0:e0] - basis0 @ c[:4]
        sumsq[start:start + block.shape[1]] = np.einsum("ij,ij->j", resid, resid)
    out = []
    for i, (start, stop) in enumerate(spans):
        c = coef[4 * i:4 * i + 4]
        rms = np.sqrt(sumsq / (e0 - s0)) if i == 0 else np.full(n_grains, np.nan)
        out.append(LockIn(amplitude=c[0] + 1j * c[1], residual_rms=rms, n_samples=stop - start))
    return out
