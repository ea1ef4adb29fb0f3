"""Assembly of the pattern-generator controller (48) as a python-control ``StateSpace``.

    x̂' = A x̂ + B2 u + 𝓕 (C2 x̂ − y),
    ξ'  = Λ ξ + (Y𝓕 − V)(C2 x̂ − y),                                         (48)
    u  = (U − 𝒦X) ξ + 𝒦 x̂.

The same structure with other (Y, V) gives the baselines of Section V-C ((Y, V) = (0, 0))
and Section IV-B (the separation-principle choice).

Its discrete-time counterpart (48d) (:mod:`patterngen.design.theorem2`) adds a direct term
D from the innovation ``y − C2 x̂`` to u:

    x̂⁺ = A x̂ + B2 u + 𝓕 (C2 x̂ − y),
    ξ⁺  = Λ ξ + (Y𝓕 − V)(C2 x̂ − y),                                        (48d)
    u  = (U − 𝒦X) ξ + 𝒦 x̂ − D (C2 x̂ − y).
"""

from __future__ import annotations

import numpy as np

from ..common import named_controller

__all__ = ["controller_48", "controller_48_matrices", "controller_48d_matrices"]


def controller_48_matrices(A, B2, C2, Lam, X, U, K, F, Vtilde):
    """``(A_K, B_K, C_K, D_K)`` of (48) with states ``col(x̂, ξ)``; ``Vtilde = Y𝓕 − V``.

    Examples
    --------
    >>> Ak, Bk, Ck, Dk = controller_48_matrices(*(np.eye(1),) * 3, np.zeros((1, 1)),
    ...     np.eye(1), np.zeros((1, 1)), -2 * np.eye(1), -2 * np.eye(1), np.zeros((1, 1)))
    >>> Ak.tolist(), Ck.tolist()
    ([[-3.0, 2.0], [0.0, 0.0]], [[-2.0, 2.0]])
    """
    N = U - K @ X  # the feed-forward gain U − 𝒦X of (48)
    Ak = np.block([[A + B2 @ K + F @ C2, B2 @ N], [Vtilde @ C2, Lam]])
    Bk = np.vstack([-F, -Vtilde])
    Ck = np.hstack([K, N])
    Dk = np.zeros((B2.shape[1], C2.shape[0]))
    return Ak, Bk, Ck, Dk


def controller_48d_matrices(A, B2, C2, Lam, X, U, K, F, Vtilde, D):
    """``(A_K, B_K, C_K, D_K)`` of the discrete (48d): (48) with the direct term ``D_K = D``.

    With ``u = 𝒦x̂ + (U − 𝒦X)ξ + D(y − C2x̂)`` the estimate update sees ``B2 D (y − C2 x̂)``
    too, so ``A_K = A_48 − [B2 D C2, 0; 0, 0]``, ``B_K = B_48 + [B2 D; 0]``,
    ``C_K = C_48 − [D C2, 0]``.

    Examples
    --------
    >>> Ak, Bk, Ck, Dk = controller_48d_matrices(*(np.eye(1),) * 3, np.eye(1), np.eye(1),
    ...     np.zeros((1, 1)), -np.eye(1), -np.eye(1), np.zeros((1, 1)), 0.5 * np.eye(1))
    >>> Ak.tolist(), Bk.ravel().tolist(), Ck.tolist(), Dk.tolist()
    ([[-1.5, 1.0], [0.0, 1.0]], [1.5, -0.0], [[-1.5, 1.0]], [[0.5]])
    """
    Ak, Bk, Ck, _ = controller_48_matrices(A, B2, C2, Lam, X, U, K, F, Vtilde)
    n = A.shape[0]
    Ak[:n, :n] -= B2 @ D @ C2  # x̂⁺ ∋ B2 u ∋ B2 D (y − C2 x̂)
    Bk[:n] += B2 @ D
    Ck[:, :n] -= D @ C2  # u = 𝒦x̂ + (U − 𝒦X)ξ + D (y − C2 x̂)
    return Ak, Bk, Ck, np.array(D, dtype=float)


def controller_48(plant, pattern, X, U, K, F, Vtilde, *, name: str = "pattern_controller", D=None):
    """The controller (48) from y to u as a ``control.StateSpace`` with named signals.

    States are ``xhat[i]`` (the Kalman estimate x̂) and ``xi[j]`` (the pattern generator ξ);
    inputs ``y[k]``; outputs ``u[l]``. For a discrete plant the system has the plant's
    ``dt`` and is (48d) with the direct term ``D`` (zero when omitted).
    """
    if plant.discrete:
        D = np.zeros((plant.n_u, plant.n_y)) if D is None else D
        Ak, Bk, Ck, Dk = controller_48d_matrices(
            plant.A, plant.B2, plant.C2, pattern.Lam, X, U, K, F, Vtilde, D
        )
    else:
        Ak, Bk, Ck, Dk = controller_48_matrices(
            plant.A, plant.B2, plant.C2, pattern.Lam, X, U, K, F, Vtilde
        )
    return named_controller((Ak, Bk, Ck, Dk), plant, (("xhat", plant.n), ("xi", pattern.r)), name)
