"""An extended-precision reference for Theorem 2's cost γ*, written without the library.

The true relative error of a returned cost can only be measured against something more
accurate than double precision. This module computes γ* = min ϱ(Y, V) over (25) for a
given plant and (X, U), in the user's signals (weights R_u = D1ᵀD1, R_y = D2D2ᵀ and the
cross terms as they are: no normalization), with every quantity held in ``numpy.longdouble``
(80-bit extended precision on x86-64, eps ≈ 1.1e-19; 128-bit quad on aarch64 Linux):

* 𝒫, 𝒬 by Newton's method on the Riccati equations (47) with cross terms (continuous) or
  Hewer's method on the two DAREs (discrete), started from scipy's solution, with the
  residual evaluated in extended precision and the Newton correction solved in double
  (mixed-precision iterative refinement: each step gains a factor ~eps·cond);
* the solution set of (25) through Ṽ (SPEC-NOTES §3): Y(Ṽ) by refined Sylvester solves;
* ϱ as an explicit quadratic in vec Ṽ (and the discrete direct term D), assembled in
  extended precision, minimized by a refined pseudo-inverse solve, and evaluated at the
  minimizer as a sum of positive semidefinite traces (no cancellation).

Where ``longdouble`` is no more precise than double (e.g. macOS arm64) the reference is
no better than the library and :data:`AVAILABLE` is False; tests that need it skip.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

LD = np.longdouble
#: Whether this platform's longdouble is more precise than double.
AVAILABLE = bool(np.finfo(LD).eps < 1e-18)


def _ld(M):
    return np.asarray(M, dtype=float).astype(LD)


def _f(M):
    return np.asarray(M, dtype=LD).astype(float)


def _solve(A, B, steps=4):
    """A⁻¹B for a small A, refined in extended precision."""
    lu = sla.lu_factor(_f(A))
    X = sla.lu_solve(lu, _f(B)).astype(LD)
    for _ in range(steps):
        X = X + sla.lu_solve(lu, _f(B - A @ X))
    return X


def _newton(residual, step, P0, iters=12):
    """Mixed-precision Newton: ``P ← P + step(P, residual(P))`` until the correction is
    below extended-precision rounding."""
    P = _ld(P0)
    for _ in range(iters):
        R = residual(P)
        d = step(P, R)
        P = P + d.astype(LD)
        P = (P + P.T) / 2
        if np.max(np.abs(d)) <= 1e-20 * float(np.max(np.abs(P))):
            break
    return P


def care_ld(A, B, Q, R, S):
    """The stabilizing solution of AᵀP + PA − (PB + S)R⁻¹(BᵀP + Sᵀ) + Q = 0 and its gain
    K = −R⁻¹(BᵀP + Sᵀ), in extended precision."""
    A, B, Q, R, S = (_ld(M) for M in (A, B, Q, R, S))
    P0 = sla.solve_continuous_are(_f(A), _f(B), _f(Q), _f(R), s=_f(S))

    def gain(P):
        return -_solve(R, B.T @ P + S.T)

    def residual(P):
        return A.T @ P + P @ A + (P @ B + S) @ gain(P) + Q

    def step(P, Res):
        Ac = _f(A + B @ gain(P))
        return sla.solve_continuous_lyapunov(Ac.T, -_f(Res))

    P = _newton(residual, step, P0)
    return P, gain(P)


def dare_ld(A, B, Q, R, S):
    """The stabilizing solution of AᵀPA − P − (AᵀPB + S)(R + BᵀPB)⁻¹(BᵀPA + Sᵀ) + Q = 0,
    the gain K = −(R + BᵀPB)⁻¹(BᵀPA + Sᵀ) and R̃ = R + BᵀPB, in extended precision."""
    A, B, Q, R, S = (_ld(M) for M in (A, B, Q, R, S))
    P0 = sla.solve_discrete_are(_f(A), _f(B), _f(Q), _f(R), s=_f(S))

    def gain(P):
        return -_solve(R + B.T @ P @ B, B.T @ P @ A + S.T)

    def residual(P):
        return A.T @ P @ A - P + (A.T @ P @ B + S) @ gain(P) + Q

    def step(P, Res):
        Ak = _f(A + B @ gain(P))  # Hewer: A_kᵀ δ A_k − δ = −Res
        # the Kronecker ("direct") method: scipy's default for n > 10 is a bilinear
        # transformation, which loses the digits of modes near the unit circle
        method = "direct" if Ak.shape[0] <= 40 else "bilinear"
        return sla.solve_discrete_lyapunov(Ak.T, _f(Res), method=method)

    P = _newton(residual, step, P0)
    return P, gain(P), R + B.T @ P @ B


def _sylvester_basis(Af, Lam, C2):
    """Y_i with Y_i Af − Λ Y_i = E_i C2 for every unit E_i (r × n_y), refined: (m, r, n)."""
    r, ny, n = Lam.shape[0], C2.shape[0], Af.shape[0]
    m = r * ny
    E = np.eye(m, dtype=LD).reshape(m, r, ny)
    rhs = E @ C2  # (m, r, n)
    a, b = _f(Af).T, -_f(Lam).T  # transposed: Afᵀ Yᵀ − Yᵀ Λᵀ = C2ᵀ Eᵀ, all i side by side
    big_b = sla.block_diag(*([b] * m)) if m else np.zeros((0, 0))

    def solve(R):  # R (m, r, n) → Y (m, r, n)
        Rt = np.transpose(R, (2, 0, 1)).reshape(n, m * r)  # column blocks Rᵢᵀ
        Yt = sla.solve_sylvester(a, big_b, _f(Rt))
        return np.transpose(Yt.reshape(n, m, r), (1, 2, 0))

    Y = solve(rhs).astype(LD)
    for _ in range(4):
        Res = rhs - (Y @ Af - np.einsum("ab,mbn->man", Lam, Y))
        Y = Y + solve(Res)
    return Y


class ReferenceError(ArithmeticError):
    """The extended-precision reference did not converge (it never returns a guess)."""


def _minimize(H, g, steps=40):
    """argmin of 2gᵀv + vᵀHv (H PSD, g in its range), refined in extended precision.

    H is Jacobi-scaled first (its diagonal to one), which removes the bad scaling of the
    unknowns; the pseudo-inverse of the scaled H in double is then a good enough
    preconditioner for the refinement to converge. Raises ReferenceError if it does not.
    """
    d = np.sqrt(np.maximum(_f(np.diag(H)), 1e-300))
    Hs = _f(H) / np.outer(d, d)
    w, E = np.linalg.eigh((Hs + Hs.T) / 2)
    keep = w > 1e-15 * max(w.max(initial=0.0), 1e-300)
    Hp = ((E[:, keep] / w[keep]) @ E[:, keep].T) / np.outer(d, d)
    v = (-(Hp @ _f(g))).astype(LD)
    gnorm = float(np.linalg.norm(_f(g)))
    for _ in range(steps):
        res = -g - H @ v
        if float(np.linalg.norm(_f(res))) <= 1e-15 * gnorm:
            return v
        v = v + (Hp @ _f(res)).astype(LD)
    res = float(np.linalg.norm(_f(-g - H @ v)))
    if res > 1e-12 * gnorm:
        raise ReferenceError(
            f"the reference minimization did not converge (‖Hv + g‖ = {res:.1e}·‖g‖)"
        )
    return v


def gamma_star(plant, pattern, X, U):
    """γ* of Theorem 2 (continuous) or of the discrete Theorem 2, in extended precision.

    Returns ``(gamma, details)`` with ``details`` holding ``P, Q`` (longdouble) and the
    minimizer ``Vtilde`` (r × n_y) in the user's signals.
    """
    A, B1, B2, C1, D1, C2, D2 = (_ld(M) for M in plant.matrices)
    X, U, Lam = _ld(X), _ld(U), _ld(pattern.Lam)
    n, r = A.shape[0], Lam.shape[0]
    Ru, Ry = D1.T @ D1, D2 @ D2.T
    Sc, Sf = C1.T @ D1, B1 @ D2.T
    if plant.discrete:
        P, K, Rt = dare_ld(A, B2, C1.T @ C1, Ru, Sc)
        Qm, Fk, _ = dare_ld(A.T, C2.T, B1 @ B1.T, Ry, Sf)
        F = Fk.T
    else:
        P, K = care_ld(A, B2, C1.T @ C1, Ru, Sc)
        Qm, Fk = care_ld(A.T, C2.T, B1 @ B1.T, Ry, Sf)
        F = Fk.T
    Af = A + F @ C2
    Yb = _sylvester_basis(Af, Lam, C2)  # (m, r, n)
    m = Yb.shape[0]
    ny, nu = C2.shape[0], B2.shape[1]
    Eb = np.eye(m, dtype=LD).reshape(m, r, ny)  # Ṽ basis
    Vb = Yb @ F - Eb  # V = Y𝓕 − Ṽ
    In = np.eye(n, dtype=LD)

    if not plant.discrete:

        def parts(Y, V, D=None):
            T = In - X @ Y
            Bo = T @ B1 - X @ V @ D2
            Ko = K @ T + U @ Y
            return float(np.sum(Bo * (P @ Bo)) + np.sum(Ko * (Ru @ Ko @ Qm)))

        nd = 0
    else:

        def parts(Y, V, D):
            T = In - X @ Y
            BD = T @ B1 - X @ V @ D2 + B2 @ D @ D2
            KD = K @ T + U @ Y - D @ C2
            direct = np.sum(D * (Ru @ D @ Ry))
            return float(np.sum(BD * (P @ BD)) + np.sum(KD * (Rt @ KD @ Qm)) + direct)

        nd = nu * ny
    # ϱ is quadratic in θ = (vec Ṽ[, vec D]): recover H, g exactly from the affine maps
    Db = np.eye(nd, dtype=LD).reshape(nd, nu, ny)
    zY, zV, zD = np.zeros((r, n), LD), np.zeros((r, ny), LD), np.zeros((nu, ny), LD)

    def lin(theta):  # (Y, V, D) at θ
        tv, td = theta[:m], theta[m:]
        Y = np.tensordot(tv, Yb, 1) if m else zY
        V = np.tensordot(tv, Vb, 1) if m else zV
        D = np.tensordot(td, Db, 1) if nd else zD
        return Y, V, D

    vec_T, vec_Ko = _affine_parts(plant.discrete, X, U, B1, B2, C2, D2, K, Yb, Vb, Db, In)
    H, g, c0 = _quadratic(plant.discrete, vec_T, vec_Ko, P, Qm, Ru, Ry, Rt if nd else None)
    theta = _minimize(H, g) if H.size else np.zeros(0, LD)
    gamma = parts(*lin(theta))
    return gamma, {"P": P, "Q": Qm, "Vtilde": _f(theta[:m]).reshape(r, ny), "c0": c0}


def _affine_parts(discrete, X, U, B1, B2, C2, D2, K, Yb, Vb, Db, In):
    """The affine maps θ ↦ B_D and θ ↦ K_D as (constant, basis) pairs."""
    m, nd = Yb.shape[0], Db.shape[0]
    B0, K0 = B1, K  # at θ = 0
    dB = [-(X @ Yb[i] @ B1) - X @ Vb[i] @ D2 for i in range(m)]
    dK = [-(K @ X @ Yb[i]) + U @ Yb[i] for i in range(m)]
    if discrete:
        dB += [B2 @ Db[j] @ D2 for j in range(nd)]
        dK += [-(Db[j] @ C2) for j in range(nd)]
    return (B0, dB), (K0, dK)


def _quadratic(discrete, vec_B, vec_K, P, Qm, Ru, Ry, Rt):
    """ϱ(θ) = c0 + 2gᵀθ + θᵀHθ from B(θ) = B0 + Σθ_i dB_i, K(θ) = K0 + Σθ_i dK_i."""
    B0, dB = vec_B
    K0, dK = vec_K
    W = Rt if discrete else Ru
    k = len(dB)
    if k == 0:
        return np.zeros((0, 0), LD), np.zeros(0, LD), None
    dBs = np.stack(dB)  # (k, n, nw)
    dKs = np.stack(dK)  # (k, nu, n)
    PB = np.einsum("ab,kbw->kaw", P, dBs)
    WKQ = np.einsum("uv,kvn,nm->kum", W, dKs, Qm)
    H = np.einsum("iaw,jaw->ij", dBs, PB) + np.einsum("iun,jun->ij", dKs, WKQ)
    g = np.einsum("aw,jaw->j", B0, PB) + np.einsum("un,jun->j", K0, WKQ)
    if discrete:  # + tr(R_u D R_y Dᵀ): D enters only through the last block of θ
        m = k - Ru.shape[0] * Ry.shape[0]
        for j in range(m, k):
            for i in range(m, k):
                Di = _unit(i - m, Ru.shape[0], Ry.shape[0])
                Dj = _unit(j - m, Ru.shape[0], Ry.shape[0])
                H[i, j] += np.sum(Di * (Ru @ Dj @ Ry))
    c0 = np.sum(B0 * (P @ B0)) + np.sum(K0 * (W @ K0 @ Qm))
    return (H + H.T) / 2, g, c0


def _unit(idx, nu, ny):
    E = np.zeros((nu, ny), LD)
    E.flat[idx] = 1
    return E


def varrho_at(plant, pattern, X, U, Vtilde, D=None, *, _cache=None):
    """ϱ (or ϱ_d) in extended precision at a given generator gain Ṽ = Y𝓕 − V (user signals;
    Y from (25) with the extended-precision 𝓕) and, in discrete time, direct term D."""
    A, B1, B2, C1, D1, C2, D2 = (_ld(M) for M in plant.matrices)
    X, U, Lam = _ld(X), _ld(U), _ld(pattern.Lam)
    Ru, Ry = D1.T @ D1, D2 @ D2.T
    if plant.discrete:
        P, K, Rt = dare_ld(A, B2, C1.T @ C1, Ru, C1.T @ D1)
        Qm, Fk, _ = dare_ld(A.T, C2.T, B1 @ B1.T, Ry, B1 @ D2.T)
    else:
        P, K = care_ld(A, B2, C1.T @ C1, Ru, C1.T @ D1)
        Qm, Fk = care_ld(A.T, C2.T, B1 @ B1.T, Ry, B1 @ D2.T)
    F = Fk.T
    Yb = _sylvester_basis(A + F @ C2, Lam, C2)
    Y = np.tensordot(_ld(Vtilde).ravel(), Yb, 1)
    V = Y @ F - _ld(Vtilde)
    T = np.eye(A.shape[0], dtype=LD) - X @ Y
    if plant.discrete:
        D = _ld(np.zeros((B2.shape[1], C2.shape[0])) if D is None else D)
        BD = T @ B1 - X @ V @ D2 + B2 @ D @ D2
        KD = K @ T + U @ Y - D @ C2
        return float(
            np.sum(BD * (P @ BD)) + np.sum(KD * (Rt @ KD @ Qm)) + np.sum(D * (Ru @ D @ Ry))
        )
    Bo = T @ B1 - X @ V @ D2
    Ko = K @ T + U @ Y
    return float(np.sum(Bo * (P @ Bo)) + np.sum(Ko * (Ru @ Ko @ Qm)))
