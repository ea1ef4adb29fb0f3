"""A nonlinear plant with the signal structure of (1), for closed-loop simulation.

    ẋ = f(t, x, u)   between impulses,          y = C2 x + D2 w,
    x(t_k⁺) = J(x(t_k⁻), w_o)   for w(t) = w_o δ(t − t_k).

The linear plant (1) is the special case ``f = A x + B2 u``, ``J(x, w_o) = x + B1 w_o``
(:meth:`NonlinearPlant.from_linear`). The measurement stays linear, as in every plant of
the paper; the performance output z is not needed to simulate.

Ludeke & Iwasaki, "Linear Optimal Control for Autonomous Pattern Generation", IEEE TAC,
doi:10.1109/TAC.2023.3326866.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._arrays import as_matrix
from ..errors import DimensionError
from .plant import GeneralizedPlant

__all__ = ["NonlinearPlant"]


@dataclass(frozen=True, eq=False)
class NonlinearPlant:
    """A plant ``ẋ = f(t, x, u)`` with impulse jumps and the measurement ``y = C2 x + D2 w``.

    Parameters
    ----------
    rhs : callable ``rhs(t, x, u) -> (n,) ndarray``
        The vector field between impulses (w = 0 there).
    jump : callable ``jump(x, w_o) -> (n,) ndarray``
        The state just after an impulse ``w_o δ(t − t_k)``, from the state just before.
    C2 : (n_y, n) array_like
    D2 : (n_y, n_w) array_like
        The measurement matrices of (1); ``D2 w_o`` is the impulsive part of y.
    n_u : int
        Number of control inputs.
    name : str, optional

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> P = NonlinearPlant.from_linear(double_integrator()[0])
    >>> P.n, P.n_u, P.n_y, P.n_w
    (2, 1, 1, 2)
    >>> P.jump(np.zeros(2), np.array([1.0, 0.0])).tolist()
    [0.0, 1.0]
    """

    rhs: Callable[[float, np.ndarray, np.ndarray], np.ndarray]
    jump: Callable[[np.ndarray, np.ndarray], np.ndarray]
    C2: np.ndarray
    D2: np.ndarray
    n_u: int
    name: str = ""

    def __post_init__(self) -> None:
        if not callable(self.rhs):
            raise DimensionError("NonlinearPlant rhs should be a callable rhs(t, x, u)")
        if not callable(self.jump):
            raise DimensionError("NonlinearPlant jump should be a callable jump(x, w_o)")
        C2 = as_matrix(self.C2, "C2")
        D2 = as_matrix(self.D2, "D2", (C2.shape[0], None), hint="rows of D2 = n_y = rows of C2")
        if int(self.n_u) != self.n_u or self.n_u < 1:
            raise DimensionError(f"NonlinearPlant n_u should be a positive integer, got {self.n_u}")
        object.__setattr__(self, "C2", C2)
        object.__setattr__(self, "D2", D2)
        object.__setattr__(self, "n_u", int(self.n_u))

    @property
    def n(self) -> int:
        """State dimension."""
        return self.C2.shape[1]

    @property
    def n_y(self) -> int:
        """Measured output dimension."""
        return self.C2.shape[0]

    @property
    def n_w(self) -> int:
        """Disturbance dimension."""
        return self.D2.shape[1]

    @classmethod
    def from_linear(cls, plant: GeneralizedPlant) -> NonlinearPlant:
        """The linear plant (1) in this form: ``f = A x + B2 u``, ``J(x, w_o) = x + B1 w_o``."""
        A, B1, B2 = plant.A, plant.B1, plant.B2
        return cls(
            rhs=lambda t, x, u: A @ x + B2 @ u,
            jump=lambda x, w_o: x + B1 @ w_o,
            C2=plant.C2,
            D2=plant.D2,
            n_u=plant.n_u,
            name="linear plant (1)",
        )
