"""Snakemake script (rule ``estimate``): print and write the sweep's cost estimate (grainsound.common.cost)."""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.common.cost import by_rule, estimate, format_estimate, load_rates  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
config = snakemake.config  # noqa: F821
rates = load_rates(snakemake.input.rates)  # noqa: F821
jobs = estimate(config, rates, results_root=".", reads=snakemake.input.reads)  # noqa: F821
table = format_estimate(jobs, rates, config["name"])
Path(snakemake.output.table).write_text(table)  # noqa: F821
# the run ids (params.runs, the sweep's identity) name what was estimated
summary = {"runs": list(snakemake.params.runs), "rules": by_rule(jobs),  # noqa: F821
           "total_cpu_s": sum(j.cpu_s for j in jobs), "total_disk_bytes": sum(j.disk_bytes for j in jobs),
           "jobs": [j.__dict__ for j in jobs], "calibration": rates["provenance"]}
Path(snakemake.output.json).write_text(json.dumps(summary, indent=2) + "\n")  # noqa: F821
print(table, end="", flush=True)
