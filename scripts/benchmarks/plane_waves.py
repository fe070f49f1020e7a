"""Cost of one plane-wave susceptibility χ(k, ω̂) against N: sparse route and modal route (docs/performance.md).

    PYTHONPATH=. .venv/bin/python scripts/benchmarks/plane_waves.py --packings results/plane_wave_packings/packings/d2_p0.01_s1 \
        results/plane_wave_packings_large/packings/d2_p0.1_s1 --lattice 2000 8000 32000

For each system (fully periodic backbone, :func:`analysis.plane_waves.periodic_backbone`): the CPU and wall
time of one :class:`analysis.plane_waves.Resolvent` factorisation + solve (best of ``--repeats``), the
complex SuperLU factors' memory (L + U non-zeros × 24 bytes: value and index) per grain, and, for
N ≤ ``--dense-limit``, the dense eigen-decomposition (with vectors) that the modal route
(:class:`analysis.plane_waves.ModalResolvent`) pays once, and its cost per χ afterwards.  Periodic
triangular lattices of ``--lattice`` grains (masses 0.5–2 at random, so that nothing is degenerate) show
the scaling beyond the packings built.  Prints one JSON line per system.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from analysis.linear_response import LinearSystem, normal_modes
from analysis.plane_waves import ModalResolvent, Resolvent, periodic_backbone, plane_wave
from analysis.results import load_packing


def lattice(n_grains: int, seed: int = 1) -> LinearSystem:
    """A periodic triangular lattice of about n_grains unit discs at spacing 0.95, random masses 0.5–2."""
    # a square box: L_x = columns·a = L_y = row_pairs·a√3 and N = 2·columns·row_pairs
    row_pairs = max(2, int(round(math.sqrt(n_grains / (2 * math.sqrt(3))))))
    columns = max(4, int(round(n_grains / (2 * row_pairs))))
    a = 0.95
    i, j = np.meshgrid(np.arange(columns), np.arange(2 * row_pairs), indexing="ij")
    pos = np.column_stack([(i + 0.5 * (j % 2)).ravel() * a, j.ravel() * a * math.sqrt(3) / 2])
    box = np.array([columns * a, row_pairs * a * math.sqrt(3)])
    masses = np.random.default_rng(seed).uniform(0.5, 2.0, len(pos))
    return LinearSystem.from_arrays(pos, np.ones(len(pos)), masses, np.zeros(len(pos), int), box, [True, True])


def measure(system: LinearSystem, repeats: int, dense_limit: int) -> dict:
    wave = plane_wave(system, 1, "longitudinal")
    omega = 0.1
    resolvent = Resolvent(system, 0.0, 1e-3)
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        resolvent.susceptibility([wave], omega)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    factors = resolvent.factor(omega)
    nnz = int(factors.L.nnz + factors.U.nnz)
    row = dict(n_grains=system.n_grains, n_dofs=system.n_grains * system.dimension, solve_cpu_s=min(cpu),
               solve_wall_s=min(wall), factor_bytes_per_grain=24.0 * nnz / system.n_grains,
               solve_cpu_us_per_grain=1e6 * min(cpu) / system.n_grains)
    if system.n_grains <= dense_limit:
        start, start_cpu = time.perf_counter(), time.process_time()
        modes = normal_modes(system, exclude_rattlers=False)
        row.update(eigh_wall_s=time.perf_counter() - start, eigh_cpu_s=time.process_time() - start_cpu,
                   eigh_bytes_per_grain=8.0 * modes.vectors.size / system.n_grains)
        modal = ModalResolvent(system, modes, 0.0, 1e-3)
        modal.susceptibility([wave], omega)  # weights once
        start = time.process_time()
        for w in np.linspace(0.05, 0.15, 100):
            modal.susceptibility([wave], w)
        row["modal_chi_cpu_us"] = 1e6 * (time.process_time() - start) / 100
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, nargs="*", default=[], help="packing folders (packing.h5 inside)")
    parser.add_argument("--lattice", type=int, nargs="*", default=[], help="sizes of periodic lattices")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dense-limit", type=int, default=3000)
    args = parser.parse_args()
    systems = [(folder.name, periodic_backbone(LinearSystem.from_packing(load_packing(folder / "packing.h5"),
                                                                         periodic=[True, True])))
               for folder in args.packings]
    systems += [(f"lattice_{n}", lattice(n)) for n in args.lattice]
    for name, system in systems:
        print(json.dumps(dict(system=name, **measure(system, args.repeats, args.dense_limit))), flush=True)


if __name__ == "__main__":
    main()
