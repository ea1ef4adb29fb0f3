"""Robust pattern generation where it matters (issue 19): data and figures.

* ``data`` (:mod:`patterngen.reproduce.robust.data`) — the formation with every mass
  ±10 %, the cart–pendulum with an uncertain pendulum mass (one sensor, and the angle
  measured too), on the linear and on the nonlinear plant with the generator (54): nominal
  against robust designs (``pg.design(..., robust_to=...)``);
* ``figures`` (:mod:`patterngen.reproduce.robust.figures`) — the showcase's figure.

``python -m patterngen.reproduce.robust DIR`` writes ``robust.png`` and ``summary.json``.
Importing this package does not import matplotlib; ``figures`` does.
"""

from . import data
from .data import *  # noqa: F403 (the data's public names, listed once in data.__all__)

__all__ = list(data.__all__)
