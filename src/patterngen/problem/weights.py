"""LQG weights → the matrices of the generalized plant (1), exactly.

The transient cost depends on the plant's performance and noise channels only through

    [C1 D1]ᵀ[C1 D1] = [[Q, N], [Nᵀ, R]],
    [B1; D2][B1; D2]ᵀ = [[G QN Gᵀ, G NN], [NNᵀGᵀ, RN]]

(SPEC-NOTES §7), so any factor of these two positive semidefinite matrices gives the same
design problem. python-control's conventions: ``lqr(A, B, Q, R, N)`` penalizes
``x'Qx + 2x'Nu + u'Ru``; ``lqe(A, G, C, QN, RN, NN)`` has process noise ``G w`` with
covariance QN, measurement noise ``v`` with covariance RN and ``E{w vᵀ} = NN``.
Arrays in, arrays out.
"""

from __future__ import annotations

import numpy as np

from .._arrays import as_matrix
from ..errors import AssumptionError, DimensionError

__all__ = ["noise_factor", "performance_factor", "psd_factor"]

#: Relative tolerance for symmetry and for negative eigenvalues of a weight.
PSD_RTOL = 1e-10


def psd_factor(W: np.ndarray, name: str) -> np.ndarray:
    """A factor ``L`` (rank(W) rows) with ``LᵀL = W`` for a symmetric PSD ``W``.

    Raises :class:`AssumptionError` naming ``name`` when W is not symmetric or not
    positive semidefinite.

    Examples
    --------
    >>> L = psd_factor(np.array([[4.0, 0.0], [0.0, 0.0]]), "Q")
    >>> L.shape, float(abs(L[0, 0]))
    ((1, 2), 2.0)
    """
    scale = max(float(np.linalg.norm(W)), np.finfo(float).tiny)
    asym = float(np.linalg.norm(W - W.T)) / scale
    if asym > PSD_RTOL:
        raise AssumptionError(
            f"weight {name} should be symmetric; ‖{name} − {name}ᵀ‖/‖{name}‖ = {asym:.1e}",
            assumption="weights",
            matrix=name,
        )
    w, E = np.linalg.eigh((W + W.T) / 2)
    if w.size and w[0] < -PSD_RTOL * max(w[-1], 0.0) - np.finfo(float).tiny:
        raise AssumptionError(
            f"weight {name} should be positive semidefinite, but it has the eigenvalue "
            f"{w[0]:.6g} (largest {w[-1]:.6g})",
            assumption="weights",
            matrix=name,
        )
    keep = w > max(w[-1] if w.size else 0.0, 0.0) * W.shape[0] * np.finfo(float).eps
    return np.sqrt(w[keep])[:, None] * E[:, keep].T


def performance_factor(Q, R, N=None, *, n: int, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """``(C1, D1)`` with ``[C1 D1]ᵀ[C1 D1] = [[Q, N], [Nᵀ, R]]``.

    Without N the factor is block diagonal, ``C1 = [L_Q; 0]``, ``D1 = [0; L_R]``, so that
    ``D1ᵀC1 = 0`` exactly (no cross term appears that the data do not have).
    """
    Q = as_matrix(Q, "Q", (n, n), hint="Q is n × n (n = rows of A)")
    R = as_matrix(R, "R", (nu, nu), hint="R is n_u × n_u (n_u = columns of B)")
    if N is None:
        Lq, Lr = psd_factor(Q, "Q"), psd_factor(R, "R")
        C1 = np.vstack([Lq, np.zeros((Lr.shape[0], n))])
        D1 = np.vstack([np.zeros((Lq.shape[0], nu)), Lr])
    else:
        N = as_matrix(N, "N", (n, nu), hint="N is n × n_u (the cross weight 2x'Nu)")
        L = psd_factor(np.block([[Q, N], [N.T, R]]), "[[Q, N], [Nᵀ, R]]")
        C1, D1 = L[:, :n], L[:, n:]
    if C1.shape[0] == 0:
        raise DimensionError("weights Q and R are both zero: there is no cost to minimize")
    return C1, D1


def noise_factor(G, QN, RN, NN=None, *, n: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """``(B1, D2)`` with ``[B1; D2][B1; D2]ᵀ = [[G QN Gᵀ, G NN], [NNᵀGᵀ, RN]]``.

    ``G`` defaults to the identity (noise on every state). Without NN the factor is block
    diagonal, so that ``B1D2ᵀ = 0`` exactly.
    """
    G = np.eye(n) if G is None else as_matrix(G, "G", (n, None), hint="G is n × (noise size)")
    ng = G.shape[1]
    QN = as_matrix(QN, "QN", (ng, ng), hint="QN is the covariance of the process noise w")
    RN = as_matrix(RN, "RN", (ny, ny), hint="RN is n_y × n_y (n_y = rows of C)")
    if NN is None:
        Lq, Lr = psd_factor(QN, "QN"), psd_factor(RN, "RN")
        B1 = np.hstack([G @ Lq.T, np.zeros((n, Lr.shape[0]))])
        D2 = np.hstack([np.zeros((ny, Lq.shape[0])), Lr.T])
    else:
        NN = as_matrix(NN, "NN", (ng, ny), hint="NN = E{w vᵀ} is (noise size) × n_y")
        L = psd_factor(np.block([[QN, NN], [NN.T, RN]]), "[[QN, NN], [NNᵀ, RN]]")
        B1, D2 = G @ L[:, :ng].T, L[:, ng:].T
    if B1.shape[1] == 0:
        raise DimensionError("noise covariances QN and RN are both zero: there is no disturbance")
    return B1, D2
