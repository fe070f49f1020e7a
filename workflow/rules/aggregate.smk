# One aggregation path for every system: the active system's run results → its summary table(s)
# (grainsound/<system>/summary.py: SUMMARY_OUTPUTS, summary_inputs, aggregate), dispatched through
# the registry.  A system without a summary (fit) has no aggregate job.
if hasattr(SYSTEM, "aggregate"):

    rule aggregate:
        input:
            results=SYSTEM.summary_inputs(config),
        output:
            **SYSTEM.SUMMARY_OUTPUTS,
        params:
            system=SYSTEM.SYSTEM,
        log:
            script=layout.rule_log("aggregate"),
        benchmark:
            layout.rule_benchmark("aggregate")
        conda:
            "../envs/grainsound.yaml"
        script:
            "../../scripts/aggregate.py"
