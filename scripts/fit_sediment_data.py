"""Snakemake script (rule ``fit_sediment_data``): fit (c0, f*) to a sediment CSV; writes fit.json, the data-vs-fit figure and
the data-vs-all-models figure (granular fit plus the continuum models of analysis.continuum)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
import _snakelog  # noqa: E402

from analysis.figures import save_figure_files  # noqa: E402
from analysis.fitting import fit_csv  # noqa: E402
from analysis.model_comparison import plot_models_vs_data  # noqa: E402

_snakelog.setup(snakemake)  # noqa: F821
p = snakemake.params  # noqa: F821
kwargs = {}
if p.c0 is not None:
    kwargs.update(c0=p.c0, fix_c0=True)
if p.f_star is not None:
    kwargs.update(f_star_hz=p.f_star, fix_f_star=True)
result = fit_csv(snakemake.input.data, c_water=p.c_water, **kwargs)  # noqa: F821
result.to_json(Path(snakemake.output.json))  # noqa: F821
out = snakemake.output  # noqa: F821
save_figure_files(result.plot(), out.figure, out.figure_pdf)
save_figure_files(plot_models_vs_data(result), out.models, out.models_pdf)
