"""Algebraic Riccati equations, continuous and discrete, solved and then checked.

We solve, for their stabilizing solutions, the control-type equations

    Aᵀ P + P A − (P B + S) R⁻¹ (Bᵀ P + Sᵀ) + Q = 0                       (CARE)
    Aᵀ P A − P − (Aᵀ P B + S)(R + BᵀPB)⁻¹(Bᵀ P A + Sᵀ) + Q = 0            (DARE)

Both Riccati equations (47) of Theorem 2 have this form: the LQR one with
``(A, B2, C1ᵀC1, R_u, C1ᵀD1)`` and the Kalman one, by duality, with
``(Aᵀ, C2ᵀ, B1B1ᵀ, R_y, B1D2ᵀ)``; the sampled-data route solves the DAREs. Whatever back
end produced ``P`` (:mod:`.backends`), :func:`care` and :func:`dare` return it only after
refining it (Newton–Kleinman, resp. Hewer) when its residual is above a threshold and
checking the relative residual, the symmetry and the stability of the closed loop
``A + BK`` (Hurwitz, resp. inside the unit circle); a fast back end that fails falls back
to scipy with a :class:`~patterngen.errors.RiccatiFallbackWarning`, never silently. The
two equations differ only in the pieces of :class:`_Equation`.

Sign convention: the returned gain is ``K = −R⁻¹(BᵀP + Sᵀ)`` (CARE) or
``K = −(R + BᵀPB)⁻¹(BᵀPA + Sᵀ)`` (DARE), for ``u = +K x`` as in the paper
(python-control's ``lqr``/``dlqr`` return ``−K``).

Both refinements solve their Lyapunov (Stein) equations by the Schur method
(:class:`~patterngen.linalg.lyapunov.Lyapunov`). scipy's ``solve_discrete_lyapunov``
transforms a Stein equation with n > 10 bilinearly into a continuous one, which loses the
digits of modes near the unit circle: on a sampled plant with cond(𝒫) = 1.8e8 a Hewer step
through it lowered the residual from 1.9e-9 to 1.2e-10 while the error of 𝒫 (against
extended precision, tests/precise.py) grew from 2.5e-8 to 8.7e-5, and the design's cost
went 1.4e-4 wrong; through the Schur method the same step took the error to 4.3e-11. (An
earlier threshold of 1e-11 for the DARE was this solver's symptom.)

References
----------
D. Kleinman, "On an iterative technique for Riccati equation computations", IEEE TAC
13(1), 1968. doi:10.1109/TAC.1968.1098829
G. A. Hewer, "An iterative technique for the computation of the steady state gains for
the discrete optimal regulator", IEEE TAC 16(4), 1971. doi:10.1109/TAC.1971.1099755
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._arrays import frozen
from ..errors import RiccatiError, RiccatiFallbackWarning
from . import backends
from .lyapunov import Lyapunov

__all__ = [
    "AUTO_SCIPY_BELOW",
    "BACKENDS",
    "DARE_BACKENDS",
    "REFINE_ABOVE",
    "CareSolution",
    "DareSolution",
    "RiccatiSolution",
    "care",
    "care_residual",
    "choose_backend",
    "dare",
    "dare_residual",
    "refine",
    "refine_dare",
]

BACKENDS = ("scipy", "slicot", "sign")
DARE_BACKENDS = ("scipy", "slicot")
#: ``auto`` uses SLICOT whenever a binding is installed; without one, scipy below this size
#: and the sign function above (CARE). Measured on the benchmark machine (one BLAS thread,
#: the oscillator chain; benchmarks/RESULTS.md and the note in choose_backend).
AUTO_SCIPY_BELOW = 60
#: Residual above which a back end's answer is refined (Newton–Kleinman, resp. Hewer).
REFINE_ABOVE = 1e-13


@dataclass(frozen=True)
class RiccatiSolution:
    """A verified stabilizing solution of (CARE) or (DARE).

    Attributes
    ----------
    P : (n, n) ndarray
        The stabilizing solution, symmetric.
    K : (m, n) ndarray
        The gain (paper's convention ``u = +K x``; module docstring).
    residual : float
        Relative Frobenius residual (:func:`care_residual`, :func:`dare_residual`).
    closed_loop_eigenvalues : (n,) ndarray
        The eigenvalues of ``A + B K``: negative real parts (CARE) or inside the unit
        circle (DARE).
    backend : str
        The back end that produced ``P``.
    R_tilde : (m, m) ndarray or None
        ``R + BᵀPB`` (DARE: the weight of the completion of squares); None for a CARE.
    """

    P: np.ndarray
    K: np.ndarray
    residual: float
    closed_loop_eigenvalues: np.ndarray
    backend: str
    R_tilde: np.ndarray | None = None


#: The names of the 0.1 API: one type serves both equations.
CareSolution = RiccatiSolution
DareSolution = RiccatiSolution


def care_residual(A, B, Q, P, R=None, S=None) -> float:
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
    term = PBS @ (PBS.T if R is None else np.linalg.solve(R, PBS.T))
    AtP = A.T @ P
    res = AtP + AtP.T - term + Q
    scale = 2 * np.linalg.norm(AtP) + np.linalg.norm(term) + np.linalg.norm(Q)
    return float(np.linalg.norm(res) / scale) if scale > 0 else float(np.linalg.norm(res))


def _dare_parts(A, B, P, R, S):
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
    G, Rt = _dare_parts(A, B, P, R, S)
    term = G @ np.linalg.solve(Rt, G.T)
    AtPA = A.T @ P @ A
    res = AtPA - P - term + Q
    scale = np.linalg.norm(AtPA) + np.linalg.norm(P) + np.linalg.norm(term) + np.linalg.norm(Q)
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
    if "slicot" in backends.available():
        return "slicot"
    return "scipy" if n < AUTO_SCIPY_BELOW else "sign"


@dataclass(frozen=True)
class _Equation:
    """What differs between (CARE) and (DARE) in solving and checking them."""

    kind: str  # "Riccati" (the CARE) or "DARE", as messages name them
    names: tuple[str, ...]  # its back ends
    stable: str  # the stability region, for messages

    def solve(self, backend, A, B, Q, R, S):
        if self.kind == "Riccati":
            return backends.solve(backend, A, B, Q, R, S)
        return backends.solve_dare(backend, A, B, Q, R, S)

    def refine(self, A, B, Q, R, S, P):
        return (refine if self.kind == "Riccati" else refine_dare)(A, B, Q, R, S, P)

    def residual(self, A, B, Q, P, R, S) -> float:
        return (care_residual if self.kind == "Riccati" else dare_residual)(A, B, Q, P, R, S)

    def gain(self, A, B, P, R, S):
        """``(K, R_tilde)``."""
        if self.kind == "Riccati":
            PBS = P @ B if S is None else P @ B + S
            return -(PBS.T if R is None else np.linalg.solve(R, PBS.T)), None
        G, Rt = _dare_parts(A, B, P, R, S)
        return -np.linalg.solve(Rt, G.T), Rt

    def unstable(self, eigs):
        """The least stable eigenvalue of ``eigs`` if it is not stable, else None."""
        if not eigs.size:
            return None
        if self.kind == "Riccati":
            worst = eigs[np.argmax(eigs.real)]
            return None if worst.real < 0 else worst
        worst = eigs[np.argmax(np.abs(eigs))]
        return None if abs(worst) < 1 else worst


_CARE = _Equation("Riccati", BACKENDS, "Hurwitz")
_DARE = _Equation("DARE", DARE_BACKENDS, "inside the unit circle")


def care(A, B, Q, R=None, S=None, *, backend="auto", rtol=1e-9, name="CARE") -> RiccatiSolution:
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
        :mod:`patterngen.linalg.backends`. ``"auto"`` picks by size
        (:func:`choose_backend`). Whatever the back end, the answer is refined by
        Newton–Kleinman when its residual is above 1e-13 and then checked; a fast back
        end that fails falls back to scipy with a :class:`RiccatiFallbackWarning`.
    rtol : float
        Largest accepted relative residual (see :func:`care_residual`).
    name : str
        Name of the equation in error messages, e.g. ``"Riccati equation for 𝒫 (47)"``.

    Returns
    -------
    RiccatiSolution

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
    chosen = choose_backend(np.shape(A)[0]) if backend == "auto" else backend
    return _solve(_CARE, A, B, Q, R, S, chosen, backend, rtol, name)


def dare(A, B, Q, R=None, S=None, *, backend="auto", rtol=1e-9, name="DARE") -> RiccatiSolution:
    """Solve (DARE) for its stabilizing solution and verify it.

    Parameters
    ----------
    A, B, Q, R, S
        As for :func:`care`.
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
    RiccatiSolution
        With ``R_tilde = R + BᵀPB``.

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
    chosen = backend
    if backend == "auto":
        chosen = "slicot" if backends.slicot_binding() is not None else "scipy"
    return _solve(_DARE, A, B, Q, R, S, chosen, backend, rtol, name)


def _solve(eq: _Equation, A, B, Q, R, S, chosen, asked, rtol, name) -> RiccatiSolution:
    A, B, Q = (np.asarray(M, dtype=float) for M in (A, B, Q))
    R = None if R is None else np.asarray(R, dtype=float)
    S = None if S is None else np.asarray(S, dtype=float)
    if chosen not in eq.names:
        raise ValueError(
            f"unknown {eq.kind} backend {asked!r}; choose one of {('auto', *eq.names)}"
        )
    try:
        P = eq.solve(chosen, A, B, Q, R, S)
        return _verified(eq, A, B, Q, R, S, eq.refine(A, B, Q, R, S, P), chosen, rtol, name)
    except (RiccatiError, np.linalg.LinAlgError, ValueError, ImportError) as e:
        if chosen == "scipy":
            if isinstance(e, RiccatiError):
                raise
            raise RiccatiError(f"{name}: scipy's solver failed: {e}") from e
        warnings.warn(
            f"{name}: the {chosen} {eq.kind} back end failed ({e}); falling back to scipy",
            RiccatiFallbackWarning,
            stacklevel=3,
        )
        return _solve(eq, A, B, Q, R, S, "scipy", "scipy", rtol, name)


def refine(A, B, Q, R, S, P, *, steps: int = 2, target: float = REFINE_ABOVE) -> np.ndarray:
    """Newton–Kleinman refinement: ``(A + BK)ᵀP⁺ + P⁺(A + BK) + Q + KᵀRK + SK + KᵀSᵀ = 0``.

    Each step costs one Lyapunov solve and, from a stabilizing ``P``, converges
    quadratically (Kleinman 1968). A step is kept only if it lowers the residual, so
    refinement can never make ``P`` worse.
    """
    return _refine(_CARE, A, B, Q, R, S, P, steps, target)


def refine_dare(A, B, Q, R, S, P, *, steps: int = 2, target: float = REFINE_ABOVE):
    """Hewer's Newton step: ``P⁺ = A_Kᵀ P⁺ A_K + Q + KᵀRK + SK + KᵀSᵀ``, ``A_K = A + BK``.

    One Stein (discrete Lyapunov) solve per step; from a stabilizing ``P`` the iteration
    converges quadratically (Hewer 1971). A step is kept only if it lowers the residual.
    """
    return _refine(_DARE, A, B, Q, R, S, P, steps, target)


def _refine(eq: _Equation, A, B, Q, R, S, P, steps, target):
    if not np.all(np.isfinite(P)):
        return P
    best, best_res = P, eq.residual(A, B, Q, P, R, S)
    Rm = np.eye(B.shape[1]) if R is None else R
    for _ in range(steps):
        if best_res <= target:
            break
        K, _ = eq.gain(A, B, best, R, S)
        Ak = A + B @ K
        rhs = Q + K.T @ Rm @ K
        if S is not None:
            rhs = rhs + S @ K + K.T @ S.T
        try:  # (A + BK)ᵀP⁺ + P⁺(A + BK) = −rhs, or its Stein form, by the Schur method
            Pn = Lyapunov(Ak.T, discrete=eq.kind == "DARE").solve(-(rhs + rhs.T) / 2)
        except (np.linalg.LinAlgError, ValueError):
            break
        if not np.all(np.isfinite(Pn)):  # A + BK not stabilizing: a singular equation
            break
        Pn = (Pn + Pn.T) / 2
        res = eq.residual(A, B, Q, Pn, R, S)
        if not res < best_res:
            break
        best, best_res = Pn, res
    return best


def _verified(eq: _Equation, A, B, Q, R, S, P, backend, rtol, name) -> RiccatiSolution:
    if not np.all(np.isfinite(P)):
        raise RiccatiError(f"{name}: the {backend} back end returned a non-finite solution")
    asym = np.linalg.norm(P - P.T) / max(np.linalg.norm(P), np.finfo(float).tiny)
    if asym > 1e-8:
        raise RiccatiError(f"{name}: the {backend} solution is not symmetric ({asym:.1e})")
    P = (P + P.T) / 2
    res = eq.residual(A, B, Q, P, R, S)
    if not res <= rtol:
        raise RiccatiError(
            f"{name}: relative residual {res:.2e} of the {backend} solution exceeds {rtol:.0e}"
        )
    K, Rt = eq.gain(A, B, P, R, S)
    eigs = np.linalg.eigvals(A + B @ K)
    worst = eq.unstable(eigs)
    if worst is not None:
        where = (
            "an unobservable imaginary-axis mode"
            if eq.kind == "Riccati"
            else ("an unobservable unit-circle mode")
        )
        raise RiccatiError(
            f"{name}: the {backend} solution is not stabilizing: A + BK has the eigenvalue "
            f"{worst:.6g}, not {eq.stable}; is (A, B) stabilizable and (Q, A) free of {where}?"
        )
    return RiccatiSolution(
        frozen(P), frozen(K), res, frozen(eigs), backend, None if Rt is None else frozen(Rt)
    )
