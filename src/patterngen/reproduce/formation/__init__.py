"""The heterogeneous-formation showcase (``patterngen demo formation``): data and figures.

* ``data`` (:mod:`patterngen.reproduce.formation.data`) — the designs, the re-phasing run,
  robustness, the ω sweep and the scaling table, re-exported here (``from
  patterngen.reproduce import formation as rf; rf.run(6)``);
* ``figures`` (:mod:`patterngen.reproduce.formation.figures`) — the demo's figures drawn
  from that data, built on the generic :mod:`patterngen.plotting`.

Importing this package does not import matplotlib; ``figures`` does.
"""

from .data import (
    FormationDemo,
    Rephasing,
    Scaling,
    mass_sampler,
    rephasing,
    run,
    scaling,
    spec_mapping,
    summary,
)

__all__ = [
    "FormationDemo",
    "Rephasing",
    "Scaling",
    "mass_sampler",
    "rephasing",
    "run",
    "scaling",
    "spec_mapping",
    "summary",
]
