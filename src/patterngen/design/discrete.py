"""The discrete Theorem 2: the optimal sampled-data pattern generator from two DAREs.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 2 and Appendix D, in
discrete time. The derivation, step by step with the continuous steps it mirrors, is in
``docs/discrete_theorem2.md``; this docstring states the problem, the result and the proof.

**Problem.** The plant ``x⁺ = Ax + B1w + B2u``, ``z = C1x + D1u``, ``y = C2x + D2w``
(python-control's ``dt > 0``); the controller any discrete LTI system from y to u, a
direct term allowed. The pattern (Π, Λ) has no eigenvalue of Λ inside the unit circle
(Assumption 1, discrete form); a controller is admissible when (3) holds with "inside the
unit circle" for C₋; (9) and its dual (25) keep their form. The cost is
``‖F_s‖²₂ = Σ_{k≥0} ‖f_s(k)‖²_F``, where ``F = F_s + F_u`` splits the closed loop from w
to z into the part with the r pattern modes, F_u, taken **strictly proper**, and the rest
F_s, which carries the whole direct term ``D1 D_K D2``. That is the split the decoupling
of Lemma 2 produces (``ρ = ξ + Ŷr``, ``z = Zρ + z_s``), and the only one under which
(X, U) = (0, 0) (hence Z = 0, F_u = 0) is the standard discrete H2 problem
(:mod:`patterngen.analysis.discrete`).

**Result.** For a regular plant (D1 full column rank, D2 full row rank), with the DAREs,
gains and cost ϱ_d of :mod:`patterngen.design.discrete_h2`:

    γ* = min { ϱ_d(Y, V, D) : ΛY = YA + VC2 },

    x̂⁺ = A x̂ + B2 u + 𝓕 (C2 x̂ − y),
    ξ⁺  = Λ ξ + (Y𝓕 − V)(C2 x̂ − y),                                      (48d)
    u  = (U − 𝒦X) ξ + 𝒦 x̂ − D (C2 x̂ − y),

at the minimizer. **The optimal controller has a direct term** D, in general nonzero: for
fixed (Y, V), ``D = (K_o𝒬C2ᵀ − R̃⁻¹B2ᵀ𝒫B_oD2ᵀ) S̃⁻¹`` with ``K_o = 𝒦T + UY``, which is
``u = 𝒦x̂_{k|k} + (U − 𝒦X) ξ_{k|k} + 𝒦₀ ŵ_{k|k}`` in current (filtered) estimates
(``x̂_{k|k} = x̂ + 𝒬C2ᵀS̃⁻¹ν``, ``ξ_{k|k} = ξ + Y𝒬C2ᵀS̃⁻¹ν``, ``ŵ_{k|k} = D2ᵀS̃⁻¹ν``,
``𝒦₀ = −R̃⁻¹B2ᵀ𝒫B_o``, ν = y − C2x̂). Compared with (48) it is **one extra free gain**,
D, which the direct term makes affordable: in continuous time any D ≠ 0 gives
``D1DD2 ≠ 0`` and an infinite cost; here ``‖D1DD2‖²_F`` is a finite price. Even under
Assumption 3 and a pattern, ``B_oD2ᵀ = −XVR_y ≠ 0``, so the pattern adds its own part to
the standard current-estimator gain 𝒦𝒬C2ᵀS̃⁻¹. (Y, V, D) is one convex least squares
(:mod:`patterngen.design.discrete_ls`).

**Proof (outline; docs/discrete_theorem2.md).** (i) Lower bound, any admissible controller
with pattern (X, U): its left Λ-eigenvectors give ``ρ = Yx + κ`` (κ a function of the
controller state) with ``ρ⁺ = Λρ + (YB1 + VD2)w`` and (Y, V) solving (25) (Lemma 2's
decoupling, time-base free). Then ``x̃ = x − Xρ``, ``ũ = u − Uρ`` obey the plant with
``B_o = TB1 − XVD2`` in place of B1 and ``z_s = C1x̃ + D1ũ``; completing the square with 𝒫
(the discrete Lemma 5) gives ``γ = tr(B_oᵀ(𝒫 − 𝒫B2R̃⁻¹B2ᵀ𝒫)B_o) + ‖R̃^{1/2}(ũ − 𝒦x̃ −
𝒦₀w)‖²₂``, and ``ũ − 𝒦x̃ = (u − Nκ) − K_o x`` with u − Nκ known to the controller, so the
last term is an estimation error bounded below by the Kalman filter (𝒬, current estimate).
This is ``min_D ϱ_d(Y, V, D)``. (ii) Attainment: for (48d) with any (Y, V, D), the closed
loop in ``η = ξ + Ye``, ``h = x̂ − Xξ``, ``e = x − x̂`` is block triangular,
``η⁺ = Λη + (YB1 + VD2)w``, ``z = Zη + z_s``, and the same identity holds with equality
(primal form); the Gramian of (h, e) is ``diag(H, 𝒬)`` (the cross term vanishes by the
definition of 𝓕), which gives the dual form. Both forms are checked against the
independent :func:`~patterngen.transient_cost` and against SLICOT SB10ED in the tests.

**Steps.** 0. Normalize u and y (:mod:`patterngen.normalize`, cross terms kept).
1. The two DAREs with cross terms (:func:`~patterngen.design.discrete_h2.dare_pair`,
SLICOT SB02OD, verified). 2. (X, U) from (9), with the discrete 𝒦 closing the Sylvester
map. 3. (Ṽ, D) by least squares; Y from ``Y(A + 𝓕C2) − ΛY = ṼC2`` (SPEC-NOTES §3, the
spectra are disjoint: |eig(A + 𝓕C2)| < 1 ≤ |eig Λ|). 4. (48d) in the user's signals, a
discrete ``StateSpace`` with the plant's dt. 5. Self-checks before returning: residuals,
primal = dual = least squares, and (``verify="full"``) the independent transient cost.
"""

from __future__ import annotations

import warnings

import numpy as np

from .._arrays import frozen
from ..analysis.transient import transient_cost
from ..errors import ConditioningWarning, RankDeficiencyError, TimebaseError, VerificationError
from ..normalize import regular_form
from ..regulator import dual_regulator_residual
from .accuracy import (
    LOOSE,
    cost_floor,
    independent_bound,
    refuse_unknown,
    relative,
    warn_inaccurate,
)
from .common import check_types, resolve_xu
from .controller import controller_48
from .discrete_h2 import dare_pair, varrho_d
from .discrete_ls import DiscreteLeastSquares
from .result import DesignResult
from .robust.report import robustness_report
from .robust.solve import robust_problem

__all__ = ["design_discrete"]

#: Relative agreement required between the primal and dual ϱ_d, the least-squares value,
#: the user-signal evaluation and (verify="full") transient_cost.
COST_RTOL = 1e-7
#: Largest accepted relative residual of the dual regulator equation (25).
DUAL_RTOL = 1e-9
#: Largest accepted relative stationarity of the least squares.
OPTIMALITY_RTOL = 1e-8
#: ‖Ṽ‖ / max(1, ‖𝓕‖) above which the design is checked by transient_cost whatever
#: ``verify`` says, and a ConditioningWarning is issued if it passes (as in riccati.py).
FRAGILE_GAIN = 1e4


def design_discrete(
    plant,
    pattern,
    X=None,
    U=None,
    *,
    verify: str = "structure",
    riccati_backend: str = "auto",
    robust_to=None,
    robust_weight=None,
) -> DesignResult:
    """The discrete Theorem 2 for a regular discrete plant; see :func:`patterngen.design`.

    Parameters
    ----------
    plant : GeneralizedPlant
        A discrete plant (``dt > 0`` or ``dt = True``), regular.
    pattern : TargetPattern
        With the plant's dt (Assumption 1: no eigenvalue of Λ inside the unit circle).
    X, U : (n, r), (n_u, r) array_like, optional
        A solution of (9), ``XΛ = AX + B2U``; solved from Π and Cp when omitted.
    verify : {"structure", "full"}
        ``"full"`` also evaluates the controller with the independent transient_cost.
    riccati_backend : {"auto", "scipy", "slicot"}
        The DARE back end (:func:`patterngen.linalg.dare.dare`).
    robust_to, robust_weight :
        As for :func:`patterngen.design` (:mod:`patterngen.design.robust`).

    Returns
    -------
    DesignResult
        ``method == "riccati"``; ``controller`` is a discrete ``StateSpace`` (the plant's
        dt) from y to u, (48d), whose ``D`` is the direct term; ``P, Q, K, F`` are 𝒫, 𝒬,
        𝒦 and the predictor gain 𝓕 of the DAREs; ``W = YB1 + VD2`` gives ``ρ_1 = W w_o``
        one sample after an impulse; ``details`` holds ``cost_dual``, ``cost_h2`` (the
        standard discrete H2 optimum), ``generator_gain_ratio`` and ``direct_term_norm``.

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.examples import double_integrator
    >>> plant, pattern, X, U = double_integrator()
    >>> sampled, pat = pg.c2d(plant, pattern, 0.1)
    >>> res = pg.design(sampled, pat)
    >>> res.controller.dt, res.method
    (0.1, 'riccati')
    >>> bool(abs(res.cost - pg.transient_cost(sampled, pat, res.controller).cost) < 1e-8 * res.cost)
    True
    """
    check_types(plant, pattern)
    if not plant.discrete:
        raise TimebaseError(
            "design_discrete needs a discrete plant (dt > 0); the plant is continuous, "
            "use pg.design (Theorem 2) or pg.c2d"
        )
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    try:
        form = regular_form(plant)
    except RankDeficiencyError as e:  # the continuous message offers the LMI route
        text = str(e).split(", or use method='lmi'")[0]
        raise RankDeficiencyError(
            f"{text} (there is no LMI route in discrete time)",
            assumption=e.assumption,
            matrix=e.matrix,
        ) from None
    plant.assumptions().require("3(i)", "3(ii)", "2(ii)")
    pair = dare_pair(plant, backend=riccati_backend, form=form)
    X, U, reg = resolve_xu(plant, pattern, X, U, K=pair.K)
    plant.assumptions(X).require("2(i)")

    p = form.plant
    Un = U if form.exact else form.S_u_inv @ U  # U' = S_u⁻¹U
    ls = DiscreteLeastSquares(
        p.A, p.B1, p.B2, p.C2, p.D2, pattern.Lam, pair.P, pair.K_n, pair.lqr.R_tilde,
        pair.Q, pair.F_n,
    )  # fmt: skip
    robust = robust_problem(plant, pattern, form, robust_to, robust_weight)
    if robust is None:
        sol = ls.solve(X, Un)
    else:  # the least squares over (25) ∩ the invariance equations (design/robust)
        sol, robust_info = robust.solve(ls, X, Un)
    Y = sol.Y
    Vn = Y @ pair.F_n - sol.Vtilde  # Ṽ = Y𝓕 − V (SPEC-NOTES §3)
    primal, dual = varrho_d(p, X, Un, Y, Vn, sol.D, pair.P, pair.Q)
    if form.exact:
        Vt, V, D = sol.Vtilde, Vn, sol.D
    else:  # V = V'S_y, D = S_u D' S_y (normalize.py)
        Vt, V, D = sol.Vtilde @ form.S_y, Vn @ form.S_y, form.S_u @ sol.D @ form.S_y
    user, _ = varrho_d(plant, X, U, Y, V, D, pair.P, pair.Q)
    h2 = pair.cost_h2
    ref = max(abs(primal), abs(dual), h2, np.finfo(float).tiny)  # scale of cost errors
    residuals = {
        "riccati_P": pair.lqr.residual,
        "riccati_Q": pair.kal.residual,
        **reg,
        "dual_regulator": dual_regulator_residual(plant.A, plant.C2, pattern.Lam, Y, V),
        "optimality": sol.stationarity,
        "cost_primal_dual": abs(primal - dual) / ref,
        "cost_least_squares": abs(sol.objective - primal) / ref,
        "cost_user_signals": abs(user - primal) / ref,
    }
    gain = float(np.linalg.norm(sol.Vtilde)) / max(1.0, float(np.linalg.norm(pair.F_n)))
    fragile = gain > FRAGILE_GAIN
    why = (
        f"; the optimum needs a generator gain ‖Ṽ‖ = {gain:.1e} ‖𝓕‖ (γ* ≈ {primal:.3g} "
        f"against the H2 cost {h2:.3g}), which floating point cannot realize"
        if fragile
        else ""
    )
    robustness = None
    if robust is not None:  # the drift recomputed from (Y, V), checked (robust/report.py)
        robustness = robustness_report(robust, robust_info, pair.F_n, pattern, X, U, Y, V, primal)
        if robustness.weight is None:  # imposed: the first-order drift is a residual
            residuals["robust_drift"] = robustness.residual
    _check(residuals, why)
    controller = controller_48(plant, pattern, X, U, pair.K, pair.F, Vt, D=D)
    poles = np.concatenate(
        [pair.lqr.closed_loop_eigenvalues, pattern.eigenvalues(), pair.kal.closed_loop_eigenvalues]
    )
    details = {
        "cost_dual": dual,
        "cost_h2": h2,
        "generator_gain_ratio": gain,
        "direct_term_norm": float(np.linalg.norm(D)),
    }
    floor = cost_floor(h2)
    accuracy = max(  # relative to γ itself (accuracy.py), not to the H2 scale of `ref`
        relative(g, primal, floor) for g in (primal - dual, sol.objective - primal, user - primal)
    )
    if verify == "full" or fragile or accuracy > LOOSE:
        tc = _independent(plant, pattern, controller, X, primal, ref, residuals, details, why)
        accuracy = min(accuracy, independent_bound(primal, tc, floor))
        if fragile:
            warnings.warn(
                f"the optimal generator gain ‖Ṽ‖ is {gain:.1e} times the Kalman gain ‖𝓕‖ "
                f"(γ* = {primal:.3g} against the H2 cost {h2:.3g}): the design passed the "
                "independent check, but it is numerically fragile",
                ConditioningWarning,
                stacklevel=3,
            )
    refuse_unknown(accuracy, primal, floor, f"discrete Theorem 2{why}")
    if not fragile:
        warn_inaccurate(accuracy, primal, floor, "discrete Theorem 2")
    r = pattern.r
    return DesignResult(
        plant=plant,
        pattern=pattern,
        method="riccati",
        cost=primal,
        X=frozen(X),
        U=frozen(U),
        Y=frozen(Y),
        V=frozen(V),
        Vtilde=frozen(Vt),
        W=frozen(Y @ plant.B1 + V @ plant.D2),  # ρ_1 = (YB1 + VD2) w_o, (31)
        Z=frozen(plant.C1 @ X + plant.D1 @ U),  # (12)
        P=pair.P,
        Q=pair.Q,
        K=pair.K,
        F=frozen(pair.F),
        controller=controller,
        closed_loop_poles=frozen(poles),
        Y_cl=frozen(np.hstack([Y, -Y, np.eye(r)])),  # ρ = ξ + Y(x − x̂), as for (48)
        residuals=residuals,
        verification=verify,
        details=details,
        accuracy=float(accuracy),
        robustness=robustness,
    )


def _independent(plant, pattern, controller, X, cost, ref, residuals, details, why):
    """The check that does not trust the derivation: transient_cost of (48d)."""
    tc = transient_cost(plant, pattern, controller, X=X)
    if tc.cost is None or not np.isfinite(tc.cost):
        raise VerificationError(
            f"discrete Theorem 2 controller failed the independent check: {tc.reason}{why}"
        )
    gap = abs(tc.cost - cost) / ref
    residuals["cost_independent"] = gap
    details["cost_independent"] = tc.cost
    if gap > max(COST_RTOL, tc.admissibility.rounding_bound):
        raise VerificationError(
            f"discrete Theorem 2 cost {cost:.10g} disagrees with the independent "
            f"transient_cost {tc.cost:.10g} (relative {gap:.1e}){why}"
        )
    return tc


def _check(residuals: dict[str, float], why: str = "") -> None:
    limits = {
        "dual_regulator": DUAL_RTOL,
        "optimality": OPTIMALITY_RTOL,
        "cost_primal_dual": COST_RTOL,
        "cost_least_squares": COST_RTOL,
        "cost_user_signals": COST_RTOL,
    }
    for key, limit in limits.items():
        if not residuals[key] <= limit:
            raise VerificationError(
                f"discrete Theorem 2 self-check '{key}' failed: {residuals[key]:.2e} "
                f"> {limit:.0e}; the design was not returned{why}"
            )
