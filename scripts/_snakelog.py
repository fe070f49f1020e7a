"""Send a Snakemake script's ``grainsound`` logger *and* its stderr to the rule's own script log.

Every rule names its script log ``log.script`` (a LAMMPS rule also has ``log.lammps``, which
LAMMPS writes and nothing else touches); a rule without one logs to stderr.
File descriptor 2 is redirected too, so a traceback, a warning or a message that C code
(LAMMPS in-process) writes to stderr lands in the same file.
"""

import logging
import os
import sys


def script_log_path(snakemake):
    """The rule's script log ``log.script``, or None."""
    return getattr(snakemake.log, "script", None)


def setup(snakemake) -> None:
    path = script_log_path(snakemake)
    if path:
        stream = open(path, "a", buffering=1, encoding="utf-8")  # noqa: SIM115  (lives as long as the job)
        sys.stderr.flush()
        os.dup2(stream.fileno(), 2)
        sys.stderr = stream
        handler = logging.StreamHandler(stream)
    else:
        handler = logging.StreamHandler()
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    logger = logging.getLogger("grainsound")
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
