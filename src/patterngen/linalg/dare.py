"""Discrete-time algebraic Riccati equations with a cross term, solved and then checked.

We solve the control-type DARE

    AᵀPA − P − (AᵀPB + S)(R + BᵀPB)⁻¹(BᵀPA + Sᵀ) + Q = 0                  (DARE)

for its stabilizing solution. Both Riccati equations of the discrete Theorem 2
(:mod:`patterngen.design.discrete`) have this form: the LQR one with ``(A, B2, C1ᵀC1, R_u,
C1ᵀD1)`` and the Kalman one, by duality, with ``(Aᵀ, C2ᵀ, B1B1ᵀ, R_y, B1D2ᵀ)``. Whatever
back end produced ``P``, :func:`dare` returns it only after checking the relative residual,
the symmetry and the Schur stability of ``A + BK`` (every eigenvalue inside the unit
circle). This module mirrors :mod:`patterngen.linalg.riccati` (the continuous CARE).

Sign convention: the returned gain is ``K = −(R + BᵀPB)⁻¹(BᵀPA + Sᵀ)``, for ``u = +K x``
as in the paper (python-control's ``dlqr`` returns ``−K``).

Back ends: ``slicot`` is SLICOT ``SB02OD`` (generalized Schur method on the extended
symplectic pencil, with the cross term, through the BSD-3 ``ctrlsys`` binding); ``scipy``
is :func:`scipy.linalg.solve_discrete_are` (also the extended pencil, with balancing).
``auto`` takes SLICOT when a binding is installed. Either answer is refined by Hewer's
Newton iteration when its residual is above ``REFINE_ABOVE`` = 1e-11 — not at 1e-13 as the
CARE is (:func:`patterngen.linalg.riccati.refine`): on a sampled plant (cond(𝒬) ≈ 1e5) a
Hewer step from SB02OD's answer (residual 1.7e-13, error 2e-12) lowered the residual to
7.8e-14 but moved 𝒬 by 4.4e-8, in a direction the residual does not see, and the design's
cost with it (against SB10ED: 4.4e-8 with the step, 5e-11 without). Over 150 random
discrete plants, no design's agreement with SB10ED got worse with the higher threshold.

References
----------
G. A. Hewer, "An iterative technique for the computation of the steady state gains for
the discrete optimal regulator", IEEE TAC 16(4), 1971. doi:10.1109/TAC.1971.1099755
T. Pappas, A. J. Laub, N. R. Sandell, "On the numerical solution of the discrete-time
algebraic Riccati equation", IEEE TAC 25(4), 1980. doi:10.1109/TAC.1980.1102434
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from threadpoolctl import threadpool_limits

from .._arrays import frozen
from ..errors import RiccatiError, RiccatiFallbackWarning
from .care_backends import slicot_binding

__all__ = ["DARE_BACKENDS", "REFINE_ABOVE", "DareSolution", "dare", "dare_residual", "refine_dare"]

DARE_BACKENDS = ("scipy", "slicot")
#: Residual above which a back end's answer is refined by Hewer's iteration (module doc).
REFINE_ABOVE = 1e-11


@dataclass(frozen=True)
class DareSolution:
    """A verified stabilizing solution of (DARE).

    Attributes
    ----------
    P : (n, n) ndarray
        The stabilizing solution, symmetric.
    K : (m, n) ndarray
        The gain ``−(R + BᵀPB)⁻¹(BᵀPA + Sᵀ)`` (paper's convention ``u = +K x``).
    R_tilde : (m, m) ndarray
        ``R + BᵀPB``, the weight of the completion of squares (positive definite).
    residual : float
        Relative Frobenius residual of (DARE) (:func:`dare_residual`).
    closed_loop_eigenvalues : (n,) ndarray
        The eigenvalues of ``A + B K``, all inside the unit circle.
    backend : str
        The back end that produced ``P``.
    """

    P: np.ndarray
    K: np.ndarray
    R_tilde: np.ndarray
    residual: float
    closed_loop_eigenvalues: np.ndarray
    backend: str


def _parts(A, B, Q, P, R, S):
    """``(AᵀPB + S, R + BᵀPB)``."""
    G = A.T @ P @ B if S is None else A.T @ P @ B + S
    Rt = B.T @ P @ B + (np.eye(B.shape[1]) if R is None else R)
    return G, (Rt + Rt.T) / 2


def dare_residual(A, B, Q, P, R=None, S=None) -> float:
    """Relative Frobenius residual of (DARE) at ``P``.

    Divided by ``‖AᵀPA‖ + ‖P‖ + ‖(AᵀPB + S)(R + BᵀPB)⁻¹(BᵀPA + Sᵀ)‖ + ‖Q‖``, the size of
    the rounding errors made in evaluating it.

    Examples
    --------
    >>> dare_residual(np.array([[2.0]]), np.eye(1), np.zeros((1, 1)), np.array([[3.0]]))
    0.0
    """
    G, Rt = _parts(A, B, Q, P, R, S)
    term = G @ np.linalg.solve(Rt, G.T)
    AtPA = A.T @ P @ A
    res = AtPA - P - term + Q
    scale = np.linalg.norm(AtPA) + np.linalg.norm(P) + np.linalg.norm(term) + np.linalg.norm(Q)
    return float(np.linalg.norm(res) / scale) if scale > 0 else float(np.linalg.norm(res))


def dare(
    A,
    B,
    Q,
    R=None,
    S=None,
    *,
    backend: str = "auto",
    rtol: float = 1e-9,
    name: str = "DARE",
) -> DareSolution:
    """Solve (DARE) for its stabilizing solution and verify it.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    Q : (n, n) array_like
        Symmetric positive semidefinite state weight.
    R : (m, m) array_like, optional
        Symmetric positive definite input weight; identity when omitted.
    S : (n, m) array_like, optional
        Cross weight; zero when omitted.
    backend : {"auto", "scipy", "slicot"}
        ``"auto"``: SLICOT SB02OD when ``ctrlsys`` (or ``slycot``) is installed, else scipy.
        A SLICOT answer that fails the checks falls back to scipy with a
        :class:`RiccatiFallbackWarning`.
    rtol : float
        Largest accepted relative residual (:func:`dare_residual`).
    name : str
        Name of the equation in error messages.

    Returns
    -------
    DareSolution

    Raises
    ------
    RiccatiError
        If no back end produces a solution that passes the checks (residual above
        ``rtol``, or ``A + BK`` not Schur stable: ``(A, B)`` not stabilizable, or
        ``(Q, A)`` with an unobservable mode on the unit circle).

    Examples
    --------
    >>> sol = dare(np.array([[2.0]]), np.array([[1.0]]), np.array([[0.0]]))
    >>> round(float(sol.P[0, 0]), 12), round(float(sol.K[0, 0]), 12)  # pole 2 → 1/2
    (3.0, -1.5)
    """
    A, B, Q = (np.asarray(M, dtype=float) for M in (A, B, Q))
    R = None if R is None else np.asarray(R, dtype=float)
    S = None if S is None else np.asarray(S, dtype=float)
    chosen = backend
    if backend == "auto":
        chosen = "slicot" if slicot_binding() is not None else "scipy"
    if chosen not in DARE_BACKENDS:
        raise ValueError(
            f"unknown DARE backend {backend!r}; choose one of {('auto', *DARE_BACKENDS)}"
        )
    try:
        with threadpool_limits(limits=1):  # Schur methods: one BLAS thread (riccati.py)
            P = _slicot(A, B, Q, R, S) if chosen == "slicot" else _scipy(A, B, Q, R, S)
        return _verified(A, B, Q, R, S, refine_dare(A, B, Q, R, S, P), chosen, rtol, name)
    except (RiccatiError, np.linalg.LinAlgError, ValueError, ImportError) as e:
        if chosen == "scipy":
            if isinstance(e, RiccatiError):
                raise
            raise RiccatiError(f"{name}: scipy's solver failed: {e}") from e
        warnings.warn(
            f"{name}: the {chosen} DARE back end failed ({e}); falling back to scipy",
            RiccatiFallbackWarning,
            stacklevel=2,
        )
        return dare(A, B, Q, R, S, backend="scipy", rtol=rtol, name=name)


def refine_dare(A, B, Q, R, S, P, *, steps: int = 2, target: float = REFINE_ABOVE) -> np.ndarray:
    """Hewer's Newton step: ``P⁺ = A_Kᵀ P⁺ A_K + Q + KᵀRK + SK + KᵀSᵀ``, ``A_K = A + BK``.

    One Stein (discrete Lyapunov) solve per step; from a stabilizing ``P`` the iteration
    converges quadratically (Hewer 1971). A step is kept only if it lowers the residual.
    """
    if not np.all(np.isfinite(P)):
        return P
    best, best_res = P, dare_residual(A, B, Q, P, R, S)
    Rm = np.eye(B.shape[1]) if R is None else R
    for _ in range(steps):
        if best_res <= target:
            break
        G, Rt = _parts(A, B, Q, best, R, S)
        K = -np.linalg.solve(Rt, G.T)
        Ak = A + B @ K
        rhs = Q + K.T @ Rm @ K
        if S is not None:
            rhs = rhs + S @ K + K.T @ S.T
        try:
            Pn = sla.solve_discrete_lyapunov(Ak.T, (rhs + rhs.T) / 2)
        except (np.linalg.LinAlgError, ValueError):
            break
        Pn = (Pn + Pn.T) / 2
        res = dare_residual(A, B, Q, Pn, R, S)
        if not res < best_res:
            break
        best, best_res = Pn, res
    return best


def _scipy(A, B, Q, R, S):
    Rm = np.eye(B.shape[1]) if R is None else R
    return sla.solve_discrete_are(A, B, Q, Rm, s=S)


def _slicot(A, B, Q, R, S):
    lib = slicot_binding()
    if lib is None:
        raise ImportError("no SLICOT binding installed: pip install ctrlsys")
    n, m = B.shape
    f = np.asfortranarray
    Rm = np.eye(m) if R is None else R
    L = np.zeros((n, m)) if S is None else S
    jobl = "Z" if S is None else "N"
    if lib.__name__ == "ctrlsys":
        out = lib.sb02od("D", "B", "N", "U", jobl, "S", n, m, 0, f(A), f(B), f(Q), f(Rm), f(L), 0.0)
        X, info = out[0], out[-1]
        if info != 0:
            raise np.linalg.LinAlgError(f"SLICOT SB02OD returned info = {info}")
        return np.array(X)
    X, *_ = lib.sb02od(n, m, f(A), f(B), f(Q), f(Rm), "D", p=0, L=f(L), fact="N")  # slycot
    return np.array(X)


def _verified(A, B, Q, R, S, P, backend, rtol, name) -> DareSolution:
    if not np.all(np.isfinite(P)):
        raise RiccatiError(f"{name}: the {backend} back end returned a non-finite solution")
    asym = np.linalg.norm(P - P.T) / max(np.linalg.norm(P), np.finfo(float).tiny)
    if asym > 1e-8:
        raise RiccatiError(f"{name}: the {backend} solution is not symmetric ({asym:.1e})")
    P = (P + P.T) / 2
    res = dare_residual(A, B, Q, P, R, S)
    if not res <= rtol:
        raise RiccatiError(
            f"{name}: relative residual {res:.2e} of the {backend} solution exceeds {rtol:.0e}"
        )
    G, Rt = _parts(A, B, Q, P, R, S)
    K = -np.linalg.solve(Rt, G.T)
    eigs = np.linalg.eigvals(A + B @ K)
    worst = eigs[np.argmax(np.abs(eigs))] if eigs.size else None
    if worst is not None and not abs(worst) < 1:
        raise RiccatiError(
            f"{name}: the {backend} solution is not stabilizing: A + BK has the eigenvalue "
            f"{worst:.6g}, not inside the unit circle; is (A, B) stabilizable and (Q, A) "
            "free of unobservable unit-circle modes?"
        )
    return DareSolution(frozen(P), frozen(K), frozen(Rt), res, frozen(eigs), backend)
