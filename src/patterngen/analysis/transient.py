"""The transient cost γ = ‖𝔉_s‖²₂ (4)–(5) of any admissible controller, with its accuracy.

Nothing here trusts a design: it takes any LTI controller, forms the closed loop, and
separates its r pattern modes from the rest **by count and gap** (SPEC-NOTES §4), not by
the sign of the real part: a Jordan block of Λ appears as eigenvalues ±√eps apart. The
ordered real Schur form ``A_cl = Q [[S11, S12], [0, S22]] Qᵀ`` (S11 the r modes with the
largest real parts) is block-diagonalized by ``S11 Z − Z S22 = −S12`` (Lemma 2's
decoupling, as in the proof of Lemma 2 via Lemma 8 of [27]), which yields

* the stable part 𝔉_s = (S22, b2, c1 Z + c2, D) and its H2 norm from a Lyapunov equation;
* the eigenstructure ``X_cl = Q1 M`` with ``S11 M = M Λ`` and ``Π = H X_cl`` (3);
* the steady-state map (7): ``ρ_o = W w_o + Y_cl x_cl(0)``, ``z_a = Z e^{Λt} ρ_o``.

A discrete plant and controller (``dt > 0``) are analysed the same way with the unit
circle in place of the imaginary axis (largest moduli, ``|λ| < 1``, a discrete Lyapunov
equation and a finite direct term): :mod:`patterngen.timebase` holds those rules
and the convention (F_u strictly proper) under which the discrete cost is defined.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import timebase
from .._display import OneLine
from ..problem.pattern import TargetPattern
from ..problem.plant import GeneralizedPlant
from .accuracy import COVER, transient_error
from .admissibility import AdmissibilityReport, analyze
from .closed_loop import closed_loop

__all__ = ["TransientCost", "transient_cost"]


@dataclass(frozen=True, repr=False)
class TransientCost(OneLine):
    """γ(K̊) = ‖𝔉_s‖²₂ of (5), or why it is undefined or infinite.

    Attributes
    ----------
    cost : float or None
        The cost; ``math.inf`` when 𝔉_s has a direct term ``D1 D_K D2 ≠ 0`` (continuous
        time; in discrete time the direct term is part of the finite cost); ``None`` when
        the controller is not admissible (the cost is then undefined).
    reason : str
        Why ``cost`` is ``None`` or infinite; empty otherwise.
    admissibility : AdmissibilityReport
    W : (r, n_w) ndarray or None
        ``ρ_o = W w_o`` for an impulse from zero initial state (7). In discrete time
        ``ρ_1 = W w_o`` (the pattern coordinate one sample after the impulse).
    Z : (n_z, r) ndarray or None
        ``z_a(t) = Z e^{Λt} ρ_o`` (7).
    stable_part : tuple of ndarray or None
        ``(A_s, B_s, C_s, D_s)`` of 𝔉_s.
    error : float
        The estimated absolute error of ``cost`` (:mod:`patterngen.analysis.accuracy`:
        the signed first-order error computed from the residuals, plus ``COVER`` standard
        deviations of the rounding that is not known); NaN when the cost is not finite.
    realization : float
        ``COVER`` standard deviations of the change of the cost if every entry of the
        controller moved by its rounding (eps relative): how well the cost of a
        controller computed in floating point is defined at all.
    """

    cost: float | None
    reason: str
    admissibility: AdmissibilityReport
    W: np.ndarray | None = None
    Z: np.ndarray | None = None
    stable_part: tuple[np.ndarray, ...] | None = None
    error: float = math.nan
    realization: float = math.nan

    @property
    def admissible(self) -> bool:
        """Whether the controller is admissible (Definition 1)."""
        return self.admissibility.admissible

    @property
    def accuracy(self) -> float:
        """``error / |cost|``: the estimated relative accuracy of the cost."""
        if self.cost is None or not math.isfinite(self.cost):
            return math.nan
        return self.error / abs(self.cost) if self.cost else (0.0 if not self.error else math.inf)

    def _headline(self) -> tuple[str, ...]:
        cost = "None" if self.cost is None else f"{self.cost:.10g}"
        why = (f"reason={self.reason!r}",) if self.reason else ()
        accuracy = f"accuracy={self.accuracy:.1e}"
        return (f"cost={cost}", f"admissible={self.admissible}", *why, accuracy)


def transient_cost(
    plant: GeneralizedPlant, pattern: TargetPattern, controller, *, X=None
) -> TransientCost:
    """The transient cost γ(K̊) = ‖𝔉_s‖²₂ (5) of any LTI controller, independently of its design.

    Parameters
    ----------
    plant, pattern, controller, X
        As in :func:`check_admissible`.

    Returns
    -------
    TransientCost
        ``cost`` is None when the controller is not admissible and ``math.inf`` when the
        stable part has a direct feed-through (continuous time only); ``reason`` says
        which. For a discrete plant and controller, ``cost`` is
        ``Σ_{k≥0} ‖f_s(k)‖²_F`` with F_u strictly proper
        (:mod:`patterngen.timebase`).

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> import patterngen as pg
    >>> plant, pattern, X, U = double_integrator()
    >>> result = pg.design(plant, pattern, X=X, U=U)
    >>> tc = transient_cost(plant, pattern, result.controller)
    >>> bool(abs(tc.cost - result.cost) <= 1e-8 * result.cost)
    True
    """
    cl = closed_loop(plant, controller)
    report, parts = analyze(plant, pattern, cl, X)
    if not report.admissible:
        return TransientCost(None, f"not admissible: {report.reason}", report)
    Z_sep, T, Q, M = parts  # X_cl = Q1 M
    r = pattern.r
    b = Q.T @ cl.B
    c = cl.C @ Q
    W = np.linalg.solve(M, b[:r] - Z_sep @ b[r:])
    Za = c[:, :r] @ M
    As, Bs, Cs, Ds = T[r:, r:], b[r:], c[:, :r] @ Z_sep + c[:, r:], cl.D
    scale = max(1.0, float(np.linalg.norm(cl.C)) * float(np.linalg.norm(cl.B)))
    tb = timebase.of(plant.dt)
    cost, why = tb.h2(As, Bs, Cs, Ds, scale)
    error = realization = math.nan
    if math.isfinite(cost):
        first, noise, real = transient_error(tb, T, Q, Z_sep, b, c, cl, r)
        error = abs(first) + COVER * noise + 4 * np.finfo(float).eps * abs(cost)
        realization = COVER * real
    return TransientCost(cost, why, report, W, Za, (As, Bs, Cs, Ds), error, realization)
