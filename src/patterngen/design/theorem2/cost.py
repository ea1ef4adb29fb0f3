"""Theorem 2's cost ϱ in its two forms, for both time bases.

For (Y, V) solving (25), T = I − XY, B_o = TB1 − XVD2, C_o = C1T − D1UY (38), and in
discrete time the direct term D of (48d),

    primal = tr(𝒫 B_D B_Dᵀ) + tr(R̃ K_D 𝒬 K_Dᵀ) + tr(R_u D R_y Dᵀ),
    dual   = tr(𝒬 C_Dᵀ C_D) + tr(𝒫 F_D S̃ F_Dᵀ) + tr(R_u D R_y Dᵀ),

    B_D = B_o + B2 D D2,   K_D = 𝒦T + UY − D C2,
    C_D = C_o + D1 D C2,   F_D = T𝓕 + XV − B2 D,

with R_u = D1ᵀD1, R_y = D2D2ᵀ and the gains and weights of the time base: in continuous
time D = 0, R̃ = R_u, S̃ = R_y and these are Theorem 2's two forms of ϱ(Y, V) (as printed
under Assumption 3, where R_u = R_y = I); in discrete time R̃ = R_u + B2ᵀ𝒫B2,
S̃ = R_y + C2𝒬C2ᵀ, 𝒦 = −R̃⁻¹(B2ᵀ𝒫A + D1ᵀC1), 𝓕 = −(A𝒬C2ᵀ + B1D2ᵀ)S̃⁻¹ (the discrete
counterparts, ``docs/discrete_theorem2.md``: the transient cost of (48d), proved there and
checked against the independent evaluator and SLICOT SB10ED). They agree whenever (Y, V)
solves (25) and 𝒫, 𝒬 solve their Riccati equations.
"""

from __future__ import annotations

import numpy as np

__all__ = ["forms", "varrho"]


def forms(B1, B2, C1, C2, D1, D2, X, U, Y, V, D, P, Q, K, F, Rt, St) -> tuple[float, float]:
    """``(primal, dual)`` from given gains 𝒦, 𝓕 and weights R̃, S̃ (D = None: continuous)."""
    T = np.eye(X.shape[0]) - X @ Y  # (38)
    Bo = T @ B1 - X @ V @ D2  # (38)
    Co = C1 @ T - D1 @ U @ Y  # (38)
    Ko = K @ T + U @ Y  # Theorem 2
    Fo = X @ V + T @ F  # Theorem 2
    direct = 0.0
    if D is not None:
        Bo = Bo + B2 @ D @ D2
        Ko = Ko - D @ C2
        Co = Co + D1 @ D @ C2
        Fo = Fo - B2 @ D
        direct = float(np.sum(D * ((D1.T @ D1) @ D @ (D2 @ D2.T))))  # ‖D1 D D2‖²_F
    primal = np.sum((P @ Bo) * Bo) + np.sum((Ko @ Q) * (Rt @ Ko)) + direct
    dual = np.sum((Co @ Q) * Co) + np.sum((P @ Fo) * (Fo @ St)) + direct
    return float(primal), float(dual)


def varrho(plant, X, U, Y, V, P, Q, D=None) -> tuple[float, float]:
    """Both expressions of Theorem 2's cost ϱ(Y, V) (ϱ(Y, V, D) in discrete time),
    ``(primal, dual)``, in the user's signals.

    The gains and weights (𝒦, 𝓕, R̃, S̃) are computed here from 𝒫, 𝒬 and the plant as it
    is (no normalization, module docstring), so the function is an independent check of
    the normalized algebra of the design. For a discrete plant D is the direct term of
    (48d) (zero when omitted).

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> res = pg.design(plant, pattern, X=X, U=U)
    >>> p, d = varrho(plant, X, U, res.Y, res.V, res.P, res.Q)
    >>> bool(abs(p - res.cost) < 1e-9 * res.cost and abs(p - d) < 1e-9 * p)
    True
    """
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    X, U, Y, V, P, Q = (np.asarray(M, dtype=float) for M in (X, U, Y, V, P, Q))
    Ru, Ry = D1.T @ D1, D2 @ D2.T
    if plant.discrete:
        D = np.zeros((plant.n_u, plant.n_y)) if D is None else np.asarray(D, dtype=float)
        Rt, St = Ru + B2.T @ P @ B2, Ry + C2 @ Q @ C2.T
        K = -np.linalg.solve(Rt, B2.T @ P @ A + D1.T @ C1)  # 𝒦
        F = -np.linalg.solve(St, C2 @ Q @ A.T + D2 @ B1.T).T  # 𝓕 (predictor)
    else:
        D, Rt, St = None, Ru, Ry
        K = -np.linalg.solve(Ru, B2.T @ P + D1.T @ C1)  # 𝒦 = −R_u⁻¹(B2ᵀ𝒫 + D1ᵀC1)
        F = -np.linalg.solve(Ry, C2 @ Q + D2 @ B1.T).T  # 𝓕 = −(𝒬C2ᵀ + B1D2ᵀ)R_y⁻¹
    return forms(B1, B2, C1, C2, D1, D2, X, U, Y, V, D, P, Q, K, F, Rt, St)
