"""Independent references for the Theorem 2 route, written without the library's algebra.

``best_48``: the best controller of the form (48) with the cross-term gains computed by
scipy (weights R_u = D1ᵀD1, R_y = D2D2ᵀ as they are: no normalization), the best being
found over the whole solution set of (25) with the cost of each controller evaluated by
the independent :func:`patterngen.transient_cost`. The cost of (48) is a quadratic
function of (Y, V) (Appendix D), so it is recovered exactly from 1 + m + m(m+1)/2
evaluations (m = r·n_y) and minimized in closed form.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

import patterngen as pg
from patterngen.design.theorem2.controller import controller_48


def scipy_gains(plant):
    """(𝒦, 𝓕) of (47) with cross terms and weights, by scipy, in the user's signals."""
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    Ru, Ry = D1.T @ D1, D2 @ D2.T
    P = sla.solve_continuous_are(A, B2, C1.T @ C1, Ru, s=C1.T @ D1)
    Q = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, Ry, s=B1 @ D2.T)
    K = -np.linalg.solve(Ru, B2.T @ P + D1.T @ C1)  # u = 𝒦x
    F = -np.linalg.solve(Ry, C2 @ Q + D2 @ B1.T).T  # x̂' = … + 𝓕(C2x̂ − y)
    return K, F


def cost_48(plant, pattern, X, U, K, F, Y, V, *, report=False):
    """transient_cost of (48) built from (Y, V) (None if not admissible); with
    ``report=True`` the whole TransientCost (for its rounding_bound)."""
    ctrl = controller_48(plant, pattern, X, U, K, F, Y @ F - V)
    tc = pg.transient_cost(plant, pattern, ctrl, X=X)
    return tc if report else tc.cost


def best_48(plant, pattern, X, U):
    """min over (25) of the transient cost of (48) with scipy's gains: ``(cost, Y, V)``."""
    K, F = scipy_gains(plant)
    dual = pg.solve_dual_regulator(plant, pattern)
    Yb, Vb = dual.Y_basis, dual.V_basis
    m = Yb.shape[0]

    def f(c):
        return cost_48(plant, pattern, X, U, K, F, np.tensordot(c, Yb, 1), np.tensordot(c, Vb, 1))

    f0 = f(np.zeros(m))
    if m == 0:
        return f0, np.zeros((pattern.r, plant.n)), np.zeros((pattern.r, plant.n_y))
    E = np.eye(m)
    fp = np.array([f(E[i]) for i in range(m)])
    fm = np.array([f(-E[i]) for i in range(m)])
    g = (fp - fm) / 2
    H = np.diag(fp + fm - 2 * f0)
    for i in range(m):
        for j in range(i + 1, m):
            H[i, j] = H[j, i] = f(E[i] + E[j]) - f0 - g[i] - g[j] - (H[i, i] + H[j, j]) / 2
    c = -np.linalg.lstsq(H, g, rcond=1e-12)[0]
    Y, V = np.tensordot(c, Yb, 1), np.tensordot(c, Vb, 1)
    return f(c), Y, V
