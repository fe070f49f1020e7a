# Workstation / laptop (the default): snakemake --profile workflow/profiles/local --configfile <config>
# Jobs run as local processes; a chain run on N MPI ranks (config `resources.mpi_ranks`) reserves N
# of the cores below and starts the mpich wheel's `mpiexec -n N`.
# Builds on the workflow profile profiles/default/ (applied to every invocation, this one too):
# rerun-incomplete, keep-going, printshellcmds and show-failed-logs come from there.
cores: 2                  # cores Snakemake may use at once; set to the machine's (or fewer)
latency-wait: 5           # seconds to wait for a job's outputs to appear
