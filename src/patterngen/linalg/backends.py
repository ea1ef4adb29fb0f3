"""Riccati back ends: arrays in, a candidate solution out, no checks (:mod:`.riccati` checks).

**CARE.** Each back end solves ``Aᵀ X + X A − X G X + Q = 0`` for ``G = B R⁻¹ Bᵀ`` after the cross
term has been removed (``A ← A − B R⁻¹ Sᵀ``, ``Q ← Q − S R⁻¹ Sᵀ``), except ``scipy``, which
takes (A, B, Q, R, S) as they are.

* ``scipy``: :func:`scipy.linalg.solve_continuous_are` — generalized Schur (QZ) method on
  the extended pencil, with balancing. Always available; O(n³) with a large constant.
* ``slicot``: SLICOT ``SB02MD``, Laub's Hamiltonian Schur method, through the BSD-3
  ``ctrlsys`` binding (or GPL ``slycot`` if only that is installed).
* ``sign``: the matrix sign function of the Hamiltonian by Newton's iteration with
  determinant scaling, ``Z ← (Z/c + c Z⁻¹)/2``, ``c = |det Z|^{1/2n}`` (Byers 1987), then
  ``X`` from the least-squares system ``[W₁₂; W₂₂ + I] X = −[W₁₁ + I; W₂₁]``. Built on
  LU inversions and products, it runs at matrix-product speed at large n. Its residual is
  ~10× that of the Schur methods, so ``riccati.care`` refines it (Newton–Kleinman).

References
----------
**DARE.** ``slicot`` is SLICOT ``SB02OD`` (generalized Schur method on the extended
symplectic pencil, with the cross term, through ``ctrlsys``); ``scipy`` is
:func:`scipy.linalg.solve_discrete_are` (also the extended pencil, with balancing).

R. Byers, "Solving the algebraic Riccati equation with the matrix sign function",
Linear Algebra Appl. 85, 1987. doi:10.1016/0024-3795(87)90222-9
A. J. Laub, "A Schur method for solving algebraic Riccati equations", IEEE TAC 24(6),
1979. doi:10.1109/TAC.1979.1102178
"""

from __future__ import annotations

import importlib

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack
from threadpoolctl import ThreadpoolController

__all__ = ["SignDidNotConverge", "available", "slicot_binding", "solve", "solve_dare"]


class SignDidNotConverge(np.linalg.LinAlgError):
    """The sign-function iteration did not converge (eigenvalues near the imaginary axis)."""


def slicot_binding():
    """The installed SLICOT binding: ``ctrlsys`` (BSD-3) first, else ``slycot``, else None."""
    for name in ("ctrlsys", "slycot"):
        try:
            return importlib.import_module(name)
        except ImportError:
            continue
    return None


_controller: ThreadpoolController | None = None


def one_blas_thread():
    """A context limiting every loaded BLAS to one thread (the SLICOT binding's own
    OpenBLAS included). The controller is created once: threadpoolctl's scan of the
    loaded libraries costs ~4 ms, more than a whole small CARE."""
    global _controller
    if _controller is None:
        slicot_binding()  # load it first, so that the controller covers it
        _controller = ThreadpoolController()
    return _controller.limit(limits=1)


def available() -> tuple[str, ...]:
    """The back ends usable on this installation."""
    return ("scipy", "sign") + (("slicot",) if slicot_binding() is not None else ())


def solve(backend: str, A, B, Q, R=None, S=None) -> np.ndarray:
    """Run one back end on (CARE); return the candidate ``X`` (not yet checked).

    Threading policy: the Schur back ends (``scipy``, ``slicot``) run with BLAS limited to
    one thread — on this project's 2-core benchmark machine OpenBLAS threading made them
    2–4× slower (benchmarks/RESULTS.md) — while ``sign``, built on matrix products and
    inversions that do scale with threads, runs with the caller's setting.
    """
    if backend in ("scipy", "slicot"):
        if backend == "slicot":
            slicot_binding()  # load its own OpenBLAS first, so that the limit below covers it
        with one_blas_thread():
            return _solve(backend, A, B, Q, R, S)
    return _solve(backend, A, B, Q, R, S)


def _solve(backend, A, B, Q, R, S):
    if backend == "scipy":
        Rm = np.eye(B.shape[1]) if R is None else R
        return sla.solve_continuous_are(A, B, Q, Rm, s=S)
    if backend not in ("sign", "slicot"):
        raise ValueError(f"unknown Riccati backend {backend!r}; choose one of {available()}")
    A2, G, Q2 = _reduce(A, B, Q, R, S)
    d = _symplectic_scaling(A2, G, Q2)  # x = D x̃: Ã = D⁻¹AD, G̃ = D⁻¹GD⁻¹, Q̃ = DQD
    Xs = (_sign if backend == "sign" else _slicot)(
        A2 * (d[None, :] / d[:, None]), G / np.outer(d, d), Q2 * np.outer(d, d)
    )
    return Xs / np.outer(d, d)  # X = D⁻¹ X̃ D⁻¹


def _symplectic_scaling(A, G, Q) -> np.ndarray:
    """Diagonal D (powers of 2) balancing the Hamiltonian by diag(D, D⁻¹), as scipy does.

    Balance |H| (LAPACK gebal, no permutation), then impose the symplectic structure
    D = sqrt(t_i / t_{n+i}) of the balancing T = diag(t) (Benner 1997), rounded to powers
    of 2 so that the scaling is exact.
    """
    n = A.shape[0]
    H = np.abs(np.block([[A, G], [Q, A.T]]))
    _, sca = sla.matrix_balance(H, permute=False, separate=True)
    sca = np.log2(sca[0] if isinstance(sca, tuple) else sca)
    return 2.0 ** np.round((sca[:n] - sca[n:]) / 2)


def _reduce(A, B, Q, R, S):
    """Remove R and S: (A − B R⁻¹ Sᵀ, B R⁻¹ Bᵀ, Q − S R⁻¹ Sᵀ)."""
    if R is None and S is None:
        return A, B @ B.T, Q
    Rm = np.eye(B.shape[1]) if R is None else R
    RiBt = np.linalg.solve(Rm, B.T)
    G = B @ RiBt
    if S is None:
        return A, (G + G.T) / 2, Q
    RiSt = np.linalg.solve(Rm, S.T)
    Q2 = Q - S @ RiSt
    return A - B @ RiSt, (G + G.T) / 2, (Q2 + Q2.T) / 2


def _slicot(A, G, Q):
    lib = slicot_binding()
    if lib is None:
        raise ImportError("no SLICOT binding installed: pip install ctrlsys")
    n = A.shape[0]
    f = np.asfortranarray
    if lib.__name__ == "ctrlsys":
        out = lib.sb02md("C", "D", "U", "N", "S", n, f(A), f(G), f(Q))
        X, info = out[0], out[-1]
        if info != 0:
            raise np.linalg.LinAlgError(f"SLICOT SB02MD returned info = {info}")
        return np.array(X)
    X, *_ = lib.sb02md(n, f(A), f(G), f(Q), "C")  # slycot: raises on failure
    return np.array(X)


def _sign(A, G, Q, *, tol: float = 1e-12, maxit: int = 100):
    n = A.shape[0]
    Z = np.block([[A, -G], [-Q, -A.T]])  # the Hamiltonian
    err = prev = np.inf
    for _ in range(maxit):
        lu, piv, info = lapack.dgetrf(Z)
        if info != 0:
            raise SignDidNotConverge("the Hamiltonian iterate became singular")
        c = np.exp(np.mean(np.log(np.abs(np.diag(lu)))))  # |det Z|^{1/2n}
        Zi, info = lapack.dgetri(lu, piv)
        Zn = 0.5 * (Z / c + c * Zi)
        err = np.linalg.norm(Zn - Z, 1) / np.linalg.norm(Zn, 1)
        Z = Zn
        if err <= tol or (err < 1e-8 and err >= prev):  # converged, or stagnating at rounding
            break
        prev = err
    else:
        raise SignDidNotConverge(f"sign iteration stalled at relative step {err:.1e}")
    M = np.vstack([Z[:n, n:], Z[n:, n:] + np.eye(n)])  # (sign H + I) [I; X] = 0
    rhs = -np.vstack([Z[:n, :n] + np.eye(n), Z[n:, :n]])
    Qm, Rm = np.linalg.qr(M)
    X = sla.solve_triangular(Rm, Qm.T @ rhs)
    return (X + X.T) / 2


def solve_dare(backend: str, A, B, Q, R=None, S=None) -> np.ndarray:
    """Run one DARE back end (``"scipy"`` or ``"slicot"``) with one BLAS thread; the
    candidate is not yet checked."""
    with one_blas_thread():  # Schur methods: one BLAS thread (see solve)
        if backend == "slicot":
            return _slicot_dare(A, B, Q, R, S)
        Rm = np.eye(B.shape[1]) if R is None else R
        return sla.solve_discrete_are(A, B, Q, Rm, s=S)


def _slicot_dare(A, B, Q, R, S):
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
