"""Theorem 1 (method="lmi") against independent computations: regular plants.

Achieved accuracy (relative, verified cost of the returned controller):

* against Theorem 2 on the cart–pendulum (all six Table I patterns): ≤ 1.1e-7 (asserted: 5e-7);
* against Theorem 2 on random well-conditioned plants with n ≤ 5: median 2e-11, worst
  observed 2e-6 (asserted: 1e-5, the target of issue 4);
* on plants that violate Assumption 3 (cross terms, D1ᵀD1 ≠ I, D2D2ᵀ ≠ I): against
  Theorem 2 with cross terms (:func:`theorem2_cross`, min of ϱ over (25) by least
  squares) ≤ 1e-9 typically, asserted 1e-6; and the H2 optimum of the augmented plant (37)
  at the LMI's (Y, V) (Lemma 4) agrees; random admissible controllers do no better.

"Well-conditioned" excludes draws whose H2 Riccati solutions have condition numbers above
1e5 or transient poles within 0.05 of the imaginary axis: there Clarabel can stop at
"optimal" 1e-4..1e-3 above the optimum (a documented limitation of the route, design/lmi.py).
Draws on the boundary of (45) (γ* ≪ the LQG cost, det(I − XY) → 0) are not skipped: the
route backs off and the tests assert that the reported lmi_gap bounds the suboptimality.
Singular plants: tests/test_lmi_singular.py; the back-off itself: tests/test_lmi_boundary.py.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest
from hypothesis import assume, example, given
from hypothesis import strategies as st

import patterngen as pg
from conftest import random_lam, random_plant, well_conditioned
from patterngen.design import lmi as lmi_module
from patterngen.design.lmi import boundary as lmi_boundary
from patterngen.design.lmi import candidates as lmi_candidates
from patterngen.design.lmi import sdp as lmi_sdp
from patterngen.design.lmi.controller import controller_10
from patterngen.systems import cart_pendulum as cp
from test_lmi_references import (
    COND_MAX,
    KINDS,
    SETTINGS,
    _observer_theta,
    general_problem,
    lmi_settings,
    problem,
    riccati_conditioning,
    theorem2_cross,
    wp,
)

pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")
pytestmark = pytest.mark.lmi


# ------------------------------------------------------------------------ cart–pendulum
@pytest.mark.parametrize("name", list(cp.TABLE_I))
def test_cart_pendulum_table_i_matches_theorem_2(name):
    """SPEC-NOTES §5: on the raw data Clarabel fails; preconditioned, all six patterns agree.

    Achieved: |γ_lmi − γ_ric| / γ_ric and lmi_gap ≤ 1.1e-7 on every pattern. Which
    patterns come out at 1e-7 rather than 1e-10 depends on rounding in the preconditioner
    (its two CAREs by scipy, SLICOT or the sign function move Clarabel's end point), so
    the assertions leave a factor 5.
    """
    plant, pattern = cp.linear_plant(), cp.pattern()
    X, U = cp.regulator_solution(name)
    ref = pg.design(plant, pattern, X=X, U=U)
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.cost == pytest.approx(ref.cost, rel=5e-7)
    assert res.details["lmi_objective"] == pytest.approx(ref.cost, rel=5e-7)
    assert res.details["lmi_gap"] <= 5e-7
    # an independent re-evaluation of the returned controller
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.cost == pytest.approx(res.cost, rel=1e-9)
    # Section V-B: the optimal target trajectory x = X e^{Λt} W w_o is unique
    obs = np.vstack([X @ np.linalg.matrix_power(pattern.Lam, k) for k in range(pattern.r)])
    scale = np.abs(obs @ ref.W).max(initial=1.0)
    assert np.allclose(obs @ res.W, obs @ ref.W, atol=1e-5 * scale)


# -------------------------------------------------------- random plants, Assumption 3
@SETTINGS
@example(seed=903750, n=2, nu=2, ny=2, kind="mixture", share=False)  # γ* = 0, β = 1e-10
@example(seed=212989277, n=4, nu=1, ny=1, kind="mixture", share=False)  # γ* = 1.75e-5 LQG
@example(seed=5566, n=4, nu=1, ny=1, kind="mixture", share=True)  # γ* = 0, β = 1.6e-8 LQG
@example(seed=3962, n=5, nu=1, ny=1, kind="mixture", share=False)  # β 2e-4 above γ
@example(seed=4988, n=2, nu=1, ny=1, kind="mixture", share=True)  # γ* = 0: needs δ = 1
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(KINDS),
    st.booleans(),
)
def test_random_plants_match_theorem_2(seed, n, nu, ny, kind, share):
    plant, pattern, X, U = problem(seed, n, nu, ny, kind, share=share)
    with warnings.catch_warnings():  # Theorem 2's own fragility warning: not under test
        warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
        ref = pg.design(plant, pattern, X=X, U=U)
    assume(well_conditioned(ref, margin=0.05) and riccati_conditioning(plant) < COND_MAX)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pg.errors.ConditioningWarning)
        res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.method == "lmi" and res.verification == "full"
    assert res.residuals["dual_regulator"] <= 1e-9
    assert_honest(res, ref.cost, caught)
    boundary = (
        np.linalg.cond(np.eye(n) - X @ ref.Y) > 1e6 or ref.cost < 1e-4 * ref.details["cost_h2"]
    )
    if not boundary:  # away from the boundary of (45): Theorem 2's cost to 1e-5
        assert res.cost == pytest.approx(ref.cost, rel=1e-5)
        # β itself can be off (seed 3962: γ_LQG = 3e8, β 2e-4 above a cost within 7e-8
        # of γ*): then the route says so (lmi_bound_ok = 0, a warning); else it is tight
        assert res.details["lmi_gap"] <= 1e-5 or not res.details["lmi_bound_ok"]
        # Lemma 5: the LMI's 𝒫̄ = Q⁻¹ bounds the LQR Riccati solution 𝒫 from above
        assert np.linalg.eigvalsh(res.P - ref.P).min() >= -1e-5 * np.linalg.norm(ref.P)


def assert_honest(res, optimum, caught=(), *, lqg=None):
    """The verified cost is attained and not below the optimum, and the reported lmi_gap
    bounds its distance to the optimum up to 1e-6 of the unit lmi_scale and the absolute
    accuracy of the LMI optimum β, 1e-7 γ_LQG (Clarabel stops at 1e-9 in the scaling where
    γ_LQG is 1; measured worst: β = 1.6e-8 γ_LQG at γ* = 0, seed 5566 below; this matters
    only where γ* ≈ 0); a design more than 1e-6 from β came with a ConditioningWarning."""
    s, gap = res.details["lmi_scale"], res.details["lmi_gap"]
    slack = 1e-6 * s + 1e-7 * (res.details["cost_h2"] if lqg is None else lqg)
    tc = pg.transient_cost(res.plant, res.pattern, res.controller, X=res.X)
    assert tc.admissible, tc.reason
    assert tc.cost == pytest.approx(res.cost, rel=1e-9, abs=1e-12 * s)
    assert res.cost >= optimum - slack - 1e-9 * abs(optimum)  # no controller beats γ*
    assert res.cost - optimum <= gap * s + slack
    warned = any(  # the optimality warning (accuracy.py's one is about evaluation)
        issubclass(w.category, pg.errors.ConditioningWarning)
        and "the LMI optimum" in str(w.message)
        for w in caught
    )
    assert warned == (gap > lmi_module.WARN_RTOL)


# ------------------------------------------------------ random plants, no Assumption 3
@lmi_settings(8)
@example(seed=1, n=3, nu=1, ny=1, kind="oscillation", dense=False)  # also used below
@example(seed=212, n=4, nu=1, ny=2, kind="oscillation", dense=True)
@example(seed=9959331, n=5, nu=1, ny=2, kind="jordan", dense=False)  # 4e-6 until whitening
@example(seed=631384339, n=4, nu=2, ny=2, kind="jordan", dense=True)  # (46) 3.5e-6 off
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(KINDS),
    st.booleans(),
)
def test_plants_without_assumption_3_are_optimal(seed, n, nu, ny, kind, dense):
    make = general_problem if dense else lambda *a: problem(*a, cross=True)
    plant, pattern, X, U = make(seed, n, nu, ny, kind)
    assume(riccati_conditioning(plant) < COND_MAX)
    failing = {c.label for c in plant.assumptions(X).failures()}
    assert {"3(iii)", "3(iv)"} <= failing  # the test is about such plants
    optimum, Y_opt, _ = theorem2_cross(plant, pattern, X, U)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pg.errors.ConditioningWarning)
        res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert_honest(res, optimum, caught)
    riccati = pg.design(plant, pattern, X=X, U=U, method="riccati").cost  # regular plant
    assert riccati == pytest.approx(optimum, rel=1e-6)  # the reference, independently
    if np.linalg.cond(np.eye(n) - X @ Y_opt) < 1e6 and optimum > 1e-4 * res.details["cost_h2"]:
        assert res.cost == pytest.approx(optimum, rel=1e-6)
        # Lemma 4: at the LMI's (Y, V) the H2 optimum of the augmented plant (37) is its cost
        assert wp(plant, pattern, X, U, res.Y, res.V) == pytest.approx(res.cost, rel=1e-6)


@lmi_settings(6)
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 4),
    st.sampled_from(KINDS),
    st.integers(0, 2**31 - 1),
)
def test_no_random_admissible_controller_beats_the_lmi(seed, n, kind, cseed):
    plant, pattern, X, U = problem(seed, n, 1, 1, kind, cross=True)
    assume(pattern.r < n and riccati_conditioning(plant) < COND_MAX)
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    rng = np.random.default_rng(cseed)
    for _ in range(5):
        theta = _observer_theta(plant, pattern, X, rng)
        tc = pg.transient_cost(
            plant, pattern, controller_10(theta, plant.C2, pattern.Lam, X, U), X=X
        )
        assert tc.admissible, tc.reason  # Lemma 2: any stabilizing Θ gives an admissible (10)
        assert tc.cost >= res.cost * (1 - 1e-9)


def test_local_perturbations_of_theta_do_not_lower_the_cost():
    """The returned controller is (10); small random changes of its Θ cost more."""
    plant, pattern, X, U = problem(3, 3, 1, 1, "oscillation", cross=True)
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    n = plant.n
    Ak, Bk, Ck, Dk = (
        np.asarray(M)
        for M in (res.controller.A, res.controller.B, res.controller.C, res.controller.D)
    )
    theta = (Ak[:n, :n], Bk[:n], Ck[:, :n], Dk, Ak[n:, :n], Bk[n:])  # invert (10)
    rebuilt = controller_10(theta, plant.C2, pattern.Lam, X, U)
    for M, M0 in zip(rebuilt, (Ak, Bk, Ck, Dk), strict=True):  # the controller is of form (10)
        assert np.allclose(M, M0, rtol=1e-10, atol=1e-10 * np.abs(M0).max(initial=1.0))
    rng = np.random.default_rng(0)
    for eps in (1e-4, 1e-3, 1e-2):
        for _ in range(4):
            pert = tuple(
                M if k == 3 else M + eps * np.abs(M).max(initial=1.0) * rng.standard_normal(M.shape)
                for k, M in enumerate(theta)
            )  # D_θ1 stays 0: a direct term D1 D_θ1 D2 would make the cost infinite
            tc = pg.transient_cost(plant, pattern, controller_10(pert, plant.C2, pattern.Lam, X, U))
            if tc.cost is not None:  # a large perturbation may destabilize Θ
                assert tc.cost >= res.cost * (1 - 1e-8)


def test_printed_J_of_46_fails_when_D1tD1_is_not_identity():
    """lmi_controller's docstring: (46)'s J needs D1ᵀD1 K where the paper prints K."""
    import cvxpy

    from patterngen.design.lmi.controller import Reconstruction, theta_40

    plant, pattern, X, U = problem(1, 3, 1, 1, "oscillation", cross=True)
    cands = lmi_module._two_passes(lmi_candidates.Run(cvxpy, plant, pattern, X, U, {}))
    best = min(cands, key=lambda c: abs(c["cost"] - c["objective"]))
    sol, phi, scaling = best["sol"], best["phi"], best["scaling"]
    d = scaling.apply(plant, X, U)
    T = np.eye(plant.n) - d.X @ sol["Y"]
    Ti = np.linalg.inv(T)
    R = Ti.T @ sol["P"] @ Ti - phi.Pbar
    extra = phi.C_phi.T @ (np.eye(plant.n_u) - d.D1.T @ d.D1) @ phi.K  # J_printed − J
    assert np.linalg.norm(d.D1.T @ d.D1 - np.eye(plant.n_u)) > 0.1
    printed = Reconstruction(
        phi.A_phi + np.linalg.solve(R, extra),
        phi.B_phi,
        phi.C_phi,
        phi.D_phi,
        phi.K,
        phi.Pbar,
        0.0,
        0.0,
        0.0,
    )
    costs = []
    for p in (phi, printed):
        th = theta_40(p, d.B2, d.C2, pattern.Lam, d.X, d.U, sol["Y"], sol["V"], sol["Y"])
        ctrl = scaling.controller(*controller_10(th, d.C2, pattern.Lam, d.X, d.U), plant.n)
        costs.append(pg.transient_cost(plant, pattern, ctrl, X=X).cost)
    assert costs[0] == pytest.approx(best["objective"], rel=1e-7)
    assert costs[1] is None or abs(costs[1] - best["objective"]) > 1e-3 * best["objective"]


# ------------------------------------------------------------------------ bad input
def test_rank_deficient_D1_and_D2_are_designed(double_integrator):
    """Singular plants are no longer refused (tests/test_lmi_singular.py for accuracy)."""
    plant, pattern, X, U = double_integrator
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    for bad in ({"D1": np.zeros((2, 1))}, {"D2": np.zeros((1, 2))}):
        singular = pg.GeneralizedPlant(**{**kw, **bad})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
            res = pg.design(singular, pattern, X=X, U=U, method="lmi")
        tc = pg.transient_cost(singular, pattern, res.controller, X=X)
        assert tc.admissible and tc.cost == pytest.approx(res.cost, rel=1e-9)
        # cheaper than with the penalty (D1) or the noise (D2) that was removed
        assert res.cost <= 2 * np.sqrt(2) * (1 + 1e-9)


def test_unstabilizable_plant_is_refused(double_integrator):
    plant = double_integrator[0]
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    bad = pg.GeneralizedPlant(**{**kw, "A": np.eye(2), "B2": [[1.0], [0.0]]})
    with pytest.raises(pg.StabilizabilityError, match=r"\(A, B2\)"):
        pg.design(
            bad, pg.TargetPattern([[0.0]]), X=np.zeros((2, 1)), U=np.zeros((1, 1)), method="lmi"
        )


def test_missing_cvxpy_names_the_extra(double_integrator, monkeypatch):
    monkeypatch.setitem(sys.modules, "cvxpy", None)  # import cvxpy → ImportError
    with pytest.raises(pg.errors.MissingDependencyError, match=r"pip install 'patterngen\[lmi\]'"):
        pg.design(*double_integrator, method="lmi")


def test_solver_status_is_checked(double_integrator, monkeypatch):
    monkeypatch.setattr(lmi_sdp, "MAX_ITER", 2)  # Clarabel stops at its iteration limit
    with pytest.raises(pg.errors.SolverError, match=r"status") as info:
        pg.design(*double_integrator, method="lmi")
    assert isinstance(info.value, np.linalg.LinAlgError)


def test_optimum_on_the_boundary_det_T_is_backed_off():
    """γ* = 0 with r > n: the infimum needs det(I − XY) → 0 (Lemma 3) and is not attained.

    The route used to refuse (VerificationError). Now it backs off (lmi_boundary): the
    returned controller is verified and costs at most β + δ·s, δ = lmi_backoff.
    """
    rng = np.random.default_rng(5)
    plant = random_plant(rng, 2, 1, 1, nwp=2, nzp=2)
    pattern = pg.TargetPattern(random_lam(rng, "double-oscillation"))
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    assert pg.design(plant, pattern, X=X, U=U).cost < 1e-12  # Theorem 2 attains 0 without T⁻¹
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pg.errors.ConditioningWarning)
        res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    d = res.details
    assert d["lmi_backoff"] in lmi_boundary.BACKOFFS
    assert d["lmi_objective"] == pytest.approx(0.0, abs=1e-9 * d["cost_h2"])
    assert 0.0 <= res.cost <= d["lmi_objective"] + d["lmi_backoff"] * d["lmi_scale"] * (1 + 1e-6)
    assert res.cost <= 1e-6 * d["cost_h2"]  # s = max(|β|, 1e-6 γ_LQG) at γ* = 0
    assert_honest(res, 0.0, caught)


def test_result_fields(double_integrator):
    plant, pattern, X, U = double_integrator
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.controller.state_labels == ["q[0]", "q[1]", "xi[0]"]
    assert res.controller.input_labels == ["y[0]"] and res.controller.output_labels == ["u[0]"]
    assert res.Q is None and res.F is None
    keys = {"lmi_gap", "lmi_objective", "lmi_margin", "cost_h2", "lmi_backoff", "lmi_scale"}
    assert keys <= set(res.details)
    assert res.details["lmi_backoff"] == 0.0 and res.details["lmi_regularization"] == 0.0
    assert res.cost == pytest.approx(2 * np.sqrt(2), rel=1e-7)
    # Appendix D: with Ỹ = Y the realization's generator gain is Ṽ = Y𝓕 − V of (48)
    ref = pg.design(plant, pattern, X=X, U=U)
    assert np.allclose(res.Vtilde, ref.Vtilde, rtol=1e-4, atol=1e-6)


def test_solver_options_reach_clarabel(double_integrator):
    res = pg.design(*double_integrator, method="lmi", solver_options={"max_threads": 1})
    assert res.cost == pytest.approx(2 * np.sqrt(2), rel=1e-7)
    with pytest.raises(ValueError, match="solver_options"):
        pg.design(*double_integrator, method="lmi", solver_options={"no_such_setting": 1})
