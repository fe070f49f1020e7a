# grainsound: sound in granular sediment from discrete-grain simulations.
#   snakemake --cores 2                              # the demo sweep (config/config.yaml)
#   snakemake --cores 2 --configfile config/X.yaml   # another sweep, merged over the demo config
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


include: "workflow/rules/common.smk"


# the report's front page: the active system's own description, or the generic one
report: REPORT_CAPTION


wildcard_constraints:
    name=NAME,



# the rules of every registered system (grainsound.common.registry): workflow/rules/<system>.smk
for _system in SYSTEM_NAMES:
    include: f"workflow/rules/{_system}.smk"


# the active system's summary (one generic rule), and the cost estimate
include: "workflow/rules/aggregate.smk"


include: "workflow/rules/cost.smk"


rule all:
    default_target: True
    input:
        all_targets(),
