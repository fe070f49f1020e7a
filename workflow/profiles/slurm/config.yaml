# SLURM cluster, through snakemake-executor-plugin-slurm (pinned in requirements.txt):
#   snakemake --profile workflow/profiles/slurm --configfile config/<campaign>.yaml
# Every job becomes one `sbatch` job; the main Snakemake process stays on the login node (run it
# in tmux/screen, or itself inside a small long-running job) and polls the scheduler.
# How to run a campaign, resume it and what the test proves: docs/cluster.md.
executor: slurm
jobs: 200               # SLURM jobs queued or running at once (site limits may be lower)
keep-going: true        # one failed run does not stop the others
rerun-incomplete: true  # outputs of jobs killed with their node are rebuilt, not trusted
latency-wait: 60        # seconds to wait for outputs that a shared file system shows late
retries: 1              # resubmit a failed job once (node failure, preemption)
printshellcmds: true
show-failed-logs: true  # print a failed job's script log (its error and the LAMMPS log path)
# Batching: the render/run/extract jobs of one run form a group (`group:` in chain.smk/waves.smk),
# and each SLURM job runs this many runs' groups side by side (their cores, memory add up; the
# runtime is the longest run's): N runs become ceil(N/k) SLURM jobs. Keep k at 1 for long MPI runs.
group-components:
  - chain_run=20
  - waves_run=10
# Rules that do not set them (render, extract, aggregate, figures: all light, one core).
# The LAMMPS rules take runtime, mem_mb and tasks (= MPI ranks, one core each) from the config's
# `resources:` block (workflow/rules/common.smk), so no `set-resources` constants here: a
# `set-resources` entry would silently override the config (use one only for a site quirk).
default-resources:
  runtime: 30           # minutes
  mem_mb: 1000
  # slurm_partition: "<partition>"   # else the cluster's default partition
  # slurm_account: "<account>"       # else guessed from sacct; clusters without accounts:
  #                                  # add `slurm-no-account: true` below
# Executor options (any `--slurm-<option>` on the command line, here without the dashes):
# slurm-no-account: true
# slurm-status-command: squeue       # clusters without slurmdbd (sacct disabled); needs MinJobAge >= 3 min
# slurm-logdir: .snakemake/slurm_logs
