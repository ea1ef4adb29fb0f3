"""Uncontrollable and unobservable modes by an orthogonal staircase reduction.

The Hautus (PBH) test evaluated at computed eigenvalues is unreliable when ``A`` has
defective eigenvalues (they split by about sqrt(eps), SPEC-NOTES §4). We therefore
reduce ``(A, B)`` to the controllability staircase form with orthogonal transformations,
as SLICOT's AB01OD does, and read the uncontrollable modes off the trailing block:

    Zᵀ A Z = [[A_c, A_12], [0, A_uc]],   Zᵀ B = [[B_c], [0]].

References
----------
P. Van Dooren, "The generalized eigenstructure problem in linear system theory",
IEEE TAC 26(1), 1981. doi:10.1109/TAC.1981.1102559
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

__all__ = ["Mode", "UnstableSubspaces", "uncontrollable_modes", "unobservable_modes"]


@dataclass(frozen=True)
class Mode:
    """An eigenvalue ``value`` of A with a left (or right) eigenvector ``vector``."""

    value: complex
    vector: np.ndarray


def _default_tol(A: np.ndarray, B: np.ndarray) -> float:
    scale = max(np.linalg.norm(A, 1), np.linalg.norm(B, 1), np.finfo(float).tiny)
    return 100.0 * max(A.shape[0], B.shape[1], 1) * np.finfo(float).eps * scale


def uncontrollable_modes(A: np.ndarray, B: np.ndarray, *, tol: float | None = None) -> list[Mode]:
    """Return the uncontrollable modes of ``(A, B)`` with left eigenvectors.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    tol : float, optional
        Rank threshold of the staircase steps; default ``100 max(n, m) eps ‖[A B]‖₁``.

    Returns
    -------
    list of Mode
        Each ``Mode(λ, ℓ)`` satisfies ``ℓᴴA = λℓᴴ`` and ``ℓᴴB = 0`` (to rounding).

    Examples
    --------
    >>> [m.value for m in uncontrollable_modes([[1.0, 0.0], [0.0, -2.0]], [[1.0], [0.0]])]
    [(-2+0j)]
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n = A.shape[0]
    if tol is None:
        tol = _default_tol(A, B)
    At = A.copy()
    Z = np.eye(n)
    block = B.copy()
    start = 0
    while start < n:
        U, s, _ = sla.svd(block, full_matrices=True)
        rho = int(np.sum(s > tol))
        if rho == 0:
            break
        At[start:, :] = U.T @ At[start:, :]
        At[:, start:] = At[:, start:] @ U
        Z[:, start:] = Z[:, start:] @ U
        block = At[start + rho :, start : start + rho]
        start += rho
    if start == n:
        return []
    Auc = At[start:, start:]
    values, left = sla.eig(Auc, left=True, right=False)
    vectors = Z[:, start:] @ left
    return [
        Mode(complex(v), vectors[:, k] / np.linalg.norm(vectors[:, k]))
        for k, v in enumerate(values)
    ]


def unobservable_modes(C: np.ndarray, A: np.ndarray, *, tol: float | None = None) -> list[Mode]:
    """Return the unobservable modes of ``(C, A)`` with right eigenvectors (``Cv = 0``).

    Examples
    --------
    >>> [m.value for m in unobservable_modes([[1.0, 0.0]], [[1.0, 0.0], [0.0, 3.0]])]
    [(3+0j)]
    """
    modes = uncontrollable_modes(np.asarray(A, float).T, np.asarray(C, float).T, tol=tol)
    # ℓᴴAᵀ = λℓᴴ with A real gives A ℓ̄ = λ ℓ̄ and C ℓ̄ = 0.
    return [Mode(m.value, m.vector.conj()) for m in modes]


class UnstableSubspaces:
    """The invariant subspaces of A for its not-stable eigenvalues, from one real Schur form.

    ``A Q_r = Q_r S_r`` (right) and ``L A = S_l L`` (left, ``L = Q_lᵀ``) for the k
    eigenvalues that are not stable by a margin ``margin = 1e-6 · max(1, ‖A‖₁)`` (slower
    modes are numerically marginal, and a split Jordan block stays on one side): in
    continuous time ``Re λ ≥ −margin`` (the closed right half-plane), in discrete time
    (``discrete=True``) ``|λ| ≥ 1 − margin`` (not inside the unit circle). The Hautus
    test then only runs on the k × k blocks: (A, B) is stabilizable iff (S_l, L B) is
    controllable, and (C, A) is detectable iff (C Q_r, S_r) is observable. Cost: one Schur
    decomposition of A and two reorderings, shared by every pair with the same A.

    Examples
    --------
    >>> sub = UnstableSubspaces(np.array([[1.0, 0.0], [0.0, -2.0]]))
    >>> [m.value for m in sub.uncontrollable(np.array([[0.0], [1.0]]))]
    [(1+0j)]
    >>> sub = UnstableSubspaces(np.array([[0.5, 0.0], [0.0, -2.0]]), discrete=True)
    >>> [m.value for m in sub.uncontrollable(np.array([[1.0], [0.0]]))]
    [(-2+0j)]
    """

    def __init__(self, A: np.ndarray, *, discrete: bool = False) -> None:
        A = np.asarray(A, dtype=float)
        self.discrete = discrete
        self.margin = 1e-6 * max(1.0, float(np.linalg.norm(A, 1)))
        T, Q = sla.schur(A, output="real")
        eigs = _quasi_triangular_eigenvalues(T)
        if discrete:
            unstable = np.abs(eigs) >= 1.0 - self.margin
        else:
            unstable = eigs.real >= -self.margin
        self.k = int(np.sum(unstable))
        n = A.shape[0]
        if self.k == 0:
            self._right = self._left = (np.zeros((0, 0)), np.zeros((n, 0)))
            return
        Tr, Qr, *_ = lapack.dtrsen(unstable.astype(np.int32), T, Q, job="N")
        Tl, Ql, *_ = lapack.dtrsen((~unstable).astype(np.int32), T, Q, job="N")
        k = self.k
        self._right = (Tr[:k, :k], Qr[:, :k])
        self._left = (Tl[n - k :, n - k :], Ql[:, n - k :])

    def uncontrollable(self, B: np.ndarray) -> list[Mode]:
        """Unstable uncontrollable modes of ``(A, B)``, with left eigenvectors."""
        S, Qu = self._left
        if self.k == 0:
            return []
        modes = uncontrollable_modes(S, Qu.T @ np.asarray(B, dtype=float))
        return [Mode(m.value, Qu @ m.vector) for m in modes]

    def unobservable(self, C: np.ndarray) -> list[Mode]:
        """Unstable unobservable modes of ``(C, A)``, with right eigenvectors."""
        S, Qu = self._right
        if self.k == 0:
            return []
        modes = unobservable_modes(np.asarray(C, dtype=float) @ Qu, S)
        return [Mode(m.value, Qu @ m.vector) for m in modes]


def _quasi_triangular_eigenvalues(T: np.ndarray) -> np.ndarray:
    """Eigenvalues of a real Schur form: its 1×1 blocks and the pairs of its 2×2 blocks."""
    d = np.diag(T).astype(complex)
    sub = np.diag(T, -1)
    for i in np.flatnonzero(sub != 0.0):  # block [[a, b], [c, d]] at (i, i)
        a, b, c, e = T[i, i], T[i, i + 1], T[i + 1, i], T[i + 1, i + 1]
        mean, root = (a + e) / 2, np.sqrt(complex(((a - e) / 2) ** 2 + b * c))
        d[i], d[i + 1] = mean + root, mean - root
    return d
