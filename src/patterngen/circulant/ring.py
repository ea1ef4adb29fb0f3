"""A ring of identical mass–spring–damper agents: the circulant showcase's plant.

Agent i (mass m, damping c) is joined to its neighbours i ± 1 (mod N) by springs of
stiffness k, pushed by its own force u_i and a disturbance force d_i, and measures its
position with noise:

    m q̈_i = −c q̇_i − k (2q_i − q_{i−1} − q_{i+1}) + u_i + h_d d_i,   y_i = q_i + σ v_i,

x_i = (q_i, q̇_i), w_i = (d_i, v_i), z_i = (h_q q_i, h_v q̇_i, u_i), p_i = q_i — the
agents of :mod:`patterngen.systems.formation`, all alike and closed into a ring, so that
the plant is block-circulant with offsets {0, ±1}. The ring has a rigid-body mode at
spatial frequency 0 (every agent displaced alike), which the pattern does not fix.
"""

from __future__ import annotations

import numpy as np

from .plant import CirculantPlant

__all__ = ["mass_spring_ring"]


def mass_spring_ring(
    N: int,
    *,
    mass: float = 1.0,
    damping: float = 0.2,
    spring: float = 1.0,
    h_q: float = 3.0,
    h_v: float = 0.5,
    h_d: float = 1.0,
    noise: float = 0.05,
) -> CirculantPlant:
    """The ring of the module docstring as a :class:`CirculantPlant` (m = 2 states/agent).

    Examples
    --------
    >>> ring = mass_spring_ring(6)
    >>> ring.n, sorted(ring.A)
    (12, [-1, 0, 1])
    """
    m, c, k = float(mass), float(damping), float(spring)
    return CirculantPlant(
        N,
        A={
            0: [[0.0, 1.0], [-2 * k / m, -c / m]],
            1: [[0.0, 0.0], [k / m, 0.0]],
            -1: [[0.0, 0.0], [k / m, 0.0]],
        },
        B1={0: [[0.0, 0.0], [h_d / m, 0.0]]},
        B2={0: [[0.0], [1.0 / m]]},
        C1={0: [[h_q, 0.0], [0.0, h_v], [0.0, 0.0]]},
        D1={0: [[0.0], [0.0], [1.0]]},
        C2={0: [[1.0, 0.0]]},
        D2={0: [[0.0, noise]]},
        Cp={0: np.array([[1.0, 0.0]])},
    )
