"""What a production chain run costs against the bare LAMMPS system, and engine settings (docs/performance.md, 'Engine').

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/engine.py [--points demo] [--repeat 3] [--part output pair neighbor]

* ``output``: every point's deck exactly as the pipeline renders it (``chain_jobs.render_run``, default
  sampling) against the same deck with **no output at all** (no dumps, no drive log, no health section,
  one thermo line), and against variants with one output item removed, so that what costs is visible.
  Each variant is run ``--repeat`` times, interleaved (ABAB…, so a load change hits every variant alike),
  the best run counts.  Rates are atom-steps per CPU second of the whole LAMMPS process (start-up and
  output included: what the pipeline pays) and of the LAMMPS loop alone (``Loop time``).
* ``pair``: the production deck with ``pair granular`` (hooke, damping velocity) against ``pair gran/hooke``
  with the converted dashpot (:func:`grainsound.common.deck_variants.gran_hooke_gamma`), same run, interleaved.
* ``neighbor``: the production deck with other neighbour settings (skin, bin/nsq, every/delay/check),
  for the chain, and a 2D packing wave deck (``--packing`` a packing.data, optional).

The ratios are measured within one invocation, the load average (``os.getloadavg``) is printed
before and after: the 2 cores are shared.  1 against 2 ranks for a 10⁴-grain packing is
``scripts/benchmarks/scaling.py`` (branch mpi), not here.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import resource
import subprocess
import tempfile
from pathlib import Path

from grainsound.chain.jobs import render_run
from grainsound.chain.validation import validation_run
from grainsound.common.deck_variants import commands, no_output_deck, set_neighbor, strip_output
from grainsound.common.lammps_shim import lmp_binary

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "lammps_inputs" / "chain.lmp"
#: The demo's nine points (config/config.yaml, n_grains ≤ 400) and the long, capped perf-sweep point.
POINTS = {
    "demo": [(w, g, 400) for w in (0.2, 0.5, 1.0) for g in (0.1, 1.0, 10.0)],
    "demo3": [(0.5, 1.0, 400), (1.0, 0.1, 400), (1.0, 10.0, 400)],
    "one": [(1.0, 0.1, 400)],
    "long": [(0.3, 0.05, 2500)],
}


def _time(deck: Path) -> tuple[float, float, int, int]:
    """(process CPU s, loop s, steps, atoms) of one serial LAMMPS run of ``deck`` in its folder.

    CPU seconds (user + sys of the LAMMPS process, start-up and output included) rather than wall:
    with the cores shared, a run's wall time includes the time it waited for a core."""
    binary, env = lmp_binary()
    cmd = [binary, "-in", deck.name, "-log", "log.lammps", "-screen", "none", "-nocite"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, cwd=deck.parent, env=env, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    text = (deck.parent / "log.lammps").read_text()
    loops = list(re.finditer(r"Loop time of (\S+) on \d+ procs for (\d+) steps with (\d+) atoms", text))
    return (wall, sum(float(m.group(1)) for m in loops), sum(int(m.group(2)) for m in loops),
            int(loops[-1].group(3)))


def _measure(variants: dict[str, str], folder: Path, repeat: int) -> dict[str, dict]:
    decks = {}
    for label, text in variants.items():
        sub = folder / re.sub(r"\W+", "_", label)
        sub.mkdir(parents=True, exist_ok=True)
        (sub / "in.lmp").write_text(text)
        decks[label] = sub / "in.lmp"
    best: dict[str, dict] = {}
    for _ in range(repeat):
        for label, deck in decks.items():
            wall, loop, steps, atoms = _time(deck)
            row = best.setdefault(label, {"cpu_s": wall, "loop_s": loop, "steps": steps, "atoms": atoms})
            row["cpu_s"], row["loop_s"] = min(row["cpu_s"], wall), min(row["loop_s"], loop)
    for row in best.values():
        row["rate_cpu"] = row["atoms"] * row["steps"] / row["cpu_s"]
        row["rate_loop"] = row["atoms"] * row["steps"] / row["loop_s"]
    return best


def _production(w: float, g: float, n: int, folder: Path) -> str:
    run = dataclasses.replace(validation_run(w, g), n_grains=n, name="bench")
    folder.mkdir(parents=True, exist_ok=True)
    render_run(run.as_dict(), TEMPLATE, folder / "in.chain.lmp", folder / "params.json")
    return (folder / "in.chain.lmp").read_text()


def _granular(text: str) -> str:
    """The deck with ``pair granular`` (the contact model before the engine work, docs/performance.md, 'Engine')."""
    return text.replace("variable contact_model     index gran/hooke", "variable contact_model     index granular")


def _one_run_drive(text: str) -> str:
    """The deck with the ramp formula evaluated for the whole run (one ``run``; the deck before the engine work)."""
    return "".join(c for c in commands(text) if "run             ${ramp_end} upto" not in c)


def part_output(points, tmp: Path, repeat: int, detail: bool = False, neighbor: bool = False) -> list[dict]:
    rows = []
    totals = {}
    for (w, g, n) in points:
        prod = _production(w, g, n, tmp / f"p_{w}_{g}_{n}")
        old = _granular(_one_run_drive(prod))
        variants = {"production": prod, "no output": no_output_deck(prod),
                    "production, granular": _granular(prod), "production, one-run drive": _one_run_drive(prod),
                    "before: production": old, "before: no output": no_output_deck(old)}
        if detail:
            for item in ("signal dump", "drive log", "health", "openings", "thermo"):
                variants[f"without {item}"] = strip_output(prod, [item])
        if neighbor:
            for label, kw in (("skin 0.1", {"skin": 0.1}), ("skin 1.0", {"skin": 1.0}), ("nsq", {"style": "nsq"}),
                              ("every 20 delay 0 check yes", {"every": 20}),
                              ("every 1000 delay 0 check no", {"every": 1000, "check": "no"})):
                variants[f"neighbor {label}"] = set_neighbor(prod, **kw)
        res = _measure(variants, tmp / f"o_{w}_{g}_{n}", repeat)
        base = res["no output"]
        print(f"ω̂={w} γ̂={g} N≤{n}: {res['production']['atoms']} atoms × {res['production']['steps']} steps")
        for label, row in res.items():
            row["ratio_cpu"] = base["cpu_s"] / row["cpu_s"]
            row["ratio_loop"] = base["loop_s"] / row["loop_s"]
            print(f"   {label:22s} CPU {row['cpu_s']:6.2f} s  loop {row['loop_s']:6.2f} s  "
                  f"{row['rate_cpu']:.3g} / {row['rate_loop']:.3g} atom-steps/s (CPU / loop)  "
                  f"rate vs no output ×{row['ratio_cpu']:.3f} (CPU) ×{row['ratio_loop']:.3f} (loop)")
            t = totals.setdefault(label, [0.0, 0.0, 0])
            t[0] += row["cpu_s"]
            t[1] += row["loop_s"]
            t[2] += row["atoms"] * row["steps"]
        rows.append({"point": [w, g, n], **{k: v for k, v in res.items()}})
    if len(points) > 1:
        print("all points together (summed time):")
        for label, (wall, loop, work) in totals.items():
            print(f"   {label:22s} {work / wall:.3g} / {work / loop:.3g} atom-steps/s (CPU / loop); vs no output "
                  f"×{totals['no output'][0] / wall:.3f} (CPU) ×{totals['no output'][1] / loop:.3f} (loop)")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", nargs="+", default=["demo"], choices=sorted(POINTS))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--detail", action="store_true", help="also the production deck without each output item")
    parser.add_argument("--neighbor", action="store_true", help="also other neighbour settings")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    points = [p for name in args.points for p in POINTS[name]]
    out = {"load_start": os.getloadavg()}
    print(f"load average: {out['load_start']}")
    with tempfile.TemporaryDirectory(dir=os.environ.get("BENCH_TMP")) as tmp:
        out["output"] = part_output(points, Path(tmp), args.repeat, args.detail, args.neighbor)
    out["load_end"] = os.getloadavg()
    print(f"load average: {out['load_end']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
