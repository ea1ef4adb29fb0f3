"""Small built-in problems, for the docs, the tests and ``patterngen demo``."""

from __future__ import annotations

import numpy as np

from .problem.pattern import TargetPattern, constant
from .problem.plant import GeneralizedPlant

__all__ = ["double_integrator"]


def double_integrator() -> tuple[GeneralizedPlant, TargetPattern, np.ndarray, np.ndarray]:
    """The sliding block of Section II-B: ``ÿ = u + w₁``, stopped at an arbitrary position.

    State ``x = (position, velocity)``, measurement ``y = position + w₂``, performance
    ``z = (position, u)``, pattern: the position converges to a constant (Λ = 0, Π = 1 on
    ``p = position``). The plant's eigenvalue 0 is shared with Λ (SPEC-NOTES §3).

    Returns
    -------
    plant, pattern, X, U
        With ``X = [[1], [0]]``, ``U = [[0]]``, the solution of (9).

    Examples
    --------
    >>> plant, pattern, X, U = double_integrator()
    >>> plant.n, pattern.r
    (2, 1)
    """
    plant = GeneralizedPlant(
        A=[[0.0, 1.0], [0.0, 0.0]],
        B1=[[0.0, 0.0], [1.0, 0.0]],
        B2=[[0.0], [1.0]],
        C1=[[1.0, 0.0], [0.0, 0.0]],
        D1=[[0.0], [1.0]],
        C2=[[1.0, 0.0]],
        D2=[[0.0, 1.0]],
        Cp=[[1.0, 0.0]],
    )
    return plant, constant([1.0]), np.array([[1.0], [0.0]]), np.array([[0.0]])
