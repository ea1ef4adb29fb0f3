"""Theorem 2: the optimal pattern-generation controller from two Riccati equations.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 2 and Appendix D; for a
sampled-data plant (``dt > 0``) its discrete counterpart (``docs/discrete_theorem2.md``).
One pipeline serves both time bases; what differs is named by the time base
(:mod:`patterngen.timebase`): the Riccati equations (CARE or DARE), the stability region,
the cost convention and the direct term D of the discrete controller (48d).

Theorem 2 is stated under Assumption 3; this route solves it for every *regular* plant
(D1 of full column rank, D2 of full row rank), of which Assumption 3 is the special case:

0. Normalize u and y exactly (:mod:`patterngen.problem.normalize`): ``D1ᵀD1 = I``,
   ``D2D2ᵀ = I``, cross terms kept. Plants that satisfy Assumption 3 are not touched.
1. The LQR and Kalman Riccati equations (47) with the cross terms (Lemma 5's form),
   :mod:`.riccati`, give 𝒫, 𝒦 and 𝒬, 𝓕 (solved at the same time in two processes when
   that pays, :mod:`patterngen.linalg.care_pair`).
2. (X, U) from (9) when not given (minimum ‖U‖_F), with 𝒦 closing the Sylvester map.
3. (Y, V) minimizes the convex quadratic ϱ(Y, V) subject to (25): with Ṽ = Y𝓕 − V
   (SPEC-NOTES §3) one linear least squares in Ṽ (and, in discrete time, the direct term
   D), :mod:`.leastsq`.
4. The controller (48) (or (48d)), :mod:`.controller`, assembled in the user's signals.
5. Self-checks before anything is returned: the residuals of (25) and of the least
   squares' stationarity, the primal and dual forms of ϱ (:mod:`.cost`) and the
   least-squares value against each other *within their computed error estimates*
   (:mod:`.accuracy`), and — when the estimate is above ``WARN_ABOVE``, a self-check
   disagrees, the generator gain is huge, or ``verify="full"`` — the independent
   ``transient_cost``; a design is refused only when two evaluations disagree beyond their
   estimated errors.

Every field of the result (𝒦, 𝓕, Y, V, Ṽ, W, the controller, the residuals of (9) and
(25)) is in the user's own signals u and y; the Riccati residuals are those of the
normalized equations (the same 𝒫 and 𝒬). The cost is that of the two Riccati solves plus
O(r n³) (the Sylvester factorizations of (25), two Schur forms for the accuracy) and
O(r² n_y n²); memory is O(n²).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from ..._arrays import frozen
from ...analysis.transient import transient_cost
from ...errors import RankDeficiencyError, RiccatiError, VerificationError
from ...linalg.care_pair import Later, prestart
from ...linalg.rounding import EPS
from ...problem.normalize import RegularForm, regular_form
from ...problem.pattern import TargetPattern
from ...problem.plant import GeneralizedPlant
from ...problem.regulator import RegulatorSolutionSet, dual_regulator_residual, solve_regulator
from ..accuracy import WARN_ABOVE, cost_floor, independent_check, relative, warn_inaccurate
from ..common import check_types, resolve_xu
from ..result import DesignResult, generator_fields
from .accuracy import COVER, theorem2_errors
from .controller import controller_48
from .cost import forms, varrho
from .leastsq import DualPart, LeastSquares, dual_part
from .riccati import RiccatiPair, riccati_pair_then, user_K
from .robust.report import robustness_report
from .robust.solve import robust_problem

__all__ = ["Theorem2Setup", "design_at", "design_theorem2", "prepare", "varrho"]

#: Largest accepted relative residual of the dual regulator equation (25).
DUAL_RTOL = 1e-9
#: Largest accepted relative stationarity of the least squares.
OPTIMALITY_RTOL = 1e-8
#: A cost decrease beyond this fraction of γ along the directions the least squares had to
#: drop (leastsq.LSTSQ_RCOND) means the optimum is not realizable: refused.
UNREALIZED_RTOL = 1e-8
#: ‖Ṽ‖ / max(1, ‖𝓕‖) above which the design is always checked by transient_cost: the
#: generator gain is then large enough for the realization (48) to lose digits.
FRAGILE_GAIN = 1e4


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
        𝒫, 𝒬 and the gains of (47) (the DAREs for a discrete plant).
    vtilde : LeastSquares
        The least-squares problem with its (X, U)-independent parts precomputed.
    dual : DualPart
        The map Ṽ ↦ Y of (25) and its factorization (for the accuracy).
    regulator : Later or None
        ``prepare(..., regulator=True)``: the solution set of (9) (or the error solving
        it raised), computed with 𝒦 right after 𝒫.
    """

    plant: GeneralizedPlant
    pattern: TargetPattern
    form: RegularForm
    pair: RiccatiPair
    vtilde: LeastSquares
    dual: DualPart
    regulator: Later | None = None

    @property
    def route(self) -> str:
        """``"Theorem 2"`` or ``"discrete Theorem 2"``, for messages."""
        return "discrete Theorem 2" if self.pair.discrete else "Theorem 2"

    def normalized_U(self, U: np.ndarray) -> np.ndarray:
        """``U' = S_u⁻¹U`` (U itself when nothing was rescaled)."""
        return U if self.form.exact else self.form.S_u_inv @ U


def prepare(
    plant, pattern, *, riccati_backend: str = "auto", regulator: bool = False
) -> Theorem2Setup:
    """Normalize the plant and solve the Riccati pair (47) (or the DAREs).

    With ``regulator``, (9) is solved with 𝒦 too (:attr:`Theorem2Setup.regulator`). Each
    piece of work that needs one Riccati solution only runs right after it, in the process
    that solved it (``care_pair``'s ``then``): (9) after 𝒫, the 𝒬-part of the Ṽ problem
    after 𝒬, so that the helper process and this process finish together.
    """
    check_types(plant, pattern)
    prestart(plant.n)  # the Riccati helper's start overlaps the work below (care_pair)
    try:
        form = regular_form(plant)
    except RankDeficiencyError as e:
        if not plant.discrete:
            raise
        text = str(e).split(", or use method='lmi'")[0]  # no LMI route in discrete time
        raise RankDeficiencyError(
            f"{text} (there is no LMI route in discrete time)",
            assumption=e.assumption,
            matrix=e.matrix,
        ) from None
    p = form.plant
    then = (
        partial(_regulator_after_lqr, plant, pattern, form) if regulator else None,
        partial(_dual_after_kalman, p.A, p.B1, p.C2, p.D2, pattern.Lam),
    )
    pair, solved, dual = riccati_pair_or_named_cause(plant, riccati_backend, form, then)
    d = dual.get()
    ls = LeastSquares(
        p.A, p.B1, p.B2, p.C2, p.D2, pattern.Lam, pair.P, pair.K_n, pair.Q, pair.F_n,
        R_tilde=pair.R_tilde, direct=pair.discrete, dual=d,
    )  # fmt: skip
    return Theorem2Setup(plant, pattern, form, pair, ls, d, solved)


def _dual_after_kalman(A, B1, C2, D2, Lam, kal) -> DualPart:
    """The 𝒬-part of the least squares from the Kalman solution (𝒬 = P, 𝓕' = Kᵀ)."""
    return dual_part(A, B1, C2, D2, Lam, kal.P, kal.K.T)


def _regulator_after_lqr(plant, pattern, form, lqr) -> RegulatorSolutionSet:
    """(9) solved with the user-signal 𝒦 of the LQR solution (``then`` of the pair)."""
    return solve_regulator(plant, pattern, K=user_K(form, lqr))


def riccati_pair_or_named_cause(plant, backend: str, form, then=(None, None)):
    """The Riccati pair and the ``then`` outcomes; if it has no verified stabilizing
    solution, the cause named.

    Assumptions 3(ii) and 2(ii) ((A, B2) stabilizable, (C2, A) detectable) and 3(i) (on
    the reduced pairs of a regular plant) are checked when the equations fail, to name the
    mode, not up front: each costs a Schur form, and verified stabilizing solutions imply
    3(ii) and 2(ii) (A + B2𝒦 and A + 𝓕C2 stable, checked by ``care``/``dare``) and 2(i)'s
    stabilizability of (A, [B2, −X]) (more columns than B2). 3(i) is what the paper
    assumes for the equations: sufficient for their stabilizing solutions, not necessary.
    """
    try:
        return riccati_pair_then(plant, then, backend=backend, form=form)
    except RiccatiError:
        plant.assumptions(only=("3(ii)", "2(ii)")).require("3(ii)", "2(ii)")
        plant.assumptions(only=("3(i)",)).require("3(i)")
        raise


def design_theorem2(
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
    """Theorem 2 (or its sampled-data counterpart) for a regular plant; see
    :func:`patterngen.design` for the parameters (``robust_to``, ``robust_weight``:
    :mod:`patterngen.design.theorem2.robust`).

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> sampled, pat = pg.c2d(plant, pattern, 0.1)
    >>> res = design_theorem2(sampled, pat)
    >>> res.controller.dt, res.method
    (0.1, 'riccati')
    >>> bool(abs(res.cost - pg.transient_cost(sampled, pat, res.controller).cost) < 1e-8 * res.cost)
    True
    """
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
    ``robust`` a :class:`~patterngen.design.theorem2.robust.RobustProblem` (``robust_to``):
    the least squares over (25) ∩ the first-order invariance equations."""
    plant, pattern, form, pair = setup.plant, setup.pattern, setup.form, setup.pair
    route = setup.route
    p, P, Q = form.plant, pair.P, pair.Q
    Un = setup.normalized_U(U)  # U' = S_u⁻¹U
    if robust is None:
        sol = setup.vtilde.solve(X, Un)
    else:
        sol, robust_info = robust.solve(setup.vtilde, X, Un)
    Y, Dn = sol.Y, sol.D
    Vn = Y @ pair.F_n - sol.Vtilde  # Ṽ = Y𝓕 − V (SPEC-NOTES §3)
    St = pair.kal.R_tilde if pair.discrete else np.eye(p.n_y)
    primal, dual = forms(
        p.B1, p.B2, p.C1, p.C2, p.D1, p.D2, X, Un, Y, Vn, Dn, P, Q, pair.K_n, pair.F_n,
        pair.R_tilde, St,
    )  # fmt: skip
    if form.exact:
        Vt, V, D = sol.Vtilde, Vn, Dn
    else:  # V = V'S_y, D = S_u D' S_y (normalize.py)
        Vt, V = sol.Vtilde @ form.S_y, Vn @ form.S_y
        D = None if Dn is None else form.S_u @ Dn @ form.S_y
    user, _ = varrho(plant, X, U, Y, V, P, Q, D)  # the user-signal algebra, independently
    h2 = pair.cost_h2  # ϱ(0, 0), the LQG cost
    floor = cost_floor(h2)  # matters only where γ* = 0 is possible
    residuals = {
        "riccati_P": pair.lqr.residual,
        "riccati_Q": pair.kal.residual,
        **reg,
        "dual_regulator": dual_regulator_residual(plant.A, plant.C2, pattern.Lam, Y, V),
        "optimality": sol.stationarity,
    }
    gain = float(np.linalg.norm(sol.Vtilde)) / max(1.0, float(np.linalg.norm(pair.F_n)))
    lower, needed = sol.unrealized
    if lower > UNREALIZED_RTOL * abs(primal) + COVER * EPS * sol.objective_scale:
        # a lower cost exists along directions J resolves only to 1e-12 of its norm
        raise VerificationError(
            f"{route}: the optimum is {lower:.3g} below the realizable cost {primal:.6g} "
            f"but needs a generator gain ‖Ṽ‖ ≈ {needed:.1e} ‖𝓕‖ along directions that "
            "floating point resolves only to 1e-12 (e.g. X nearly loses rank on a Jordan "
            "block of Λ); the design was not returned"
        )
    why = (
        f"; the optimum needs a generator gain ‖Ṽ‖ = {gain:.1e} ‖𝓕‖ (γ* ≈ {primal:.3g} "
        f"against the LQG cost {h2:.3g}, e.g. Λ absorbs every plant mode), which floating "
        "point cannot realize"
        if gain > FRAGILE_GAIN
        else ""
    )
    robustness = None
    if robust is not None:  # the drift recomputed from (Y, V), checked (robust/report.py)
        robustness = robustness_report(
            robust, robust_info, pair.F_n, pattern, X, U, Y, V, primal
        )  # fmt: skip
        if robustness.weight is None:  # imposed: the first-order drift is a residual
            residuals["robust_drift"] = robustness.residual
    _check(residuals, route, why)  # (25) and the optimality of θ: refuse outright
    e_primal, e_dual = theorem2_errors(
        plant, pair, pattern.Lam, X, Un, Y, Vn, sol.Vtilde, Dn, setup.dual.sylvester, sol,
        forms=None,
    )  # fmt: skip
    # the two forms, the user-signal algebra and the least-squares value against each
    # other, within their error estimates (accuracy.py): a disagreement is evidence
    # of rounding beyond the model or of broken algebra, and calls the independent check
    gaps = {
        "cost_primal_dual": (
            (primal - e_primal.first_order) - (dual - e_dual.first_order),
            COVER * (e_primal.noise + e_dual.noise) + e_primal.second_order,
        ),
        "cost_user_signals": (user - primal, 2 * COVER * e_primal.noise),
        "cost_least_squares": (
            sol.objective - primal,
            COVER * (e_primal.noise + EPS * sol.objective_scale),
        ),
    }
    inconsistent = [k for k, (g, tol) in gaps.items() if not abs(g) <= tol + EPS * abs(primal)]
    for k, (g, _) in gaps.items():
        residuals[k] = relative(g, primal, floor)
    error = e_primal.size
    accuracy = relative(error, primal, floor) + 2 * EPS
    controller = controller_48(plant, pattern, X, U, pair.K, pair.F, Vt, D=D)
    details = {
        "cost_dual": dual,
        "cost_h2": h2,
        "generator_gain_ratio": gain,
        "cost_first_order_error": e_primal.first_order,
    }
    if D is not None:
        details["direct_term_norm"] = float(np.linalg.norm(D))
    if verify == "full" or why or inconsistent or accuracy > WARN_ABOVE:
        tc = transient_cost(plant, pattern, controller, X=X)
        broken = f" (self-checks {inconsistent} also disagree)" if inconsistent else ""
        accuracy, gap = independent_check(route, primal, error, tc, floor, why + broken)
        if gap is None:  # inconclusive, not contradicting: what was verified is the structure
            verify = "structure"
        else:
            residuals["cost_independent"] = gap
            details["cost_independent"] = tc.cost
    warn_inaccurate(accuracy, primal, floor, route, stacklevel=5)  # the caller of pg.design
    lqr_eigs, kal_eigs = pair.lqr.closed_loop_eigenvalues, pair.kal.closed_loop_eigenvalues
    r = pattern.r
    return DesignResult(
        plant=plant,
        pattern=pattern,
        method="riccati",
        cost=primal,
        # W = Y B1 + V D2 (31); ρ_1 = W w_o in discrete time
        **generator_fields(plant, X, U, Y, V, Vt, Y @ plant.B1 + V @ plant.D2),
        P=P,
        Q=Q,
        K=pair.K,
        F=frozen(pair.F),
        controller=controller,
        closed_loop_poles=frozen(np.concatenate([lqr_eigs, pattern.eigenvalues(), kal_eigs])),
        Y_cl=frozen(np.hstack([Y, -Y, np.eye(r)])),  # ρ = ξ + Y(x − x̂), Appendix D
        residuals=residuals,
        verification=verify,
        details=details,
        accuracy=float(accuracy),
        robustness=robustness,
    )


def _check(residuals: dict[str, float], route: str, why: str = "") -> None:
    limits = {"dual_regulator": DUAL_RTOL, "optimality": OPTIMALITY_RTOL}
    for key, limit in limits.items():
        if not residuals[key] <= limit:
            raise VerificationError(
                f"{route} self-check '{key}' failed: {residuals[key]:.2e} "
                f"> {limit:.0e}; the design was not returned{why}"
            )
