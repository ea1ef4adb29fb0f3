"""Theorem 2: the optimal pattern-generation controller from two Riccati equations.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 2 and Appendix D.

Theorem 2 is stated under Assumption 3; this route solves it for every *regular* plant
(D1 of full column rank, D2 of full row rank), of which Assumption 3 is the special case:

0. Normalize u and y exactly (:mod:`patterngen.normalize`): ``D1ᵀD1 = I``, ``D2D2ᵀ = I``,
   cross terms ``D1ᵀC1``, ``B1D2ᵀ`` kept. Plants that satisfy Assumption 3 are not touched.
1. The LQR and Kalman Riccati equations (47) with the cross terms (Lemma 5's form,
   :mod:`patterngen.design.h2`) give 𝒫, 𝒦 = −(B2ᵀ𝒫 + D1ᵀC1) and 𝒬, 𝓕 = −(𝒬C2ᵀ + B1D2ᵀ).
2. (Y, V) minimizes the convex quadratic ϱ(Y, V) subject to (25). Following SPEC-NOTES §3
   we substitute Ṽ = Y𝓕 − V, so that (25) reads ``Y(A + 𝓕C2) − ΛY = ṼC2`` and fixes Y
   from Ṽ even when spec(A) ∩ spec(Λ) ≠ ∅; ϱ is then an unconstrained least-squares
   problem in the r·n_y entries of Ṽ (:mod:`patterngen.design.vtilde`, which also says
   why ϱ and (48) keep their form with cross terms).
3. The controller is (48), assembled in the user's signals.

Every field of the result (𝒦, 𝓕, Y, V, Ṽ, W, the controller, the residuals of (9) and
(25)) is in the user's own signals u and y; the Riccati residuals are those of the
normalized equations (the same 𝒫 and 𝒬).

The cost of a design is that of the two Riccati solves plus O(r n³) (r LU factorizations
and an ordered Schur form of A for the assumption checks) and O(r² n_y n²); memory is O(n²).
"""

from __future__ import annotations

import warnings

import numpy as np

from .._arrays import frozen
from ..analysis.transient import transient_cost
from ..errors import ConditioningWarning, VerificationError
from ..normalize import regular_form
from ..regulator import dual_regulator_residual
from .common import check_types, resolve_xu
from .controller import controller_48
from .h2 import riccati_pair
from .result import DesignResult
from .vtilde import VtildeProblem, varrho_normalized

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

    primal = tr(𝒫 B_o B_oᵀ + 𝒬 K_oᵀ R_u K_o),  K_o = 𝒦T + UY,
    dual   = tr(𝒬 C_oᵀ C_o + 𝒫 F_o R_y F_oᵀ),  F_o = XV + T𝓕,
    with T = I − XY, B_o = T B1 − X V D2, C_o = C1 T − D1 U Y (38), R_u = D1ᵀD1,
    R_y = D2D2ᵀ and the cross-term gains 𝒦 = −R_u⁻¹(B2ᵀ𝒫 + D1ᵀC1),
    𝓕 = −(𝒬C2ᵀ + B1D2ᵀ)R_y⁻¹; all in the user's signals, for any regular plant (under
    Assumption 3, R_u = I, R_y = I and this is Theorem 2's formula as printed). They agree
    whenever (Y, V) solves (25) and 𝒫, 𝒬 solve (47).
    """
    form = regular_form(plant)
    p = form.plant
    X, U, Y, V = (np.asarray(M, dtype=float) for M in (X, U, Y, V))
    S_c, S_f = form.cross_terms
    K = -p.B2.T @ P if S_c is None else -(p.B2.T @ P + S_c.T)  # 𝒦' (normalized)
    F = -Q @ p.C2.T if S_f is None else -(Q @ p.C2.T + S_f)  # 𝓕' (normalized)
    if not form.exact:
        U, V = form.S_u_inv @ U, V @ form.S_y_inv  # U' = S_u⁻¹U, V' = V S_y⁻¹
    return varrho_normalized(p.B1, p.C1, p.D1, p.D2, X, U, Y, V, P, Q, K, F)


def design_riccati(
    plant,
    pattern,
    X=None,
    U=None,
    *,
    verify: str = "structure",
    riccati_backend: str = "auto",
) -> DesignResult:
    """Theorem 2 design for a regular plant; see :func:`patterngen.design` for the parameters."""
    check_types(plant, pattern)
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    form = regular_form(plant)  # RankDeficiencyError for a singular plant
    plant.assumptions().require("3(i)", "3(ii)", "2(ii)")
    pair = riccati_pair(plant, backend=riccati_backend, form=form)
    X, U, reg = resolve_xu(plant, pattern, X, U, K=pair.K)
    plant.assumptions(X).require("2(i)")

    p, P, Q = form.plant, pair.P, pair.Q
    K, F = pair.K_n, pair.F_n  # 𝒦', 𝓕' (normalized signals)
    Un = U if form.exact else form.S_u_inv @ U  # U' = S_u⁻¹U
    sol = VtildeProblem(p.A, p.B1, p.C2, p.D2, pattern.Lam, P, K, Q, F).solve(X, Un)
    Y = sol.Y
    Vn = Y @ F - sol.Vtilde  # Ṽ = Y𝓕 − V (SPEC-NOTES §3)
    primal, dual = varrho_normalized(p.B1, p.C1, p.D1, p.D2, X, Un, Y, Vn, P, Q, K, F)
    Vt, V = (sol.Vtilde, Vn) if form.exact else (sol.Vtilde @ form.S_y, Vn @ form.S_y)
    h2 = pair.cost_h2  # ϱ(0, 0), the LQG cost
    ref = max(abs(primal), abs(dual), h2, np.finfo(float).tiny)  # scale of cost errors
    residuals = {
        "riccati_P": pair.lqr.residual,
        "riccati_Q": pair.kal.residual,
        **reg,
        "dual_regulator": dual_regulator_residual(plant.A, plant.C2, pattern.Lam, Y, V),
        "optimality": sol.stationarity,
        "cost_primal_dual": abs(primal - dual) / ref,
        "cost_least_squares": abs(sol.objective - primal) / ref,
    }
    gain = float(np.linalg.norm(sol.Vtilde)) / max(1.0, float(np.linalg.norm(F)))
    fragile = gain > FRAGILE_GAIN
    why = (
        f"; the optimum needs a generator gain ‖Ṽ‖ = {gain:.1e} ‖𝓕‖ (γ* ≈ {primal:.3g} "
        f"against the LQG cost {h2:.3g}, e.g. Λ absorbs every plant mode), which "
        "floating point cannot realize"
        if fragile
        else ""
    )
    _check(residuals, why)
    controller = controller_48(plant, pattern, X, U, pair.K, pair.F, Vt)
    poles = np.concatenate(
        [pair.lqr.closed_loop_eigenvalues, pattern.eigenvalues(), pair.kal.closed_loop_eigenvalues]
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
    W = Y @ plant.B1 + V @ plant.D2  # (31)
    Z = plant.C1 @ X + plant.D1 @ U  # (12)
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
        K=pair.K,
        F=frozen(pair.F),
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
