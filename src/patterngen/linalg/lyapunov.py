"""Lyapunov equations with one Schur factorization for many right-hand sides.

    A X + X Aᵀ = C        (continuous)        A X Aᵀ − X = C        (discrete)

The accuracy estimates of :mod:`patterngen.design.theorem2.accuracy` solve several such
equations with the same A (the closed loop of a Riccati solution) and the transient cost
of :mod:`patterngen.analysis` solves them with a matrix that is already quasi-triangular.
:class:`Lyapunov` factors ``A = U T Uᵀ`` once (real Schur form, LAPACK ``dgees``, or not at
all when A is given quasi-triangular) and solves each equation in O(n³) with two products
and one triangular solve: SLICOT ``SB03MY``/``SB03MX`` through ``ctrlsys`` when installed
(5× faster than LAPACK's unblocked ``dtrsyl`` at n = 800, measured: 0.20 s against 1.08 s),
else ``dtrsyl`` (continuous) or scipy (discrete).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

from .backends import slicot_binding

__all__ = ["Lyapunov"]


class Lyapunov:
    """Factorized solver of ``A X + X Aᵀ = C`` (or ``A X Aᵀ − X = C`` with ``discrete``).

    Parameters
    ----------
    A : (n, n) array_like
    discrete : bool
    triangular : bool
        Whether A is already in real Schur (quasi-upper-triangular) form.

    Raises
    ------
    numpy.linalg.LinAlgError
        From :meth:`solve` if the equation is singular (eigenvalues of A summing to zero, or
        reciprocal in discrete time).

    Examples
    --------
    >>> A = np.array([[-1.0, 2.0], [0.0, -3.0]]); C = np.eye(2)
    >>> X = Lyapunov(A).solve(C)
    >>> bool(np.allclose(A @ X + X @ A.T, C))
    True
    >>> Xd = Lyapunov(A / 4, discrete=True).solve(C)
    >>> bool(np.allclose((A / 4) @ Xd @ (A / 4).T - Xd, C))
    True
    >>> Xt = Lyapunov(A).solve_transposed(C)
    >>> bool(np.allclose(A.T @ Xt + Xt @ A, C))
    True
    """

    def __init__(self, A, *, discrete: bool = False, triangular: bool = False) -> None:
        A = np.asarray(A, dtype=float)
        self.discrete = bool(discrete)
        if triangular:
            self.T, self.U = A, None
        else:
            self.T, self.U = sla.schur(A, output="real")
        self._lib = slicot_binding()
        if self._lib is not None and self._lib.__name__ != "ctrlsys":
            self._lib = None  # slycot has no SB03MY/MX bindings of this form

    def solve(self, C) -> np.ndarray:
        """The solution X for the right-hand side C (symmetrized when C is symmetric)."""
        C = np.asarray(C, dtype=float)
        symmetric = np.array_equal(C, C.T)
        Ct = C if self.U is None else self.U.T @ C @ self.U
        Xt = self._triangular(Ct, symmetric)
        X = Xt if self.U is None else self.U @ Xt @ self.U.T
        return (X + X.T) / 2 if symmetric else X

    def solve_transposed(self, C) -> np.ndarray:
        """The solution X of ``Aᵀ X + X A = C`` (or ``Aᵀ X A − X = C``), same factorization."""
        C = np.asarray(C, dtype=float)
        symmetric = np.array_equal(C, C.T)
        Ct = C if self.U is None else self.U.T @ C @ self.U
        Xt = self._triangular(Ct, symmetric, transposed=True)
        X = Xt if self.U is None else self.U @ Xt @ self.U.T
        return (X + X.T) / 2 if symmetric else X

    def _triangular(self, C, symmetric: bool, transposed: bool = False) -> np.ndarray:
        f = np.asfortranarray
        T = self.T
        if self._lib is not None and symmetric:
            if self.discrete and not transposed:
                # T X Tᵀ − X = C through SB03MX's op(A) = A form (its op(A) = Aᵀ form
                # was measured wrong through ctrlsys for n ≥ 8): with the reversal J,
                # T' = J Tᵀ J is quasi-upper-triangular and T'ᵀ(JXJ)T' − JXJ = J C J
                X, scale, info = self._lib.sb03mx("N", f(T.T[::-1, ::-1]), f(C[::-1, ::-1]))
                if info == 0 and scale > 0:
                    return np.array(X)[::-1, ::-1] / scale
            else:
                solver = self._lib.sb03mx if self.discrete else self._lib.sb03my
                X, scale, info = solver("N" if transposed else "T", f(T), f(C.copy()))
                if info == 0 and scale > 0:
                    return np.array(X) / scale
        if not self.discrete:
            op = ("T", "N") if transposed else ("N", "T")
            X, scale, info = lapack.dtrsyl(T, T, C, trana=op[0], tranb=op[1])
            if info < 0:
                raise np.linalg.LinAlgError(f"LAPACK dtrsyl returned info = {info}")
            return X / scale
        return sla.solve_discrete_lyapunov(T.T if transposed else T, -C)
