"""The price of robustness: transient cost against first-order drift, ``robust_weight`` swept.

Each point is a full, verified ``pg.design(..., robust_to=..., robust_weight=μ)``: the
minimizer of ``γ + μ Σ(drift)²`` (:mod:`patterngen.design.theorem2.robust.solve`). μ = 0 is the
nominal optimum; as μ grows the drift falls and the cost rises towards the constrained
optimum (μ = ∞, the equations imposed exactly), which closes the curve when it exists.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RobustnessError

__all__ = ["TradeoffCurve", "robust_tradeoff"]

#: Default weights: μ₀ × 10^k for these k, μ₀ = γ*_nominal / Σ(drift_nominal)².
DEFAULT_DECADES = np.linspace(-2.0, 4.0, 13)


@dataclass(frozen=True, eq=False, repr=False)
class TradeoffCurve:
    """Cost against drift along ``robust_weight`` (:func:`robust_tradeoff`).

    Attributes
    ----------
    weights : (k,) ndarray
        μ of each point, increasing; ``inf`` for the constrained optimum.
    cost : (k,) ndarray
        The transient cost γ of each design.
    drift : (k,) ndarray
        √Σ(drift)² over every direction (what μ weighs).
    largest : (k,) ndarray
        ``max |dλ/dε|`` over the directions and pattern eigenvalues.
    cost_nominal, drift_nominal : float
        The nominal optimum (μ = 0) and its drift.
    designs : tuple of DesignResult
    note : str
        Why the constrained end point is missing, if it is.
    """

    weights: np.ndarray
    cost: np.ndarray
    drift: np.ndarray
    largest: np.ndarray
    cost_nominal: float
    drift_nominal: float
    designs: tuple
    note: str = ""

    def __repr__(self) -> str:
        return (
            f"TradeoffCurve({self.weights.size} points, cost {self.cost[0]:.6g} … "
            f"{self.cost[-1]:.6g}, drift {self.drift[0]:.3g} … {self.drift[-1]:.3g})"
        )

    def rows(self) -> list[dict]:
        """One dict per point: ``weight, cost, drift, largest``."""
        return [
            {"weight": float(w), "cost": float(c), "drift": float(d), "largest": float(m)}
            for w, c, d, m in zip(self.weights, self.cost, self.drift, self.largest, strict=True)
        ]


def robust_tradeoff(plant, pattern, robust_to, weights=None, **design_kwargs) -> TradeoffCurve:
    """The curve cost-vs-drift of ``pg.design(plant, pattern, robust_to=..., robust_weight=μ)``.

    Parameters
    ----------
    plant, pattern :
        As for :func:`patterngen.design` (a Theorem 2 route).
    robust_to : sequence of mapping
        The uncertainty directions.
    weights : sequence of float, optional
        The μ to design for (≥ 0). Default: μ₀ · 10^k, k = −2 … 4 (13 points),
        μ₀ = γ*_nominal / Σ(drift_nominal)², so that the middle of the curve trades
        comparable amounts. The constrained optimum (μ = ∞) is appended whenever it exists.
    **design_kwargs
        Passed to every :func:`patterngen.design` (``X``, ``U``, ``method``, ``verify``,
        ``xu``, ...).

    Returns
    -------
    TradeoffCurve

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> dA = {"A": [[0.0, 0.0], [-1.0, 0.0]]}  # a stiffness
    >>> curve = pg.robust_tradeoff(plant, pattern, [dA], weights=[0.0, 1.0], X=X, U=U)
    >>> bool(curve.cost[0] <= curve.cost[1] and curve.drift[0] >= curve.drift[1])
    True
    """
    from ..design import design  # the public entry point

    if "robust_weight" in design_kwargs:
        raise ValueError("robust_tradeoff sweeps robust_weight itself; pass weights=")
    nominal = design(plant, pattern, robust_to=robust_to, robust_weight=0.0, **design_kwargs)
    rep = nominal.robustness
    drift0 = float(np.hypot.reduce([d.drift for d in rep.nominal]))
    if weights is None:
        mu0 = rep.cost_nominal / drift0**2 if drift0 > 0 else 1.0
        weights = mu0 * 10.0**DEFAULT_DECADES
    mus = np.sort(np.asarray(weights, dtype=float).ravel())
    if mus.size and (not np.all(np.isfinite(mus)) or mus[0] < 0):
        raise ValueError(f"weights should be finite and ≥ 0, got {weights!r}")
    designs = [
        nominal
        if mu == 0.0
        else design(plant, pattern, robust_to=robust_to, robust_weight=mu, **design_kwargs)
        for mu in mus
    ]
    note = ""
    try:
        designs.append(design(plant, pattern, robust_to=robust_to, **design_kwargs))
        mus = np.append(mus, np.inf)
    except RobustnessError as e:
        note = str(e)
    reps = [d.robustness for d in designs]
    return TradeoffCurve(
        weights=mus,
        cost=np.array([d.cost for d in designs]),
        drift=np.array([np.hypot.reduce([x.drift for x in r.robust]) for r in reps]),
        largest=np.array([max(x.largest for x in r.robust) for r in reps]),
        cost_nominal=float(rep.cost_nominal),
        drift_nominal=drift0,
        designs=tuple(designs),
        note=note,
    )
