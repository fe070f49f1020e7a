# Generic: config validation (before any LAMMPS time is spent), the active system, execution settings.
# Nothing here knows a system; each system's run table and rules are in workflow/rules/<system>.smk.
import re
import sys
from pathlib import Path

from analysis import layout
from grainsound.common.config import ConfigError, load_schema, validate_config
from grainsound.common.execution import LammpsJobs
from grainsound.common.results_guard import quarantine_incomplete, release_stale_lock
from grainsound.common.registry import SYSTEMS, SpecTable, get_system, runs_to_build

try:
    config = validate_config(config, load_schema(Path(workflow.basedir) / "workflow/schemas/config.schema.yaml"))
except ConfigError as exc:
    raise WorkflowError(str(exc)) from None

NAME = config["name"]
SYSTEM = get_system(config["system"])
#: Every registered system: the Snakefile includes workflow/rules/<system>.smk for each.
SYSTEM_NAMES = sorted(SYSTEMS)
#: The HTML report's front page (relative to the Snakefile): workflow/report/workflow_<system>.rst if the
#: active system has one, else the generic workflow/report/workflow.rst.
REPORT_CAPTION = next(p for p in (f"workflow/report/workflow_{config['system']}.rst", "workflow/report/workflow.rst")
                      if (Path(workflow.basedir) / p).exists())
#: The deck templates, absolute so that --directory elsewhere still finds them.
TEMPLATES = Path(workflow.basedir) / "lammps_inputs"


# How a LAMMPS job is executed is not what it is: each system's rules take threads:/resources: from
# a grainsound.common.execution.LammpsJobs over its runs (rank count from resources.mpi_ranks, or `auto`
# from the job's grain count), never from params.


def all_targets():
    """The default target: the active system's targets."""
    return SYSTEM.targets(config)


# A result file that exists but is truncated or corrupted is moved aside (never read) and rebuilt.
# Only the main Snakemake process does this; a cluster job re-parsing the Snakefile does not.
if getattr(workflow, "is_main_process", True):
    for _moved in quarantine_incomplete(SYSTEM.result_files(config)):
        print(f"grainsound: {_moved.name[:-len('.corrupt')]} of {_moved.parent.name} is incomplete or corrupted; "
              f"moved to {_moved} and rebuilt", file=sys.stderr)

# A Snakemake killed with SIGKILL leaves its directory lock: released when it was taken on this host
# and no Snakemake runs here any more, so that the bare command resumes (grainsound.common.results_guard).
if getattr(workflow, "is_main_process", True):
    if release_stale_lock(Path.cwd()):
        print("grainsound: released the lock a killed Snakemake left in .snakemake/locks", file=sys.stderr)
