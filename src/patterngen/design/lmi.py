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

import time
import warnings

import numpy as np

from .._arrays import frozen
from ..errors import ConditioningWarning, MissingDependencyError, SolverError, VerificationError
from .common import check_types, resolve_xu
from .lmi_boundary import BACKOFFS, FALLBACK_EPS, REGULARIZATIONS, back_off, lemma4
from .lmi_candidates import Run
from .lmi_scaling import h2_preconditioner
from .result import DesignResult

__all__ = ["AUTO_MAX_N", "design_lmi"]

#: Skip pass 2 when pass 1 already verifies to |γ − tr ℧| ≤ GAP_TARGET · tr ℧.
GAP_TARGET = 1e-10
#: Back off when no minimization verifies with γ − β ≤ GAP_RTOL · s (``gap_rtol``).
GAP_RTOL = 1e-6
#: A ConditioningWarning is issued when the returned design's lmi_gap exceeds this.
WARN_RTOL = 1e-6
#: Clarabel's (tolerance, equilibration) for pass 1 and pass 2; within a pass the next
#: setting is tried only if the previous one did not end with status "optimal".
PASS1 = ((1e-9, False), (1e-8, True))
PASS2 = ((1e-10, False), (1e-8, True))
#: Largest n for which method="auto" should take this route on singular plants (measured,
#: module docstring).
AUTO_MAX_N = 12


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
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    cp = _import_cvxpy()
    X, U, reg = resolve_xu(plant, pattern, X, U)
    report = plant.assumptions(X)
    report.require("3(ii)")  # (A, B2) stabilizable, (C2, A) detectable
    report.require("2")
    t0 = time.perf_counter()
    run = Run(cp, plant, pattern, X, U, dict(solver_options or {}))
    cands = _two_passes(run)
    ref = _reference(cands)
    if ref is None:
        raise SolverError(
            f"Theorem 1 LMI (45): Clarabel returned no usable point (statuses: "
            f"{run.statuses}); the problem is ill-conditioned or its optimum is not attained"
        )
    beta = run.set_reference(ref)
    # Lemma 4 at the LMI's (Y, V): Φ the H2-optimal controller of (37), by two CAREs
    # (regularized by ε → 0 for a singular plant); cheap, and more accurate than (46)
    # where Clarabel's (Q, P, G, H) are off but its (Y, V) are not (module docstring)
    cands += [lemma4(run, ref, eps) for eps in (REGULARIZATIONS if run.split else (0.0,))]
    if not _near(cands, beta, run.scale, gap_rtol):
        cands += back_off(run, ref)  # the margin program (lmi_boundary)
    if not any(c["cost"] is not None for c in cands):
        for delta in (0.0, *BACKOFFS):  # a last resort: Lemma 4 (exact if regular)
            cands.append(lemma4(run, ref, FALLBACK_EPS if run.split else 0.0, delta))
            if cands[-1]["cost"] is not None:
                break
    valid = [c for c in cands if c["cost"] is not None]
    if not valid:
        raise VerificationError(
            "Theorem 1 LMI: no solve of (45), no back-off from its boundary and no "
            f"regularization gave a verified controller; last: {cands[-1]['reason']} "
            f"(statuses: {run.statuses})"
        )
    best = min(valid, key=lambda c: c["cost"])  # every verified cost is attained
    gap = abs(best["cost"] - beta) / run.scale
    if gap > WARN_RTOL:
        how = f" (backed off by δ = {best['delta']:.0e})" if best["delta"] else ""
        how += f" (regularized by ε = {best['eps']:.0e})" if best["eps"] else ""
        side = "above" if best["cost"] > beta else "below (so tr(℧) is no lower bound)"
        warnings.warn(
            f"Theorem 1 LMI: the returned controller's verified cost {best['cost']:.10g} is "
            f"{gap:.1e} (relative) {side} the LMI optimum tr(℧) = {beta:.10g}{how}",
            ConditioningWarning,
            stacklevel=3,
        )
    seconds = time.perf_counter() - t0
    return _result(
        plant, pattern, X, U, reg, best, beta, gap, seconds, len(run.statuses), run.scale
    )


def _near(cands, beta, scale, gap_rtol) -> bool:
    """Whether a verified candidate has (γ − β) / s ≤ gap_rtol (no back-off needed)."""
    return any(c["cost"] is not None and (c["cost"] - beta) / scale <= gap_rtol for c in cands)


def _reference(cands):
    """The minimization whose objective is β: the lowest credible "optimal" one, else the
    lowest credible one, else the one closest to the cones."""
    mins = [c for c in cands if c["kind"] == "min"]
    for pool in (
        [c for c in mins if c["credible"] and c["status"] == "optimal"],
        [c for c in mins if c["credible"]],
    ):
        if pool:
            return min(pool, key=lambda c: c["objective"])
    return max(mins, key=lambda c: c["sol"]["margin"]) if mins else None


def _two_passes(run):
    """Pass 1 in the predicted scaling; pass 2 rebalanced from pass 1 (module docstring)."""
    cands, last = [], None

    def attempts(scaling, settings):
        nonlocal last
        for tol, equilibrate in settings:  # the first "optimal" one ends the pass
            cand = run.solve(scaling, tol, equilibrate, kind="min")
            if cand is not None:
                cands.append(cand)
                last = cand
                if cand["status"] == "optimal":
                    break

    scaling = h2_preconditioner(run.plant)
    attempts(scaling, PASS1)
    done = last is not None and last["cost"] is not None and last["status"] == "optimal"
    done = done and abs(last["cost"] - last["objective"]) <= GAP_TARGET * abs(last["objective"])
    if last is not None and not done:
        sol = last["sol"]
        scaling = scaling.rebalanced(sol["Q"], sol["P"], sol["value"] / scaling.cw**2)
        attempts(scaling, PASS2)
    return cands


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


def _result(plant, pattern, X, U, reg, best, beta, gap, seconds, solves, run_scale):
    import control

    tc = best["tc"]
    adm = tc.admissibility
    poles = np.concatenate([adm.pattern_eigenvalues, adm.transient_eigenvalues])
    common = {
        "lmi_objective": beta,
        "lmi_gap": gap,
        "lmi_bound_ok": float(best["cost"] >= beta - WARN_RTOL * run_scale),
        "lmi_backoff": best["delta"],
        "lmi_regularization": best["eps"],
        "lmi_lemma4": float(best["kind"] == "lemma4"),
        "lmi_scale": run_scale,
        "lmi_bound": best["objective"],
        "lmi_solves": float(solves),
        "lmi_seconds": seconds,
    }
    sol, phi, theta = best["sol"], best["phi"], best["theta"]
    scaling = best["scaling"]
    Ti = scaling.Ts_inv
    Y, V, dual_res = best["Y"], best["V"], best["dual_res"]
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
    details = {
        **common,
        "lmi_margin": sol["margin"],
        "lmi_iterations": float(sol["iterations"]),
        "cond_T": phi.cond_T,
        "cond_R": phi.cond_R,
    }
    if scaling.cost_h2 is not None and not scaling.regularized:
        details["cost_h2"] = scaling.cost_h2
    residuals = {**reg, "dual_regulator": dual_res, "lmi_gap": gap}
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
