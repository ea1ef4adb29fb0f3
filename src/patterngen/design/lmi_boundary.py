"""Off the boundary of (45): a strictly feasible point a stated fraction above the optimum,
and, for singular plants, a regularized problem whose optimum is attained.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 1, Lemmas 3 and 4.

**Back-off.** The infimum of tr(℧) over the strict LMIs (45) is not attained (Appendix D)
and the reconstruction (46) needs T = I − XY and R = P̂ − 𝒫̄ invertible. Where the
solver's end point is too close to the boundary for (46) — det(I − XY) → 0 (Lemma 3:
γ* = 0 when Λ absorbs every plant mode), R singular (γ* ≪ the LQG cost) — we give up a
stated fraction δ and solve the ``"margin"`` program of
:func:`~patterngen.design.lmi_sdp.solve_theorem1`,

    maximize t  subject to  tr(℧) ≤ β + δ·s,  (45) with margin t,  He(Ω T) ⪰ 2tI,

with β the optimum and ``s = max(|β|, SCALE_FLOOR · γ_LQG)`` (γ* = 0 has no relative
unit). Any point with t > 0 is strictly feasible, so (46) exists there and Theorem 1 gives
a controller of cost ≤ tr(℧) ≤ β + δs. Ω is the orthogonal polar factor of
``T_σ = (1 − σ)T* + σI`` (T* the optimum's T, ``σ = δs / (γ_LQG − β)``): by convexity of
(45) the σ-combination of the optimal point and the LQG point ((Y, V) = 0, T = I, cost
γ_LQG) meets the level, and ``He(Ω T_σ) = 2|T_σ| ⪰ 2σ_min(T_σ)I``, so the program is
strictly feasible whenever T_σ is invertible (all but finitely many σ). δ runs through
BACKOFFS; the first δ whose controller passes the independent check ends the search.
The naive version (no Ω, δ = 1e-6, cart–pendulum) was ill-posed for Clarabel: it
reported "optimal" margins of −1e-5, i.e. (1 + 1e-6)β was below the solver's own
accuracy of the infimum; the sequence of δ and the independent check handle that.

**Regularization** (singular plants: D1 or D2 rank deficient). The infimum of a singular
H2 problem is approached by gains that grow without bound. When no point of the singular
LMI (split form) gives a verified controller near β, :func:`regularized_plant` penalizes
the singular directions with weight ε: ``z ← (z, ε w₁ N1ᵀu)``, ``y ← y + ε w₂ N2 w'``,
``w ← (w, w')``, a regular plant whose optimum is attained and whose cost for any
controller is the singular cost plus the penalty, hence ≥ it; its controllers are
evaluated on the singular plant by the independent check. ε runs through REGULARIZATIONS.
"""

from __future__ import annotations

import numpy as np

from ..plant import GeneralizedPlant
from .lmi_scaling import input_weight
from .lmi_sdp import singular_structure

__all__ = [
    "BACKOFFS",
    "REGULARIZATIONS",
    "SCALE_FLOOR",
    "back_off",
    "polar_direction",
    "regularized_plant",
]

#: The fractions δ tried, in this order, until the controller verifies.
BACKOFFS = (1e-6, 1e-4, 1e-2)
#: The unit s of the back-off is max(|β|, SCALE_FLOOR · γ_LQG).
SCALE_FLOOR = 1e-6
#: Clarabel's (tolerance, equilibration) for the margin program.
SETTINGS = ((1e-9, False), (1e-8, True))
#: The weights ε of the regularization of a singular plant, in this order.
REGULARIZATIONS = (1e-6, 1e-4)


def polar_direction(T_opt, sigma: float) -> np.ndarray:
    """Ω = Wᵀ for the polar decomposition ``T_σ = W |T_σ|``, ``T_σ = (1 − σ)T* + σI``.

    Examples
    --------
    >>> polar_direction(np.diag([-1.0, 0.0]), 0.5).tolist()  # T_σ = diag(−0.5, 0.5)
    [[-1.0, 0.0], [0.0, 1.0]]
    """
    n = T_opt.shape[0]
    Ts = (1.0 - sigma) * T_opt + sigma * np.eye(n)
    Uu, _, Vt = np.linalg.svd(Ts)
    return (Uu @ Vt).T


def back_off(run, ref, scale, cost_lqg):
    """Solve the margin program for δ in BACKOFFS from the minimization ``ref``.

    ``run`` is the route's :class:`~patterngen.design.lmi._Run` (it solves, logs and
    verifies), ``scale`` the unit s and ``cost_lqg`` γ_LQG (None if unknown). Returns the
    candidates made; stops at the first with a verified cost.
    """
    scaling, sol = ref["scaling"], ref["sol"]
    data = scaling.apply(run.plant, run.X, run.U)
    beta = ref["objective"]
    T_opt = np.eye(run.plant.n) - data.X @ sol["Y"]
    span = (cost_lqg - beta) if cost_lqg is not None else np.inf
    out = []
    for delta in BACKOFFS:
        sigma = float(np.clip(delta * scale / span, 0.0, 1.0)) if span > 0 else 1.0
        Omega = polar_direction(T_opt, sigma)
        level = (beta + delta * scale) * scaling.cw**2  # in the scaled units of tr(℧)
        for tol, equilibrate in SETTINGS:
            cand = run.solve(
                scaling, tol, equilibrate, kind="margin", delta=delta, level=level, Omega=Omega
            )
            if cand is None:
                continue
            out.append(cand)
            if cand["cost"] is not None:
                return out
            if cand["status"] == "optimal":
                break
    return out


def regularized_plant(plant: GeneralizedPlant, eps: float) -> GeneralizedPlant:
    """The plant with the singular directions of D1 and D2 penalized by ε (module docstring).

    Examples
    --------
    >>> p = GeneralizedPlant(A=[[-1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], D1=[[0.0]],
    ...                      C2=[[1.0]], D2=[[1.0]])
    >>> r = regularized_plant(p, 1e-3)
    >>> r.D1.ravel().tolist(), r.B1.shape, r.D2.shape  # z gains 1e-3·u, w is unchanged
    ([0.0, 0.001], (1, 1), (1, 1))
    """
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    sg = singular_structure(D1, D2, B2, C2)
    n, k1, k2 = plant.n, sg.N1.shape[1], sg.N2.shape[1]
    w1 = eps * input_weight(D1, C1, B2, A)
    w2 = eps * input_weight(D2.T, B1.T, C2.T, A.T)
    return GeneralizedPlant(
        A=A,
        B1=np.hstack([B1, np.zeros((n, k2))]),
        B2=B2,
        C1=np.vstack([C1, np.zeros((k1, n))]),
        D1=np.vstack([D1, w1 * sg.N1.T]),  # z ← (z, ε w₁ N1ᵀ u)
        C2=C2,
        D2=np.hstack([D2, w2 * sg.N2]),  # y ← y + ε w₂ N2 w'
        Cp=plant.Cp,
        Dp=plant.Dp,
    )
