"""Theorem 2's Ṽ least squares on a ring: supported on the pattern's frequencies, solved there.

In normalized signals (:mod:`.symbols`), with Ṽ = Y𝓕 − V (SPEC-NOTES §3), (25) reads
``Y(A + 𝓕C2) − ΛY = ṼC2`` and, row type (:mod:`.dft`), splits per frequency:

    Ŷ_l (Â + F̂Ĉ2)(l) − Λ Ŷ_l = Ṽ̂_l Ĉ2(l),   Δ̂_l = Ŷ_l B̂_F(l) − Ṽ̂_l D̂2(l),   (25 at l)

B_F = B1 + 𝓕D2. The cost of :mod:`patterngen.design.theorem2.leastsq`, ϱ = tr(𝒫B_oB_oᵀ) +
tr(𝒬K_oᵀK_o) with B_o = B1 − XΔ, K_o = 𝒦 + NY (N := U − 𝒦X), becomes in the frequency
basis, since X̂, N̂ vanish off the support S of the pattern (:mod:`.regulator`),

    tr(𝒫B_oB_oᵀ) = Σ_k tr(B̂1ᴴP̂B̂1) − 2 Re Σ_{l∈S} tr(B̂1ᴴP̂X̂ Δ̂_l) + Σ_l tr(Δ̂_lᴴ G_x Δ̂_l),
    tr(𝒬K_oᵀK_o) = Σ_k tr(K̂Q̂K̂ᴴ) + 2 Re Σ_{l∈S} tr(K̂ᴴN̂ Ŷ_l Q̂) + Σ_l tr(Ŷ_l Q̂ Ŷ_lᴴ G_n),

with the r × r Gram matrices ``G_x = XᵀꝒX = Σ_{k∈S} X̂_kᴴP̂_kX̂_k`` and ``G_n = NᵀN``. So ϱ
is a sum over frequencies l of a PSD quadratic in Ṽ̂_l, plus a linear term only for l ∈ S:
off S the minimum-norm minimizer is Ṽ̂_l = 0, and the optimal Ṽ (hence Y, V) is supported
on S. On each l ∈ S the problem is the small least squares of the dense route,

    ‖L_xᴴ Δ̂_l − c_l‖² + ‖L_nᴴ Ŷ_l L_q + D_l‖²,  L_xL_xᴴ = G_x, L_x c_l = X̂_lᴴP̂_lB̂1_l,
                                                L_nL_nᴴ = G_n, L_n D_l = N̂_lᴴK̂_lL_q,

(L_qL_qᴴ = Q̂_l), whose minima at l and N − l are conjugate. The optimal cost is

    γ* = Σ_k ϱ_k(0, 0) + Σ_{l∈S} (‖J ṽ_l − b_l‖² − ‖c_l‖² − ‖D_l‖²),

the per-frequency LQG costs plus the pattern correction on S.

Both forms of ϱ (:func:`patterngen.varrho`) are evaluated in the frequency basis too:
the dual one, tr(𝒬C_oᵀC_o) + tr(𝒫F_oF_oᵀ) with C_o = C1 − ZY (Z = C1X + D1U) and
F_o = 𝓕 − XṼ, is by the same expansion

    Σ_k [tr(Ĉ1Q̂Ĉ1ᴴ) + tr(F̂ᴴP̂F̂)] − 2 Re Σ_{l∈S} [tr(Ẑ_lŶ_lQ̂_lĈ1_lᴴ) + tr(F̂ᴴP̂X̂Ṽ̂_l)]
    + Σ_{l∈S} [tr(Ŷ_lQ̂_lŶ_lᴴG_z) + tr(Ṽ̂_lᴴG_xṼ̂_l)],  G_z = ZᵀZ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = ["Correction", "gram", "psd_factor", "solve_vtilde"]


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


def psd_factor(M: np.ndarray):
    """``(L, L⁺)`` with ``M = L Lᴴ`` for a small Hermitian PSD M (dropping a null space)."""
    w, E = np.linalg.eigh((M + _h(M)) / 2)
    keep = w > max(float(w.max(initial=0.0)), 0.0) * M.shape[0] * 1e-14
    L = E[:, keep] * np.sqrt(w[keep])
    return L, _h(E[:, keep] / np.sqrt(w[keep]))


def gram(weight: np.ndarray, A: np.ndarray, M: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``Σ_l w_l Re(A_lᴴ M_l B_l)`` over the representatives (a real matrix: the conjugate
    frequency contributes the conjugate)."""
    return np.real(np.einsum("l,lia,lij,ljb->ab", weight, np.conj(A), M, B))


@dataclass(frozen=True, eq=False)
class Correction:
    """The optimal Ṽ̂ on the support and the pattern part of both forms of ϱ.

    Attributes
    ----------
    Vtilde, Y, V : (L, r, n_y), (L, r, m), (L, r, n_y) complex ndarray
        Ṽ̂_l, Ŷ_l, V̂_l on the support (normalized signals).
    objective : float
        Σ_l w_l (‖Jṽ_l − b_l‖² − ‖c_l‖² − ‖D_l‖²) (add Σ_k ϱ_k(0, 0) for γ*).
    primal, dual : float
        The pattern parts of the two forms of ϱ (module docstring).
    stationarity : float
        Worst ‖Jᴴ(Jṽ − b)‖ over its rounding scale.
    lstsq : tuple of (ndarray, float, float)
        Per frequency of the support: the singular values of J that the solve kept, ‖ṽ‖
        and ‖Jṽ − b‖ (the least squares' perturbation theory, :mod:`.accuracy`).
    objective_scale : float
        Σ_l w_l ‖b_l‖²: the size of the terms that cancel in ``objective``.
    """

    Vtilde: np.ndarray
    Y: np.ndarray
    V: np.ndarray
    objective: float
    primal: float
    dual: float
    stationarity: float
    lstsq: tuple = ()
    objective_scale: float = 0.0


def _y_basis(A_F, C2, Lam):
    """Ŷ for Ṽ̂ = E_ij: ``Ŷ A_F − ΛŶ = E_ij Ĉ2`` (Kronecker, row-major vec): (r·n_y, r, m)."""
    m, ny, r = A_F.shape[0], C2.shape[0], Lam.shape[0]
    L = np.kron(np.eye(r), A_F.T) - np.kron(Lam, np.eye(m))
    R = np.zeros((r, m, r * ny), dtype=complex)
    for i in range(r):
        for j in range(ny):
            R[i, :, i * ny + j] = C2[j, :]
    sol = np.linalg.solve(L, R.reshape(r * m, r * ny))
    return np.transpose(sol.reshape(r, m, r * ny), (2, 0, 1))


def solve_vtilde(f: dict, X, Un, weight, Lam) -> Correction:
    """Minimize ϱ over Ṽ on the support (module docstring).

    ``f`` holds the normalized symbols and Riccati data at the support's representatives
    (``A, B1, C1, D1n, C2n, D2n, P, Q, K, F``: arrays with a leading axis L); ``X``, ``Un``
    are X̂_l and Û'_l there, ``weight`` the conjugate weights.
    """
    A, B1, C1, D1, C2, D2 = f["A"], f["B1"], f["C1"], f["D1n"], f["C2n"], f["D2n"]
    P, Q, K, F = f["P"], f["Q"], f["K"], f["F"]
    L, r = X.shape[0], Lam.shape[0]
    ny, nw = C2.shape[1], B1.shape[2]
    N = Un - K @ X  # N̂ = Û' − K̂'X̂
    Z = C1 @ X + D1 @ Un  # Ẑ = Ĉ1X̂ + D̂1'Û' (12)
    Gx, Gn, Gz = gram(weight, X, P, X), gram(weight, N, _eye(N), N), gram(weight, Z, _eye(Z), Z)
    Lx, Lx_pinv = psd_factor(Gx)
    Ln, Ln_pinv = psd_factor(Gn)
    Vt = np.zeros((L, r, ny), dtype=complex)
    Y = np.zeros((L, r, A.shape[1]), dtype=complex)
    objective = primal = dual = scale_b = 0.0
    worst = 0.0
    info = []
    for l in range(L):  # noqa: E741
        BF = B1[l] + F[l] @ D2[l]
        Yb = _y_basis(A[l] + F[l] @ C2[l], C2[l], Lam)  # (r·n_y, r, m)
        E = np.zeros((r * ny, r, nw), dtype=complex)
        for i in range(r):
            E[i * ny : (i + 1) * ny, i, :] = D2[l]
        Delta = Yb @ BF - E  # Δ̂ for Ṽ̂ = E_ij
        Lq, _ = psd_factor(Q[l])
        c = Lx_pinv @ (_h(X[l]) @ P[l] @ B1[l])
        D = Ln_pinv @ (_h(N[l]) @ K[l] @ Lq)
        J1 = np.einsum("rk,mrw->mkw", np.conj(Lx), Delta).reshape(r * ny, -1)
        J2 = np.einsum("rk,mrq,qs->mks", np.conj(Ln), Yb, Lq).reshape(r * ny, -1)
        J = np.hstack([J1, J2]).T
        b = np.concatenate([c.ravel(), -D.ravel()])
        if J.shape[0] == 0 or not np.any(J):
            v, kept = np.zeros(J.shape[1], dtype=complex), np.zeros(0)
        else:
            v, _, rank, sv = sla.lstsq(J, b, lapack_driver="gelsd")
            kept = sv[:rank]
        res = J @ v - b
        info.append((kept, float(np.linalg.norm(v)), float(np.linalg.norm(res))))
        nJ = np.linalg.norm(J)
        scale = nJ * (nJ * np.linalg.norm(v) + np.linalg.norm(b))
        if scale > 0:
            worst = max(worst, float(np.linalg.norm(_h(J) @ res) / scale))
        w = float(weight[l])
        objective += w * float(np.vdot(res, res).real - np.vdot(c, c).real - np.vdot(D, D).real)
        scale_b += w * float(np.vdot(b, b).real)
        Vt[l] = v.reshape(r, ny)
        Y[l] = np.tensordot(v, Yb, 1)
        Dl = Y[l] @ BF - Vt[l] @ D2[l]  # Δ̂_l
        primal += w * float(
            -2 * np.real(np.trace(_h(B1[l]) @ P[l] @ X[l] @ Dl))
            + np.real(np.trace(_h(Dl) @ Gx @ Dl))
            + 2 * np.real(np.trace(_h(K[l]) @ N[l] @ Y[l] @ Q[l]))
            + np.real(np.trace(Y[l] @ Q[l] @ _h(Y[l]) @ Gn))
        )
        dual += w * float(
            -2 * np.real(np.trace(Z[l] @ Y[l] @ Q[l] @ _h(C1[l])))
            + np.real(np.trace(Y[l] @ Q[l] @ _h(Y[l]) @ Gz))
            - 2 * np.real(np.trace(_h(F[l]) @ P[l] @ X[l] @ Vt[l]))
            + np.real(np.trace(_h(Vt[l]) @ Gx @ Vt[l]))
        )
    V = Y @ F - Vt  # V̂ = Ŷ F̂ − Ṽ̂
    return Correction(Vt, Y, V, objective, primal, dual, worst, tuple(info), scale_b)


def _eye(M):
    """Identity weights for a Gram matrix ``Σ Mᴴ M`` (broadcast over the support)."""
    return np.broadcast_to(np.eye(M.shape[1]), (M.shape[0], M.shape[1], M.shape[1]))
