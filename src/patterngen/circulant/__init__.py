"""Identical agents on a ring: Theorem 2 exactly through the block DFT, at any N.

* :class:`CirculantPlant`, :func:`travelling_wave` — the problem data (:mod:`.plant`);
  :func:`mass_spring_ring` — the showcase's ring of mass–spring–damper agents;
* ``pg.design(ring, wave)`` → :class:`CirculantDesignResult` (:mod:`.design`: the
  per-frequency Riccati pairs batched, (9) and (25) on the wave's frequencies, the Ṽ
  least squares, the controller (48) in block-circulant form, :mod:`.accuracy`);
* :func:`ring_cost` — the exact transient cost of a block-circulant (48) through the
  transform (:mod:`.evaluate`); :func:`locality` — gain decay and truncated controllers;
* :func:`simulate_ring` — the closed loop simulated through the same transform;
* the showcase ``patterngen demo formation --ring N`` lives in :mod:`patterngen.reproduce.ring`.

Heterogeneous agents (different masses, gains or couplings along the ring) are not
circulant: they stay on the dense route, ``pg.design(GeneralizedPlant(...), pattern)``;
:meth:`CirculantPlant.from_dense` says which block breaks the symmetry.

Imports flow one way: ``dft → plant → symbols → riccati, assumptions, regulator, vtilde →
evaluate, accuracy → result → design → locality, simulate``; nothing here imports
:mod:`patterngen.design`, which dispatches a CirculantPlant to :func:`design_circulant`.
"""

from .design import design_circulant
from .evaluate import RingCost, ring_cost
from .locality import (
    GainDecay,
    LocalityReport,
    gain_decay,
    locality,
    truncate,
    truncated_controller,
)
from .plant import CirculantPlant, NotCirculantError, travelling_wave
from .result import CirculantDesignResult, ControllerSymbols
from .ring import mass_spring_ring
from .simulate import RingSimulation, agent_impulse, simulate_ring

__all__ = [
    "CirculantDesignResult",
    "CirculantPlant",
    "ControllerSymbols",
    "GainDecay",
    "LocalityReport",
    "NotCirculantError",
    "RingCost",
    "RingSimulation",
    "agent_impulse",
    "design_circulant",
    "gain_decay",
    "locality",
    "mass_spring_ring",
    "ring_cost",
    "simulate_ring",
    "travelling_wave",
    "truncate",
    "truncated_controller",
]
