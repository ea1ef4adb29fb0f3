"""How accurately a design knows its own cost: ``DesignResult.accuracy``, and when to refuse.

``accuracy`` estimates |γ_reported − γ_true| / max(|γ_reported|, floor), where γ_true is
the transient cost (5) of the exact optimal controller — to first order also that of the
returned floating-point controller. It is relative to the cost itself: an error of 1e3 on
a cost of 1e3 is 100 %, however large the LQG cost ϱ(0, 0) is. The only absolute
``floor``, ``ZERO_RTOL · ϱ(0, 0)``, matters only where γ* = 0 is possible (Λ absorbs
every plant mode, r ≥ n; or a performance channel that the pattern can null completely):
a computed cost below it is zero to working accuracy — a correct answer, which the summary
states with its absolute error instead of a relative accuracy (no warning).

Each route states an estimate built from the conditioning of what its cost is made of,
not a bound multiplied by eigenvector condition numbers: Theorem 2 (both time bases) a
first-order error model of ϱ from the residuals of its equations
(:mod:`patterngen.design.theorem2.accuracy`); the routes that evaluate their controller
with the independent ``transient_cost`` (Theorem 1, Corollary 1, the baselines) that
evaluation's own model (:mod:`patterngen.analysis.accuracy`). These are realistic
estimates (a first-order error computed from the residuals, plus a multiple of the
standard deviation of what rounding leaves unknown), not loose bounds; they follow the
true error measured in extended precision (tests/test_accuracy.py, tests/precise.py,
benchmarks/RESULTS.md).

**Refusal only with evidence.** A design is refused when a residual or a stability
certificate fails, or when two independent evaluations of its cost disagree beyond their
estimated errors (:func:`independent_check`) — never because an estimate is large. A
large estimate is reported and warned about: ``warn_inaccurate`` issues the
ConditioningWarning, with the number, when ``accuracy`` exceeds ``WARN_ABOVE``, and only
then.
"""

from __future__ import annotations

import math

import numpy as np

from .._display import warn_if_inaccurate
from ..errors import VerificationError
from ..linalg.rounding import ZERO_RTOL

__all__ = [
    "WARN_ABOVE",
    "ZERO_RTOL",
    "cost_floor",
    "independent_check",
    "relative",
    "warn_inaccurate",
]

#: ``accuracy`` above this: a ConditioningWarning with the number.
WARN_ABOVE = 1e-6


def cost_floor(cost_h2: float | None) -> float:
    """The absolute floor of relative cost errors, ``ZERO_RTOL · ϱ(0, 0)`` (docstring)."""
    if cost_h2 is None or not math.isfinite(cost_h2):
        return 0.0
    return ZERO_RTOL * abs(cost_h2)


def relative(error: float, cost: float, floor: float) -> float:
    """``|error| / max(|cost|, floor)`` (inf when both are 0 and the error is not)."""
    scale = max(abs(cost), floor)
    if scale > 0:
        return abs(error) / scale
    return 0.0 if error == 0 else math.inf


def independent_check(route: str, cost: float, error: float, tc, floor: float, why: str = ""):
    """Compare a route's cost with the independent ``transient_cost`` of its controller.

    ``error`` is the route's estimate of |cost − γ*| for the exact optimal controller; the
    returned controller is that one rounded, whose cost differs from γ* by up to the
    evaluation's ``tc.realization`` (the cost's sensitivity to the rounding of the
    controller's own entries: negligible unless the gains are huge or the pattern block is
    barely separated). Two evaluations that agree within the sum of their estimated errors
    (``error + realization``, and the evaluation's own ``tc.error``) confirm the route's
    estimate, which is returned as the accuracy (``error + realization``, relative: it
    covers the error against γ* and against the returned controller's own cost; the
    evaluation's agreement does not shrink it, since the evaluator is usually the less
    accurate of the two). Two that disagree beyond it are evidence that one of them is
    wrong, and the design is refused.

    The evaluation is *inconclusive* when it cannot certify the loop stable on its own
    (``condition == "uncertified"``: a large non-normal loop whose slowest transient mode is
    closer to the boundary than eps·‖A_cl‖·κ, while the route certified its own smaller
    factors, e.g. A + B2𝒦 and A + 𝓕C2): that is no evidence against the design. Unless
    the route's own self-checks disagree (``why``), the route's estimate stands and
    ``gap`` is None (the caller reports ``verification="structure"``).

    Returns
    -------
    (accuracy, gap) : (float, float or None)
        Both relative to the cost (with the floor); ``gap`` None when inconclusive.

    Raises
    ------
    VerificationError
        If the independent evaluation finds the controller not admissible or its cost
        infinite, or cannot certify it while the self-checks disagree, or the two costs
        disagree beyond their errors.
    """
    adm = getattr(tc, "admissibility", None)
    if tc.cost is None and not why and adm is not None and adm.condition == "uncertified":
        return relative(error, cost, floor), None
    if tc.cost is None or not math.isfinite(tc.cost):
        raise VerificationError(
            f"{route} controller failed the independent check: {tc.reason}{why}"
        )
    diff = abs(tc.cost - cost)
    gap = relative(diff, cost, floor)
    tc_error = float(tc.error)
    error = error + float(tc.realization)
    # two costs that are zero to working accuracy agree: rounding on the LQG scale
    # (floor / ZERO_RTOL = ϱ(0, 0)) is inherent in both evaluations
    rounding = 4 * np.finfo(float).eps * max(abs(cost), floor / ZERO_RTOL)
    if not diff <= error + tc_error + rounding:
        raise VerificationError(
            f"{route} cost {cost:.10g} disagrees with the independent transient_cost "
            f"{tc.cost:.10g} (relative {gap:.1e}, beyond both error estimates "
            f"{relative(error, cost, floor):.1e} and {relative(tc_error, cost, floor):.1e}){why}"
        )
    return relative(error, cost, floor), gap


def warn_inaccurate(accuracy: float, cost: float, floor: float, route: str, stacklevel: int = 4):
    """The ConditioningWarning of a design whose cost is not known to ``WARN_ABOVE``.

    A cost that is zero to working accuracy (at or below the floor, e.g. Λ absorbs every
    plant mode) is a correct answer, not a doubtful one: no warning, unless its absolute
    error is not known to ``WARN_ABOVE`` of the floor either (the summary says it is zero)."""
    see, above = "DesignResult.accuracy", WARN_ABOVE
    warn_if_inaccurate(route, cost, accuracy, floor, above=above, see=see, stacklevel=stacklevel)
