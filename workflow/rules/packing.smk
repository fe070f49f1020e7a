# system: packing — jammed 2D/3D packings at target pressures (grainsound/packing/plan.py): build each
# packing, aggregate packings.csv, one force-network figure per packing and the sweep figure.
from grainsound import packing as packing_system

# every validated value of each packing the sweep builds (a packing sweep's own, or those a system
# that consumes packings asks for): its identity
PACKINGS = SpecTable(runs_to_build(packing_system.SYSTEM, config), "packing_id")
# how each build executes (threads/tasks from resources.mpi_ranks or its grain count)
PACKING_JOBS = LammpsJobs(config["resources"], PACKINGS)


wildcard_constraints:
    packing_id=PACKINGS.constraint,


rule build_packing:
    input:
        deck=str(TEMPLATES / "packing.lmp"),
        check_deck=str(TEMPLATES / "packing_check.lmp"),
    output:
        h5=layout.PACKING_H5,
        data=layout.PACKING_DATA,
    params:
        packing=PACKINGS.params,
    log:
        script=layout.rule_log("packing", "packing_id"),
        lammps=layout.PACKING_LAMMPS_LOG,
    benchmark:
        layout.rule_benchmark("packing", "packing_id")
    # the LAMMPS driver on `threads` MPI ranks (srun under SLURM, mpiexec locally), as run_chain
    threads: PACKING_JOBS.threads
    resources:
        mpi_ranks=PACKING_JOBS.threads,
        tasks=PACKING_JOBS.tasks,
        cpus_per_task=PACKING_JOBS.cpus_per_task,
        mpi=PACKING_JOBS.mpi,
        runtime=PACKING_JOBS.runtime,
        mem_mb=PACKING_JOBS.mem_mb,
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/build_packing.py"


rule aggregate_packings:
    input:
        packing_system.result_files(config),
    output:
        layout.PACKINGS_CSV,
    log:
        layout.rule_log("aggregate_packings"),
    benchmark:
        layout.rule_benchmark("aggregate_packings")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/aggregate_packings.py"


rule packing_figure:
    input:
        layout.PACKING_H5,
    output:
        png=report(f"{layout.PACKING_FIGURE}.png", caption="../report/packing.rst", category="Packings",
                   subcategory="{packing_id}"),
        pdf=f"{layout.PACKING_FIGURE}.pdf",
    log:
        layout.rule_log("packing_figure", "packing_id"),
    benchmark:
        layout.rule_benchmark("packing_figure", "packing_id")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/plot_packings.py"


rule packing_sweep_figure:
    input:
        table=layout.PACKINGS_CSV,
    output:
        png=report(f"{layout.PACKING_SWEEP_FIGURE}.png", caption="../report/packings_sweep.rst",
                   category="Packings"),
        pdf=f"{layout.PACKING_SWEEP_FIGURE}.pdf",
    params:
        name=NAME,
    log:
        layout.rule_log("packing_sweep_figure"),
    benchmark:
        layout.rule_benchmark("packing_sweep_figure")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/plot_packings.py"
