"""Problem 1: the optimal realization (X, U) of a pattern, not only the optimal (Y, V).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Problem 1 (6), Lemma 1 and
Section II-C, which leave it open: Theorem 2 solves Problem 2, with (X, U) fixed first.
Here (X, U) ranges over the whole solution set of (9) with ``Π = Cp X + Dp U``,

    (X, U)(θ) = (X₀, U₀) + Σ_k θ_k (X_k, U_k)      (solve_regulator: min-‖U‖ point + basis),

and we minimize γ*(θ) := min over (Y, V) of ϱ — the Theorem 2 optimum at (X, U)(θ).

**Fast and exact.** 𝒫, 𝒬 and the map Ṽ ↦ Y of (25) do not depend on (X, U)
(:class:`~patterngen.design.theorem2.pipeline.Theorem2Setup` computes them once), so each γ*(θ) is
one small least-squares solve (:class:`~patterngen.design.theorem2.leastsq.LeastSquares`). Its
gradient follows from the envelope theorem: at the optimal Ṽ (normalized signals, with
Δ = Y B_F − Ṽ D2, B_o = B1 − XΔ, K_o = 𝒦 + (U − 𝒦X)Y, ϱ = ⟨B_o, 𝒫B_o⟩ + ⟨K_o, K_o𝒬⟩),

    ∂ϱ/∂X = −2 𝒫 B_o Δᵀ − 2 𝒦ᵀ K_o 𝒬 Yᵀ,     ∂ϱ/∂U = 2 K_o 𝒬 Yᵀ,

and ∂γ*/∂θ_k = ⟨∂ϱ/∂X, X_k⟩ + ⟨∂ϱ/∂U, S_u⁻¹U_k⟩ (tested against finite differences).
The minimizer is L-BFGS-B on γ*/γ*(0) with this gradient, in the box |θ_k| ≤ R.

**Several starts.** γ*(θ) is not convex (ϱ is biconvex in (X, U) and (Y, V)). We start
from θ = 0 (the min-norm solution, so the result is never worse than it) and from
``STARTS − 1`` seeded random points of the size of (X₀, U₀). Why 8: on 40 random
multi-input plants with Π on one output and 32 starts each, the best of the first 8 was
within 1e-9 of the best of 32 on every plant (the spread of the end points is reported).

**Symmetries.** γ* is invariant under (X, U) → (XS, US) for invertible S commuting with Λ
(Y, V absorb S; SPEC-NOTES §8). Such a move stays in the solution set only if ΠS = Π;
the directions (XE, UE) with ΛE = EΛ, ΠE = 0 are flat (zero gradient) and are counted in
:attr:`Problem1Report.symmetries`. The optimizer cannot be fooled by S with ΠS ≠ Π:
every iterate is a point (X, U)(θ) of the solution set, which satisfies Π exactly.

**The trap.** The Theorem 2 formula also evaluates at points where the design is invalid
or unrealizable: where Assumption 2(i) fails, where X loses rank on a Jordan block of Λ
(on the cart–pendulum, c₁ → 0 under Λ₂: the generator gain ‖Ṽ‖ grows like 1/c₁ and at
c₁ = 0 the value jumps), or where the optimum needs a generator gain that floating point
cannot realize. So every end point is checked, not only the best: each is designed in full
(:func:`~patterngen.design.theorem2.pipeline.design_at` with ``verify="full"``, the independent
``transient_cost``), in order of cost, and the first that passes is returned; refused end
points are reported with their reason. If the best end point lies on the box ‖θ‖∞ = R, the
infimum seems to be approached only as ‖X‖ → ∞: we say so, warn, and return that bounded
design, never a silently huge X.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from functools import partial

import numpy as np
import scipy.optimize as so
from threadpoolctl import threadpool_limits

from ..errors import ConditioningWarning, DimensionError, PatterngenError, VerificationError
from ..problem.regulator import regulator_residual
from .result import DesignResult
from .theorem2.pipeline import Theorem2Setup, design_at, prepare
from .theorem2.robust.problem1 import gamma_star_robust as _gamma_robust
from .theorem2.robust.solve import robust_problem

__all__ = ["Problem1Report", "Problem1Start", "design_problem1", "gamma_star"]

#: Local searches: at least STARTS, then more until AGREE of them reach the best value
#: (to 1e-9), at most MAX_STARTS; see the module docstring.
STARTS = 16
MAX_STARTS = 64
AGREE = 2
#: The box |θ_k| ≤ RADIUS · max(1, ‖(X₀, U₀)‖_F) bounds the search.
RADIUS = 1e3
#: When the best end point lies on the box, the box grows by EXPANSION, at most EXPANSIONS
#: times (to 1e7 × the scale); still on the box then: the infimum needs ‖X‖ → ∞.
EXPANSION = 100.0
EXPANSIONS = 2
#: L-BFGS-B's relative gradient tolerance on γ*/γ*(0).
GTOL = 1e-10


@dataclass(frozen=True)
class Problem1Start:
    """One local search: how it was started, where, and where it ended."""

    kind: str
    theta0: np.ndarray
    theta: np.ndarray
    cost: float
    gradient_norm: float
    iterations: int
    message: str
    on_box: bool = False


@dataclass(frozen=True, eq=False)
class Problem1Report:
    """What the Problem 1 search found (``DesignResult.xu``).

    Attributes
    ----------
    dimension : int
        Free coordinates θ of the solution set of (9) with Π.
    symmetries : int
        Of those, the directions (XE, UE), ΛE = EΛ, ΠE = 0, along which γ* is constant.
    cost : float
        γ* at the returned (X, U) (verified by transient_cost).
    cost_min_norm : float
        γ* at the minimum-‖U‖ solution, the default ``xu="min-norm"``.
    theta : ndarray
        The returned point's coordinates.
    gradient_norm : float
        ‖∇γ*(θ)‖ / γ*(0) at the returned point.
    starts : tuple of Problem1Start
    unbounded : bool
        The best end point lies on the box |θ_k| = R: the infimum seems to be approached
        only as ‖X‖ → ∞; the returned design is the best bounded one.
    radius : float
        R.
    refused : tuple of str
        Why better end points than the returned one were refused (the trap).
    """

    dimension: int
    symmetries: int
    cost: float
    cost_min_norm: float
    theta: np.ndarray
    gradient_norm: float
    starts: tuple[Problem1Start, ...]
    unbounded: bool
    radius: float
    refused: tuple[str, ...] = ()

    def summary(self) -> str:
        """Two lines for :meth:`DesignResult.summary`."""
        ratio = self.cost_min_norm / self.cost if self.cost > 0 else np.inf
        ends = sorted(s.cost for s in self.starts)
        lines = [
            f"  Problem 1 (xu=optimal)  {self.dimension} free coordinates "
            f"({self.symmetries} symmetries), {len(self.starts)} starts, "
            f"‖∇γ*‖/γ*(0) = {self.gradient_norm:.1e}",
            f"  min-norm (X, U) cost    {self.cost_min_norm:.10g} ({ratio:.3g}× the optimum); "
            f"start end points {ends[0]:.6g} … {ends[-1]:.6g}",
        ]
        if self.unbounded:
            lines.append("  the infimum seems to need ‖X‖ → ∞: best bounded design returned")
        return "\n".join(lines)


def gamma_star(setup: Theorem2Setup, X, U) -> tuple[float, np.ndarray, np.ndarray]:
    """γ*(X, U) and its gradients ``(∂/∂X, ∂/∂U)`` in the user's signals (module docstring)."""
    vt, pair = setup.vtilde, setup.pair
    p = setup.form.plant
    P, Q, K, F = pair.P, pair.Q, pair.K_n, pair.F_n
    Un = setup.normalized_U(U)
    sol = vt.solve(X, Un)
    Y = sol.Y
    Delta = Y @ (p.B1 + F @ p.D2) - sol.Vtilde @ p.D2  # Δ = Y B_F − Ṽ D2
    Bo = p.B1 - X @ Delta  # B_o = T B1 − X V D2
    Ko = K + (Un - K @ X) @ Y  # K_o = 𝒦T + UY
    KoQ = Ko @ Q
    value = float(np.sum(Bo * (P @ Bo)) + np.sum(Ko * KoQ))  # ϱ, primal form
    GX = -2 * (P @ Bo) @ Delta.T - 2 * K.T @ (KoQ @ Y.T)  # envelope theorem
    GU = 2 * KoQ @ Y.T
    if not setup.form.exact:
        GU = setup.form.S_u_inv @ GU  # ∂/∂U = S_u⁻ᵀ ∂/∂U', S_u symmetric
    return value, GX, GU


def design_problem1(
    plant,
    pattern,
    *,
    verify: str = "full",
    riccati_backend: str = "auto",
    starts: int = STARTS,
    max_starts: int = MAX_STARTS,
    seed: int = 0,
    robust_to=None,
    robust_weight=None,
) -> DesignResult:
    """Theorem 2 at the optimal (X, U) of Problem 1 (``pg.design(..., xu="optimal")``).

    The returned design is always verified by the independent ``transient_cost``
    (``verification == "full"``); its ``xu`` field is the :class:`Problem1Report`.
    Needs the pattern's Π and the plant's Cp (the solution set of (9) with Π). With
    ``robust_to`` the search minimizes the robust γ*(X, U) with its constrained gradient
    (:mod:`patterngen.design.theorem2.robust.problem1`).
    """
    if not 1 <= starts <= max_starts:
        raise ValueError(f"need 1 ≤ starts ≤ max_starts, got starts={starts}, {max_starts=}")
    if getattr(pattern, "Pi", None) is None or getattr(plant, "Cp", None) is None:
        raise DimensionError(
            "xu='optimal' optimizes over the solution set of (9) with Π = Cp X + Dp U: it "
            "needs the pattern's Π and the plant's Cp"
        )
    setup = prepare(plant, pattern, riccati_backend=riccati_backend, regulator=True)
    robust = robust_problem(plant, pattern, setup.form, robust_to, robust_weight)
    gamma = gamma_star if robust is None else partial(_gamma_robust, robust=robust)
    sol = setup.regulator.get()
    k = sol.dimension
    Xb, Ub = sol.X_basis, sol.U_basis
    scale = max(1.0, float(np.sqrt(np.sum(sol.X**2) + np.sum(sol.U**2))))
    R = RADIUS * scale
    f0 = gamma(setup, sol.X, sol.U)[0]
    unit = f0 if f0 > 0 else 1.0

    def fun(theta):
        X, U = sol.point(theta)
        value, GX, GU = gamma(setup, X, U)
        grad = np.tensordot(Xb, GX, 2) + np.tensordot(Ub, GU, 2)
        return value / unit, grad / unit

    def local(kind, theta0, radius):
        res = so.minimize(
            fun,
            theta0,
            jac=True,
            method="L-BFGS-B",
            bounds=[(-radius, radius)] * k,
            options={"gtol": GTOL, "ftol": 1e-15, "maxiter": 500},
        )
        g = float(np.linalg.norm(fun(res.x)[1]))
        cost, on_box = float(res.fun) * unit, bool(np.max(np.abs(res.x)) >= 0.999 * radius)
        return Problem1Start(kind, theta0, res.x, cost, g, int(res.nit), str(res.message), on_box)

    rng = np.random.default_rng(seed)
    runs = []
    if k == 0:
        runs.append(Problem1Start("min-norm", np.zeros(0), np.zeros(0), f0, 0.0, 0, "no freedom"))
    points = _starting_points(setup, sol, scale, rng) if k else iter(())
    with threadpool_limits(limits=1):  # small products: BLAS threads only cost (7× measured)
        for kind, theta0 in points:  # at least `starts`; more until the best is found twice
            runs.append(local(kind, theta0, R))
            if len(runs) >= max_starts or (len(runs) >= starts and _agree(runs) >= AGREE):
                break
        for _ in range(EXPANSIONS):  # the best end point on the box: look further out
            best = min(runs, key=lambda r: r.cost)
            if not best.on_box:
                break
            R *= EXPANSION
            runs.append(local("continued (box × 100)", best.theta, R))
    refused, caught = [], []
    for run in sorted(runs, key=lambda r: r.cost):
        X, U = sol.point(run.theta)
        reg = regulator_residual(plant, pattern, X, U)
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ConditioningWarning)
                result = design_at(setup, X, U, reg, verify="full", robust=robust)
        except PatterngenError as e:
            refused.append(f"end point at γ* = {run.cost:.6g}: {e}")
            continue
        break
    else:
        raise VerificationError(
            "Problem 1: no end point of the search gave a verified design; "
            + "; ".join(refused[:3])
        )
    for w in caught:  # the returned design's own warnings (accuracy, fragile gains)
        warnings.warn(w.message, w.category, stacklevel=3)
    unbounded = k > 0 and min(runs, key=lambda r: r.cost).on_box
    report = Problem1Report(
        dimension=k,
        symmetries=_symmetries(sol, pattern, run.theta),
        cost=result.cost,
        cost_min_norm=f0,
        theta=run.theta,
        gradient_norm=run.gradient_norm,
        starts=tuple(runs),
        unbounded=unbounded,
        radius=R,
        refused=tuple(refused),
    )
    if unbounded:
        warnings.warn(
            f"Problem 1: γ* keeps decreasing as ‖X‖ grows (the best end point lies on the "
            f"search box |θ| ≤ {R:.3g}); returned the best bounded design, γ* = "
            f"{result.cost:.6g} against {f0:.6g} at the min-norm (X, U)",
            ConditioningWarning,
            stacklevel=3,
        )
    if refused and run is not min(runs, key=lambda r: r.cost):
        warnings.warn(
            f"Problem 1: {len(refused)} better end point(s) were refused by the independent "
            f"check (e.g. {refused[0]}); returned the best verified one",
            ConditioningWarning,
            stacklevel=3,
        )
    details = {**result.details, "cost_min_norm": f0}
    return replace(result, xu=report, details=details)


def _starting_points(setup, sol, scale, rng):
    """Starting points θ₀, without end: two structured ones (the min-norm-U and min-norm-X
    solutions), then alternately the best θ for a random generator gain Ṽ (of the size of
    the min-norm optimum's, × 10^±1) and a random θ at a radius from 0.1 to 100 × scale."""
    k = sol.dimension
    Xb = sol.X_basis.reshape(k, -1).T
    yield "min-norm U", np.zeros(k)
    yield "min-norm X", -np.linalg.lstsq(Xb, sol.X.ravel(), rcond=None)[0]
    Vt0 = setup.vtilde.solve(sol.X, setup.normalized_U(sol.U)).Vtilde
    size = max(float(np.linalg.norm(Vt0)), 1.0)
    yield "best for a Ṽ", theta_for_vtilde(setup, sol, Vt0)
    i = 0
    while True:
        Vt = rng.standard_normal(Vt0.shape) * size * 10.0 ** rng.uniform(-1, 1)
        yield "best for a Ṽ", theta_for_vtilde(setup, sol, Vt)
        d = rng.standard_normal(k)
        radius = scale * 10.0 ** (-1.0 + 3.0 * ((i * 0.6180339887) % 1.0))  # 0.1 … 100 × scale
        yield "random", radius * d / np.linalg.norm(d)
        i += 1


def theta_for_vtilde(setup: Theorem2Setup, sol, Vt) -> np.ndarray:
    """argmin over θ of ϱ(θ, Ṽ) for a fixed generator gain Ṽ (normalized signals).

    For fixed Ṽ (hence Y), B_o = B1 − XΔ and K_o = 𝒦 + (U − 𝒦X)Y are affine in θ, so
    ϱ = ‖L_pᵀB_o‖² + ‖K_oL_q‖² is a linear least-squares problem (ϱ is biconvex).
    """
    vt, pair, p = setup.vtilde, setup.pair, setup.form.plant
    K = pair.K_n
    Y = np.tensordot(Vt.ravel(), vt.Yb, 1)
    Delta = Y @ (p.B1 + pair.F_n @ p.D2) - Vt @ p.D2
    Lp, Lq = vt.Lp, vt.Lq
    Ubn = sol.U_basis if setup.form.exact else setup.form.S_u_inv @ sol.U_basis

    def parts(X, U):  # the part of (L_pᵀB_o, K_oL_q) that is linear in (X, U)
        return np.concatenate([-(Lp.T @ (X @ Delta)).ravel(), ((U - K @ X) @ Y @ Lq).ravel()])

    b = np.concatenate([(Lp.T @ p.B1).ravel(), (K @ Lq).ravel()])
    rhs = b + parts(sol.X, setup.normalized_U(sol.U))  # the residual vector at θ = 0
    M = np.column_stack([parts(Xk, Uk) for Xk, Uk in zip(sol.X_basis, Ubn, strict=True)])
    return -np.linalg.lstsq(M, rhs, rcond=None)[0]


def _agree(runs) -> int:
    """How many end points reach the best value (to 1e-9 relative); 0 if it is on the box
    (a search that ran into the box has not found a minimum)."""
    best = min(runs, key=lambda r: r.cost)
    if best.on_box:
        return 0
    tol = 1e-9 * max(abs(best.cost), np.finfo(float).tiny)
    return sum(1 for r in runs if r.cost <= best.cost + tol)


def _symmetries(sol, pattern, theta) -> int:
    """dim of {(XE, UE) : ΛE = EΛ, ΠE = 0} in θ coordinates at the point θ."""
    r = pattern.r
    Ir = np.eye(r)
    comm = np.kron(pattern.Lam, Ir) - np.kron(Ir, pattern.Lam.T)  # vec(ΛE − EΛ), row-major
    rows = [comm]
    if pattern.Pi is not None:
        rows.append(np.kron(pattern.Pi, Ir))  # vec(ΠE)
    M = np.vstack(rows)
    _, s, Vt = np.linalg.svd(M)
    E = Vt[int(np.sum(s > 1e-10 * max(s[0], 1.0))) :]
    if E.shape[0] == 0 or sol.dimension == 0:
        return 0
    X, U = sol.point(theta)
    dirs = [
        np.tensordot(sol.X_basis, X @ e.reshape(r, r), 2)
        + np.tensordot(sol.U_basis, U @ e.reshape(r, r), 2)
        for e in E
    ]
    D = np.array(dirs)
    sv = np.linalg.svd(D, compute_uv=False)
    return int(np.sum(sv > 1e-8 * max(sv[0] if sv.size else 0.0, 1e-300)))
