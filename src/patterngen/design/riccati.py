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
from dataclasses import dataclass
from functools import partial

import numpy as np

from .._arrays import frozen
from ..analysis.transient import transient_cost
from ..errors import ConditioningWarning, RiccatiError, VerificationError
from ..linalg.care_pair import Later, prestart
from ..normalize import RegularForm, regular_form
from ..pattern import TargetPattern
from ..plant import GeneralizedPlant
from ..regulator import RegulatorSolutionSet, dual_regulator_residual, solve_regulator
from .accuracy import (
    LOOSE,
    cost_floor,
    independent_bound,
    refuse_unknown,
    relative,
    structural_bound,
    warn_inaccurate,
)
from .common import check_types, resolve_xu
from .controller import controller_48
from .h2 import RiccatiPair, riccati_pair_then, user_K
from .result import DesignResult
from .robust.report import robustness_report
from .robust.solve import robust_problem
from .vtilde import VtildeProblem, dual_part_after_kalman, varrho_normalized

__all__ = ["Theorem2Setup", "design_at", "design_riccati", "prepare", "varrho"]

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


@dataclass(frozen=True, eq=False)
class Theorem2Setup:
    """What a Theorem 2 design needs before (X, U) is known: the parts shared by every
    (X, U) (Problem 1 evaluates many; the Riccati pair is solved once).

    Attributes
    ----------
    plant, pattern : GeneralizedPlant, TargetPattern
    form : RegularForm
        The exact normalization of u and y.
    pair : RiccatiPair
        𝒫, 𝒬 and the cross-term gains of (47).
    vtilde : VtildeProblem
        The Ṽ least-squares problem with its (X, U)-independent parts precomputed.
    regulator : Later or None
        ``prepare(..., regulator=True)``: the solution set of (9) (or the error solving
        it raised), computed with 𝒦 right after 𝒫.
    """

    plant: GeneralizedPlant
    pattern: TargetPattern
    form: RegularForm
    pair: RiccatiPair
    vtilde: VtildeProblem
    regulator: Later | None = None

    def normalized_U(self, U: np.ndarray) -> np.ndarray:
        """``U' = S_u⁻¹U`` (U itself when nothing was rescaled)."""
        return U if self.form.exact else self.form.S_u_inv @ U


def prepare(
    plant, pattern, *, riccati_backend: str = "auto", regulator: bool = False
) -> Theorem2Setup:
    """Check the assumptions that do not involve (X, U) and solve the Riccati pair (47).

    With ``regulator``, (9) is solved with 𝒦 too (:attr:`Theorem2Setup.regulator`). Each
    piece of work that needs one Riccati solution only runs right after it, in the process
    that solved it (``care_pair``'s ``then``): (9) after 𝒫, the 𝒬-part of the Ṽ problem
    after 𝒬, so that the CARE helper and this process finish together.
    """
    check_types(plant, pattern)
    prestart(plant.n)  # the CARE helper's start overlaps the work below (care_pair)
    form = regular_form(plant)  # RankDeficiencyError for a singular plant
    p = form.plant
    then = (
        partial(_regulator_after_lqr, plant, pattern, form) if regulator else None,
        partial(dual_part_after_kalman, p.A, p.B1, p.C2, p.D2, pattern.Lam),
    )
    pair, solved, dual = riccati_pair_or_named_cause(plant, riccati_backend, form, then)
    vt = VtildeProblem(
        p.A, p.B1, p.C2, p.D2, pattern.Lam, pair.P, pair.K_n, pair.Q, pair.F_n, dual=dual.get()
    )
    return Theorem2Setup(plant, pattern, form, pair, vt, solved)


def _regulator_after_lqr(plant, pattern, form, lqr) -> RegulatorSolutionSet:
    """(9) solved with the user-signal 𝒦 of the LQR solution (``then`` of the pair)."""
    return solve_regulator(plant, pattern, K=user_K(form, lqr))


def riccati_pair_or_named_cause(plant, backend: str, form, then=(None, None)):
    """The Riccati pair (47) and the ``then`` outcomes; if it has no verified stabilizing
    solution, the cause named.

    Assumptions 3(ii) and 2(ii) ((A, B2) stabilizable, (C2, A) detectable) and 3(i) (on
    the reduced pairs of a regular plant) are checked when the equations fail, to name the
    mode, not up front: each costs a Schur form, and verified stabilizing solutions imply
    3(ii) and 2(ii) (A + B2𝒦 and A + 𝓕C2 are Hurwitz, checked by ``care``) and 2(i)'s
    stabilizability of (A, [B2, −X]) (more columns than B2). 3(i) is what the paper
    assumes for the equations: sufficient for their stabilizing solutions, not necessary.
    """
    try:
        return riccati_pair_then(plant, then, backend=backend, form=form)
    except RiccatiError:
        plant.assumptions(only=("3(ii)", "2(ii)")).require("3(ii)", "2(ii)")
        plant.assumptions(only=("3(i)",)).require("3(i)")
        raise


def design_riccati(
    plant,
    pattern,
    X=None,
    U=None,
    *,
    verify: str = "structure",
    riccati_backend: str = "auto",
    robust_to=None,
    robust_weight=None,
) -> DesignResult:
    """Theorem 2 design for a regular plant; see :func:`patterngen.design` for the parameters."""
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    solve = X is None and U is None
    setup = prepare(plant, pattern, riccati_backend=riccati_backend, regulator=solve)
    robust = robust_problem(plant, pattern, setup.form, robust_to, robust_weight)
    X, U, reg = resolve_xu(plant, pattern, X, U, solved=setup.regulator)
    return design_at(setup, X, U, reg, verify=verify, robust=robust)


def design_at(
    setup: Theorem2Setup, X, U, reg, *, verify: str = "structure", robust=None
) -> DesignResult:
    """The Theorem 2 design at a given solution (X, U) of (9), ``reg`` its residuals;
    ``robust`` a :class:`~patterngen.design.robust.RobustProblem` (``robust_to``)."""
    plant, pattern, form, pair = setup.plant, setup.pattern, setup.form, setup.pair
    # 2(i): (A, [B2, −X]) is stabilizable because (A, B2) is (the verified 𝒦 of (47));
    # the regulator-equation part of 2(i) is ``reg``, checked by the caller.
    p, P, Q = form.plant, pair.P, pair.Q
    K, F = pair.K_n, pair.F_n  # 𝒦', 𝓕' (normalized signals)
    Un = setup.normalized_U(U)  # U' = S_u⁻¹U
    if robust is None:
        sol = setup.vtilde.solve(X, Un)
    else:  # the least squares over (25) ∩ the invariance equations (design/robust)
        sol, robust_info = robust.solve(setup.vtilde, X, Un)
    Y = sol.Y
    Vn = Y @ F - sol.Vtilde  # Ṽ = Y𝓕 − V (SPEC-NOTES §3)
    primal, dual = varrho_normalized(p.B1, p.C1, p.D1, p.D2, X, Un, Y, Vn, P, Q, K, F)
    Vt, V = (sol.Vtilde, Vn) if form.exact else (sol.Vtilde @ form.S_y, Vn @ form.S_y)
    h2 = pair.cost_h2  # ϱ(0, 0), the LQG cost
    floor = cost_floor(h2)  # matters only where γ* = 0 is possible
    ref = max(abs(primal), abs(dual), h2, np.finfo(float).tiny)  # refusals: the LQG scale
    gaps = {"cost_primal_dual": primal - dual, "cost_least_squares": sol.objective - primal}
    residuals = {
        "riccati_P": pair.lqr.residual,
        "riccati_Q": pair.kal.residual,
        **reg,
        "dual_regulator": dual_regulator_residual(plant.A, plant.C2, pattern.Lam, Y, V),
        "optimality": sol.stationarity,
        **{k: relative(g, primal, floor) for k, g in gaps.items()},  # against γ itself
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
    robustness = None
    if robust is not None:  # the drift recomputed from (Y, V), checked (robust/report.py)
        robustness = robustness_report(robust, robust_info, F, pattern, X, U, Y, V, primal)
        if robustness.weight is None:  # imposed: the first-order drift is a residual
            residuals["robust_drift"] = robustness.residual
    _check(residuals, why)  # (25) and the optimality of Ṽ: refuse outright
    # the two expressions of ϱ and the least squares disagree on the LQG scale: rounding
    # (ill-conditioned 𝒫, 𝒬) or broken algebra; the independent check decides which
    inconsistent = [k for k, g in gaps.items() if not abs(g) / ref <= COST_RTOL]
    controller = controller_48(plant, pattern, X, U, pair.K, pair.F, Vt)
    lqr_eigs, kal_eigs = pair.lqr.closed_loop_eigenvalues, pair.kal.closed_loop_eigenvalues
    poles = np.concatenate([lqr_eigs, pattern.eigenvalues(), kal_eigs])
    accuracy = max(residuals["cost_primal_dual"], residuals["cost_least_squares"])
    accuracy += structural_bound(
        _loop_norm_bound(plant, controller),
        X,
        Y,
        pattern.eigenvalues(),
        np.concatenate([lqr_eigs, kal_eigs]),
    )
    details = {"cost_dual": dual, "cost_h2": h2, "generator_gain_ratio": gain}
    if verify == "full" or fragile or inconsistent or accuracy > LOOSE:
        tc = transient_cost(plant, pattern, controller, X=X)
        if tc.cost is None or not np.isfinite(tc.cost):
            raise VerificationError(
                f"Theorem 2 controller failed the independent check: {tc.reason}{why}"
            )
        gap = relative(tc.cost - primal, primal, floor)
        residuals["cost_independent"] = gap
        details["cost_independent"] = tc.cost
        # refuse when the two evaluations disagree beyond both of their error bounds
        # (tc's own: AdmissibilityReport.rounding_bound) and on the LQG scale too
        rb = tc.admissibility.rounding_bound
        if gap > max(COST_RTOL, accuracy + rb) and abs(tc.cost - primal) / ref > COST_RTOL:
            broken = f" (self-checks {inconsistent} also failed)" if inconsistent else ""
            raise VerificationError(
                f"Theorem 2 cost {primal:.10g} disagrees with the independent "
                f"transient_cost {tc.cost:.10g} (relative {gap:.1e}, beyond both error "
                f"bounds {accuracy:.1e} and {rb:.1e}){broken}{why}"
            )
        accuracy = min(accuracy, independent_bound(primal, tc, floor))
    refuse_unknown(accuracy, primal, floor, f"Theorem 2{why}")
    if fragile:
        warnings.warn(
            f"the optimal generator gain ‖Ṽ‖ is {gain:.1e} times the Kalman gain ‖𝓕‖ "
            f"(γ* = {primal:.3g} against the LQG cost {h2:.3g}, relative accuracy "
            f"{accuracy:.1e}): the design passed the independent check, but it is "
            "numerically fragile",
            ConditioningWarning,
            stacklevel=3,
        )
    else:
        warn_inaccurate(accuracy, primal, floor, "Theorem 2")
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
        accuracy=float(accuracy),
        robustness=robustness,
    )


def _loop_norm_bound(plant, controller) -> float:
    """An upper bound on ‖A_cl‖₁ of plant and (48) (D_K = 0), without forming A_cl."""
    n1 = lambda M: float(np.linalg.norm(np.asarray(M), 1))  # noqa: E731
    Ak, Bk, Ck = controller.A, controller.B, controller.C
    return max(n1(plant.A) + n1(Bk) * n1(plant.C2), n1(plant.B2) * n1(Ck) + n1(Ak))


def _check(residuals: dict[str, float], why: str = "") -> None:
    limits = {"dual_regulator": DUAL_RTOL, "optimality": 1e-8}
    for key, limit in limits.items():
        if not residuals[key] <= limit:
            raise VerificationError(
                f"Theorem 2 self-check '{key}' failed: {residuals[key]:.2e} "
                f"> {limit:.0e}; the design was not returned{why}"
            )
