# The cost model (grainsound/cost.py): `snakemake --configfile X estimate` prints the sweep's core-hours
# and disk per rule from the plans and the calibration workflow/cost_rates.json (scripts/calibrate_cost.py),
# before any LAMMPS run.  A waves sweep's plans need its packings: this rule builds them first.
from grainsound import cost as cost_model


rule estimate:
    input:
        **cost_model.estimate_inputs(config, workflow.basedir),
    output:
        table=paths.ESTIMATE.format(name=NAME),
        json=paths.ESTIMATE_JSON.format(name=NAME),
    params:
        # the sweep's identity: a changed config re-estimates
        runs=cost_model.sweep_identity(config),
    log:
        paths.rule_log("estimate").format(name=NAME),
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/estimate_cost.py"
