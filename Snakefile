# grainsound: sound in granular sediment from discrete-grain simulations.
#   snakemake --cores 2                              # the demo sweep (config/config.yaml)
#   snakemake --cores 2 --configfile config/X.yaml   # another sweep, merged over the demo config
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"


wildcard_constraints:
    name=NAME,



include: "workflow/rules/chain.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/packing.smk"
include: "workflow/rules/waves.smk"
include: "workflow/rules/cost.smk"


rule all:
    default_target: True
    input:
        all_targets(),
