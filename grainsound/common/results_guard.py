"""Corrupted results are never read: move them aside so that Snakemake rebuilds them."""

from __future__ import annotations

import logging
import os
from pathlib import Path

from analysis.results import is_complete

__all__ = ["quarantine_incomplete"]

log = logging.getLogger("grainsound")


def quarantine_incomplete(results: list[Path]) -> list[Path]:
    """Move every existing but incomplete or corrupted result file aside, so it is rebuilt.

    Snakemake trusts an output that exists and is newer than its inputs; a
    truncated or corrupted ``result.h5`` (disk full, a bad copy) would be read by
    the aggregate step.  The workflow calls this once, in the main Snakemake
    process, before building its DAG: each such file is renamed
    ``<name>.corrupt`` (kept for inspection, never read), so Snakemake sees the
    result missing and reruns the job that makes it.  Returns the moved paths.
    """
    moved = []
    for path in map(Path, results):
        if path.exists() and not is_complete(path):
            target = path.with_name(path.name + ".corrupt")
            os.replace(path, target)
            log.warning("result %s is incomplete or corrupted: moved to %s, it will be rebuilt", path, target)
            moved.append(target)
    return moved
