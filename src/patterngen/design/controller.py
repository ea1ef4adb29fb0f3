"""Assembly of the pattern-generator controller (48) as a python-control ``StateSpace``.

    x̂' = A x̂ + B2 u + 𝓕 (C2 x̂ − y),
    ξ'  = Λ ξ + (Y𝓕 − V)(C2 x̂ − y),                                         (48)
    u  = (U − 𝒦X) ξ + 𝒦 x̂.

The same structure with other (Y, V) gives the baselines of Section V-C ((Y, V) = (0, 0))
and Section IV-B (the separation-principle choice).
"""

from __future__ import annotations

import numpy as np

__all__ = ["controller_48", "controller_48_matrices"]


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


def controller_48(plant, pattern, X, U, K, F, Vtilde, *, name: str = "pattern_controller"):
    """The controller (48) from y to u as a ``control.StateSpace`` with named signals.

    States are ``xhat[i]`` (the Kalman estimate x̂) and ``xi[j]`` (the pattern generator ξ);
    inputs ``y[k]``; outputs ``u[l]``.
    """
    import control

    Ak, Bk, Ck, Dk = controller_48_matrices(
        plant.A, plant.B2, plant.C2, pattern.Lam, X, U, K, F, Vtilde
    )
    return control.ss(
        Ak,
        Bk,
        Ck,
        Dk,
        inputs=[f"y[{k}]" for k in range(plant.n_y)],
        outputs=[f"u[{k}]" for k in range(plant.n_u)],
        states=[f"xhat[{i}]" for i in range(plant.n)] + [f"xi[{j}]" for j in range(pattern.r)],
        name=name,
    )
