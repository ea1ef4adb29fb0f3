"""The naive Theorem 2 route a researcher would write from the paper (a peer, not library code).

Two scipy CAREs, then the (Y, V) problem as one dense equality-constrained quadratic
program in (vec Y, vec V): the KKT matrix has size (r(n + n_y) + r n)², e.g. 345 MiB at
n = 800 (r = 4, n_y = 80). Row-major vec: vec(M X N) = (M ⊗ Nᵀ) vec X.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla


def naive_design(plant, pattern, X, U):
    """Return (cost, Y, V, kkt_bytes) of Theorem 2 by Kronecker products and a dense KKT."""
    A, B1, B2, C1, C2, D2 = plant.A, plant.B1, plant.B2, plant.C1, plant.C2, plant.D2
    n, ny, r = plant.n, plant.n_y, pattern.r
    P = sla.solve_continuous_are(A, B2, C1.T @ C1, np.eye(plant.n_u))
    Q = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, np.eye(ny))
    K = -B2.T @ P
    N = U - K @ X
    # ϱ = ‖𝒫^½ B_o‖² + ‖K_o 𝒬^½‖² with vec(B_o) = vec(B1) − (X ⊗ B1ᵀ) y − (X ⊗ D2ᵀ) v and
    # vec(K_o) = vec(𝒦) + (N ⊗ I) y; the Hessian blocks by the mixed-product rule
    # (M ⊗ N)ᵀ(P ⊗ I)(M ⊗ N) = (MᵀPM) ⊗ (NᵀN): dense (r(n + n_y))², no n·n_w-sized factors.
    XPX = X.T @ P @ X
    Hyy = np.kron(XPX, B1 @ B1.T) + np.kron(N.T @ N, Q)
    Hyv = np.kron(XPX, B1 @ D2.T)
    Hvv = np.kron(XPX, D2 @ D2.T)
    H = 2 * np.block([[Hyy, Hyv], [Hyv.T, Hvv]])
    g = 2 * np.concatenate(
        [-(X.T @ P @ B1 @ B1.T).ravel() + (N.T @ K @ Q).ravel(), -(X.T @ P @ B1 @ D2.T).ravel()]
    )
    const = np.sum(B1 * (P @ B1)) + np.sum(K * (K @ Q))
    In = np.eye(n)
    # (25): (Λ ⊗ I) y − (I ⊗ Aᵀ) y − (I ⊗ C2ᵀ) v = 0
    C = np.hstack([np.kron(pattern.Lam, In) - np.kron(np.eye(r), A.T), -np.kron(np.eye(r), C2.T)])
    m = C.shape[0]
    KKT = np.block([[H, C.T], [C, np.zeros((m, m))]])
    rhs = np.concatenate([-g, np.zeros(m)])
    try:
        sol = np.linalg.solve(KKT, rhs)
    except np.linalg.LinAlgError:
        sol = np.linalg.lstsq(KKT, rhs, rcond=None)[0]
    theta = sol[: H.shape[0]]
    cost = float(const + g @ theta + 0.5 * theta @ H @ theta)
    Y = theta[: r * n].reshape(r, n)
    V = theta[r * n :].reshape(r, ny)
    return cost, Y, V, KKT.nbytes
