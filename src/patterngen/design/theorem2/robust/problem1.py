"""Problem 1 with robustness: the robust γ*(X, U) and its gradient, for the (X, U) search.

The invariance equations ``c(θ; X, U) = C(X, U) θ_v = 0`` are bilinear: Δ of a direction is
``Y (δA X + δB2' U') + V' δC2' X`` (normalized signals). For fixed (X, U) the robust
γ*(X, U) is the constrained least squares of :mod:`patterngen.design.theorem2.robust.solve`; we
minimize it over the solution set of (9) with the search of
:mod:`patterngen.design.problem1`, giving it the **constrained envelope gradient**

    dγ*/dX = ∂ϱ/∂X + Σ_kj λ_kj ∂c_kj/∂X,     dγ*/dU' = ∂ϱ/∂U' + Σ_kj λ_kj ∂c_kj/∂U',

at the constrained minimizer θ*, with ∂ϱ/∂(X, U') that of the nominal search (the
envelope formula, :func:`~patterngen.design.problem1.gamma_star`) and the Lagrange
multipliers λ = −(Cᵀ)⁺ ∇_θ ‖Jθ − b‖² of the constrained least squares (unique on the
retained rank: the projected gradient vanishes at θ*). For the row ``c = w tr(G Δ_k)``,
``∂c/∂X = w (G (Y δA + V' δC2'))ᵀ`` and ``∂c/∂U' = w (G Y δB2')ᵀ``. This holds where the
rank of C(X, U) is locally constant, which is generic (a structural rank drop, such as the
formation's zero mode, is the same at every (X, U)); the search is a local method and
every end point is designed and verified in full, so a point where it fails is caught.
The per-direction scaling of C does not enter: its derivative multiplies C θ* = 0.

With ``robust_weight=μ`` the search minimizes the penalized objective
``ϱ + μ Σ(drift)²`` instead, whose gradient is ``∂ϱ + 2μ Σ c_kj ∂c_kj`` (the same terms
with λ = 2μ c); the returned design's ``cost`` is its ϱ.
"""

from __future__ import annotations

import numpy as np

__all__ = ["gamma_star_robust"]


def gamma_star_robust(setup, X, U, *, robust) -> tuple[float, np.ndarray, np.ndarray]:
    """Robust γ*(X, U) and its gradients ``(∂/∂X, ∂/∂U)`` in the user's signals."""
    vt, pair = setup.vtilde, setup.pair
    p = setup.form.plant
    P, Q, K, F = pair.P, pair.Q, pair.K_n, pair.F_n
    Un = setup.normalized_U(U)
    sol, info = robust.solve(vt, X, Un, nominal=False)
    Y, Vt = sol.Y, sol.Vtilde
    Delta = Y @ (p.B1 + F @ p.D2) - Vt @ p.D2  # Δ = Y B_F − Ṽ D2 (vtilde.py)
    Bo = p.B1 - X @ Delta
    Ko = K + (Un - K @ X) @ Y
    KoQ = Ko @ Q
    value = float(np.sum(Bo * (P @ Bo)) + np.sum(Ko * KoQ))  # ϱ, primal form
    GX = -2 * (P @ Bo) @ Delta.T - 2 * K.T @ (KoQ @ Y.T)  # ∂ϱ/∂X at fixed θ*
    GU = 2 * KoQ @ Y.T
    H = _multipliers(robust, info, vt, X, Un, sol)
    if H is not None:
        if info.weight is not None:
            value += float(info.weight) * _drift_squared(robust, vt, X, Un, sol)
        Vn = Y @ F - Vt  # V' = Y𝓕' − Ṽ
        for Hk, (dA, dB2, dC2) in zip(H, robust.normalized, strict=True):
            GX = GX + (Hk @ (Y @ dA + Vn @ dC2)).T  # ∂ tr(H Δ)/∂X
            GU = GU + (Hk @ Y @ dB2).T  # ∂ tr(H Δ)/∂U'
    if not setup.form.exact:
        GU = setup.form.S_u_inv @ GU  # ∂/∂U = S_u⁻ᵀ ∂/∂U', S_u symmetric
    return value, GX, GU


def _rows(robust, vt, X, Un, sol):
    """``(K, g)``: the weighted drift rows of θ* per direction."""
    Craw = robust.raw_constraints(vt.Yb, vt.F, X, Un)
    return Craw @ sol.Vtilde.ravel()


def _drift_squared(robust, vt, X, Un, sol) -> float:
    return float(np.sum(_rows(robust, vt, X, Un, sol) ** 2))


def _multipliers(robust, info, vt, X, Un, sol):
    """Per direction ``H_k = Σ_j λ_kj w_j G_j`` (r × r), or None when nothing is imposed."""
    G, w = robust.G, robust.row_weight
    K, g = len(robust.normalized), G.shape[0]
    if g == 0:
        return None
    if info.weight is not None:  # penalized: λ = 2μ c
        lam = 2.0 * info.weight * _rows(robust, vt, X, Un, sol)
    else:
        if info.rank == 0:
            return None
        Uc, s, Vt, norms = info.basis
        J, _, _ = vt.system(X, Un)
        grad = 2.0 * J.T @ sol.residual  # ∇_θ ‖Jθ − b‖² at θ*
        rank = info.rank
        scaled = -Uc[:, :rank] @ ((Vt[:rank] @ grad) / s[:rank])  # λ of the scaled rows
        lam = np.zeros((K, g))
        live = np.flatnonzero(norms > 0)
        lam[live] = scaled.reshape(live.size, g) / norms[live, None]  # rows were C_k/‖C_k‖
    return np.einsum("kj,jab->kab", lam * w[None, :], G)
