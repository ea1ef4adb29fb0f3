"""How local can the ring's controller be? Gain decay and truncated controllers, exactly.

The optimal 𝒦 and 𝓕 of a ring are block-circulant with blocks at *every* offset — each
agent's input depends on every agent's estimate — but the blocks decay with the distance
between agents (exponentially, for a symbol analytic on the unit circle: Bamieh, Paganini
& Dahleh, IEEE TAC 47(7), 2002). A distributed implementation keeps the offsets ``|o| ≤ m``:

    𝒦^m = Σ_{|o|≤m} 𝒦_o (block (i, i + o)),  𝓕^m likewise,  N^m = U − 𝒦^m X,

and (48) with these gains, the generator gain Ṽ and the r generator states unchanged.
(The generator is the one global part: ξ' = Λξ + Σ_i Ṽ_i(C2x̂ − y)_i sums over every agent
— a rank-r broadcast, e.g. by consensus — and u_i = N_i ξ + … reads it back.) Whatever m,
X_cl = col(X, X, I) still solves A_cl X_cl = X_cl Λ with Π = H_cl X_cl, and the loop's
other modes are eig(A + B2𝒦^m) ∪ eig(A + 𝓕^mC2) (the loop is block-triangular in
(x̂ − Xξ, x − x̂, ξ)); so the truncated controller is admissible (Definition 1) iff those
are Hurwitz at every frequency, and its transient cost is evaluated exactly through the
transform (:func:`.evaluate.ring_cost`). ``tests/test_circulant_locality.py`` checks both
against the dense :func:`patterngen.transient_cost` and :func:`patterngen.check_admissible`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import dft
from .evaluate import ring_cost
from .regulator import pi_hat
from .result import CirculantDesignResult, ControllerSymbols, dense_controller

__all__ = [
    "GainDecay",
    "LocalityReport",
    "gain_decay",
    "locality",
    "truncate",
    "truncated_controller",
]


@dataclass(frozen=True)
class GainDecay:
    """‖𝒦_o‖ and ‖𝓕_o‖ (Frobenius) against the distance ``|o|`` = 0 … ⌊N/2⌋.

    Attributes
    ----------
    distance : (D,) ndarray of int
    K, F : (D,) ndarray
        max(‖𝒦_o‖, ‖𝒦_{−o}‖) and the same for 𝓕, relative to the block at offset 0.
    rate_K, rate_F : float
        The fitted decay per agent: ``‖·‖ ≈ c·exp(−rate·|o|)`` over the distances where the
        norm is above 1e-13 (rounding), 0 if it does not decay.
    """

    distance: np.ndarray
    K: np.ndarray
    F: np.ndarray
    rate_K: float
    rate_F: float


def _by_distance(blocks: np.ndarray) -> np.ndarray:
    N = blocks.shape[0]
    norms = np.linalg.norm(blocks, axis=(1, 2))
    d = np.arange(N // 2 + 1)
    out = np.maximum(norms[d], norms[(-d) % N])
    return out / out[0] if out[0] > 0 else out


def _rate(values: np.ndarray) -> float:
    keep = np.flatnonzero(values > 1e-13)
    if keep.size < 3:
        return 0.0
    slope = np.polyfit(keep, np.log(values[keep]), 1)[0]
    return float(max(-slope, 0.0))


def gain_decay(result: CirculantDesignResult) -> GainDecay:
    """The decay of the gains with the distance between agents (module docstring)."""
    K = _by_distance(result.K_offsets())
    F = _by_distance(result.F_offsets())
    return GainDecay(np.arange(K.size), K, F, _rate(K), _rate(F))


def truncate(result: CirculantDesignResult, m: int) -> ControllerSymbols:
    """The controller (48) with 𝒦 and 𝓕 kept at the offsets ``|o| ≤ m`` (module docstring)."""
    N, sym = result.plant.N, result.symbols
    keep = {o % N for o in range(-int(m), int(m) + 1)}
    signed = sorted({o if o <= N // 2 else o - N for o in keep})

    def cut(hat):
        blocks = dft.offsets_of(hat, N)
        return dft.symbol({o: blocks[o % N] for o in signed}, N, sym.k)

    K, F = cut(result.K_hat), cut(result.F_hat)
    S, h = result.hats["index"], result.hats
    return ControllerSymbols(K, F, S, h["U"] - K[S] @ h["X"], h["Vtilde"])


def truncated_controller(result: CirculantDesignResult, m: int):
    """The truncated controller as a dense ``StateSpace`` (moderate N; independent checks)."""
    return dense_controller(result, truncate(result, m))


@dataclass(frozen=True)
class LocalityReport:
    """The truncated controllers of one design: ``rows`` of (m, cost, ratio, admissible, why).

    Attributes
    ----------
    decay : GainDecay
    rows : tuple of dict
        ``{"neighbours": m, "cost": γ or None, "ratio": γ/γ*, "admissible": bool,
        "reason": str}`` for each m, in the order asked.
    optimal : float
        γ* of the full controller.
    """

    decay: GainDecay
    rows: tuple[dict, ...]
    optimal: float

    def table(self) -> str:
        """The rows as a plain-text table."""
        lines = [f"{'±m':>4}  {'cost':>16}  {'γ/γ* − 1':>10}  admissible"]
        for row in self.rows:
            cost = "-" if row["cost"] is None else f"{row['cost']:.10g}"
            ratio = "-" if row["ratio"] is None else f"{row['ratio'] - 1:.2e}"
            ok = "yes" if row["admissible"] else f"no ({row['reason']})"
            lines.append(f"{row['neighbours']:>4}  {cost:>16}  {ratio:>10}  {ok}")
        return "\n".join(lines)


def locality(result: CirculantDesignResult, neighbours=(0, 1, 2, 3, 4, 6, 8)) -> LocalityReport:
    """The gain decay and the exact cost and admissibility of each truncation ±m.

    Works at any N (the costs come through the transform, :func:`.evaluate.ring_cost`).

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.circulant import mass_spring_ring
    >>> res = pg.design(mass_spring_ring(20), pg.travelling_wave(20, 1.0))
    >>> rep = locality(res, neighbours=(0, 10))
    >>> [row["admissible"] for row in rep.rows], round(rep.rows[-1]["ratio"], 9)
    ([True, True], 1.0)
    """
    pattern = result.pattern
    Pi = None if pattern.Pi is None else pi_hat(result.plant, pattern)[result.hats["index"]]
    rows = []
    for m in neighbours:
        g = truncate(result, m)
        ev = ring_cost(result.symbols, g.support, g.K, g.F, g.Vtilde_hat, result.hats["X"],
                       result.hats["U"], pattern.Lam, Pi)  # fmt: skip
        rows.append({
            "neighbours": int(m),
            "cost": ev.cost,
            "ratio": None if ev.cost is None else ev.cost / result.cost,
            "admissible": ev.admissible,
            "reason": ev.reason,
        })  # fmt: skip
    return LocalityReport(gain_decay(result), tuple(rows), result.cost)
