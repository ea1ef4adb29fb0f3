"""Theorem 2 as it stood before regular plants (commit 44a9eda), frozen for the tests.

A normalized plant (Assumption 3) must give bit for bit what this gives: the regular-plant
route leaves such plants untouched (patterngen.problem.normalize). Only the design's arithmetic is
kept; the checks and the result type are the library's.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

from patterngen._arrays import frozen
from patterngen.analysis.transient import transient_cost
from patterngen.design.common import check_types, resolve_xu
from patterngen.design.result import DesignResult
from patterngen.design.theorem2.controller import controller_48
from patterngen.errors import ConditioningWarning, VerificationError
from patterngen.linalg.riccati import care
from patterngen.problem.regulator import dual_regulator_basis, dual_regulator_residual

__all__ = ["design_riccati", "varrho"]

#: Relative agreement required between the primal and dual ϱ, and with transient_cost.
COST_RTOL = 1e-7
#: Largest accepted relative residual of the dual regulator equation (25).
DUAL_RTOL = 1e-9
#: ‖Ṽ‖ / max(1, ‖𝓕‖) above which the design is checked by transient_cost whatever
#: ``verify`` says, and a ConditioningWarning is issued if it passes.
FRAGILE_GAIN = 1e4


def varrho(plant, X, U, Y, V, P, Q) -> tuple[float, float]:
    """Both expressions of Theorem 2's cost ϱ(Y, V): ``(primal, dual)``.

    primal = tr(𝒫 B_o B_oᵀ + 𝒬 K_oᵀ K_o),  K_o = 𝒦T + UY,
    dual   = tr(𝒬 C_oᵀ C_o + 𝒫 F_o F_oᵀ),  F_o = XV + T𝓕,
    with T = I − XY, B_o = T B1 − X V D2, C_o = C1 T − D1 U Y (38). They agree whenever
    (Y, V) solves (25) and 𝒫, 𝒬 solve (47).
    """
    B1, B2, C1, D1, C2, D2 = plant.B1, plant.B2, plant.C1, plant.D1, plant.C2, plant.D2
    K = -B2.T @ P
    F = -Q @ C2.T
    T = np.eye(plant.n) - X @ Y  # (38)
    Bo = T @ B1 - X @ V @ D2  # (38)
    Co = C1 @ T - D1 @ U @ Y  # (38)
    Ko = K @ T + U @ Y  # Theorem 2
    Fo = X @ V + T @ F  # Theorem 2
    primal = np.sum((P @ Bo) * Bo) + np.sum((Ko @ Q) * Ko)
    dual = np.sum((Co @ Q) * Co) + np.sum((P @ Fo) * Fo)
    return float(primal), float(dual)


def design_riccati(
    plant,
    pattern,
    X=None,
    U=None,
    *,
    verify: str = "structure",
    riccati_backend: str = "auto",
) -> DesignResult:
    """Theorem 2 design; see :func:`patterngen.design` for the parameters."""
    check_types(plant, pattern)
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    A, B1, B2, C1, C2, D2 = plant.A, plant.B1, plant.B2, plant.C1, plant.C2, plant.D2
    lqr = care(A, B2, C1.T @ C1, backend=riccati_backend, name="Riccati equation (47) for 𝒫")
    kal = care(A.T, C2.T, B1 @ B1.T, backend=riccati_backend, name="Riccati equation (47) for 𝒬")
    P, K = lqr.P, lqr.K  # 𝒦 = −B2ᵀ𝒫
    Q, F = kal.P, kal.K.T  # 𝓕 = −𝒬C2ᵀ
    X, U, reg = resolve_xu(plant, pattern, X, U, K=K)
    plant.assumptions(X).require("2(i)")

    Vt, opt = _optimal_vtilde(plant, pattern, X, U, P, K, Q, F)
    Yb = opt.pop("_basis")
    Y = np.tensordot(Vt.ravel(), Yb, 1)
    V = Y @ F - Vt  # Ṽ = Y𝓕 − V (SPEC-NOTES §3)
    primal, dual = varrho(plant, X, U, Y, V, P, Q)
    h2 = float(np.sum(B1 * (P @ B1)) + np.sum(K * (K @ Q)))  # ϱ(0, 0), the LQG cost
    ref = max(abs(primal), abs(dual), h2, np.finfo(float).tiny)  # scale of cost errors
    residuals = {
        "riccati_P": lqr.residual,
        "riccati_Q": kal.residual,
        **reg,
        "dual_regulator": dual_regulator_residual(A, C2, pattern.Lam, Y, V),
        "optimality": opt["stationarity"],
        "cost_primal_dual": abs(primal - dual) / ref,
        "cost_least_squares": abs(opt["objective"] - primal) / ref,
    }
    gain = float(np.linalg.norm(Vt)) / max(1.0, float(np.linalg.norm(F)))
    fragile = gain > FRAGILE_GAIN
    why = (
        f"; the optimum needs a generator gain ‖Ṽ‖ = {gain:.1e} ‖𝓕‖ (γ* ≈ {primal:.3g} "
        f"against the LQG cost {h2:.3g}, e.g. Λ absorbs every plant mode), which "
        "floating point cannot realize"
        if fragile
        else ""
    )
    _check(residuals, why)
    controller = controller_48(plant, pattern, X, U, K, F, Vt)
    poles = np.concatenate(
        [lqr.closed_loop_eigenvalues, pattern.eigenvalues(), kal.closed_loop_eigenvalues]
    )
    details = {"cost_dual": dual, "cost_h2": h2, "generator_gain_ratio": gain}
    if verify == "full" or fragile:  # the algebra of Appendix D is not enough at such gains
        tc = transient_cost(plant, pattern, controller, X=X)
        if tc.cost is None or not np.isfinite(tc.cost):
            raise VerificationError(
                f"Theorem 2 controller failed the independent check: {tc.reason}{why}"
            )
        gap = abs(tc.cost - primal) / ref
        residuals["cost_independent"] = gap
        details["cost_independent"] = tc.cost
        # the independent evaluation is itself only as accurate as the closed loop's
        # pattern/transient separation allows (AdmissibilityReport.rounding_bound)
        if gap > max(COST_RTOL, tc.admissibility.rounding_bound):
            raise VerificationError(
                f"Theorem 2 cost {primal:.10g} disagrees with the independent "
                f"transient_cost {tc.cost:.10g} (relative {gap:.1e}){why}"
            )
        if fragile:
            warnings.warn(
                f"the optimal generator gain ‖Ṽ‖ is {gain:.1e} times the Kalman gain ‖𝓕‖ "
                f"(γ* = {primal:.3g} against the LQG cost {h2:.3g}): the design passed the "
                "independent check, but it is numerically fragile",
                ConditioningWarning,
                stacklevel=3,
            )
    Ycl = np.hstack([Y, -Y, np.eye(pattern.r)])  # ρ = ξ + Y(x − x̂), Appendix D
    W = Y @ B1 + V @ D2  # (31)
    Z = C1 @ X + plant.D1 @ U  # (12)
    return DesignResult(
        plant=plant,
        pattern=pattern,
        method="riccati",
        cost=primal,
        X=frozen(X),
        U=frozen(U),
        Y=frozen(Y),
        V=frozen(V),
        Vtilde=frozen(Vt),
        W=frozen(W),
        Z=frozen(Z),
        P=P,
        Q=Q,
        K=K,
        F=frozen(F),
        controller=controller,
        closed_loop_poles=frozen(poles),
        Y_cl=frozen(Ycl),
        residuals=residuals,
        verification=verify,
        details=details,
    )


def _check(residuals: dict[str, float], why: str = "") -> None:
    limits = {
        "dual_regulator": DUAL_RTOL,
        "optimality": 1e-8,
        "cost_primal_dual": COST_RTOL,
        "cost_least_squares": COST_RTOL,
    }
    for key, limit in limits.items():
        if not residuals[key] <= limit:
            raise VerificationError(
                f"Theorem 2 self-check '{key}' failed: {residuals[key]:.2e} "
                f"> {limit:.0e}; the design was not returned{why}"
            )


def _optimal_vtilde(plant, pattern, X, U, P, K, Q, F):
    """Minimize ϱ over Ṽ as the linear least-squares problem ϱ = c₀ + ‖J ṽ − b‖².

    With Y = Y(Ṽ) linear, Δ := Y B_F − Ṽ D2 (B_F := B1 + 𝓕D2) and N := U − 𝒦X,
    B_o = B1 − XΔ and K_o = 𝒦 + NY (Theorem 2 with V = Y𝓕 − Ṽ), so

        tr(𝒫B_oB_oᵀ) = tr(B1ᵀ𝒫B1) − ‖c‖² + ‖L_xᵀΔ − c‖²,   L_xL_xᵀ = Xᵀ𝒫X, L_x c = Xᵀ𝒫B1,
        tr(𝒬K_oᵀK_o) = tr(𝒦𝒬𝒦ᵀ) − ‖D‖² + ‖L_nᵀY L_q + D‖²,  L_nL_nᵀ = NᵀN, L_qL_qᵀ = 𝒬,
                                                          L_n D = Nᵀ𝒦L_q.
    """
    B1, D2, C2, A = plant.B1, plant.D2, plant.C2, plant.A
    r, ny = pattern.r, plant.n_y
    m = r * ny
    Yb = dual_regulator_basis(A, C2, pattern.Lam, F)  # (m, r, n): Y for Ṽ = E_ij
    BF = B1 + F @ D2
    N = U - K @ X
    Lx, Lx_pinv = _psd_factor(X.T @ P @ X)
    Ln, Ln_pinv = _psd_factor(N.T @ N)
    Lq = _psd_factor_large(Q)
    c = Lx_pinv @ (X.T @ P @ B1)
    D = Ln_pinv @ (N.T @ K @ Lq)
    E = np.zeros((m, r, plant.n_w))
    for i in range(r):
        E[i * ny : (i + 1) * ny, i, :] = D2  # Ṽ D2 for Ṽ = E_ij
    Delta = Yb @ BF - E
    J1 = np.einsum("rk,mrw->mkw", Lx, Delta).reshape(m, -1)
    J2 = np.einsum("rk,mrq->mkq", Ln, Yb @ Lq).reshape(m, -1)
    J = np.hstack([J1, J2]).T
    b = np.concatenate([c.ravel(), -D.ravel()])
    const = (
        np.sum(B1 * (P @ B1)) - c.ravel() @ c.ravel() + np.sum(K * (K @ Q)) - D.ravel() @ D.ravel()
    )
    if J.shape[0] == 0 or not np.any(J):
        v = np.zeros(m)
    else:
        v, *_ = sla.lstsq(J, b, lapack_driver="gelsd")
    res = J @ v - b
    grad = J.T @ res
    scale = np.linalg.norm(J) * (np.linalg.norm(J) * np.linalg.norm(v) + np.linalg.norm(b))
    info = {
        "objective": float(const + res @ res),
        "stationarity": float(np.linalg.norm(grad) / scale) if scale > 0 else 0.0,
        "_basis": Yb,
    }
    return v.reshape(r, ny), info


def _psd_factor(M):
    """``L`` (k columns) with ``M = L Lᵀ`` for a small PSD M, and the pseudo-inverse of L."""
    w, E = np.linalg.eigh((M + M.T) / 2)
    keep = w > max(w.max(initial=0.0), 0.0) * M.shape[0] * 1e-14
    L = E[:, keep] * np.sqrt(w[keep])
    return L, (E[:, keep] / np.sqrt(w[keep])).T


def _psd_factor_large(M):
    """``L`` with ``M = L Lᵀ`` for a large PSD M, by pivoted Cholesky (LAPACK ?pstrf)."""
    n = M.shape[0]
    c, piv, rank, info = lapack.dpstrf((M + M.T) / 2, lower=1)
    if info < 0:
        raise VerificationError(f"pivoted Cholesky of 𝒬 failed (info = {info})")
    L = np.tril(c)[:, :rank]
    out = np.zeros((n, rank))
    out[piv - 1] = L
    return out
