"""Snakemake script (rule ``aggregate``): the active system's summary tables from its run results.

The rule's outputs are the system's ``SUMMARY_OUTPUTS``, passed to its ``aggregate`` by name
(``tests/test_rule_contract.py`` checks that the names are the function's parameters).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from grainsound.common.registry import get_system  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
get_system(snakemake.params.system).aggregate(  # noqa: F821
    [Path(p) for p in snakemake.input.results], **{key: Path(path) for key, path in snakemake.output.items()})  # noqa: F821
