"""Batched complex Riccati equations: one small CARE per spatial frequency, all at once.

𝒫 and 𝒬 of (47) are block-circulant when the plant is (the stabilizing solution is unique,
and the shift of the ring maps it to a stabilizing solution), so their symbols solve, at
every spatial frequency k (normalized signals, R = I, cross term S):

    Â(k)ᴴ P + P Â(k) − (P B̂(k) + Ŝ(k))(B̂(k)ᴴ P + Ŝ(k)ᴴ) + Q̂(k) = 0,          (47 at k)

with (Â, B̂2, Ĉ1ᴴĈ1, Ĉ1ᴴD̂1) for 𝒫 and (Âᴴ, Ĉ2ᴴ, B̂1B̂1ᴴ, B̂1D̂2ᴴ) for 𝒬, complex
Hermitian data. Frequencies k and N − k are conjugate and solved once (the caller passes
the representatives 0 … ⌊N/2⌋).

:func:`care_batch` solves them with numpy over all frequencies at once:

1. the stable invariant subspace of each Hamiltonian
   ``[[Ã, −BBᴴ], [−Q̃, −Ãᴴ]]`` (Ã = A − BSᴴ, Q̃ = Q − SSᴴ) from its matrix sign function
   (the scaled Newton iteration, batched: a few 2m × 2m inverses per frequency; twice as
   fast as a batched eigendecomposition, which remains the fallback where it does not
   converge);
2. batched Newton–Kleinman refinement (Kleinman 1968): the Lyapunov correction
   ``A_cᴴ ΔP + ΔP A_c = −Res(P)``, A_c = A − B(BᴴP + Sᴴ), by its Kronecker form (m² × m²
   per frequency, m ≤ ``KRON_MAX_M``); a step is kept only where it lowers the residual;
3. every frequency verified: finite, relative residual (that of
   :func:`patterngen.linalg.care_residual`) ≤ ``RTOL``, ``A + BK`` Hurwitz. A frequency
   that fails is solved again by scipy's ``solve_continuous_are`` (complex), refined and
   verified; one that still fails is reported in ``failed`` (the route then names the
   cause, :mod:`.assumptions`).

Cost O(K m³) time and O(K m²) memory (K frequencies; m⁶ for the Kronecker step), in
chunks of ``CHUNK`` frequencies.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = ["CHUNK", "KRON_MAX_M", "RTOL", "BatchCare", "care_batch", "care_residuals", "lyap_batch"]

#: Largest accepted relative residual of (47 at k) (that of :func:`patterngen.linalg.care`).
RTOL = 1e-9
#: Refinement target: no further Newton–Kleinman step below this relative residual.
TARGET = 1e-14
#: Largest agent size for the batched Kronecker Lyapunov solve (beyond: per frequency).
KRON_MAX_M = 8
#: Condition number of the Lyapunov operator above which an accurate evaluation
#: (``lyap_batch(..., accurate=True)``) is redone by Bartels–Stewart.
KRON_COND_MAX = 1e6
#: Frequencies per batch (bounds the temporary memory, not the result).
CHUNK = 16384
#: The sign iteration: at most this many steps, converged at this relative step.
SIGN_STEPS, SIGN_TOL = 60, 1e-12


@dataclass(frozen=True, eq=False)
class BatchCare:
    """Verified stabilizing solutions of (47 at k) for a batch of frequencies.

    Attributes
    ----------
    P : (K, m, m) complex ndarray
        Hermitian solutions.
    K : (K, p, m) complex ndarray
        Gains ``−(BᴴP + Sᴴ)`` (paper's sign: u = +K x).
    residual : (K,) ndarray
        Relative residuals.
    eigenvalues : (K, m) complex ndarray
        Eigenvalues of ``A + BK``.
    failed : (K,) bool ndarray
        Frequencies without a verified stabilizing solution (P, K are NaN there).
    fallbacks : int
        Frequencies that needed scipy's solver.
    """

    P: np.ndarray
    K: np.ndarray
    residual: np.ndarray
    eigenvalues: np.ndarray
    failed: np.ndarray
    fallbacks: int


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


def care_residuals(A, B, Q, S, P) -> np.ndarray:
    """Relative Frobenius residuals of (47 at k) at P, batched (scale as care_residual)."""
    PBS = P @ B + S
    AhP = _h(A) @ P
    G = PBS @ _h(PBS)
    res = AhP + _h(AhP) - G + Q
    nrm = lambda M: np.linalg.norm(M, axis=(-2, -1))  # noqa: E731
    scale = 2 * nrm(AhP) + nrm(G) + nrm(Q)
    r = nrm(res)
    return np.where(scale > 0, r / np.where(scale > 0, scale, 1.0), r)


def lyap_batch(Ac, C, *, accurate: bool = False, conditions: list | None = None) -> np.ndarray:
    """``X`` with ``Acᴴ X + X Ac + C = 0`` for every frequency (batched; NaN where singular).

    The Kronecker form (m² × m² per frequency) for m ≤ ``KRON_MAX_M``, in chunks of at most
    ~64 MB; scipy's Bartels–Stewart one frequency at a time beyond. Its LU solve attains
    the worst-case accuracy κ(L)·eps of the Lyapunov operator L, which Bartels–Stewart
    usually beats by orders of magnitude on ill-conditioned operators: with ``accurate``
    (an evaluation, not a Newton step whose result is verified anyway), the frequencies
    with κ(L) > ``KRON_COND_MAX`` are solved again by Bartels–Stewart; ``conditions`` (a
    list) receives κ(L) of every frequency (NaN beyond ``KRON_MAX_M``).
    """
    K, m, _ = Ac.shape
    out = np.full((K, m, m), np.nan, dtype=complex)
    if m > KRON_MAX_M:
        for j in range(K):
            out[j] = _lyap_one(Ac[j], C[j])
        if conditions is not None:
            conditions.extend([np.nan] * K)
        return out
    step = max(1, 2**22 // m**4)  # 16 bytes × m⁴ per frequency
    for lo in range(0, K, step):
        sl = slice(lo, min(K, lo + step))
        out[sl], cond = _lyap_kron(Ac[sl], C[sl], accurate or conditions is not None)
        if conditions is not None:
            conditions.extend(cond.tolist())
        if accurate:
            for j in np.flatnonzero(~(cond <= KRON_COND_MAX)):
                out[lo + j] = _lyap_one(Ac[lo + j], C[lo + j])
    return out


def _lyap_one(Ac, C) -> np.ndarray:
    try:
        return sla.solve_continuous_lyapunov(_h(Ac), -C)
    except (np.linalg.LinAlgError, ValueError):
        return np.full(Ac.shape, np.nan, dtype=complex)


def _lyap_kron(Ac, C, want_cond: bool = False):
    K, m, _ = Ac.shape
    eye = np.eye(m)
    L = np.einsum("kij,ab->kiajb", _h(Ac), eye) + np.einsum(
        "ij,kab->kiajb", eye, np.swapaxes(Ac, 1, 2)
    )
    L = L.reshape(K, m * m, m * m)
    rhs = -C.reshape(K, m * m, 1)
    cond = np.linalg.cond(L) if want_cond else None
    try:
        return np.linalg.solve(L, rhs).reshape(K, m, m), cond
    except np.linalg.LinAlgError:  # some frequency singular: solve one by one
        out = np.full((K, m * m, 1), np.nan, dtype=complex)
        for j in range(K):
            try:
                out[j] = np.linalg.solve(L[j], rhs[j])
            except np.linalg.LinAlgError:
                pass
        return out.reshape(K, m, m), cond


def _hamiltonian_matrix(A, B, Q, S) -> np.ndarray:
    """``[[Ã, −BBᴴ], [−Q̃, −Ãᴴ]]`` with Ã = A − BSᴴ, Q̃ = Q − SSᴴ, batched."""
    At = A - B @ _h(S)
    return np.block([[At, -B @ _h(B)], [-(Q - S @ _h(S)), -_h(At)]])


def _sign(H) -> tuple[np.ndarray, np.ndarray]:
    """sign(H) by the scaled Newton iteration ``Z ← (Z/c + c Z⁻¹)/2``, c = ``|det Z|^{1/2m}``
    (Byers 1987), batched; returns it and the mask of frequencies that converged."""
    K, n2, _ = H.shape
    Z = H.copy()
    done = np.zeros(K, dtype=bool)
    for _ in range(SIGN_STEPS):
        idx = np.flatnonzero(~done)
        if not idx.size:
            break
        Zi = Z[idx]
        with np.errstate(all="ignore"):
            try:
                inv = np.linalg.inv(Zi)
            except np.linalg.LinAlgError:  # an exactly singular iterate: leave to eig
                return Z, done
            c = (np.abs(np.linalg.det(Zi)) ** (1.0 / n2))[:, None, None]
            Zn = (Zi / c + c * inv) / 2
            step = np.linalg.norm(Zn - Zi, axis=(1, 2)) / np.linalg.norm(Zn, axis=(1, 2))
        Z[idx] = Zn
        done[idx[step < SIGN_TOL]] = True
    return Z, done


def _hamiltonian(A, B, Q, S):
    """P from the stable invariant subspace of the Hamiltonian, batched (NaN where none).

    The matrix sign function W = sign(H) gives it as the least-squares solution of
    ``[W12; W22 + I] P = −[W11 + I; W21]`` (batched QR); a frequency whose iteration does
    not converge is solved from the stable eigenvectors, ``P = U2 U1⁻¹``.
    """
    m = A.shape[1]
    H = _hamiltonian_matrix(A, B, Q, S)
    W, done = _sign(H)
    P = np.full(A.shape, np.nan, dtype=complex)
    eye = np.eye(m)
    if np.any(done):
        Wd = W[done]
        M = np.concatenate([Wd[:, :m, m:], Wd[:, m:, m:] + eye], axis=1)
        b = -np.concatenate([Wd[:, :m, :m] + eye, Wd[:, m:, :m]], axis=1)
        with np.errstate(all="ignore"):
            Qm, R = np.linalg.qr(M)
            try:
                P[done] = np.linalg.solve(R, _h(Qm) @ b)
            except np.linalg.LinAlgError:
                done[:] = False
    rest = np.flatnonzero(~done)
    if rest.size:
        P[rest] = _eigenvector_solution(H[rest], m)
    return (P + _h(P)) / 2


def _eigenvector_solution(H, m):
    """``P = U2 U1⁻¹`` from the m stable eigenvectors of each Hamiltonian (NaN if none)."""
    K = H.shape[0]
    with np.errstate(all="ignore"):
        w, V = np.linalg.eig(H)
    order = np.argsort(w.real, axis=1)[:, :m]
    Vs = np.take_along_axis(V, order[:, None, :], axis=2)  # (K, 2m, m)
    U1, U2 = Vs[:, :m], Vs[:, m:]
    P = np.full((K, m, m), np.nan, dtype=complex)
    for j in range(K):  # P U1 = U2  ⇔  U1ᵀ Pᵀ = U2ᵀ (rare: frequencies the sign missed)
        try:
            P[j] = np.linalg.solve(U1[j].T, U2[j].T).T
        except np.linalg.LinAlgError:
            pass
    return P


def _refine(A, B, Q, S, P, steps: int = 3):
    """Batched Newton–Kleinman correction steps, kept where they lower the residual."""
    res = care_residuals(A, B, Q, S, P)
    for _ in range(steps):
        todo = np.isfinite(res) & (res > TARGET)
        if not np.any(todo):
            break
        a, b, q, s, p = A[todo], B[todo], Q[todo], S[todo], P[todo]
        Kg = -(_h(b) @ p + _h(s))
        PBS = p @ b + s
        AhP = _h(a) @ p
        R = AhP + _h(AhP) - PBS @ _h(PBS) + q
        with np.errstate(all="ignore"):
            dP = lyap_batch(a + b @ Kg, R)
        Pn = p + (dP + _h(dP)) / 2
        rn = care_residuals(a, b, q, s, Pn)
        better = np.isfinite(rn) & (rn < res[todo])
        idx = np.flatnonzero(todo)[better]
        P[idx], res[idx] = Pn[better], rn[better]
        if not np.any(better):
            break
    return P, res


def _verify(A, B, S, P, res):
    """Gains, closed-loop eigenvalues and the failure mask of a batch."""
    Kg = -(_h(B) @ P + _h(S))
    with np.errstate(all="ignore"):
        finite = np.all(np.isfinite(P), axis=(1, 2))
        Ac = np.where(finite[:, None, None], A + B @ Kg, 0.0)
        eigs = np.linalg.eigvals(Ac)
    ok = finite & (res <= RTOL) & np.all(eigs.real < 0, axis=1)
    return Kg, eigs, ~ok


def _scipy_one(A, B, Q, S):
    """scipy's complex CARE for one frequency (None if it fails)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            P = sla.solve_continuous_are(A, B, Q, np.eye(B.shape[1]), s=S)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return (P + P.conj().T) / 2


def care_batch(A, B, Q, S=None) -> BatchCare:
    """Solve (47 at k) for a batch of frequencies and verify every one (module docstring).

    Parameters
    ----------
    A : (K, m, m) complex array_like
    B : (K, m, p) complex array_like
    Q : (K, m, m) complex array_like
        Hermitian positive semidefinite.
    S : (K, m, p) complex array_like, optional
        Cross term (zero when omitted).

    Returns
    -------
    BatchCare

    Examples
    --------
    >>> sol = care_batch(np.ones((2, 1, 1)), np.ones((2, 1, 1)), np.zeros((2, 1, 1)))
    >>> sol.P[:, 0, 0].real.round(12).tolist(), bool(sol.failed.any())
    ([2.0, 2.0], False)
    """
    A, B, Q = (np.asarray(M, dtype=complex) for M in (A, B, Q))
    S = np.zeros(B.shape, dtype=complex) if S is None else np.asarray(S, dtype=complex)
    K, m, _ = B.shape
    P = np.empty((K, m, m), dtype=complex)
    res = np.empty(K)
    for lo in range(0, K, CHUNK):
        sl = slice(lo, min(K, lo + CHUNK))
        P0 = _hamiltonian(A[sl], B[sl], Q[sl], S[sl])
        P[sl], res[sl] = _refine(A[sl], B[sl], Q[sl], S[sl], P0)
    Kg, eigs, failed = _verify(A, B, S, P, res)
    bad = np.flatnonzero(failed)
    for j in bad:
        Pj = _scipy_one(A[j], B[j], Q[j], S[j])
        if Pj is None:
            continue
        Pr, rr = _refine(A[j : j + 1], B[j : j + 1], Q[j : j + 1], S[j : j + 1], Pj[None].copy())
        kj, ej, fj = _verify(A[j : j + 1], B[j : j + 1], S[j : j + 1], Pr, rr)
        if not fj[0]:
            P[j], res[j], Kg[j], eigs[j], failed[j] = Pr[0], rr[0], kj[0], ej[0], False
    P[failed] = np.nan
    Kg[failed] = np.nan
    return BatchCare(P, Kg, res, eigs, failed, int(bad.size))
