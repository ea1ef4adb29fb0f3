"""Closed-loop simulation: exact (linear) and ``solve_ivp`` (nonlinear), under impulses.

* :func:`simulate_linear` — any :class:`~patterngen.GeneralizedPlant` with any LTI
  controller, exact matrix-exponential discretization, and the steady state (11) that
  Theorem 2 predicts after each impulse; a discrete plant and controller are iterated at
  their samples (:func:`simulate_discrete`).
* :func:`simulate_nonlinear` — a :class:`~patterngen.problem.nonlinear.NonlinearPlant`
  with an LTI controller or one with a nonlinear pattern generator (54).
"""

from .discrete import simulate_discrete
from .linear import simulate_linear
from .nonlinear import simulate_nonlinear
from .result import Simulation, SteadyState
from .steady import eigenvectors_48, predict_steady_state, predict_steady_state_discrete

__all__ = [
    "Simulation",
    "SteadyState",
    "eigenvectors_48",
    "predict_steady_state",
    "predict_steady_state_discrete",
    "simulate_discrete",
    "simulate_linear",
    "simulate_nonlinear",
]
