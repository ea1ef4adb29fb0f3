"""Sylvester equations ``M X − X Λ = R`` with a large ``M`` and a small pattern matrix ``Λ``.

Every Sylvester equation of the theory has this shape: the regulator equation (9) closed
by a state feedback, ``(A + B2 K) X − X Λ = −B2 Ũ``, and the dual regulator equation (25)
closed by an output injection, ``Y (A + F C2) − Λ Y = Ṽ C2`` (SPEC-NOTES §3), whose
transpose is ``(A + F C2)ᵀ Yᵀ − Yᵀ Λᵀ = C2ᵀ Ṽᵀ``. ``M`` is Hurwitz there and Λ has no
stable eigenvalue (Assumption 1), so the spectra are disjoint and the solution unique.

With the complex Schur form ``Λ = W T Wᴴ`` (r × r, cheap) the equation becomes
``M X̂ − X̂ T = R W`` with ``X̂ = X W``, which is solved column by column,

    (M − t_kk I) X̂_k = (R W)_k + Σ_{j<k} t_jk X̂_j,

with one LU factorization of ``M − t_kk I`` per distinct eigenvalue of Λ (the LU of a
conjugate shift is the conjugate LU). The cost is O(r n³) once and O(r² n²) per right-hand
side; no r·n × r·n Kronecker matrix is ever formed, and memory is O(n²).

References
----------
R. H. Bartels and G. W. Stewart, "Solution of the matrix equation AX + XB = C",
Comm. ACM 15(9), 1972. doi:10.1145/361573.361582
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

__all__ = ["PatternSylvester"]


class PatternSylvester:
    """Factorized solver of ``M X − X Λ = R`` for many right-hand sides ``R``.

    Parameters
    ----------
    M : (n, n) array_like
        The large matrix; real.
    Lam : (r, r) array_like
        The pattern matrix Λ; real.
    min_rcond : float, optional
        Smallest acceptable reciprocal condition number of ``M − λ I`` for the eigenvalues
        λ of Λ; below it the spectra are treated as overlapping.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``M − λ I`` is numerically singular for an eigenvalue λ of Λ.

    Examples
    --------
    >>> M = np.array([[-1.0, 2.0], [0.0, -3.0]]); Lam = np.array([[0.0, 1.0], [-1.0, 0.0]])
    >>> R = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> X = PatternSylvester(M, Lam).solve(R)
    >>> bool(np.allclose(M @ X - X @ Lam, R))
    True
    """

    def __init__(self, M: np.ndarray, Lam: np.ndarray, *, min_rcond: float = 1e-13) -> None:
        self.M = np.asarray(M, dtype=float)
        self.Lam = np.asarray(Lam, dtype=float)
        self._min_rcond = min_rcond
        self._anorm = np.linalg.norm(self.M, 1)
        self._tol = 8 * np.finfo(float).eps * max(1.0, float(np.linalg.norm(self.Lam, 1)))
        self._factors: list[tuple[complex, np.ndarray, np.ndarray]] = []
        self._T, self._W, self._factor_of = self._schur(self.Lam)

    def _schur(self, Lam):
        """Λ = W T Wᴴ (complex Schur) and the factorization of M − t_kk I for each k."""
        T, W = sla.schur(np.asarray(Lam, dtype=float).astype(complex), output="complex")
        return T, W, [self._factor(complex(t)) for t in np.diag(T)]

    def _factor(self, t: complex):
        for s, lu, piv in self._factors:
            if abs(t - s) <= self._tol:
                return lu, piv
            if abs(t - s.conjugate()) <= self._tol:  # LU(M − s̄ I) = conj(LU(M − s I)), M real
                return lu.conj(), piv
        eye = np.eye(self.M.shape[0])
        shifted = self.M - t.real * eye if t.imag == 0.0 else self.M - t * eye
        with warnings.catch_warnings():  # singularity is reported below via rcond
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            lu, piv = sla.lu_factor(shifted, check_finite=False)
        gecon = lapack.zgecon if np.iscomplexobj(lu) else lapack.dgecon
        rcond, _ = gecon(lu, self._anorm + abs(t), norm="1")
        if not rcond > self._min_rcond:
            raise np.linalg.LinAlgError(
                f"M − λI is singular for the eigenvalue λ = {t:.6g} of Λ "
                f"(rcond = {rcond:.2e}): the spectra of M and Λ overlap"
            )
        self._factors.append((t, lu, piv))
        return lu, piv

    def solve(self, R: np.ndarray) -> np.ndarray:
        """Solve ``M X − X Λ = R``.

        Parameters
        ----------
        R : (n, r) or (n, r, m) array_like
            One right-hand side, or a stack of ``m`` of them along the last axis.

        Returns
        -------
        X : ndarray of the same shape as ``R``
            Real when ``M``, Λ and ``R`` are real.
        """
        return self._solve(R)

    def solve_transposed(self, R: np.ndarray, Lam=None) -> np.ndarray:
        """Solve ``Mᵀ X − X L = R`` for ``L = Λ`` or another L with the same eigenvalues
        (e.g. Λᵀ), with the same factorizations (``(M − λI)ᵀ = Mᵀ − λI``): the adjoint
        equation of an accuracy estimate costs no new LU factorization.

        Examples
        --------
        >>> M = np.array([[-1.0, 2.0], [0.0, -3.0]]); Lam = np.array([[0.0, 2.0], [-1.0, 0.0]])
        >>> S = PatternSylvester(M, Lam)
        >>> X = S.solve_transposed(np.eye(2), Lam.T)
        >>> bool(np.allclose(M.T @ X - X @ Lam.T, np.eye(2)))
        True
        """
        schur = (self._T, self._W, self._factor_of) if Lam is None else self._schur(Lam)
        return self._solve(R, trans=1, schur=schur)

    def _solve(self, R, trans: int = 0, schur=None) -> np.ndarray:
        T, W, factor_of = (self._T, self._W, self._factor_of) if schur is None else schur
        R = np.asarray(R)
        stacked = R.ndim == 3
        Rs = R if stacked else R[:, :, None]
        n, r, m = Rs.shape
        Rhat = np.einsum("nim,ik->nkm", Rs, W)  # R W
        Xhat = np.empty((n, r, m), dtype=complex)
        for k in range(r):
            rhs = Rhat[:, k, :]
            if k:
                rhs = rhs + np.einsum("njm,j->nm", Xhat[:, :k, :], T[:k, k])
            lu, piv = factor_of[k]
            Xhat[:, k, :] = sla.lu_solve((lu, piv), rhs, trans=trans, check_finite=False)
        X = np.einsum("nkm,ik->nim", Xhat, W.conj())  # X = X̂ Wᴴ
        if not np.iscomplexobj(R):
            X = X.real
        return X if stacked else X[:, :, 0]
