"""How accurately a design knows its own cost: ``DesignResult.accuracy``.

``accuracy`` bounds |γ_reported − γ_true| / max(|γ_reported|, floor), where γ_true is the
transient cost (5) of the returned floating-point controller. It is relative to the cost
itself: an error of 1e3 on a cost of 1e3 is 100 %, however large the LQG cost ϱ(0, 0)
is. The only absolute ``floor``, ``ZERO_RTOL · ϱ(0, 0)``, matters only where γ* = 0 is
possible (Λ absorbs every plant mode, r ≥ n; or a performance channel that the pattern
can null completely): a computed cost below it is zero to working accuracy, and the
design says so with a warning instead of claiming a relative accuracy.

The Riccati route builds the bound from what the design already has (no extra O(n³)
work): the disagreement of the two expressions of ϱ (primal and dual, Theorem 2: they
share 𝒫, 𝒬 and (Y, V) but use them differently, so errors in the Riccati solutions and in
the least squares show up as their difference) and of the least-squares objective, and the
attainable accuracy of the closed loop of the realization (48),
``10 eps ‖A_cl‖₁ κ_Λ / gap``, with κ_Λ = ‖X_cl‖‖Y_cl‖ the condition of the pattern
eigenspace (X_cl = col(X, X, I), Y_cl = [Y, −Y, I]) and ``gap`` the distance of eig(Λ)
from the transient eigenvalues eig(A + B2𝒦) ∪ eig(A + 𝓕C2) — the structural analogue of
the separation estimate ``AdmissibilityReport.rounding_bound`` of the independent
evaluator. When that bound is loose (> ``LOOSE`` = ``WARN_ABOVE``), the independent
``transient_cost`` is run, and two independent evaluations that agree give the tighter bound
``|γ − γ_tc|/γ + rounding_bound(γ_tc)``; the smaller of the two bounds is reported.

Every route sets ``accuracy``; :func:`warn_inaccurate` issues the ConditioningWarning
when it exceeds ``WARN_ABOVE`` or the cost is zero to working accuracy, and
:func:`refuse_unknown` refuses a design whose accuracy is ``REFUSE_AT`` = 100 % or worse
(its cost is not known even in magnitude).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import ConditioningWarning, VerificationError

__all__ = [
    "LOOSE",
    "WARN_ABOVE",
    "ZERO_RTOL",
    "cost_floor",
    "independent_bound",
    "refuse_unknown",
    "relative",
    "structural_bound",
    "warn_inaccurate",
]

#: ``accuracy`` above this: a ConditioningWarning with the number.
WARN_ABOVE = 1e-6
#: An error bound of REFUSE_AT × the cost, and above ZERO_REFUSE · ϱ(0, 0): the cost is
#: not known even in magnitude; refused.
REFUSE_AT = 1.0
ZERO_REFUSE = 1e-8
#: The cheap bound above this: tighten it with the independent transient_cost. That
#: costs O((2n + r)³) with a large constant (410 s at n = 1600 on the chain, 3.5× the two
#: Riccati solves), so it runs only where the cheap bound would warn; a bound below it is
#: reported as it is (``verify="full"`` always runs the independent check). Was 1e-8 until
#: the n = 1600 benchmark showed the chain's bound at 1.8e-8.
LOOSE = WARN_ABOVE
#: Costs below ZERO_RTOL · ϱ(0, 0) are zero to working accuracy (the floor).
ZERO_RTOL = 1e-12
_EPS = float(np.finfo(float).eps)


def cost_floor(cost_h2: float | None) -> float:
    """The absolute floor of relative cost errors, ``ZERO_RTOL · ϱ(0, 0)`` (docstring)."""
    if cost_h2 is None or not math.isfinite(cost_h2):
        return 0.0
    return ZERO_RTOL * abs(cost_h2)


def relative(error: float, cost: float, floor: float) -> float:
    """``error / max(|cost|, floor)`` (inf when both are 0 and the error is not)."""
    scale = max(abs(cost), floor)
    if scale > 0:
        return abs(error) / scale
    return 0.0 if error == 0 else math.inf


def structural_bound(A_cl_norm: float, X, Y, lam, transient) -> float:
    """``10 eps ‖A_cl‖₁ κ_Λ / gap`` for (48): the attainable relative accuracy of its loop."""
    r = X.shape[1]
    kappa = math.sqrt(2 * float(np.sum(X * X)) + r) * math.sqrt(2 * float(np.sum(Y * Y)) + r)
    if transient.size == 0:
        return 0.0
    gap = float(np.min(np.abs(lam[:, None] - transient[None, :])))
    return math.inf if gap == 0 else 10 * _EPS * A_cl_norm * kappa / gap


def independent_bound(cost: float, tc, floor: float) -> float:
    """``|γ − γ_tc| / γ + rounding_bound``: two independent evaluations that agree."""
    if tc.cost is None or not math.isfinite(tc.cost):
        return math.inf
    return relative(tc.cost - cost, cost, floor) + float(tc.admissibility.rounding_bound)


def refuse_unknown(accuracy: float, cost: float, floor: float, route: str) -> None:
    """Raise VerificationError when the cost is not known even in magnitude.

    That is: the absolute error bound ``accuracy · max(|cost|, floor)`` is at least the cost
    itself (``REFUSE_AT`` = 100 %) *and* more than ``ZERO_REFUSE`` of the LQG scale (for a
    cost that is zero to working accuracy, an error of 1e-11·ϱ(0, 0) is still "zero").
    """
    error = accuracy * max(abs(cost), floor)
    negligible = floor > 0 and error <= ZERO_REFUSE / ZERO_RTOL * floor
    if not (error < REFUSE_AT * abs(cost) or negligible):
        raise VerificationError(
            f"{route}: the returned controller's cost {cost:.6g} is known only to a relative "
            f"accuracy of {accuracy:.1e}: not even its magnitude can be verified in double "
            "precision; the design was not returned"
        )


def warn_inaccurate(accuracy: float, cost: float, floor: float, route: str, stacklevel: int = 4):
    """The ConditioningWarning of a design whose cost is not known to ``WARN_ABOVE``."""
    if floor > 0 and abs(cost) <= floor:
        warnings.warn(
            f"{route}: γ* = {cost:.3g} is zero to working accuracy (|error| ≤ "
            f"{accuracy * floor:.2g} = {ZERO_RTOL:.0e}·ϱ(0, 0)): Λ absorbs the plant, and "
            "a relative accuracy of the cost is meaningless",
            ConditioningWarning,
            stacklevel=stacklevel,
        )
    elif not accuracy <= WARN_ABOVE:
        warnings.warn(
            f"{route}: the cost {cost:.10g} is known only to a relative accuracy of "
            f"{accuracy:.1e} (> {WARN_ABOVE:.0e}); see DesignResult.accuracy",
            ConditioningWarning,
            stacklevel=stacklevel,
        )
