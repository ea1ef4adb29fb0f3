"""A scalable test system: a chain of N masses that must travel as a wave while drifting.

N equal masses m on a line, neighbours joined by springs k and dampers c (free–free: the
chain as a whole can translate, so A has a double eigenvalue 0, shared with the pattern's
ramp block — the hard case of SPEC-NOTES §3 at any size). Every ``stride``-th mass has
a force actuator and a position sensor, so ``n = 2N`` and ``n_u = n_y = N/stride``.

The target pattern is a travelling wave on the actuated masses at frequency ω on top of a
common drift: ``p_i(t) → a (sin(ωt + b_i + τ)) + β + γt`` with ``b_i = 2π i / n_p``,
i.e. Λ = diag([[0, ω], [−ω, 0]], [[0, 1], [0, 0]]) (r = 4) and Π = [Π_osc, 1, 0].

``w = (forces on every mass, sensor noise)`` with ``B1`` scaled by ``h_d``; ``z =
(h_x positions, h_x velocities, u)``; Assumption 3 holds by construction.
"""

from __future__ import annotations

import numpy as np

from ..problem.pattern import TargetPattern
from ..problem.plant import GeneralizedPlant

__all__ = ["oscillator_chain"]


def oscillator_chain(
    N: int,
    *,
    stride: int = 5,
    m: float = 1.0,
    k: float = 1.0,
    c: float = 0.05,
    omega: float = 0.7,
    h_x: float = 1.0,
    h_d: float = 0.3,
) -> tuple[GeneralizedPlant, TargetPattern]:
    """The chain plant (with Cp = actuated positions) and its travelling-wave pattern.

    Parameters
    ----------
    N : int
        Number of masses (state dimension n = 2N).
    stride : int
        Every ``stride``-th mass (starting with the first) is actuated and measured.
    m, k, c : float
        Mass, spring stiffness and damper coefficient of every link.
    omega : float
        Frequency of the travelling wave [rad/s].
    h_x, h_d : float
        Weights of the state in z and of the force disturbances in w.

    Returns
    -------
    plant : GeneralizedPlant
    pattern : TargetPattern
        With Π, so that ``patterngen.design(plant, pattern)`` solves (9) itself.

    Examples
    --------
    >>> plant, pattern = oscillator_chain(10)
    >>> plant.n, plant.n_u, plant.n_y, pattern.r
    (20, 2, 2, 4)
    """
    if N < 2 or stride < 1:
        raise ValueError(f"oscillator_chain needs N ≥ 2 and stride ≥ 1, got N={N}, stride={stride}")
    L = np.diag(np.r_[1.0, 2.0 * np.ones(N - 2), 1.0]) - np.eye(N, k=1) - np.eye(N, k=-1)
    act = np.arange(0, N, stride)
    na = act.size
    E = np.zeros((N, na))
    E[act, np.arange(na)] = 1.0
    Zn, In = np.zeros((N, N)), np.eye(N)
    A = np.block([[Zn, In], [-(k / m) * L, -(c / m) * L]])  # x = (positions, velocities)
    B2 = np.vstack([np.zeros((N, na)), E / m])
    B1 = np.hstack([np.vstack([np.zeros((N, N)), h_d * In / m]), np.zeros((2 * N, na))])
    C2 = np.hstack([E.T, np.zeros((na, N))])
    D2 = np.hstack([np.zeros((na, N)), np.eye(na)])
    C1 = np.vstack([h_x * np.eye(2 * N), np.zeros((na, 2 * N))])
    D1 = np.vstack([np.zeros((2 * N, na)), np.eye(na)])
    phases = 2.0 * np.pi * np.arange(na) / max(na, 1)
    Pi = np.column_stack([np.cos(phases), np.sin(phases), np.ones(na), np.zeros(na)])
    Lam = np.zeros((4, 4))
    Lam[0, 1], Lam[1, 0], Lam[2, 3] = omega, -omega, 1.0
    plant = GeneralizedPlant(
        A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2, Cp=C2, Dp=np.zeros((na, na))
    )
    return plant, TargetPattern(Lam, Pi)
