"""Identical agents on a ring: Theorem 2 exactly through the block DFT, at any N.

* :class:`CirculantPlant`, :func:`travelling_wave` — the problem data (:mod:`.plant`);
* ``pg.design(ring, wave)`` → :class:`CirculantDesignResult` (:mod:`.design`: the
  per-frequency Riccati pairs batched, (9) and (25) on the wave's frequencies, the Ṽ
  least squares, the controller (48) in block-circulant form);
* :func:`ring_cost` — the exact transient cost of a block-circulant (48) through the
  transform (:mod:`.evaluate`); :func:`locality` — gain decay and truncated controllers;
* :func:`simulate_ring` — the closed loop simulated through the same transform;
* :func:`mass_spring_ring` — the showcase's ring of mass–spring–damper agents.

Imports flow one way: ``dft → plant → symbols → riccati, assumptions, regulator, vtilde →
evaluate → result → design → locality, simulate → showcase``.
"""

from .design import design_circulant
from .plant import CirculantPlant, NotCirculantError, travelling_wave
from .result import CirculantDesignResult, ControllerSymbols
from .ring import mass_spring_ring

__all__ = [
    "CirculantDesignResult",
    "CirculantPlant",
    "ControllerSymbols",
    "NotCirculantError",
    "design_circulant",
    "mass_spring_ring",
    "travelling_wave",
]
