"""Continuous-time algebraic Riccati equations, solved and then checked.

We solve the control-type CARE

    Aᵀ P + P A − (P B + S) R⁻¹ (Bᵀ P + Sᵀ) + Q = 0                       (CARE)

for its stabilizing solution. Both Riccati equations (47) of Theorem 2 have this form:
the LQR one with ``(A, B2, C1ᵀC1)`` and the Kalman one, by duality, with
``(Aᵀ, C2ᵀ, B1B1ᵀ)``. Whatever back end produced ``P``, :func:`care` returns it only after
checking the relative residual, the symmetry and the stability of ``A − B R⁻¹(BᵀP + Sᵀ)``.

Sign convention: the returned gain is ``K = −R⁻¹(BᵀP + Sᵀ)``, for ``u = +K x`` as in the
paper (python-control's ``lqr`` returns ``−K``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._arrays import frozen
from ..errors import RiccatiError, RiccatiFallbackWarning
from . import care_backends

__all__ = ["BACKENDS", "CareSolution", "care", "care_residual", "choose_backend", "refine"]

BACKENDS = ("scipy", "slicot", "sign")
#: ``auto`` uses SLICOT whenever a binding is installed; without one, scipy below this size
#: and the sign function above. Measured on the benchmark machine (one BLAS thread, the
#: oscillator chain; benchmarks/RESULTS.md and the note in choose_backend).
AUTO_SCIPY_BELOW = 60


@dataclass(frozen=True)
class CareSolution:
    """A verified stabilizing solution of (CARE).

    Attributes
    ----------
    P : (n, n) ndarray
        The stabilizing solution, symmetric.
    K : (m, n) ndarray
        The gain ``−R⁻¹(BᵀP + Sᵀ)`` (paper's convention ``u = +K x``).
    residual : float
        Relative Frobenius residual of (CARE).
    closed_loop_eigenvalues : (n,) ndarray
        The eigenvalues of ``A + B K``, all with negative real part.
    backend : str
        The back end that produced ``P``.
    """

    P: np.ndarray
    K: np.ndarray
    residual: float
    closed_loop_eigenvalues: np.ndarray
    backend: str


def care_residual(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    P: np.ndarray,
    R: np.ndarray | None = None,
    S: np.ndarray | None = None,
) -> float:
    """Relative Frobenius residual of (CARE) at ``P``.

    The residual is divided by ``‖AᵀP‖ + ‖PA‖ + ‖(PB+S)R⁻¹(BᵀP+Sᵀ)‖ + ‖Q‖``, the size of
    the rounding errors made in evaluating it.

    Examples
    --------
    >>> A = np.array([[0.0]]); B = np.array([[1.0]]); Q = np.array([[1.0]])
    >>> care_residual(A, B, Q, np.array([[1.0]]))
    0.0
    """
    PBS = P @ B if S is None else P @ B + S
    Rinv_term = PBS @ (PBS.T if R is None else np.linalg.solve(R, PBS.T))
    AtP = A.T @ P
    res = AtP + AtP.T - Rinv_term + Q
    scale = 2 * np.linalg.norm(AtP) + np.linalg.norm(Rinv_term) + np.linalg.norm(Q)
    return float(np.linalg.norm(res) / scale) if scale > 0 else float(np.linalg.norm(res))


def choose_backend(n: int) -> str:
    """The automatic back end for an n-state CARE.

    SLICOT SB02MD (a Hamiltonian Schur method) was faster than scipy's QZ at every size
    measured, n = 10 … 800 (1.9× at n = 10, 8.4× at n = 800), and faster than the sign
    function from n = 400 up (50 s against 90 s at n = 1600). The sign function is faster
    below n ≈ 300, by at most a few milliseconds up to n = 100, which does not buy the
    weaker accuracy of an iteration on an ill-conditioned problem; it is the choice only
    when no SLICOT binding is installed and n ≥ ``AUTO_SCIPY_BELOW``.
    """
    if "slicot" in care_backends.available():
        return "slicot"
    return "scipy" if n < AUTO_SCIPY_BELOW else "sign"


def care(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray | None = None,
    S: np.ndarray | None = None,
    *,
    backend: str = "auto",
    rtol: float = 1e-9,
    name: str = "CARE",
) -> CareSolution:
    """Solve (CARE) for its stabilizing solution and verify it.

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
    backend : {"auto", "scipy", "slicot", "sign"}
        ``"scipy"``: :func:`scipy.linalg.solve_continuous_are`; ``"slicot"``: SLICOT SB02MD
        (needs ``ctrlsys`` or ``slycot``); ``"sign"``: matrix-sign-function Newton. See
        :mod:`patterngen.linalg.care_backends`. ``"auto"`` picks by size
        (:func:`choose_backend`). Whatever the back end, the answer is refined by
        Newton–Kleinman when its residual is above 1e-13 and then checked; a fast back
        end that fails falls back to scipy with a :class:`RiccatiFallbackWarning`.
    rtol : float
        Largest accepted relative residual (see :func:`care_residual`).
    name : str
        Name of the equation in error messages, e.g. ``"Riccati equation for 𝒫 (47)"``.

    Returns
    -------
    CareSolution

    Notes
    -----
    Stability of ``A + BK`` is certified by its computed eigenvalues. For a nearly
    unstabilizable pair the gain is huge (‖K‖ ≫ ‖A‖) and that eigenproblem is itself
    ill-conditioned; the certificate is then only as reliable as LAPACK's eigenvalues
    (Bauer–Fike), and a design should be checked with ``verify="full"``.

    Raises
    ------
    RiccatiError
        If no back end produces a solution that passes the checks (residual above
        ``rtol``, or ``A + B K`` not Hurwitz, which happens when ``(A, B)`` is not
        stabilizable or ``(Q, A)`` has an unobservable mode on the imaginary axis).

    Examples
    --------
    >>> sol = care(np.array([[1.0]]), np.array([[1.0]]), np.array([[0.0]]))
    >>> round(float(sol.P[0, 0]), 12), round(float(sol.K[0, 0]), 12)
    (2.0, -2.0)
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    Q = np.asarray(Q, dtype=float)
    chosen = choose_backend(A.shape[0]) if backend == "auto" else backend
    if chosen not in BACKENDS:
        raise ValueError(
            f"unknown Riccati backend {backend!r}; choose one of {('auto', *BACKENDS)}"
        )
    try:
        P = care_backends.solve(chosen, A, B, Q, R, S)
        return _verified(A, B, Q, R, S, refine(A, B, Q, R, S, P), chosen, rtol, name)
    except (RiccatiError, np.linalg.LinAlgError, ValueError, ImportError) as e:
        if chosen == "scipy":
            if isinstance(e, RiccatiError):
                raise
            raise RiccatiError(f"{name}: scipy's solver failed: {e}") from e
        warnings.warn(
            f"{name}: the {chosen} Riccati back end failed ({e}); falling back to scipy",
            RiccatiFallbackWarning,
            stacklevel=2,
        )
        return care(A, B, Q, R, S, backend="scipy", rtol=rtol, name=name)


def refine(A, B, Q, R, S, P, *, steps: int = 2, target: float = 1e-13) -> np.ndarray:
    """Newton–Kleinman refinement: ``(A + BK)ᵀP⁺ + P⁺(A + BK) + Q + KᵀRK + SK + KᵀSᵀ = 0``.

    Each step costs one Lyapunov solve and, from a stabilizing ``P``, converges
    quadratically (Kleinman, IEEE TAC 13(1), 1968, doi:10.1109/TAC.1968.1098829). A step is
    kept only if it lowers the residual, so refinement can never make ``P`` worse.
    """
    if not np.all(np.isfinite(P)):
        return P
    best, best_res = P, care_residual(A, B, Q, P, R, S)
    for _ in range(steps):
        if best_res <= target:
            break
        PBS = best @ B if S is None else best @ B + S
        K = -(PBS.T if R is None else np.linalg.solve(R, PBS.T))
        Ak = A + B @ K
        rhs = Q + K.T @ (K if R is None else R @ K)
        if S is not None:
            rhs = rhs + S @ K + K.T @ S.T
        try:
            with warnings.catch_warnings():
                # scipy perturbs a singular Lyapunov operator (A + BK not stabilizing: a
                # candidate that verification rejects anyway) and says so; the step is
                # judged by its residual below, and the result by _verified.
                warnings.filterwarnings("ignore", "Input .* eigenvalue pair", RuntimeWarning)
                Pn = sla.solve_continuous_lyapunov(Ak.T, -rhs)
        except (np.linalg.LinAlgError, ValueError):
            break
        Pn = (Pn + Pn.T) / 2
        res = care_residual(A, B, Q, Pn, R, S)
        if not res < best_res:
            break
        best, best_res = Pn, res
    return best


def _verified(A, B, Q, R, S, P, backend, rtol, name) -> CareSolution:
    if not np.all(np.isfinite(P)):
        raise RiccatiError(f"{name}: the {backend} back end returned a non-finite solution")
    asym = np.linalg.norm(P - P.T) / max(np.linalg.norm(P), np.finfo(float).tiny)
    if asym > 1e-8:
        raise RiccatiError(f"{name}: the {backend} solution is not symmetric ({asym:.1e})")
    P = (P + P.T) / 2
    res = care_residual(A, B, Q, P, R, S)
    if not res <= rtol:
        raise RiccatiError(
            f"{name}: relative residual {res:.2e} of the {backend} solution exceeds {rtol:.0e}"
        )
    PBS = P @ B if S is None else P @ B + S
    K = -(PBS.T if R is None else np.linalg.solve(R, PBS.T))
    eigs = np.linalg.eigvals(A + B @ K)
    worst = eigs[np.argmax(eigs.real)] if eigs.size else None
    if worst is not None and not worst.real < 0:
        raise RiccatiError(
            f"{name}: the {backend} solution is not stabilizing: A + BK has "
            f"the eigenvalue {worst:.6g}; is (A, B) stabilizable and "
            f"(Q, A) free of unobservable imaginary-axis modes?"
        )
    return CareSolution(frozen(P), frozen(K), res, frozen(eigs), backend)
