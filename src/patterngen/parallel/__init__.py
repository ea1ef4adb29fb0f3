"""Sweeps and Monte Carlo robustness studies on Dask (``dask.distributed``).

* :func:`sweep` — a full, verified design at every point of a parameter grid;
* :func:`robustness` — the designed controller on N sampled plants;
* :mod:`.engine` — LocalCluster / remote scheduler / serial fallback, one map;
* :mod:`.grid` — ``PATH=GRID`` parameters on a spec mapping.

Dask is optional (the ``sweep`` extra, installed by ``make setup``): without it both run
serially in this process and say so with a :class:`~patterngen.errors.SerialFallbackWarning`.
"""

from .engine import dask_available, open_engine
from .grid import MAX_POINTS, Parameter, parse_grid
from .robustness import RobustnessResult, RobustnessSample, robustness
from .sweep import SweepResult, SweepRow, sweep

__all__ = [
    "MAX_POINTS",
    "Parameter",
    "RobustnessResult",
    "RobustnessSample",
    "SweepResult",
    "SweepRow",
    "dask_available",
    "open_engine",
    "parse_grid",
    "robustness",
    "sweep",
]
