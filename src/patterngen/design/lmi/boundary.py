"""Off the boundary of (45): a strictly feasible point a stated fraction above the optimum
(the back-off), and the controller of Lemma 4 at the LMI's (Y, V).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 1, Lemmas 3 and 4.

**Back-off.** The infimum of tr(℧) over the strict LMIs (45) is not attained (Appendix D)
and the reconstruction (46) needs T = I − XY and R = P̂ − 𝒫̄ invertible. Where the
solver's end point is too close to the boundary for (46) — det(I − XY) → 0 (Lemma 3:
γ* = 0 when Λ absorbs every plant mode), R singular (γ* ≪ the LQG cost) — we give up a
stated fraction δ and solve the ``"margin"`` program of
:func:`~patterngen.design.lmi.sdp.solve_theorem1`,

    maximize t  subject to  tr(℧) ≤ β + δ·s,  (45) with margin t,  He(Ω T) ⪰ 2tI,

with β the optimum and ``s = max(|β|, SCALE_FLOOR · γ_LQG)`` (γ* = 0 has no relative
unit). Any point with t > 0 is strictly feasible, so (46) exists there and Theorem 1 gives
a controller of cost ≤ tr(℧) ≤ β + δs. Ω is the orthogonal polar factor of
``T_σ = (1 − σ)T* + σI`` (T* the optimum's T, ``σ = δs / (γ_LQG − β)``): by convexity of
(45) the σ-combination of the optimal point and the LQG point ((Y, V) = 0, T = I, cost
γ_LQG) meets the level, and ``He(Ω T_σ) = 2|T_σ| ⪰ 2σ_min(T_σ)I``, so the program is
strictly feasible whenever T_σ is invertible (all but finitely many σ). The margin of the
℧ block is weighted by level/n_w (``L2 ⪰ t·diag(I, level/n_w I)``): tr(℧) ≤ level caps
a uniform margin at level/n_w, which for γ* = 0 was 1e-12 in the minimization's scaling,
below Clarabel's tolerance (rescaling w so that the level is 1 instead made B1 600 times
larger and t 1e-9). δ runs through BACKOFFS; the first δ whose controller passes the
independent check ends the search. The naive version recorded before (no Ω, one δ = 1e-6,
cart–pendulum) was ill-posed for Clarabel: "optimal" margins of −1e-5, i.e. (1 + 1e-6)β
was below the solver's own accuracy of the infimum; the sequence of δ and the independent
check make that harmless (measured: design/lmi.py).

**Lemma 4.** With (Y, V) fixed, Problem 2 is the standard H2 problem of the augmented
plant (37); its optimal Φ (two CAREs with cross terms) mapped by (40) is the best
controller (10) for that (Y, V), with no R⁻¹ and no solver tolerance in it. :func:`lemma4`
builds it at the minimization's (Y, V) (measured: where Clarabel's (Q, P, G, H) were off
by 3.5e-6 its (Y, V) were within 1.4e-9). For a singular plant (37) is singular too; its
singular directions are penalized with weight ε (``z_s ← (z_s, ε w₁ N1ᵀu)``,
``y ← y + ε w₂ N2 w'``), a regular problem whose controllers cost, on the singular
plant, at most their regularized cost; ε runs through REGULARIZATIONS and every
controller that passes the check is a candidate (smaller ε is closer to the infimum but
has gains ~1/ε, and beyond ~1e7 transient_cost cannot resolve the closed-loop spectrum).
With ``delta > 0`` it is taken at ``(1 − σ)(Y, V)`` (cost ≤ β + δs by convexity).
"""

from __future__ import annotations

import numpy as np

from ...errors import RiccatiError
from ...linalg.riccati import care
from .controller import Reconstruction
from .scaling import input_weight
from .sdp import singular_structure

__all__ = [
    "BACKOFFS",
    "FALLBACK_EPS",
    "REGULARIZATIONS",
    "SCALE_FLOOR",
    "back_off",
    "lemma4",
    "polar_direction",
]

#: The fractions δ tried, in this order, until the controller verifies. δ = 1 (a level of
#: 2β, or 1e-6 γ_LQG at γ* = 0) was needed once: at γ* = 0 (r = 4 > n = 2, seed 4988 in
#: tests/test_lmi.py) every point below it had gains ~1e12 that transient_cost could not
#: resolve.
BACKOFFS = (1e-6, 1e-4, 1e-2, 1.0)
#: The unit s of the back-off is max(|β|, SCALE_FLOOR · γ_LQG).
SCALE_FLOOR = 1e-6
#: Clarabel's (tolerance, equilibration) for the margin program.
SETTINGS = ((1e-9, False), (1e-8, True))
#: The weights ε of the regularization of (37) for a singular plant, all tried.
REGULARIZATIONS = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4)
#: ε of the last resort (Lemma 4 with back-off) for a singular plant.
FALLBACK_EPS = 1e-5
#: Residual accepted from the two CAREs of Lemma 4 (the controller is checked anyway).
CARE_RTOL = 1e-6
#: Lemma 4 needs T⁻¹: beyond this cond(I − XY) it backs off first (σ > 0).
COND_T_MAX = 1e8


def polar_direction(T_opt, sigma: float) -> np.ndarray:
    """Ω = Wᵀ for the polar decomposition ``T_σ = W |T_σ|``, ``T_σ = (1 − σ)T* + σI``.

    Examples
    --------
    >>> polar_direction(np.diag([-2.0, 0.0]), 0.5).tolist()  # T_σ = diag(−0.5, 0.5)
    [[-1.0, 0.0], [0.0, 1.0]]
    """
    n = T_opt.shape[0]
    Ts = (1.0 - sigma) * T_opt + sigma * np.eye(n)
    Uu, _, Vt = np.linalg.svd(Ts)
    return (Uu @ Vt).T


def back_off(run, ref):
    """Solve the margin program for δ in BACKOFFS from the minimization ``ref``.

    ``run`` is the route's :class:`~patterngen.design.lmi.candidates.Run`: it solves, logs and
    verifies, and knows the unit s and σ(δ). Returns the candidates made; stops at the
    first with a verified cost.
    """
    scaling, sol = ref["scaling"], ref["sol"]
    data = scaling.apply(run.plant, run.X, run.U)
    T_opt = np.eye(run.plant.n) - data.X @ sol["Y"]
    out = []
    for delta in BACKOFFS:
        Omega = polar_direction(T_opt, run.sigma(ref, delta))
        level = max(ref["objective"] + delta * run.scale, delta * run.scale / 2)
        level *= scaling.cw**2  # in the scaled units of tr(℧)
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


def lemma4(run, ref, eps: float, delta: float = 0.0) -> dict:
    """The candidate of Lemma 4 at the optimum's (Y, V): Φ the H2-optimal controller of
    the augmented plant (37), its singular directions penalized by ε (module docstring),
    mapped to (10) by (40). With ``delta > 0``, at ``(1 − σ)(Y, V)`` (the back-off's σ).
    """
    scaling, sol = ref["scaling"], ref["sol"]
    d = scaling.apply(run.plant, run.X, run.U)
    A, B1, B2, C1, D1, C2, D2, X, U = d.A, d.B1, d.B2, d.C1, d.D1, d.C2, d.D2, d.X, d.U
    Lam = run.pattern.Lam
    sigma = run.sigma(ref, delta)
    Y, V = (1.0 - sigma) * sol["Y"], (1.0 - sigma) * sol["V"]
    out = {"objective": ref["objective"], "cost": None, "sol": sol, "scaling": scaling}
    out.update(kind="lemma4", delta=delta, eps=eps, credible=False, status="lemma4")
    n = A.shape[0]
    T = np.eye(n) - X @ Y  # (38)
    try:
        Ti = np.linalg.inv(T)
        if np.linalg.cond(T) > COND_T_MAX:
            raise np.linalg.LinAlgError(f"cond(I − XY) = {np.linalg.cond(T):.1e}")
        Bo = T @ B1 - X @ V @ D2  # (38)
        Ca = (C1 @ T - D1 @ U @ Y) @ Ti  # C_o T⁻¹, (38)
        Aa, C2a = (A - X @ Lam @ Y) @ Ti, C2 @ Ti  # (37) in x_a = T χ_o
        sg = singular_structure(D1, D2, B2, C2a)
        w1 = eps * input_weight(D1, Ca, B2, Aa)
        w2 = eps * input_weight(D2.T, Bo.T, C2a.T, Aa.T)
        D1r = np.vstack([D1, w1 * sg.N1.T])  # z_s ← (z_s, ε w₁ N1ᵀ u)
        Car = np.vstack([Ca, np.zeros((sg.N1.shape[1], n))])
        D2r = np.hstack([D2, w2 * sg.N2])  # y ← y + ε w₂ N2 w'
        Bor = np.hstack([Bo, np.zeros((n, sg.N2.shape[1]))])
        kw = {"backend": "scipy", "rtol": CARE_RTOL}
        lqr = care(Aa, B2, Car.T @ Car, D1r.T @ D1r, Car.T @ D1r, name="Lemma 4, LQR", **kw)
        kal = care(Aa.T, C2a.T, Bor @ Bor.T, D2r @ D2r.T, Bor @ D2r.T, name="Lemma 4, KF", **kw)
    except (np.linalg.LinAlgError, RiccatiError, ValueError) as e:
        out["reason"] = f"Lemma 4 at ε = {eps:.0e}: {e}"
        return out
    Fx, Lx = lqr.K, kal.K.T
    # Φ: x̂' = A_a x̂ + B2 u + L(C2a x̂ − y), u = F x̂, in the state q = −x̂ of Appendix D
    # (there B_φ = T𝓕 + XV and C_φ = −UYT⁻¹ − 𝒦), so that Ỹ = Y gives (48)'s Ṽ = Y𝓕 − V
    phi = Reconstruction(
        Aa + B2 @ Fx + Lx @ C2a, Lx, -Fx, np.zeros((B2.shape[1], C2.shape[0])),
        Fx, lqr.P, float(np.linalg.cond(T)), float("nan"), float("nan"),
    )  # fmt: skip
    return run.verify(out, phi, d, scaling, Y, V)
