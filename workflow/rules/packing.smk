# system: packing — jammed 2D/3D packings at target pressures (grainsound/packing.py): build each
# packing, aggregate packings.csv, one force-network figure per packing and the sweep figure.
from grainsound import packing as packing_system

# every validated value of each packing: its identity
PACKINGS = SpecTable(packing_system.expand(config), "packing_id")
# how each build executes (threads/tasks from resources.mpi_ranks or its grain count)
PACKING_JOBS = LammpsJobs(config["resources"], PACKINGS)


wildcard_constraints:
    packing_id=PACKINGS.constraint,


rule build_packing:
    input:
        deck=str(TEMPLATES / "packing.lmp"),
        check_deck=str(TEMPLATES / "packing_check.lmp"),
    output:
        h5=paths.PACKING_H5,
        data=paths.PACKING_DATA,
    params:
        packing=PACKINGS.params,
    log:
        script=paths.rule_log("packing", "packing_id"),
        lammps=paths.PACKING_LAMMPS_LOG,
    benchmark:
        paths.rule_benchmark("packing", "packing_id")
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
        paths.PACKINGS_CSV,
    log:
        paths.rule_log("aggregate_packings"),
    benchmark:
        paths.rule_benchmark("aggregate_packings")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/aggregate_packings.py"


rule packing_figure:
    input:
        paths.PACKING_H5,
    output:
        png=report(f"{paths.PACKING_FIGURE}.png", caption="../report/packing.rst", category="Packings",
                   subcategory="{packing_id}"),
        pdf=f"{paths.PACKING_FIGURE}.pdf",
    log:
        paths.rule_log("packing_figure", "packing_id"),
    benchmark:
        paths.rule_benchmark("packing_figure", "packing_id")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/plot_packings.py"


rule packing_sweep_figure:
    input:
        table=paths.PACKINGS_CSV,
    output:
        png=report(f"{paths.PACKING_SWEEP_FIGURE}.png", caption="../report/packings_sweep.rst",
                   category="Packings"),
        pdf=f"{paths.PACKING_SWEEP_FIGURE}.pdf",
    params:
        name=NAME,
    log:
        paths.rule_log("packing_sweep_figure"),
    benchmark:
        paths.rule_benchmark("packing_sweep_figure")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/plot_packings.py"
