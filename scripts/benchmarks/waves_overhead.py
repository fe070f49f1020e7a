"""What the health checks and the output of a LAMMPS waves run cost against the bare run (docs/performance.md, 'Waves run overheads').

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/waves_overhead.py --packing results/<sweep>/packings/<id> \
        [--omega 1.0 --gamma 0.3] [--repeat 3] [--absorber-length 60]

The run is rendered exactly as the pipeline renders it (:func:`grainsound.waves.jobs.render_run`, the
corrected dashpot, the packing's plan), then run serially in these variants, interleaved (ABC…, so a
load change hits every variant alike), best of ``--repeat``:

* ``production``: the rendered deck;
* ``bare``: the same system with no output and no health (:func:`grainsound.common.deck_variants.waves_no_output_deck`);
* ``health only``: production without the signal dump, thermo and final files (the contact-change
  check and the wall force kept): the health's cost is ``health only / bare``;
* ``no output``: production without the signal dump (health, thermo and final files kept): the
  output's cost is ``production / no output`` (the target's "production output against the run with
  no output");
* ``without <item>``: production without one :data:`~grainsound.common.deck_variants.WAVES_OUTPUT_ITEMS`.

Times are CPU seconds of the LAMMPS process (user + sys; start-up and output included, what the
pipeline pays) and LAMMPS's own loop time.  The load average is printed before and after: the 2 cores
are shared.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import tempfile
from pathlib import Path

from analysis import layout
from analysis.results import load_packing
from grainsound.common.deck_variants import WAVES_OUTPUT_ITEMS, strip_waves_output, waves_no_output_deck
from grainsound.common.lammps_shim import lmp_binary
from grainsound.waves.jobs import render_run
from grainsound.waves.spec import WavesRun

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "lammps_inputs" / "waves.lmp"


def _time(deck: Path) -> tuple[float, float, int, int]:
    """(process CPU s, loop s, steps, atoms) of one serial LAMMPS run of ``deck`` in its folder."""
    binary, env = lmp_binary()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([binary, "-in", deck.name, "-log", "log.lammps", "-screen", "none", "-nocite"], cwd=deck.parent,
                   env=env, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    text = (deck.parent / "log.lammps").read_text()
    loops = list(re.finditer(r"Loop time of (\S+) on \d+ procs for (\d+) steps with (\d+) atoms", text))
    return cpu, sum(float(m.group(1)) for m in loops), sum(int(m.group(2)) for m in loops), int(loops[-1].group(3))


def variants(production: str) -> dict[str, str]:
    """The decks compared (see the module docstring)."""
    out = {"production": production, "bare": waves_no_output_deck(production),
           "health only": strip_waves_output(production, ["signal dump", "thermo", "final files"]),
           "no output": strip_waves_output(production, ["signal dump"])}
    for item in WAVES_OUTPUT_ITEMS:
        if item != "signal dump":
            out[f"without {item}"] = strip_waves_output(production, [item])
    return out


def measure(decks: dict[str, str], packing_data: Path, folder: Path, repeat: int) -> dict[str, dict]:
    """Best CPU and loop seconds of each deck over ``repeat`` interleaved runs."""
    paths = {}
    for label, text in decks.items():
        sub = folder / re.sub(r"\W+", "_", label)
        sub.mkdir(parents=True, exist_ok=True)
        (sub / "in.lmp").write_text(text)
        (sub / layout.PACKING_DATA).symlink_to(packing_data.resolve())
        paths[label] = sub / "in.lmp"
    best: dict[str, dict] = {}
    for _ in range(repeat):
        for label, deck in paths.items():
            cpu, loop, steps, atoms = _time(deck)
            row = best.setdefault(label, {"cpu_s": cpu, "loop_s": loop, "steps": steps, "atoms": atoms})
            row["cpu_s"], row["loop_s"] = min(row["cpu_s"], cpu), min(row["loop_s"], loop)
    for label, row in best.items():
        row["dump_bytes"] = sum(p.stat().st_size for p in paths[label].parent.glob("*.dump"))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--packing", type=Path, required=True, help="a packing folder (packing.h5, packing.data)")
    parser.add_argument("--omega", type=float, default=1.0)
    parser.add_argument("--gamma", type=float, default=0.3)
    parser.add_argument("--amplitude", type=float, default=1e-6)
    parser.add_argument("--absorber-length", type=float, default=60.0)
    parser.add_argument("--absorber-strength", type=float, default=1.0)
    parser.add_argument("--record", default="lockin", choices=["lockin", "run"])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    h5 = args.packing / layout.PACKING_H5
    packing = load_packing(h5)
    run = WavesRun(name="bench", packing_id=args.packing.name, dimension=packing.dimension,
                   pressure=float(packing.stats["pressure"]), seed=1, omega_hat=args.omega, gamma_hat=args.gamma,
                   amplitude=args.amplitude, ramp_periods=2, lockin_periods=4, samples_per_period=32,
                   tolerance=1e-2, absorber_length=args.absorber_length, absorber_strength=args.absorber_strength,
                   record=args.record, crop="none")  # the variants run on the packing's own data file: the whole channel
    out = {"load_start": os.getloadavg()}
    print(f"load average: {out['load_start']}")
    with tempfile.TemporaryDirectory(dir=os.environ.get("BENCH_TMP")) as tmp:
        tmp = Path(tmp)
        render_run(run.as_dict(), TEMPLATE, h5, tmp / "in.waves.lmp", tmp / "params.json")
        plan = json.loads((tmp / "params.json").read_text())["plan"]
        print(f"ω̂={args.omega} γ̂={args.gamma}: Δt̂={plan['dt_hat']:.4g} ({plan['limited_by']}), "
              f"{plan['steps_per_period']} steps/period, frame stride k={plan['sample_every']}, "
              f"{plan['n_steps']} steps, recorded from step {plan['sample_start']}")
        res = measure(variants((tmp / "in.waves.lmp").read_text()), args.packing / layout.PACKING_DATA, tmp,
                      args.repeat)
    out["load_end"] = os.getloadavg()
    out["plan"] = {k: plan[k] for k in ("dt_hat", "steps_per_period", "sample_every", "n_steps", "sample_start")}
    out["variants"] = res
    bare, quiet = res["bare"], res["no output"]
    for label, row in res.items():
        print(f"   {label:24s} CPU {row['cpu_s']:7.2f} s  loop {row['loop_s']:7.2f} s  ×{row['cpu_s'] / bare['cpu_s']:.3f} "
              f"of bare (CPU)  ×{row['loop_s'] / bare['loop_s']:.3f} (loop)  dumps {row['dump_bytes'] / 1e6:.1f} MB")
    out["health_over_bare"] = res["health only"]["cpu_s"] / bare["cpu_s"]
    out["no_output_over_production"] = quiet["cpu_s"] / res["production"]["cpu_s"]
    print(f"health: health only / bare = {out['health_over_bare']:.3f} (CPU), "
          f"{res['health only']['loop_s'] / bare['loop_s']:.3f} (loop); target ≤ 1.1")
    print(f"output: production rate / no-output rate = {out['no_output_over_production']:.3f} (CPU), "
          f"{quiet['loop_s'] / res['production']['loop_s']:.3f} (loop); target ≥ 0.9")
    print(f"load average: {out['load_end']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
