"""How a LAMMPS job is executed (never what it computes): its MPI rank count and scheduler requests.

The config's ``resources:`` block reaches Snakemake's ``threads:`` and ``resources:`` through a
:class:`LammpsJobs` per system (``workflow/rules/<system>.smk``), so changing it reruns nothing.

Rank choice (``resources.mpi_ranks``)
-------------------------------------
- an integer: that many ranks for every LAMMPS job (1 = serial);
- ``auto`` (the default): one rank per :data:`GRAINS_PER_RANK` grains of the job's system, at
  least 1 and at most ``resources.max_mpi_ranks`` (:func:`auto_ranks`).  Locally Snakemake also
  caps a job's threads at ``--cores``, and the job runs on the threads it is given.

Why 4000 grains a rank: below a few thousand grains a rank's halo exchange is a large share of
its work (chains of 2500 grains gain only 1.1–1.2× on 2 ranks, docs/cluster.md), and a campaign
of many runs is faster with one rank per run, all running side by side.  A 10,000-grain 2D
channel gets 2 ranks (``scripts/benchmarks/scaling.py`` measures that case).
"""

from __future__ import annotations

__all__ = ["GRAINS_PER_RANK", "AUTO", "auto_ranks", "mpi_ranks", "LammpsJobs"]

#: Grains per MPI rank that ``mpi_ranks: auto`` aims at (module docstring).
GRAINS_PER_RANK = 4000
#: The config value that selects the rank count from the system size.
AUTO = "auto"


def auto_ranks(n_grains: int, max_ranks: int) -> int:
    """Ranks for a system of ``n_grains`` grains: ⌊N / GRAINS_PER_RANK⌋, within 1 … ``max_ranks``.

    Examples: 400 → 1, 7999 → 1, 10,000 → 2, 10⁵ → ``min(25, max_ranks)``.
    """
    return max(1, min(int(max_ranks), int(n_grains) // GRAINS_PER_RANK))


def mpi_ranks(resources: dict, n_grains: int) -> int:
    """The rank count of one job: ``resources.mpi_ranks`` if an integer, else :func:`auto_ranks`."""
    setting = resources.get("mpi_ranks", AUTO)
    if setting == AUTO:
        return auto_ranks(n_grains, resources.get("max_mpi_ranks", 8))
    return int(setting)


class LammpsJobs:
    """``threads:``/``resources:`` functions of one system's LAMMPS jobs (bound methods for the rules).

    Parameters
    ----------
    resources : dict
        The validated config's ``resources`` block.
    table : grainsound.common.registry.SpecTable
        The system's runs; a job's grain count is its spec's ``n_grains``.
    n_grains : int, optional
        Grain count of specs without ``n_grains`` (waves runs: their packing's, the config's
        ``n_grains``).  A chain spec's ``n_grains`` is the upper bound of its sized chain.
    """

    def __init__(self, resources: dict, table, n_grains: int | None = None):
        self.resources = dict(resources)
        self.table = table
        self.default_grains = n_grains

    def grains(self, wildcards) -> int:
        """Grains of the job's system."""
        spec = self.table.params(wildcards)
        n = spec.get("n_grains", self.default_grains)
        if n is None:
            raise ValueError(f"no grain count for {spec.get('run_id')}: give LammpsJobs its n_grains")
        return int(n)

    def threads(self, wildcards) -> int:
        """Cores the job reserves: one per MPI rank (:func:`mpi_ranks`)."""
        return mpi_ranks(self.resources, self.grains(wildcards))

    def mpi(self, wildcards) -> str | None:
        """The SLURM executor's ``mpi`` resource: ``"srun"`` for a multi-rank job, None for a serial one.

        With ``mpi`` set, the slurm plugin submits ``--ntasks=<tasks>`` and runs the job's script in
        the batch step itself, where ``grainsound.common.lammps_shim.mpi_argv`` starts ``srun -n <ranks>``;
        without it (serial) the plugin wraps the job in ``srun -n1`` as for any one-task job.
        Ignored locally.
        """
        return "srun" if self.threads(wildcards) > 1 else None

    def tasks(self, wildcards) -> int | None:
        """SLURM tasks of a multi-rank job (one per rank); None (unset) for a serial one.

        Serial jobs leave ``tasks`` and ``cpus_per_task`` unset so that the plugin asks for one task
        of ``threads`` CPUs: in a group job (batching, ``group-components``) Snakemake sums the
        resources of the runs that share it, and a summed ``cpus_per_task`` would be multiplied
        by the summed tasks.
        """
        ranks = self.threads(wildcards)
        return ranks if ranks > 1 else None

    def cpus_per_task(self, wildcards) -> int | None:
        """1 CPU per rank of a multi-rank job; None (unset) for a serial one (see :meth:`tasks`)."""
        return 1 if self.threads(wildcards) > 1 else None

    def runtime(self, wildcards) -> int:
        """Wall-time request in minutes (``resources.runtime_minutes``)."""
        return self.resources["runtime_minutes"]

    def mem_mb(self, wildcards) -> int:
        """Memory request in MB (``resources.mem_mb``)."""
        return self.resources["mem_mb"]
