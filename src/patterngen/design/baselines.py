"""Baselines the paper compares the optimal controller with: (48) with other (Y, V).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Sections IV-B and V-C.

Both are the controller (48) (Kalman filter, LQR and pattern generator,
:func:`~patterngen.design.theorem2.controller.controller_48`) with a non-optimal solution (Y, V) of
the dual regulator equation (25), so they are admissible and their cost is ϱ(Y, V)
(Appendix D), which we check against the independent :func:`~patterngen.transient_cost`:

* ``kind="regulator"``: (Y, V) = (0, 0), Section V-C. The pattern generator receives no
  feedback: the classical output regulator (LQR + Kalman filter tracking an exosystem).
* ``kind="separation"``: the separation principle of Section IV-B, the Kalman filter added
  to the optimal state feedback of Corollary 1. With ``ξ := Y x̂ − η`` it is (48) with

      Y(A + 𝓕C2) − ΛY = Y_o 𝓕 C2,   V = (Y − Y_o)𝓕,   Y_o = (Xᵀ𝒫X)⁺Xᵀ𝒫,

  i.e. the generator gain ``Ṽ = Y𝓕 − V = Y_o𝓕`` and Y from ``Y(A + 𝓕C2) − ΛY = ṼC2``
  (SPEC-NOTES §3, correct when spec(A) ∩ spec(Λ) ≠ ∅). Y_o is the rank-safe pseudo-inverse
  form of :func:`~patterngen.design.state_feedback.optimal_Y`. The paper's point: this is
  not optimal in general, so the separation principle fails.

Both take every regular plant, like Theorem 2 (:mod:`patterngen.design.theorem2.pipeline`): the
gains are the cross-term gains of :mod:`patterngen.design.theorem2.riccati`, in the user's signals.
"""

from __future__ import annotations

import numpy as np

from .._arrays import frozen
from ..analysis.transient import transient_cost
from ..errors import VerificationError
from ..linalg.sylvester import PatternSylvester
from ..problem.normalize import regular_form
from ..problem.regulator import dual_regulator_residual
from ..timebase import require_continuous
from .accuracy import cost_floor, relative, warn_inaccurate
from .common import check_types, resolve_xu
from .result import DesignResult, generator_fields, loop_fields
from .state_feedback import optimal_Y
from .theorem2.controller import controller_48
from .theorem2.pipeline import riccati_pair_or_named_cause, varrho

__all__ = ["KINDS", "baseline"]

#: The baselines: name → section of the paper.
KINDS = {"regulator": "Section V-C", "separation": "Section IV-B"}
#: ϱ(Y, V) (Appendix D) and the independent transient_cost must agree within this multiple
#: of their spreads (the evaluator's estimated error and ϱ's primal–dual disagreement): at
#: a (Y, V) that is not optimal ϱ is not stationary, so its first-order error has no model
#: of its own here; the two are a consistency check, the cost is the evaluator's.
SPREADS = 4.0


def baseline(
    plant,
    pattern,
    X=None,
    U=None,
    *,
    kind: str = "regulator",
    verify: str = "structure",
    robust_to=None,
) -> DesignResult:
    """A baseline controller of the form (48): ``kind`` is ``"regulator"`` or ``"separation"``.

    Parameters
    ----------
    plant : GeneralizedPlant
        A regular plant (D1 of full column rank, D2 of full row rank).
    pattern : TargetPattern
    X, U : (n, r), (n_u, r) array_like, optional
        As in :func:`patterngen.design`.
    kind : {"regulator", "separation"}
        ``"regulator"``: (Y, V) = (0, 0) (Section V-C); ``"separation"``: the Kalman filter
        added to Corollary 1's state feedback (Section IV-B).
    verify : {"structure", "full"}
        Accepted for symmetry with :func:`patterngen.design`; a baseline is always
        evaluated by :func:`~patterngen.transient_cost` and cross-checked with ϱ(Y, V),
        so ``result.verification`` is ``"full"``.
    robust_to : None
        Not taken (a ValueError otherwise): a baseline's (Y, V) is fixed; robust designs
        are Theorem 2's (``pg.design(..., robust_to=...)``).

    Returns
    -------
    DesignResult
        With ``method == kind``; ``cost`` is the baseline's transient cost (not optimal);
        ``details`` holds ``cost_varrho`` and ``cost_dual`` (both forms of ϱ(Y, V)) and
        ``cost_h2`` (ϱ(0, 0)). Sign conventions as for Theorem 2.

    Raises
    ------
    AssumptionError
        If Assumption 2 or 3 fails.
    VerificationError
        If ϱ(Y, V) and transient_cost disagree or the controller is not admissible.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> opt = pg.design(plant, pattern, X=X, U=U)
    >>> reg = pg.baseline(plant, pattern, X=X, U=U, kind="regulator")
    >>> bool(reg.cost > opt.cost), reg.method
    (True, 'regulator')
    """
    check_types(plant, pattern)
    if robust_to is not None:
        raise ValueError(
            f"the {kind!r} baseline does not take robust_to (its (Y, V) is fixed); robust "
            "designs are Theorem 2's: pg.design(..., robust_to=...)"
        )
    require_continuous(plant, "baseline route")
    if kind not in KINDS:
        raise ValueError(f"unknown baseline kind {kind!r}; choose one of {tuple(KINDS)}")
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    form = regular_form(plant)  # RankDeficiencyError for a singular plant
    plant.assumptions(only=("3(ii)", "2(ii)")).require("3(ii)", "2(ii)")
    A, C2, Lam = plant.A, plant.C2, pattern.Lam
    pair, _, _ = riccati_pair_or_named_cause(plant, "auto", form)
    P, K, Q, F = pair.P, pair.K, pair.Q, pair.F  # the cross-term gains, user signals
    X, U, reg = resolve_xu(plant, pattern, X, U, K=K)
    plant.assumptions(X, only=("2(i)",)).require("2(i)")
    if kind == "regulator":
        Y, V = np.zeros((pattern.r, plant.n)), np.zeros((pattern.r, plant.n_y))  # Section V-C
    else:
        Yo, _ = optimal_Y(P, X)  # Y_o = (Xᵀ𝒫X)⁺Xᵀ𝒫
        Vt = Yo @ F  # Ṽ = Y𝓕 − V = Y_o𝓕
        Y = PatternSylvester((A + F @ C2).T, Lam.T).solve(C2.T @ Vt.T).T  # Section IV-B
        V = (Y - Yo) @ F  # Section IV-B
    Vtilde = Y @ F - V
    controller = controller_48(plant, pattern, X, U, K, F, Vtilde, name=f"baseline_{kind}")
    primal, dual = varrho(plant, X, U, Y, V, P, Q)  # ϱ(Y, V): the cost of (48), Appendix D
    tc = transient_cost(plant, pattern, controller, X=X)
    if tc.cost is None or not np.isfinite(tc.cost):
        raise VerificationError(f"the {kind} baseline failed transient_cost: {tc.reason}")
    h2 = pair.cost_h2  # ϱ(0, 0)
    floor = cost_floor(h2)
    # the cost is transient_cost's evaluation of the returned controller, with its own
    # estimated accuracy; ϱ(Y, V) is a second, independent evaluation of the same loop
    e_rho = abs(primal - dual) + tc.error  # ϱ's primal–dual spread: its rounding
    gap = relative(tc.cost - primal, tc.cost, floor)
    if not abs(tc.cost - primal) <= tc.error + SPREADS * e_rho + 4 * np.finfo(float).eps * abs(
        primal
    ):
        raise VerificationError(
            f"the {kind} baseline's cost ϱ(Y, V) = {primal:.10g} (dual {dual:.10g}) "
            f"disagrees with transient_cost {tc.cost:.10g} (relative {gap:.1e}, beyond "
            f"their error estimates {relative(tc.error, tc.cost, floor):.1e})"
        )
    accuracy = relative(tc.error, tc.cost, floor)
    warn_inaccurate(accuracy, float(tc.cost), floor, f"the {kind} baseline", stacklevel=3)
    residuals = {
        "riccati_P": pair.lqr.residual,
        "riccati_Q": pair.kal.residual,
        **reg,
        "dual_regulator": dual_regulator_residual(A, C2, Lam, Y, V),
        "cost_independent": gap,
    }
    return DesignResult(
        plant=plant,
        pattern=pattern,
        method=kind,
        cost=float(tc.cost),
        **generator_fields(plant, X, U, Y, V, Vtilde, tc.W),
        P=P,
        Q=Q,
        K=K,
        F=frozen(F),
        controller=controller,
        **loop_fields(tc.admissibility),
        residuals=residuals,
        details={"cost_varrho": primal, "cost_dual": dual, "cost_h2": h2},
        accuracy=accuracy,
    )
