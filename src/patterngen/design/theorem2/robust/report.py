"""``DesignResult.robustness``: how far the pattern modes move, robust design against nominal.

Every number is recomputed from the returned (Y, V) in the user's signals,
``Δ = Y δA X + Y δB2 U + V δC2 X`` per direction — not from the least-squares basis the
solve used —, so the report doubles as the design's check that the invariance equations
hold (``residual``; a constrained design whose residual exceeds ``DRIFT_RTOL`` is refused).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...._display import Summarized
from ....errors import VerificationError
from .constraints import charpoly_drift

__all__ = ["DRIFT_RTOL", "DirectionDrift", "RobustnessReport", "robustness_report"]

#: Largest accepted first-order drift of a constrained robust design, relative to the size
#: of that direction's contributions ‖G‖(‖Y‖‖δA X + δB2 U‖ + ‖V‖‖δC2 X‖).
DRIFT_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class DirectionDrift:
    """The first-order movement of the pattern modes along one direction.

    Attributes
    ----------
    name : str
    eigenvalue_drift : (r,) complex ndarray
        Per eigenvalue of :attr:`RobustnessReport.eigenvalues`: dλ/dε for a semisimple
        eigenvalue; for one of a Jordan block of size m the coefficient κ of
        λ(ε) ≈ λ + κ ε^{1/m} (see :attr:`RobustnessReport.order`).
    charpoly_drift : (r,) ndarray
        dc_k/dε, k = 0 … r − 1, of det(sI − Λ(ε)) = s^r + Σ c_k s^k.
    drift : float
        √Σ(drift)², the measure ``robust_weight`` penalizes (the equations' residuals).
    """

    name: str
    eigenvalue_drift: np.ndarray
    charpoly_drift: np.ndarray
    drift: float

    @property
    def largest(self) -> float:
        """The largest modulus in ``eigenvalue_drift``."""
        return float(np.max(np.abs(self.eigenvalue_drift), initial=0.0))


@dataclass(frozen=True, eq=False, repr=False)
class RobustnessReport(Summarized):
    """What a robust design (``pg.design(..., robust_to=...)``) achieved, and its price.

    Attributes
    ----------
    eigenvalues : (r,) complex ndarray
        The pattern eigenvalues (cluster by cluster).
    order : (r, 2) ndarray
        Per eigenvalue the exponent of ε in its movement, ``(nominal, robust)``: (1, 2)
        semisimple, (1/m, 2/m) in a Jordan block of size m (constrained mode).
    robust, nominal : tuple of DirectionDrift
        Per direction, for the returned design and for the nominal optimum at the same
        (X, U).
    cost, cost_nominal : float
        γ of the returned design and the nominal optimum γ* at the same (X, U).
    free_parameters : int
        r·n_y, the free parameters of (25).
    equations, constraints : int
        Real equations imposed, and how many are independent (the rank; 0 when penalized).
    weight : float or None
        ``robust_weight`` μ, or None (the equations imposed exactly).
    residual : float
        The returned design's largest relative first-order drift (0 to rounding when
        constrained).
    """

    eigenvalues: np.ndarray
    order: np.ndarray
    robust: tuple[DirectionDrift, ...]
    nominal: tuple[DirectionDrift, ...]
    cost: float
    cost_nominal: float
    free_parameters: int
    equations: int
    constraints: int
    weight: float | None
    residual: float

    @property
    def names(self) -> tuple[str, ...]:
        """The directions' names."""
        return tuple(d.name for d in self.robust)

    @property
    def price(self) -> float:
        """cost / cost_nominal − 1, the relative price of robustness."""
        return self.cost / self.cost_nominal - 1.0 if self.cost_nominal > 0 else 0.0

    def _headline(self) -> tuple[str, ...]:
        how = "constrained" if self.weight is None else f"robust_weight={self.weight:.4g}"
        return (
            f"{len(self.robust)} direction(s)",
            how,
            f"constraints={self.constraints}/{self.free_parameters}",
            f"cost={self.cost:.10g}",
            f"cost_nominal={self.cost_nominal:.10g}",
            f"residual={self.residual:.1e}",
        )

    def summary(self) -> str:
        """Lines for :meth:`DesignResult.summary` (what ``print(report)`` shows)."""
        K = len(self.robust)
        if self.weight is None:
            orders = sorted({_order(o) for o in self.order[:, 1]})
            lines = [
                f"  robust to               {K} direction(s): {self.constraints} independent "
                f"constraints ({self.equations} equations) of {self.free_parameters} free "
                "parameters of (25)",
                f"  pattern modes move at   {', '.join(orders)} along them",
            ]
        else:
            total = np.hypot.reduce([d.drift for d in self.robust]) if K else 0.0
            nom = np.hypot.reduce([d.drift for d in self.nominal]) if K else 0.0
            lines = [
                f"  robust to               {K} direction(s), penalized: robust_weight = "
                f"{self.weight:.4g}, √Σdrift² {total:.3g} (nominal {nom:.3g})"
            ]
        lines += [
            f"  robust cost             {self.cost:.10g} against the nominal optimum "
            f"{self.cost_nominal:.10g} ({_price(self.price)})",
        ]
        lines.append(
            "  first-order drift       √Σ(dλ/dθ)² per unit of each parameter, robust / nominal:"
        )
        for rob, nom in zip(self.robust, self.nominal, strict=True):
            lines.append(f"    {rob.name:<21s} {rob.drift:.2e} / {nom.drift:.2e}")
        return "\n".join(lines)

    def to_json(self) -> dict:
        """Plain numbers (the ``"robustness"`` object of ``patterngen design --json``)."""

        def cplx(v):
            return [[float(z.real), float(z.imag)] for z in np.asarray(v, dtype=complex)]

        def drift(d):
            return {
                "name": d.name,
                "eigenvalue_drift": cplx(d.eigenvalue_drift),
                "largest": d.largest,
                "charpoly_drift": [float(x) for x in d.charpoly_drift],
                "drift": d.drift,
            }

        scalars = ("cost", "cost_nominal", "price", "free_parameters", "equations")
        return {
            "eigenvalues": cplx(self.eigenvalues),
            "order": self.order.tolist(),
            **{k: getattr(self, k) for k in (*scalars, "constraints", "weight", "residual")},
            "robust": [drift(d) for d in self.robust],
            "nominal": [drift(d) for d in self.nominal],
        }


def _price(price: float) -> str:
    return f"{1 + price:.3g}× the nominal" if price >= 1 else f"price {100 * price:+.3g} %"


def _order(p: float) -> str:
    """The robust order's text: 2 for a semisimple eigenvalue, 2/m in a Jordan block."""
    if p == 2.0:
        return "O(ε²) (semisimple)"
    m = round(2.0 / p)
    return f"O(ε{'' if m == 2 else f'^(2/{m})'}) (a Jordan block of size {m})"


def robustness_report(problem, info, F, pattern, X, U, Y, V, cost) -> RobustnessReport:
    """The report of a robust design, checked (module docstring).

    ``F`` is the normalized 𝓕' of the kernel (the nominal V' = Y𝓕' − Ṽ); X, U, Y, V are
    the returned design's, in the user's signals.

    Raises
    ------
    VerificationError
        A constrained design whose first-order drift exceeds DRIFT_RTOL.
    """
    nom = info.nominal
    Vn = nom.Y @ F - nom.Vtilde
    V_nominal = Vn if problem.S_y is None else Vn @ problem.S_y
    robust, worst = _drifts(problem, pattern, X, U, Y, V)
    nominal, _ = _drifts(problem, pattern, X, U, nom.Y, V_nominal)
    if problem.weight is None and not worst <= DRIFT_RTOL:
        raise VerificationError(
            f"robust design self-check failed: the first-order drift of the pattern modes "
            f"is {worst:.1e} (relative) > {DRIFT_RTOL:.0e}; the design was not returned"
        )
    eig = np.concatenate([np.full(c.multiplicity, c.eigenvalue) for c in problem.clusters])
    order = np.array([c.order for c in problem.clusters for _ in range(c.multiplicity)])
    if problem.weight is not None:
        order[:, 1] = order[:, 0]  # a trade-off: the order is not improved
    return RobustnessReport(
        eigenvalues=eig,
        order=order,
        robust=robust,
        nominal=nominal,
        cost=float(cost),
        cost_nominal=float(nom.objective),
        free_parameters=info.free,
        equations=info.equations,
        constraints=info.rank,
        weight=info.weight,
        residual=float(worst),
    )


def _drifts(problem, pattern, X, U, Y, V):
    """Per direction the :class:`DirectionDrift` of (Y, V), and the worst relative drift."""
    out, worst = [], 0.0
    gnorm = float(np.linalg.norm(problem.G)) if problem.G.size else 0.0
    for d in problem.directions:
        M, N = d.A @ X + d.B2 @ U, d.C2 @ X
        Delta = Y @ M + V @ N  # Δ = Y δA X + Y δB2 U + V δC2 X
        eig = np.concatenate([c.eigenvalue_drift(Delta) for c in problem.clusters])
        rows = np.einsum("gab,ba->g", problem.G, Delta) * problem.row_weight
        size = gnorm * (
            np.linalg.norm(Y) * np.linalg.norm(M) + np.linalg.norm(V) * np.linalg.norm(N)
        )
        total = float(np.linalg.norm(rows))
        worst = max(worst, total / size if size > 0 else 0.0)
        out.append(DirectionDrift(d.name, eig, charpoly_drift(pattern.Lam, Delta), total))
    return tuple(out), worst
