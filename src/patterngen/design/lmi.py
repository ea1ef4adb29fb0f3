"""Theorem 1: the optimal controller from the LMIs (45) and the dual regulator equation (25).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 1, Lemma 4, Appendix C.

    minimize tr(℧) over (P, Q, Y, V, M, G, H, L, ℧)  subject to (45) and (25).

Unlike Theorem 2 this needs no Assumption 3: cross terms D1ᵀC1 ≠ 0, B1D2ᵀ ≠ 0 and
non-identity D1ᵀD1, D2D2ᵀ are allowed. Required: (A, B2) stabilizable and (C2, A)
detectable ("3(ii)"), Assumptions 1–2, D1 of full column rank and D2 of full row rank.

How the LMIs are solved (the numerical decisions, each measured on the cart–pendulum of
Section V and on random plants; see ``tests/test_lmi.py`` and ``benchmarks/bench_lmi.py``):

1. **L = 0.** ``D1 L D2 = 0`` with D1 of full column rank and D2 of full row rank forces
   ``L = 0`` (as in Appendix D), so L is eliminated and the controller (46) is strictly proper.
2. **(25) by parametrization.** (Y, V) ranges over an orthonormal basis of the solution set
   of (25) (:func:`~patterngen.solve_dual_regulator`, exact also when spec(A) ∩ spec(Λ) ≠ ∅,
   SPEC-NOTES §3), less the directions that (45) does not see (:func:`_effective_basis`).
   Posed as an equality constraint instead, Clarabel failed outright ("NumericalError" at
   iteration 1) on 6 of 74 small random plants.
3. **Preconditioning** by a change of coordinates that balances the predicted solution
   (:mod:`~patterngen.design.lmi_scaling`).
4. **Strictness.** The optimum is on the boundary of the strict feasible set (Appendix D),
   so we solve the closed LMIs (same infimum, since the strict set is the interior of the
   convex closed set) and reconstruct from the interior-point solution, which is strictly
   inside the cone by about the final barrier parameter. (46) is exact at every strictly
   feasible point; its conditioning (cond T, cond R) is reported in ``details``. Two
   alternatives were tried and rejected: a uniform margin ``±εI`` biases tr(℧) by
   O(ε)·‖dual‖ (1e-7 relative per 1e-8 of ε on random plants) and does not help where it
   would be needed, and "relax tr(℧) ≤ (1+δ)·opt, then maximize the margin" is itself
   ill-posed for the solver (Clarabel reported "optimal" margins of −1e-5 for δ = 1e-6 on
   the cart–pendulum). Where the infimum needs ``det(I − XY) → 0`` (Lemma 3; e.g.
   γ* = 0 because Λ absorbs every plant mode) no strictly feasible point is near the
   optimum and we raise :class:`~patterngen.errors.VerificationError`. Nearly degenerate
   optima fail the same way: at γ* = 1.75e-5 × the LQG cost (a random r = n = 4 draw)
   Clarabel's objective was 1 % above the verified cost and the design was refused.
5. **Two passes.** Pass 1 in the predicted scaling, Clarabel at tolerance 1e-9 without its
   own equilibration (our scaling replaces it; with it, accuracy on plants without
   Assumption 3 was 10–1000× worse), falling back to 1e-8 with equilibration if the status
   is not "optimal". Pass 2, unless pass 1 already verifies to 1e-10: rebalanced with pass
   1's own (Q, P), at 1e-10 (fallback 1e-8 with equilibration). Of the verified candidates
   within ``gap_rtol`` the one with the lowest verified cost is returned: every verified
   cost is attained by a controller, so the lowest is the closest to γ*.
6. **Verification.** The controller is evaluated by the independent
   :func:`~patterngen.transient_cost`: it must be admissible and its cost γ must agree
   with the LMI objective, ``lmi_gap = |γ − tr ℧| / tr ℧ ≤ gap_rtol``. ``result.cost`` is
   the verified γ.

**Accuracy**, the relative error of the verified cost (measured; the tests assert less):

* against Theorem 2 on the cart–pendulum, all six patterns of Table I: ≤ 1.1e-7 (which
  patterns reach 1e-10 and which stop near 1e-7 depends on rounding in the preconditioner's
  two CAREs: ≤ 2e-8 when scipy solves them, ≤ 1.1e-7 with SLICOT, ≤ 1e-9 with the sign
  function);
* against Theorem 2 on 74 random plants with n ≤ 6 (tests/conftest's generator, draws
  with γ* ≈ 0 or cond(I − XY) > 1e6 excluded): median 2e-11, 90th percentile 8e-10,
  worst 4e-8, except one draw with cond 𝒫 ≈ 1e7 whose cost is 1.4e-3 too high. That
  error is **not detected**: Clarabel reports "optimal" at a point 1e-3 above the
  optimum, and the controller reconstructed there agrees with that objective;
* plants without Assumption 3, against the cross-term Riccati optimum of (37) at the
  LMI's (Y, V): ≤ 1e-9 typically, up to 1e-5 on badly conditioned draws (costs ~1e8);
* the benchmark's well-conditioned plants, n = 4 … 24: ≤ 3e-10.

Clarabel's time grows like n⁶ (0.1 s at n = 4, 3 s at 12, 14 s at 16, 160 s at 24, one
thread; ``benchmarks/bench_lmi.py``). Use Theorem 2 when Assumption 3 holds.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from .._arrays import frozen
from .._timebase import require_continuous
from ..analysis.transient import transient_cost
from ..errors import (
    MissingDependencyError,
    RankDeficiencyError,
    SolverError,
    VerificationError,
)
from ..plant import GeneralizedPlant
from ..regulator import dual_regulator_residual, solve_dual_regulator
from .common import check_types, resolve_xu
from .lmi_controller import controller_10, phi_46, theta_40
from .lmi_scaling import h2_preconditioner
from .result import DesignResult

__all__ = ["design_lmi"]

#: Skip pass 2 when pass 1 already verifies to |γ − tr ℧| ≤ GAP_TARGET · tr ℧.
GAP_TARGET = 1e-10
#: Refuse a design when |γ − tr ℧| > GAP_RTOL · tr ℧ (default of ``gap_rtol``).
GAP_RTOL = 1e-5
#: Refuse a reconstruction when T = I − XY or R = P̂ − 𝒫̄ is this ill-conditioned.
COND_MAX = 1e12
#: Directions of the solution set of (25) below this relative effect on (45) are dropped.
EFFECTIVE_RTOL = 1e-9
#: Largest accepted relative residual of (25) after undoing the scaling.
DUAL_RTOL = 1e-8
#: Clarabel's iteration limit.
MAX_ITER = 400
#: Clarabel's (tolerance, equilibration) for pass 1 and pass 2; within a pass the next
#: setting is tried only if the previous one did not end with status "optimal".
PASS1 = ((1e-9, False), (1e-8, True))
PASS2 = ((1e-10, False), (1e-8, True))


def design_lmi(
    plant,
    pattern,
    X=None,
    U=None,
    *,
    verify: str = "structure",
    gap_rtol: float = GAP_RTOL,
    solver_options: dict | None = None,
) -> DesignResult:
    """Theorem 1 design; see :func:`patterngen.design` for the parameters.

    The result is always verified by :func:`~patterngen.transient_cost` (its
    ``verification`` is ``"full"`` whatever ``verify`` says). Fields that differ from the
    Riccati route: ``P`` is 𝒫̄ = Q⁻¹ and ``K`` is H Q⁻¹ of (46) (an upper bound 𝒫̄ ⪰ 𝒫 on
    the LQR Riccati solution and its gain, Lemma 5); ``Q`` and ``F`` are None;
    ``Vtilde`` is −D_θ2, the gain from −y into ξ̇ of the returned realization, which at
    the optimum under Assumption 3 is the generator gain Y𝓕 − V of (48). ``details``
    holds ``lmi_objective`` (tr ℧), ``lmi_gap``, ``lmi_margin`` (the distance of the
    returned point inside the LMI cones, in scaled units), ``lmi_solves`` (conic solves
    made), ``lmi_iterations`` (of the returned one), ``lmi_seconds``, ``cond_T``,
    ``cond_R`` and, when it could be computed, ``cost_h2`` (the standard H2 optimum).

    Parameters
    ----------
    gap_rtol : float
        Largest accepted ``lmi_gap``, the relative disagreement between the verified cost
        of the reconstructed controller and the LMI objective tr(℧).
    solver_options : dict, optional
        Extra Clarabel settings for every solve, e.g. ``{"max_threads": 1}`` (Clarabel's
        own threads, which threadpoolctl does not limit) or ``{"time_limit": 60.0}``.
        Tolerances given here override those of the two passes.

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.examples import double_integrator
    >>> plant, pattern, X, U = double_integrator()
    >>> res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    >>> bool(abs(res.cost - 2 * np.sqrt(2)) < 1e-6)  # Theorem 2's 2√2
    True
    >>> res.controller.state_labels
    ['q[0]', 'q[1]', 'xi[0]']
    """
    check_types(plant, pattern)
    require_continuous(plant, "LMI route (Theorem 1)")
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    cp = _import_cvxpy()
    X, U, reg = resolve_xu(plant, pattern, X, U)
    report = plant.assumptions(X)
    report.require("3(ii)")  # (A, B2) stabilizable, (C2, A) detectable
    report.require("2")
    _require_full_rank(plant)

    t0 = time.perf_counter()
    extra = dict(solver_options or {})
    cands, statuses = _two_passes(cp, plant, pattern, X, U, extra)
    valid = [c for c in cands if c["gap"] is not None]
    within = [c for c in valid if c["gap"] <= gap_rtol]
    if within:  # every verified cost is attained: the lowest is the closest to γ*
        best = min(within, key=lambda c: c["cost"])
    else:
        best = min(valid, key=lambda c: c["gap"]) if valid else None
    seconds = time.perf_counter() - t0
    if best is None:
        if "optimal" not in statuses:
            raise SolverError(
                f"Theorem 1 LMI (45): Clarabel returned status {statuses[-1]!r} "
                f"(all attempts: {statuses}); the problem is ill-conditioned or its "
                "optimum is not attained"
            )
        raise VerificationError(
            f"Theorem 1 LMI: no solve gave a valid controller: {cands[-1]['reason']}"
        )
    if not best["gap"] <= gap_rtol:
        raise VerificationError(
            f"Theorem 1 LMI: the reconstructed controller's verified cost {best['cost']:.10g} "
            f"disagrees with the LMI objective tr(℧) = {best['objective']:.10g} (relative "
            f"{best['gap']:.1e} > {gap_rtol:.0e}); the design was not returned"
        )
    return _result(plant, pattern, X, U, reg, best, seconds, len(statuses))


def _two_passes(cp, plant, pattern, X, U, extra=None):
    """Pass 1 in the predicted scaling; pass 2 rebalanced from pass 1 (module docstring)."""
    statuses, cands = [], []

    def attempts(scaling, settings):
        sol = {}
        for tol, equilibrate in settings:  # the first "optimal" one ends the pass
            data = scaling.apply(plant, X, U)
            new = _solve_theorem1(cp, data, pattern, tol, equilibrate, extra)
            statuses.append(new["status"])
            sol = new if "Q" in new or "Q" not in sol else sol
            if new["status"] == "optimal":
                new["objective"] = new["value"] / scaling.cw**2
                cand = _candidate(plant, pattern, X, U, data, scaling, new)
                cand.update(attempts=len(statuses), scaling=scaling)
                cands.append(cand)
                break
        return sol

    scaling = h2_preconditioner(plant)
    sol = attempts(scaling, PASS1)
    done = bool(cands) and cands[-1]["gap"] is not None and cands[-1]["gap"] <= GAP_TARGET
    if "Q" in sol and not done:
        scaling = scaling.rebalanced(sol["Q"], sol["P"], sol["value"] / scaling.cw**2)
        attempts(scaling, PASS2)
    return cands, statuses


def _import_cvxpy():
    try:
        import clarabel  # noqa: F401  (the solver cvxpy will call)
        import cvxpy
    except ImportError as e:
        raise MissingDependencyError(
            f"method='lmi' (Theorem 1) needs cvxpy and clarabel ({e}); "
            "install them with: pip install 'patterngen[lmi]'"
        ) from e
    return cvxpy


def _require_full_rank(plant: GeneralizedPlant) -> None:
    for name, M, want, what in (
        ("D1", plant.D1, plant.n_u, "column"),
        ("D2", plant.D2, plant.n_y, "row"),
    ):
        s = np.linalg.svd(M, compute_uv=False)
        rank = int(np.sum(s > max(M.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)))
        if rank < want:
            raise RankDeficiencyError(
                f"Theorem 1 needs matrix {name} of full {what} rank {want}, but rank({name}) = "
                f"{rank}: then D1 L D2 = 0 in (45) does not force L = 0 (a singular H2 "
                "problem: a control direction unpenalized in z, or a noise-free measurement)",
                assumption="Theorem 1",
                matrix=name,
            )


def _solve_theorem1(cp, d, pattern, tol, equilibrate, extra=None) -> dict:
    """Minimize tr(℧) subject to (45) and (25) in scaled coordinates ``d``."""
    A, B1, B2, C1, D1, C2, D2, X, U = d.A, d.B1, d.B2, d.C1, d.D1, d.C2, d.D2, d.X, d.U
    n, nu, ny, nw, nz, r = (
        A.shape[0],
        B2.shape[1],
        C2.shape[0],
        B1.shape[1],
        C1.shape[0],
        X.shape[1],
    )
    Yb, Vb = _effective_basis(_plant_of(d), pattern, d.F, X, U)
    m = Yb.shape[0]
    if m:
        c = cp.Variable(m, name="c")  # (Y, V) = Σ c_k (Y_k, V_k) solves (25)
        Y = cp.reshape(Yb.reshape(m, -1).T @ c, (r, n), order="C")
        V = cp.reshape(Vb.reshape(m, -1).T @ c, (r, ny), order="C")
    else:
        Y, V = np.zeros((r, n)), np.zeros((r, ny))
    Q = cp.Variable((n, n), symmetric=True, name="Q")
    P = cp.Variable((n, n), symmetric=True, name="P")
    M = cp.Variable((n, n), name="M")
    G = cp.Variable((n, ny), name="G")
    H = cp.Variable((nu, n), name="H")
    Om = cp.Variable((nw, nw), symmetric=True, name="Om")
    T = np.eye(n) - X @ Y  # T := I − XY
    N = -X @ V  # N := B2 L − X V with L = 0
    E = -U @ Y  # E := L C2 − U Y with L = 0
    bM = cp.bmat([[A @ Q + B2 @ H, A @ T + B2 @ E], [M, P @ A + G @ C2]])  # (45)
    bG = cp.vstack([T @ B1 + N @ D2, P @ B1 + G @ D2])  # (45)
    bH = cp.hstack([C1 @ Q + D1 @ H, C1 @ T + D1 @ E])  # (45)
    bP = cp.bmat([[Q, T], [T.T, P]])  # (45)
    L1 = cp.bmat([[bM + bM.T, bH.T], [bH, -np.eye(nz)]])
    L2 = cp.bmat([[bP, bG], [bG.T, Om]])
    L1, L2 = (L1 + L1.T) / 2, (L2 + L2.T) / 2
    prob = cp.Problem(cp.Minimize(cp.trace(Om)), [L1 << 0, L2 >> 0])  # (45), closed
    opts = dict(tol_feas=tol, tol_gap_abs=tol, tol_gap_rel=tol, max_iter=MAX_ITER)
    opts["equilibrate_enable"] = equilibrate
    opts.update(extra or {})
    try:
        with warnings.catch_warnings():  # the status is checked below
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver="CLARABEL", **opts)
    except cp.error.SolverError:
        return {"status": "solver_error"}
    except TypeError as e:  # cvxpy's message for an unknown Clarabel setting
        raise ValueError(f"solver_options: {e}") from e
    if Q.value is None or P.value is None or prob.value is None:
        return {"status": str(prob.status)}
    e1 = np.linalg.eigvalsh(L1.value)
    e2 = np.linalg.eigvalsh(L2.value)
    return {
        "status": str(prob.status),
        "value": float(prob.value),
        "Q": (Q.value + Q.value.T) / 2,
        "P": (P.value + P.value.T) / 2,
        "Y": np.asarray(Y.value if m else Y).reshape(r, n),
        "V": np.asarray(V.value if m else V).reshape(r, ny),
        "G": G.value,
        "H": H.value,
        "L": np.zeros((nu, ny)),
        "margin": float(min(-e1[-1], e2[0])),
        "iterations": int(prob.solver_stats.num_iters or 0),
    }


def _effective_basis(plant, pattern, F, X, U):
    """An orthonormal basis of the solutions of (25) that matter to (45).

    (45) sees (Y, V) only through XY, UY and XV. Solutions of (25) with XY = UY = XV = 0
    (e.g. the rows of Y for a zero column of X and U, as in Table I's patterns (i)–(iii))
    are free: an interior-point solver lets them drift (to 1e6 on the cart–pendulum), and
    with them S = (I − YX)⁻¹ of (40) and the controller's gains. We drop them, which puts
    those components of (Y, V) at zero, the minimum-norm choice.
    """
    sol_set = solve_dual_regulator(plant, pattern, F=F)  # (25), exactly
    Yb, Vb = sol_set.Y_basis, sol_set.V_basis
    m = Yb.shape[0]
    if m == 0:
        return Yb, Vb
    seen = np.hstack(
        [
            np.einsum("nr,krm->knm", X, Yb).reshape(m, -1),
            np.einsum("ur,krm->kum", U, Yb).reshape(m, -1),
            np.einsum("nr,kry->kny", X, Vb).reshape(m, -1),
        ]
    )
    W, s, _ = np.linalg.svd(seen, full_matrices=False)
    keep = int(np.sum(s > EFFECTIVE_RTOL * (s[0] if s.size else 0.0)))
    Wk = W[:, :keep]
    return np.tensordot(Wk.T, Yb, 1), np.tensordot(Wk.T, Vb, 1)


def _plant_of(d) -> GeneralizedPlant:
    return GeneralizedPlant(A=d.A, B1=d.B1, B2=d.B2, C1=d.C1, D1=d.D1, C2=d.C2, D2=d.D2)


def _candidate(plant, pattern, X, U, d, scaling, sol) -> dict:
    """Reconstruct (46), (40), (10) in scaled coordinates, undo the scaling, verify."""
    out = {"objective": sol["objective"], "gap": None, "cost": None, "reason": "", "sol": sol}
    try:
        phi = phi_46(d.A, d.B2, d.C1, d.D1, d.C2, d.X, d.U, *(sol[k] for k in "QPYVGHL"))
        if phi.cond_T > COND_MAX or phi.cond_R > COND_MAX:
            raise np.linalg.LinAlgError(f"cond(T) = {phi.cond_T:.1e}, cond(R) = {phi.cond_R:.1e}")
        theta = theta_40(phi, d.B2, d.C2, pattern.Lam, d.X, d.U, sol["Y"], sol["V"], sol["Y"])
    except np.linalg.LinAlgError as e:
        out["reason"] = (
            f"the LMI solution is numerically on the boundary det(I − XY) = 0 or R = P̂ − 𝒫̄ "
            f"singular ({e}); the optimum is not attained by a strictly feasible point"
        )
        return out
    ctrl = scaling.controller(*controller_10(theta, d.C2, pattern.Lam, d.X, d.U), plant.n)
    tc = transient_cost(plant, pattern, ctrl, X=X)
    out.update(phi=phi, theta=theta, ctrl=ctrl, tc=tc)
    if tc.cost is None or not math.isfinite(tc.cost):
        out["reason"] = (
            f"the reconstructed controller failed transient_cost ({tc.reason}); "
            f"cond(I − XY) = {phi.cond_T:.1e}, cond(R) = {phi.cond_R:.1e}: if the optimum "
            "needs det(I − XY) → 0 (Lemma 3, e.g. γ* = 0) no strictly feasible LMI point "
            "reaches it; use method='riccati' when Assumption 3 holds"
        )
        return out
    floor = 1e-12 * scaling.cost_h2 if scaling.cost_h2 else np.finfo(float).tiny
    out["cost"] = tc.cost
    out["gap"] = abs(tc.cost - sol["objective"]) / max(abs(sol["objective"]), floor)
    return out


def _result(plant, pattern, X, U, reg, best, seconds, solves) -> DesignResult:
    import control

    sol, phi, theta, tc = best["sol"], best["phi"], best["theta"], best["tc"]
    scaling = best["scaling"]
    Ti = scaling.Ts_inv
    Y = sol["Y"] @ Ti  # Ỹ = Y T_s
    V = sol["V"] / scaling.sy[None, :]  # Ṽ = V S_y
    dual_res = dual_regulator_residual(plant.A, plant.C2, pattern.Lam, Y, V)
    if not dual_res <= DUAL_RTOL:
        raise VerificationError(
            f"Theorem 1 LMI: (Y, V) violates the dual regulator equation (25) after "
            f"unscaling (relative residual {dual_res:.1e} > {DUAL_RTOL:.0e})"
        )
    K = scaling.su[:, None] * phi.K @ Ti  # u = S_u K̃ T_s⁻¹ x
    Pbar = Ti.T @ phi.Pbar @ Ti
    Vtilde = -theta[5] / scaling.sy[None, :]  # −D_θ2, as a gain on y (not ỹ = S_y⁻¹y)
    Ak, Bk, Ck, Dk = best["ctrl"]
    controller = control.ss(
        Ak,
        Bk,
        Ck,
        Dk,
        inputs=[f"y[{k}]" for k in range(plant.n_y)],
        outputs=[f"u[{k}]" for k in range(plant.n_u)],
        states=[f"q[{i}]" for i in range(plant.n)] + [f"xi[{j}]" for j in range(pattern.r)],
        name="pattern_controller_lmi",
    )
    adm = tc.admissibility
    poles = np.concatenate([adm.pattern_eigenvalues, adm.transient_eigenvalues])
    details = {
        "lmi_objective": best["objective"],
        "lmi_gap": best["gap"],
        "lmi_margin": sol["margin"],
        "lmi_solves": float(solves),
        "lmi_iterations": float(sol["iterations"]),
        "lmi_seconds": seconds,
        "cond_T": phi.cond_T,
        "cond_R": phi.cond_R,
    }
    if scaling.cost_h2 is not None:
        details["cost_h2"] = scaling.cost_h2
    residuals = {**reg, "dual_regulator": dual_res, "lmi_gap": best["gap"]}
    return DesignResult(
        plant=plant,
        pattern=pattern,
        method="lmi",
        cost=float(tc.cost),
        X=frozen(X),
        U=frozen(U),
        Y=frozen(Y),
        V=frozen(V),
        Vtilde=frozen(Vtilde),
        W=frozen(tc.W),
        Z=frozen(tc.Z),
        P=frozen(Pbar),
        Q=None,
        K=frozen(K),
        F=None,
        controller=controller,
        closed_loop_poles=frozen(poles),
        Y_cl=frozen(adm.Y_cl),
        residuals=residuals,
        verification="full",
        details=details,
    )
