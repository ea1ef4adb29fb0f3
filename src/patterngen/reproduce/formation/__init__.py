"""The heterogeneous-formation showcase (``patterngen demo formation``): data and figures.

* ``data`` (:mod:`patterngen.reproduce.formation.data`) — the designs, the re-phasing run,
  robustness, the ω sweep and the scaling table, re-exported here (``from
  patterngen.reproduce import formation as rf; rf.run(6)``);
* ``figures`` (:mod:`patterngen.reproduce.formation.figures`) — the demo's figures drawn
  from that data, built on the generic :mod:`patterngen.plotting`.

Importing this package does not import matplotlib; ``figures`` does.
"""

from . import data
from .data import *  # noqa: F403 (the data's public names, listed once in data.__all__)

__all__ = list(data.__all__)
