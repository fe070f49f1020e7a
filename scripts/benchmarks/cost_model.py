"""The cost estimate against what the sweep then measures (target within 30 %; docs/performance.md, 'Cost model').

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/cost_model.py [--configs config/config.yaml config/waves_demo.yaml]

For each config, in a fresh scratch folder: ``snakemake --configfile X estimate`` (prints the estimate;
for waves it builds the packings first), then the whole sweep with ``--cores 2``; then the estimate
(``results/<name>/estimate.json``) is compared rule by rule with the Snakemake benchmark files
(``cpu_time``: the core-seconds the jobs used; ``s``, wall, is printed too: under load it includes the
time a job waited for a core) and with the bytes under ``results/<name>``.  The calibration is
``workflow/cost_rates.json`` (``scripts/benchmarks/calibrate_cost.py``, made on other sweeps than these).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from grainsound.common.cost import measured

ROOT = Path(__file__).resolve().parents[2]


def snakemake(work: Path, config: Path, *targets: str) -> None:
    subprocess.run([sys.executable, "-m", "snakemake", *targets, "--cores", "2", "--snakefile", str(ROOT / "Snakefile"),
                    "--directory", str(work), "--configfile", str(config), "--quiet"], check=True,
                   env={**os.environ, "PYTHONPATH": str(ROOT)})


def compare(results: Path) -> dict:
    est = json.loads((results / "estimate.json").read_text())
    got = measured(results)
    rows = {}
    print(f"  {'rule':22s} {'jobs':>4s} {'estimate s':>10s} {'CPU s':>8s} {'ratio':>6s} {'wall s':>8s}")
    for rule, e in est["rules"].items():
        if rule.startswith("("):
            continue
        m = got.get(rule, {"jobs": 0, "cpu_s": 0.0, "wall_s": 0.0})
        ratio = e["cpu_s"] / m["cpu_s"] if m["cpu_s"] else float("nan")
        rows[rule] = {"estimate_s": e["cpu_s"], "cpu_s": m["cpu_s"], "wall_s": m["wall_s"], "ratio": ratio,
                      "jobs": m["jobs"]}
        print(f"  {rule:22s} {m['jobs']:>4d} {e['cpu_s']:>10.1f} {m['cpu_s']:>8.1f} {ratio:>6.2f} {m['wall_s']:>8.1f}")
    # what the estimate covers: every rule it names (build_packing ran before the estimate, in the same folder)
    total_e = sum(r["estimate_s"] for r in rows.values())
    total_m = sum(r["cpu_s"] for r in rows.values())
    total_w = sum(r["wall_s"] for r in rows.values())
    disk_e, disk_m = est["total_disk_bytes"], got["(disk)"]["bytes"]
    print(f"  {'total':22s} {'':>4s} {total_e:>10.1f} {total_m:>8.1f} {total_e / total_m:>6.2f} {total_w:>8.1f}  "
          f"(core-hours: estimate {total_e / 3600:.4f}, measured {total_m / 3600:.4f})")
    print(f"  disk: estimate {disk_e / 1e6:.2f} MB, measured {disk_m / 1e6:.2f} MB, ratio {disk_e / disk_m:.2f}")
    return {"rules": rows, "total_estimate_s": total_e, "total_cpu_s": total_m, "total_wall_s": total_w,
            "cpu_ratio": total_e / total_m, "disk_estimate": disk_e, "disk_measured": disk_m,
            "disk_ratio": disk_e / disk_m}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--configs", nargs="+", type=Path,
                        default=[ROOT / "config" / "config.yaml", ROOT / "config" / "waves_demo.yaml"])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    out = {"load_start": os.getloadavg()}
    print(f"load average: {out['load_start']}")
    with tempfile.TemporaryDirectory() as tmp:
        for config in args.configs:
            name = yaml.safe_load(config.read_text())["name"]
            work = Path(tmp) / name
            work.mkdir()
            print(f"{config.name}: snakemake estimate")
            snakemake(work, config.resolve(), "estimate")
            snakemake(work, config.resolve())
            print(f"{config.name}: estimate against the benchmark files")
            out[name] = compare(work / "results" / name)
    out["load_end"] = os.getloadavg()
    print(f"load average: {out['load_end']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
