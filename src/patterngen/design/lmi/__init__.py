"""Theorem 1: the optimal controller from the LMIs (45) and the dual regulator equation (25).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 1, Lemma 4, Appendix C.

    minimize tr(℧) over (P, Q, Y, V, M, G, H, L, ℧)  subject to (45) and (25).

No Assumption 3: cross terms D1ᵀC1, B1D2ᵀ and any D1ᵀD1, D2D2ᵀ are allowed, and so are
singular plants (D1 without full column rank, D2 without full row rank). Required:
(A, B2) stabilizable and (C2, A) detectable ("3(ii)") and Assumptions 1–2; nothing is
refused for its rank any more.

The numerical decisions, each measured (tests/test_lmi*.py, benchmarks/bench_lmi*.py):

1. **L.** ``𝐋 = D1 L D2 = 0`` is imposed exactly by a basis of ``{L : D1 L D2 = 0}``
   (:func:`~patterngen.design.lmi.sdp.direct_term_basis`); it is empty for regular
   plants (L = 0, Appendix D). For singular ones (46) has ``D_φ = L``, the controller (10)
   a direct term D_K whose transient ``D1 D_K D2`` is zero (transient_cost would call the
   cost infinite otherwise; the tests check it).
2. **Forms** (:mod:`~patterngen.design.lmi.sdp`): (45) as printed for regular plants; for
   singular ones M and the singular parts of H and G are eliminated (the "split" form):
   with the printed form Clarabel's points were up to 5e-3 outside the cones and its
   objective 8e-4 above the infimum (lmi_sdp).
3. **(25) by parametrization**, less the directions (45) does not see (unchanged; as an
   equality constraint Clarabel failed on 6 of 74 plants).
4. **Preconditioning** (:mod:`~patterngen.design.lmi.scaling`), for singular plants from
   the H2 problem regularized by REGULARIZATION; the basis of (25) is whitened by the
   predicted curvature of ϱ(Y, V) (:meth:`~patterngen.design.lmi.scaling.LmiScaling.whitened`:
   a cross-term draw had curvatures 9e-11 … 0.17 and Clarabel's "optimal" 4e-6 above γ*,
   1e-10 after it, with 18 instead of 77 iterations).
5. **Two passes**: pass 1 at 1e-9 without Clarabel's equilibration (fallback 1e-8 with
   it), pass 2 rebalanced with pass 1's (Q, P) at 1e-10 (fallback 1e-8), unless pass 1
   verifies to 1e-10. Status "optimal_inaccurate" is reconstructed and checked like
   "optimal" (the issue's case was refused without a check). β, the LMI optimum, is the
   lowest objective among the credible minimizations (inside the cones to FEAS_ATOL,
   entries below SIZE_MAX), preferring status "optimal".
6. **Candidates** (:class:`~patterngen.design.lmi.candidates.Run`): the controller (46) at
   every solve, and Lemma 4's at β's (Y, V) (:func:`~patterngen.design.lmi.boundary.lemma4`:
   exact for regular plants, for singular ones ε-regularized with ε = 1e-8 … 1e-4). Θ by
   (40) with Ỹ = Y, else Ỹ = 0 (a better scaled realization of the same controller).
7. **Back-off** (:mod:`~patterngen.design.lmi.boundary`) when no candidate verifies within
   ``gap_rtol`` of β: the margin program at tr(℧) ≤ β + δs, δ = 1e-6, 1e-4, 1e-2, 1;
   last, Lemma 4 at (1 − σ)(Y, V). Nothing verified: VerificationError.
8. **Verification and report.** Every candidate is evaluated by the independent
   :func:`~patterngen.transient_cost`; the lowest verified cost is returned (it is attained;
   (46) is kept unless Lemma 4 is lower by PREFER_46 · s) and is ``result.cost``.
   ``lmi_gap = |γ − β| / s``, ``s = max(|β|, 1e-6 γ_LQG)`` (``lmi_scale``); above 1e-6 a
   ConditioningWarning gives it. ``lmi_bound_ok = 0`` when γ < β: Clarabel ended above the
   infimum and β is no lower bound (the warning says so).

**Refusals and gaps**, ``python -m benchmarks.bench_lmi_refusals`` (30 seeded plants per
class, n ≤ 6), before (main at 44a9eda, ``PYTHONPATH=<main>/src``) and after this route:

=========== ============================== ========================================
class       before: returned / refused      after: returned / refused, lmi_gap
=========== ============================== ========================================
normalized  29 / 1 VerificationError        30 / 0; median 3e-10, max 1.3e-3 (γ* = 0)
regular     29 / 1 VerificationError        30 / 0; median 7e-10, max 1.5e-4 (γ* = 0)
singular    0 / 30 RankDeficiencyError      29 / 1 VerificationError; median 1.3e-6,
                                            max 0.22, 15 warned, 10 with γ < β
=========== ============================== ========================================

Both refusals before were r = 4 > n = 2 (γ* = 0, det(I − XY) → 0); both are now backed
off (at γ* = 0 the unit s is 1e-6 γ_LQG and β is known to ~1e-9 γ_LQG, so gaps of
1e-4 … 1e-3 there are at the solver's resolution). After: 1, 1 and 4 designs backed off,
0, 3 and 23 from Lemma 4. The one refusal after: singular with γ* = 0 (r = 4 > n = 3, a
noise-free measurement), where no candidate's closed loop is resolvable by transient_cost.

**Accuracy** (relative error of the verified cost; the tests assert less):

* against Theorem 2 on the cart–pendulum, all six patterns of Table I: ≤ 1.1e-7;
* against Theorem 2 (with cross terms where Assumption 3 fails: the least squares of
  tests/test_lmi_references.py) on random regular plants with n ≤ 5: median 2e-11, worst 4e-8 on
  well-conditioned draws; a draw with γ_LQG = 5e5 had (46) 3.5e-6 above the optimum with
  Clarabel reporting 3e-9, and Lemma 4 at the same (Y, V) fixed it (1.4e-9); the earlier
  undetected 1.4e-3 at cond 𝒫 ≈ 1e7 is the same class of error. At γ* = 0 β is known only
  to ~1e-8 γ_LQG (absolute; seed 5566 in the tests);
* singular plants: the LMI optimum β is within 1e-5 of the limit of the regularized
  optima (ε → 0, Richardson-extrapolated) on 23 of 30 plants; the returned cost is limited
  by the gains transient_cost can resolve (≲ 1e7, i.e. ε ≳ 1e-7): median gap 1.6e-6.

**Time** (one thread, ``benchmarks/bench_lmi.py``; the machine was shared by other jobs,
load average 3 to 8 on 2 cores, so these are upper bounds): regular plants 0.2 s at
n = 4, 8.6 … 14 s at 12, 42 … 50 s at 16, 160 s at 24 (n⁶, 2–4 conic solves). Singular
plants (``bench_lmi.py --singular``, D1 and D2 each rank-deficient by one): 1.5 … 2.0 s at
n = 8, 6.4 … 8.8 s at 12, 32 … 41 s at 16, 208 s at 24, with 3–4 solves; a back-off adds
up to 8. Hence AUTO_MAX_N = 12 (worst case ≈ 25 s; n = 16 can exceed a minute). Use
Theorem 2 when Assumption 3 holds.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..._arrays import frozen
from ...errors import ConditioningWarning, MissingDependencyError, SolverError, VerificationError
from ...timebase import require_continuous
from ..accuracy import cost_floor, relative, warn_inaccurate
from ..common import check_types, named_controller, resolve_xu
from ..result import DesignResult, generator_fields
from .boundary import BACKOFFS, FALLBACK_EPS, REGULARIZATIONS, back_off, lemma4
from .candidates import Run
from .scaling import h2_preconditioner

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
#: A Lemma 4 candidate must beat the best (46) one by this much (in units of s) to be taken.
PREFER_46 = 1e-9
#: Largest n for which method="auto" should take this route on singular plants: measured
#: 6.4 … 8.8 s at n = 12 (4 conic solves; ≤ 12 with a back-off, ≈ 25 s) and 32 … 41 s at
#: n = 16 (over a minute with a back-off), one thread (module docstring, "Time").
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
    ``verification`` is ``"full"`` whatever ``verify`` says) and ``cost`` is the verified
    cost of the returned controller. Fields that differ from the Riccati route: ``P`` is
    𝒫̄ = Q⁻¹ and ``K`` is H Q⁻¹ of (46) (an upper bound 𝒫̄ ⪰ 𝒫 on the LQR Riccati solution
    and its gain, Lemma 5), or, when ``lmi_lemma4`` is 1, the LQR Riccati solution and gain
    of the augmented plant (37) used by Lemma 4; ``Q`` and ``F`` are None; ``Vtilde`` is
    −D_θ2, the gain from −y into ξ̇ of the returned realization, which at the optimum under
    Assumption 3 is the generator gain Y𝓕 − V of (48). A singular plant's controller may
    have a direct term ``controller.D`` (with ``D1 D D2 = 0``).

    ``details``: ``lmi_objective`` (β, the LMI optimum tr ℧), ``lmi_gap`` (|γ − β| / s),
    ``lmi_scale`` (s = max(|β|, 1e-6 γ_LQG)), ``lmi_bound_ok`` (0 if γ < β: then β is no
    lower bound), ``lmi_backoff`` (the δ of the back-off used, 0 when none),
    ``lmi_regularization`` (the ε of Lemma 4 for a singular plant, 0 when none),
    ``lmi_lemma4`` (1 if the controller is Lemma 4's), ``lmi_bound`` (tr ℧ at the point
    used), ``lmi_margin`` (its distance inside the cones, scaled units), ``lmi_solves``,
    ``lmi_iterations``, ``lmi_seconds``, ``cond_T``, ``cond_R`` and, for regular plants,
    ``cost_h2`` (γ_LQG, the standard H2 optimum).

    Parameters
    ----------
    gap_rtol : float
        The route backs off (module docstring, step 7) when no controller of the
        minimization verifies with (γ − β) / s ≤ gap_rtol. Designs are returned whatever
        their gap; a ConditioningWarning gives lmi_gap when it exceeds 1e-6 (WARN_RTOL).
    solver_options : dict, optional
        Extra Clarabel settings for every solve, e.g. ``{"max_threads": 1}`` (Clarabel's
        own threads, which threadpoolctl does not limit) or ``{"time_limit": 60.0}``.
        Tolerances given here override those of the two passes.

    Raises
    ------
    SolverError
        If no minimization returned a point.
    VerificationError
        If no candidate (module docstring, steps 6–7) passes transient_cost.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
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
    # every verified cost is attained, so the lowest is the closest to γ*; (46) is kept
    # over Lemma 4 unless Lemma 4 is better by more than PREFER_46 · s (rounding)
    best = min(valid, key=lambda c: c["cost"] + PREFER_46 * run.scale * (c["kind"] == "lemma4"))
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
    states = (("q", plant.n), ("xi", pattern.r))
    controller = named_controller(best["ctrl"], plant, states, "pattern_controller_lmi")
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
    # the cost is transient_cost's evaluation of the returned controller, with that
    # evaluator's estimated accuracy (analysis/accuracy.py); lmi_gap is about optimality
    floor = cost_floor(details.get("cost_h2"))
    accuracy = relative(tc.error, tc.cost, floor)
    warn_inaccurate(accuracy, float(tc.cost), floor, "Theorem 1 LMI", stacklevel=4)
    return DesignResult(
        plant=plant,
        pattern=pattern,
        method="lmi",
        cost=float(tc.cost),
        **generator_fields(plant, X, U, Y, V, Vtilde, tc.W),
        P=frozen(Pbar),
        K=frozen(K),
        controller=controller,
        closed_loop_poles=frozen(poles),
        Y_cl=frozen(adm.Y_cl),
        residuals=residuals,
        details=details,
        accuracy=accuracy,
    )
