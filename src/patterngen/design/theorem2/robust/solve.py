"""The robust least squares: Theorem 2's ``‖Jθ − b‖²`` over (25) ∩ the invariance equations.

The kernel is Theorem 2's least squares (:class:`~patterngen.design.theorem2.leastsq.LeastSquares`),
continuous, θ = vec Ṽ, or sampled-data, θ = (vec Ṽ, vec D), both
``ϱ(θ) = const + ‖Jθ − b‖²`` with Y = Σ θ_i Yb[i] and V' = Y𝓕' − Ṽ (normalized signals),
D not entering Y or V. The drift of every direction is linear in the Ṽ part θ_v, so the
invariance equations of :mod:`patterngen.design.theorem2.robust.constraints` are ``C θ_v = 0``.

* **Constrained** (``robust_weight=None``): ``min ‖Jθ − b‖²`` subject to ``C θ_v = 0`` by
  the null-space method. Each direction's rows are scaled to unit spectral norm (the
  equations do not depend on the size of a direction, and a small direction must count
  as much as a large one); the rank of the stacked C is the number of its singular values
  above ``RANK_RTOL`` times the largest, and N spans the rest of the right singular
  vectors. θ = N φ with φ the least-squares solution of ``(J N) φ ≈ b`` (the kernel's own
  cut-off). A constraint dropped by the rank decision is met to RANK_RTOL relative: its
  drift is below 1e-9 of that direction's scale. When rank(C) ≥ r·n_y, the free
  parameters of (25), only θ_v = 0 is left — (Y, V) = (0, 0), the classical regulator of
  Section V-C, which keeps the modes in place because its generator is an open-loop
  exosystem — and :class:`~patterngen.errors.RobustnessError` is raised with both counts
  and what would help.
* **Penalized** (``robust_weight=μ ≥ 0``): ``min ‖Jθ − b‖² + μ Σ(drift)²``, one stacked
  least squares ``[J; √μ C_w] θ ≈ [b; 0]``, with C_w the unscaled drifts (per unit of
  each direction's parameter; a non-real eigenvalue cluster weighted √2 for its
  conjugate). μ → ∞ gives the constrained optimum, μ = 0 the nominal one.

The solution has the kernel's own type (``stationarity`` is then the *projected*
gradient ``‖Nᵀ Jᵀ(Jθ − b)‖`` relative to its rounding scale, or the penalized one), so the
design checks it exactly as it checks the nominal one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ....errors import RobustnessError
from ....problem.uncertainty import validate_directions
from ..leastsq import LeastSquaresSolution, _min_norm
from .constraints import drift_basis, functionals, pattern_clusters

__all__ = ["RANK_RTOL", "RobustProblem", "RobustSolve", "robust_problem"]

#: Singular values of the scaled constraint matrix below RANK_RTOL × the largest are
#: rounding (a structurally zero equation, or one that is implied by the others).
RANK_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class RobustSolve:
    """What the robust solve found besides the solution (for the report and Problem 1).

    Attributes
    ----------
    nominal : LeastSquaresSolution or None
        The unconstrained optimum at the same (X, U) (None when not asked for).
    free : int
        r·n_y, the free parameters of (25).
    equations : int
        Real equations imposed (rows of C, before the rank decision).
    rank : int
        Independent constraints (rank of C); 0 in penalized mode.
    weight : float or None
        μ, or None (constrained).
    basis : tuple
        ``(Uc, s, Vt, norms)`` of the SVD of the scaled C (constrained mode), for the
        Lagrange multipliers of Problem 1; None otherwise.
    """

    nominal: object
    free: int
    equations: int
    rank: int
    weight: float | None
    basis: tuple | None = None


@dataclass(frozen=True, eq=False)
class RobustProblem:
    """The invariance requirement of one design: directions, equations, weight.

    Attributes
    ----------
    directions : tuple of Direction
        In the user's signals.
    normalized : tuple of (δA, δB2', δC2')
        The same in normalized signals: ``δB2' = δB2 S_u``, ``δC2' = S_y δC2``.
    clusters : tuple of Cluster
        The spectral clusters of Λ.
    G, row_weight : ndarray
        The equations ``tr(G_j Δ) = 0`` and the weight of each drift row.
    weight : float or None
        μ of the penalized mode; None for the constrained one.
    S_y : ndarray or None
        ``y' = S_y y`` (None when nothing was rescaled): V = V' S_y.
    """

    directions: tuple
    normalized: tuple
    clusters: tuple
    G: np.ndarray
    row_weight: np.ndarray
    weight: float | None
    S_y: np.ndarray | None

    @property
    def names(self) -> tuple[str, ...]:
        """The directions' names."""
        return tuple(d.name for d in self.directions)

    def raw_constraints(self, Yb, F, X, Un) -> np.ndarray:
        """``(K, g, m)``: per direction the weighted drift rows on θ_v (normalized signals)."""
        m, r, _ = Yb.shape
        ny = m // r
        E = np.eye(m).reshape(m, r, ny)
        Vb = Yb @ F - E  # V' = Y𝓕' − Ṽ for Ṽ = E_ij
        out = np.zeros((len(self.normalized), self.G.shape[0], m))
        for k, (dA, dB2, dC2) in enumerate(self.normalized):
            Db = drift_basis(Yb, Vb, X, Un, dA, dB2, dC2)  # (m, r, r)
            out[k] = np.einsum("gab,mba->gm", self.G, Db) * self.row_weight[:, None]
        return out

    def solve(self, kernel, X, Un, *, nominal: bool = True):
        """``(solution, RobustSolve)``: the robust optimum in the kernel's solution type;
        ``nominal=False`` skips the nominal optimum (``RobustSolve.nominal`` is then None)."""
        nominal = kernel.solve(X, Un) if nominal else None
        J, b, const, scale_c = kernel._system(X, Un)
        Yb = kernel.Yb
        m = Yb.shape[0]
        total = J.shape[1]
        Craw = self.raw_constraints(Yb, kernel.F, X, Un)
        K, g = Craw.shape[:2]
        if self.weight is not None:
            Cw = np.zeros((K * g, total))
            Cw[:, :m] = Craw.reshape(K * g, m)
            Astack = np.vstack([J, np.sqrt(self.weight) * Cw])
            rhs = np.concatenate([b, np.zeros(K * g)])
            theta, sv, unrealized = _min_norm(Astack, rhs)
            res = J @ theta - b
            grad = Astack.T @ (Astack @ theta - rhs)
            nA = float(np.linalg.norm(Astack))
            scale = nA * (nA * float(np.linalg.norm(theta)) + float(np.linalg.norm(b)))
            info = RobustSolve(nominal, m, K * g, 0, float(self.weight))
        else:
            norms = np.array([np.linalg.norm(C, 2) if C.size else 0.0 for C in Craw])
            scaled = np.concatenate(
                [C / n for C, n in zip(Craw, norms, strict=True) if n > 0] or [np.zeros((0, m))]
            )
            if scaled.shape[0]:
                Uc, s, Vt = sla.svd(scaled, full_matrices=True, lapack_driver="gesvd")
                rank = int(np.sum(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
            else:
                Uc, s, Vt, rank = np.zeros((0, 0)), np.zeros(0), np.eye(m), 0
            if rank >= m:
                raise _infeasible(rank, K * g, len(self.directions), m, Yb.shape[1])
            N = np.zeros((total, total - rank))
            N[:m, : m - rank] = Vt[rank:].T
            N[m:, m - rank :] = np.eye(total - m)
            JN = J @ N
            phi, sv, unrealized = _min_norm(JN, b)
            theta = N @ phi
            res = J @ theta - b
            grad = N.T @ (J.T @ res)  # the projected gradient
            nJ = float(np.linalg.norm(J))
            scale = nJ * (nJ * float(np.linalg.norm(theta)) + float(np.linalg.norm(b)))
            info = RobustSolve(nominal, m, K * g, rank, None, (Uc, s, Vt, norms))
        stationarity = float(np.linalg.norm(grad) / scale) if scale > 0 else 0.0
        objective = float(const + res @ res)
        v = theta[:m]
        r = Yb.shape[1]
        Vt_sol = v.reshape(r, m // r)
        Y = np.tensordot(v, Yb, 1)
        D = theta[m:].reshape(kernel.nu, kernel.ny) if kernel.direct else None
        sol = LeastSquaresSolution(
            Vtilde=Vt_sol, D=D, Y=Y, objective=objective, stationarity=stationarity,
            residual=res, singular_values=sv, objective_scale=scale_c + float(b @ b),
            unrealized=unrealized,
        )  # fmt: skip
        return sol, info


def _infeasible(rank, equations, K, m, r) -> RobustnessError:
    return RobustnessError(
        f"robust_to: {rank} independent first-order invariance constraints ({equations} "
        f"equations for {K} direction(s)) leave none of the {m} free parameters of (25) "
        f"(r·n_y = {r}·{m // r}): only (Y, V) = (0, 0), the classical regulator "
        "(pg.baseline(kind='regulator')), keeps the pattern modes in place to first order; "
        "more measurements (rows of C2), fewer directions, or robust_weight=μ (a trade-off "
        "between cost and drift) would help"
    )


def robust_problem(plant, pattern, form, robust_to, robust_weight) -> RobustProblem | None:
    """The :class:`RobustProblem` of a design, or None for ``robust_to`` None or empty.

    ``form`` is the plant's :class:`~patterngen.problem.normalize.RegularForm`.

    Raises
    ------
    RobustnessError, DimensionError, NonFiniteError
        Bad directions (:func:`~patterngen.design.theorem2.robust.validate_directions`).
    ValueError
        ``robust_weight`` negative or not a number, or given without directions.
    """
    weight = _weight(robust_weight)
    if robust_to is None or (not isinstance(robust_to, dict) and _empty(robust_to)):
        if robust_weight is not None:
            raise ValueError("robust_weight needs robust_to (the directions whose drift it weighs)")
        return None
    dirs = validate_directions(plant, robust_to)
    if form.exact:
        normalized = tuple((d.A, d.B2, d.C2) for d in dirs)
    else:
        normalized = tuple((d.A, d.B2 @ form.S_u, form.S_y @ d.C2) for d in dirs)
    clusters = pattern_clusters(pattern.Lam)
    G, w = functionals(clusters)
    return RobustProblem(dirs, normalized, clusters, G, w, weight, None if form.exact else form.S_y)


def _empty(robust_to) -> bool:
    try:
        return len(robust_to) == 0
    except TypeError:
        return False


def _weight(mu) -> float | None:
    if mu is None:
        return None
    try:
        value = float(mu)
    except (TypeError, ValueError):
        raise ValueError(f"robust_weight should be a number ≥ 0, got {mu!r}") from None
    if np.isnan(value) or value < 0:
        raise ValueError(f"robust_weight should be a number ≥ 0, got {mu!r}")
    return None if np.isinf(value) else value
