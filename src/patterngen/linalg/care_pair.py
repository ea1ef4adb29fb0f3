"""Two independent CAREs at once: the LQR and Kalman equations (47) of one design.

:func:`care_pair` is the one place where a design solves its pair of Riccati equations,
so that how the pair is scheduled (one after the other, or concurrently) is decided here
and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .riccati import CareSolution, care

__all__ = ["CareProblem", "care_pair"]


@dataclass(frozen=True, eq=False)
class CareProblem:
    """The data of one (CARE) ``AᵀP + PA − (PB + S)R⁻¹(BᵀP + Sᵀ) + Q = 0``; see :func:`care`."""

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray | None = None
    S: np.ndarray | None = None
    name: str = "CARE"

    def solve(self, backend: str = "auto") -> CareSolution:
        """Solve and verify this equation with :func:`care`."""
        return care(self.A, self.B, self.Q, self.R, self.S, backend=backend, name=self.name)


def care_pair(
    first: CareProblem, second: CareProblem, *, backend: str = "auto"
) -> tuple[CareSolution, CareSolution]:
    """Solve two independent CAREs; each answer is verified by :func:`care`.

    Examples
    --------
    >>> one = CareProblem(np.eye(1), np.eye(1), np.zeros((1, 1)))
    >>> [float(s.P[0, 0]) for s in care_pair(one, one)]
    [2.0, 2.0]
    """
    return first.solve(backend), second.solve(backend)
