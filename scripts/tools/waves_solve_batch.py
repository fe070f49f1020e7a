"""The linear engine's solves of a waves config in one process (no Snakemake job per run).

    PYTHONPATH=$PWD .venv/bin/python scripts/tools/waves_solve_batch.py config/thesis_3d.yaml

Each run is :func:`grainsound.waves.jobs.solve_linear_run`, written to the path the rule
``solve_waves_linear`` writes (``analysis.layout.LINEAR_H5`` in ``analysis.layout.WAVES_RUN``), skipped if it exists; the
packings must exist (``snakemake ... --until build_packing``).  Afterwards ``snakemake`` aggregates
and draws the figures as usual.  Why: on a loaded workstation the per-job start-up of Snakemake and
the imports (10–40 s per job at load 10) dwarf a solve (0.3–1.6 s for 3200 spheres).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import yaml

from analysis import layout
from grainsound.common.config import validate_config
from grainsound.waves.plan import expand, packing_sweep
from grainsound.waves.jobs import solve_linear_run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    args = parser.parse_args()
    config = validate_config(yaml.safe_load(args.config.read_text()))
    if config["engine"] != "linear":
        raise SystemExit(f"{args.config}: engine is {config['engine']!r}; this batch is for engine: linear")
    start, done = time.perf_counter(), 0
    for run in expand(config):
        out = Path(layout.WAVES_RUN.path(layout.LINEAR_H5, config["name"], run.run_id))
        if out.exists():
            continue
        packing = Path(layout.PACKING_RUN.path(layout.PACKING_H5, packing_sweep(config), run.packing_id))  # packings_from
        out.parent.mkdir(parents=True, exist_ok=True)
        solve_linear_run(run.as_dict(), packing, out)
        done += 1
        print(f"{run.run_id}: {time.perf_counter() - start:.1f} s", flush=True)
    print(f"{done} solves in {time.perf_counter() - start:.1f} s wall")


if __name__ == "__main__":
    main()
