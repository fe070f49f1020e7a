"""System ``fit``: the granular model (c0, f*) fitted to sediment data beside the continuum models."""

from grainsound.fit.plan import CONSUMES, SYSTEM, check_config, expand, result_files, targets

__all__ = ["CONSUMES", "SYSTEM", "check_config", "expand", "result_files", "targets"]
