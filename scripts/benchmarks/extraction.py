"""Extraction throughput against the thesis's per-grain sine fit, and its memory (docs/performance.md, 'Extraction').

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/extraction.py [--grains 2000] [--frames 1280] \
        [--fit-grains 200] [--memory-grains 10000 --memory-frames 5000]

1. **Throughput** (grains × frames per second).  One synthetic chain signal, u_j(t) = A e^{−α̂j}
   sin(ω̂t − k̂j) + a drift + noise at the float64 floor of a position, is extracted
   * by the project's lock-in, ``analysis.chain_fit.ContinuousDriveFit`` (three lock-ins, the window
     from steadiness, SNR and reflection, the line fits), and by the bare ``analysis.signals.lockin``;
   * by the thesis's method (§4.1.2, eq. 4.1): per grain, ``scipy.optimize.curve_fit`` of
     A sin(ω̂t + φ) + C with ω̂ the drive's, started from the grain's rms and mean (the fair start:
     a fit needs one), on ``--fit-grains`` grains (it is the slow side; the rate is per grain × frame).
   Both sides' amplitudes and phases are compared (they fit the same sinusoid, so they must agree).
2. **Memory**: a ``--memory-grains`` × ``--memory-frames`` signal (float64) is allocated, then the
   lock-in extraction runs under ``tracemalloc``; its peak allocation is printed as a multiple of the
   signal's size, with the process's peak RSS (``ru_maxrss``) against the signal; and a
   ``--dump-grains`` × ``--dump-frames`` text dump (the deck's format) is read by
   ``analysis.signals.read_dump_positions`` in a fresh process: the peak RSS that reading adds,
   against the signal's size (the reader parses block-wise into the one array it returns).

The load average is printed (the cores are shared; the ratio is measured within one run).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import time
import tracemalloc
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

from analysis.chain_fit import ContinuousDriveFit
from analysis.signals import ChainSignal, lockin


def synthetic(n_grains: int, n_frames: int, omega: float = 0.5, alpha: float = 2e-3, k: float = 0.3,
              seed: int = 1) -> ChainSignal:
    """A steady damped wave over whole periods (32 frames per period), noise 1e-15 d."""
    per_period = 32
    periods = max(2, n_frames // per_period)
    t = 300.0 + np.arange(periods * per_period + 1) * (2 * math.pi / omega / per_period)
    j = np.arange(n_grains)
    rng = np.random.default_rng(seed)
    u = np.empty((len(t), n_grains))
    for start in range(0, n_grains, 1000):  # built in blocks: no temporaries of the signal's size
        jj = j[start:start + 1000]
        u[:, jj] = (1e-4 * np.exp(-alpha * jj) * np.sin(omega * t[:, None] - k * jj) + 1e-12 * t[:, None]
                    + rng.normal(0.0, 1e-15, (len(t), len(jj))))
    return ChainSignal(time=t, displacement=u, x0=0.9 * j, spacing=0.9, omega_hat=omega, gamma_hat=0.1,
                       mode="continuous", duration=float(t[-1]))


def sine_fit(t: np.ndarray, u: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 4.1 per grain, A sin(ωt + φ) + C by ``curve_fit`` (ω fixed); returns (A ≥ 0, φ) per grain."""
    amp, phase = np.empty(u.shape[1]), np.empty(u.shape[1])

    def model(tt, a, phi, c):
        return a * np.sin(omega * tt + phi) + c

    for i in range(u.shape[1]):
        y = u[:, i]
        scale = float(np.std(y)) or 1.0
        p, _ = curve_fit(model, t, y / scale, p0=(math.sqrt(2.0), 0.0, float(np.mean(y)) / scale))
        a, phi = p[0] * scale, p[1]
        if a < 0:
            a, phi = -a, phi + math.pi
        amp[i], phase[i] = a, phi
    return amp, phase


def throughput(n_grains: int, n_frames: int, fit_grains: int, repeat: int) -> dict:
    s = synthetic(n_grains, n_frames)
    cells = s.displacement.size
    best_fit = best_lock = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fit = ContinuousDriveFit(s).run().results
        best_fit = min(best_fit, time.process_time() - t0)
        t0 = time.process_time()
        lk = lockin(s.time[:-1], s.displacement[:-1], s.omega_hat)
        best_lock = min(best_lock, time.process_time() - t0)
    sub = s.displacement[:-1, :fit_grains]
    t0 = time.process_time()
    amp, phase = sine_fit(s.time[:-1], sub, s.omega_hat)
    t_sine = time.process_time() - t0
    sine_cells = sub.size
    # lock-in: u = Re(Z e^{−iωt}) = |Z| cos(ωt − arg Z) = |Z| sin(ωt − arg Z + π/2), so φ = π/2 − arg Z
    z = lk.amplitude[:fit_grains]
    amp_err = float(np.max(np.abs(amp / np.abs(z) - 1)))
    phase_err = float(np.max(np.abs(np.angle(np.exp(1j * (phase - (math.pi / 2 - np.angle(z))))))))
    out = {"grains": n_grains, "frames": s.displacement.shape[0], "fit_status": fit.status, "k_hat": fit.k_hat,
           "lockin_extraction_cpu_s": best_fit, "lockin_extraction_rate": cells / best_fit,
           "bare_lockin_cpu_s": best_lock, "bare_lockin_rate": (cells - n_grains) / best_lock,
           "sine_fit_grains": fit_grains, "sine_fit_cpu_s": t_sine, "sine_fit_rate": sine_cells / t_sine,
           "max_amplitude_rel_diff": amp_err, "max_phase_diff_rad": phase_err}
    out["ratio_extraction"] = out["lockin_extraction_rate"] / out["sine_fit_rate"]
    out["ratio_bare"] = out["bare_lockin_rate"] / out["sine_fit_rate"]
    print(f"  signal {n_grains} grains × {out['frames']} frames; fit {fit.status}, k̂ = {fit.k_hat:.9f} (true 0.3)")
    print(f"  lock-in extraction (ContinuousDriveFit): {best_fit:.3f} CPU s, {out['lockin_extraction_rate']:.3g} "
          f"grain-frames/s")
    print(f"  bare lock-in (analysis.signals.lockin): {best_lock:.3f} CPU s, {out['bare_lockin_rate']:.3g} grain-frames/s")
    print(f"  sine fit, eq. 4.1 (curve_fit, {fit_grains} grains): {t_sine:.3f} CPU s, {out['sine_fit_rate']:.3g} "
          f"grain-frames/s")
    print(f"  ratio: extraction ×{out['ratio_extraction']:.0f}, bare lock-in ×{out['ratio_bare']:.0f} (target ≥ 100)")
    print(f"  agreement on the {fit_grains} grains: |A| rel {amp_err:.1e}, phase {phase_err:.1e} rad")
    return out


def memory(n_grains: int, n_frames: int) -> dict:
    s = synthetic(n_grains, n_frames)
    size = s.displacement.nbytes
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    tracemalloc.start()
    t0 = time.process_time()
    fit = ContinuousDriveFit(s).run().results
    cpu = time.process_time() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    out = {"grains": n_grains, "frames": s.displacement.shape[0], "signal_bytes": size, "extraction_peak_bytes": peak,
           "peak_over_signal": peak / size, "max_rss_bytes": rss, "max_rss_before_bytes": rss_before,
           "rss_over_signal": rss / size, "cpu_s": cpu, "status": fit.status}
    print(f"  signal {n_grains} × {out['frames']} float64 = {size / 1e6:.0f} MB; extraction {cpu:.1f} CPU s ({fit.status})")
    print(f"  extraction's own peak allocation (tracemalloc) {peak / 1e6:.1f} MB = {peak / size:.3f} × the signal")
    print(f"  process peak RSS {rss / 1e6:.0f} MB = {rss / size:.2f} × the signal (before the extraction "
          f"{rss_before / 1e6:.0f} MB: interpreter, numpy, scipy, the signal)")
    return out


# VmHWM (the peak RSS of this address space), not ru_maxrss: Linux carries ru_maxrss across exec,
# so a child started by a large parent would report the parent's peak.
_READ_CHILD = """
import sys, time
import numpy as np
from analysis.signals import read_dump_positions
def hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
base = hwm()
t0 = time.process_time()
steps, ids, x = read_dump_positions(sys.argv[1])
cpu = time.process_time() - t0
print(x.nbytes, base, hwm(), cpu, x.shape[0], x.shape[1])
"""


def dump_memory(n_grains: int, n_frames: int, folder: Path) -> dict:
    """Read a ``n_grains`` × ``n_frames`` text dump (the deck's format) in a fresh process: the peak
    RSS added by reading, against the signal's size."""
    import subprocess
    import sys

    path = folder / "signal.dump"
    rng = np.random.default_rng(5)
    x0 = 0.9 * np.arange(n_grains)
    with open(path, "w") as fh:
        for f in range(n_frames):
            fh.write(f"ITEM: TIMESTEP\n{16 * f}\nITEM: NUMBER OF ATOMS\n{n_grains}\nITEM: BOX BOUNDS ff ff ff\n"
                     f"-1 {n_grains}\n-1 1\n-1 1\nITEM: ATOMS id type x y z\n")
            x = x0 + 1e-6 * rng.standard_normal(n_grains)
            fh.write("".join(f"{i} 1 {xi:.17g} 0 0\n" for i, xi in enumerate(x, 1)))
    res = subprocess.run([sys.executable, "-c", _READ_CHILD, str(path)], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])})
    size, base, peak, cpu, frames, grains = res.stdout.split()
    size, base, peak = int(size), int(base), int(peak)
    out = {"grains": int(grains), "frames": int(frames), "file_bytes": path.stat().st_size, "signal_bytes": size,
           "read_rss_added_bytes": peak - base, "added_over_signal": (peak - base) / size, "read_cpu_s": float(cpu)}
    print(f"  dump {out['grains']} × {out['frames']} ({out['file_bytes'] / 1e6:.0f} MB text, signal {size / 1e6:.0f} MB): "
          f"read in {float(cpu):.1f} CPU s, peak RSS added {(peak - base) / 1e6:.0f} MB = "
          f"{out['added_over_signal']:.2f} × the signal")
    path.unlink()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--grains", type=int, default=2000)
    parser.add_argument("--frames", type=int, default=1280)
    parser.add_argument("--fit-grains", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--memory-grains", type=int, default=10000)
    parser.add_argument("--memory-frames", type=int, default=5000)
    parser.add_argument("--skip-memory", action="store_true")
    parser.add_argument("--dump-grains", type=int, default=2000)
    parser.add_argument("--dump-frames", type=int, default=2500)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    out = {"load_start": os.getloadavg()}
    print(f"load average: {out['load_start']}")
    print("throughput:")
    out["throughput"] = throughput(args.grains, args.frames, args.fit_grains, args.repeat)
    if not args.skip_memory:
        print("memory:")
        out["memory"] = memory(args.memory_grains, args.memory_frames)
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            out["dump_memory"] = dump_memory(args.dump_grains, args.dump_frames, Path(tmp))
    out["load_end"] = os.getloadavg()
    print(f"load average: {out['load_end']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
