# The cost model (grainsound/common/cost.py): `snakemake --configfile X estimate` prints the sweep's core-hours
# and disk per rule from the plans and the calibration workflow/cost_rates.json (scripts/benchmarks/calibrate_cost.py),
# before any LAMMPS run.  A waves sweep's plans need its packings: this rule builds them first.
from grainsound.common import cost as cost_model


rule estimate:
    input:
        **cost_model.estimate_inputs(config, workflow.basedir),
    output:
        table=layout.ESTIMATE.format(name=NAME),
        json=layout.ESTIMATE_JSON.format(name=NAME),
    params:
        # the sweep's identity: a changed config re-estimates
        runs=cost_model.sweep_identity(config),
    log:
        script=layout.rule_log("estimate").format(name=NAME),
    benchmark:
        layout.rule_benchmark("estimate").format(name=NAME)
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/estimate.py"
