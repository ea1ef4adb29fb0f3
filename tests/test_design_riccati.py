"""Theorem 2 design: residuals, admissibility, optimality and cost, on random plants."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import (
    PATTERN_KINDS,
    design_contract,
    design_or_reject,
    random_plant,
    random_problem,
    riccati_conditioned,
    well_conditioned,
)
from patterngen.design.theorem2.controller import controller_48

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
problems = st.tuples(
    st.integers(0, 2**31 - 1),
    st.integers(2, 6),
    st.integers(1, 3),
    st.integers(1, 3),
    st.sampled_from(PATTERN_KINDS),
    st.booleans(),
)


@SETTINGS
@given(problems)
def test_random_design_is_verified_optimal_and_admissible(params):
    seed, n, nu, ny, kind, share = params
    plant, pattern, X, U = random_problem(seed, n, nu, ny, kind, share)
    assume(riccati_conditioned(plant))
    res = design_or_reject(plant, pattern, X=X, U=U)
    assume(well_conditioned(res))
    for key in ("riccati_P", "riccati_Q", "regulator", "dual_regulator"):
        assert res.residuals[key] <= 1e-9, (key, res.residuals[key])
    # the independent evaluator (Lemma 2 separation of the full closed loop)
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.admissible, tc.reason
    scale = res.details["cost_h2"]  # costs can be 0: errors are measured against ϱ(0, 0)
    assert tc.cost == pytest.approx(res.cost, rel=1e-7, abs=1e-7 * scale)
    # the primal and dual expressions of ϱ(Y, V) in Theorem 2
    primal, dual = pg.varrho(plant, res.X, res.U, res.Y, res.V, res.P, res.Q)
    assert primal == pytest.approx(dual, rel=1e-8, abs=1e-8 * scale)
    # ρ_o = W w_o of (31) agrees with the evaluator's steady-state map
    assert np.allclose(tc.W, res.W, atol=1e-7 * (1 + np.abs(res.W).max()))


@SETTINGS
@given(problems, st.integers(0, 2**31 - 1))
def test_feasible_perturbations_of_YV_never_lower_the_cost(params, pseed):
    seed, n, nu, ny, kind, share = params
    plant, pattern, X, U = random_problem(seed, n, nu, ny, kind, share)
    assume(riccati_conditioned(plant))
    res = design_or_reject(plant, pattern, X=X, U=U)
    assume(well_conditioned(res))
    dual_set = pg.solve_dual_regulator(plant, pattern)
    rng = np.random.default_rng(pseed)
    for scale in (1e-4, 1e-2, 1.0):
        c = rng.standard_normal(dual_set.dimension) * scale * (1 + np.abs(res.Y).max())
        Yp = res.Y + np.tensordot(c, dual_set.Y_basis, 1)
        Vp = res.V + np.tensordot(c, dual_set.V_basis, 1)
        assert pg.dual_regulator_residual(plant.A, plant.C2, pattern.Lam, Yp, Vp) < 1e-9
        primal, dual = pg.varrho(plant, res.X, res.U, Yp, Vp, res.P, res.Q)
        assert primal >= res.cost - 1e-9 * res.details["cost_h2"]
        assert dual == pytest.approx(primal, rel=1e-7, abs=1e-9 * res.details["cost_h2"])


@settings(max_examples=15, deadline=None)
@given(problems, st.integers(0, 2**31 - 1))
def test_varrho_is_the_transient_cost_of_controller_48(params, pseed):
    """Theorem 2 / Appendix D: for ANY (Y, V) solving (25), (48) is admissible with cost ϱ."""
    seed, n, nu, ny, kind, share = params
    plant, pattern, X, U = random_problem(seed, n, nu, ny, kind, share)
    assume(riccati_conditioned(plant))
    res = design_or_reject(plant, pattern, X=X, U=U)
    assume(well_conditioned(res))
    dual_set = pg.solve_dual_regulator(plant, pattern)
    c = np.random.default_rng(pseed).standard_normal(dual_set.dimension)
    Yp = res.Y + np.tensordot(c, dual_set.Y_basis, 1)
    Vp = res.V + np.tensordot(c, dual_set.V_basis, 1)
    ctrl = controller_48(plant, pattern, res.X, res.U, res.K, res.F, Yp @ res.F - Vp)
    tc = pg.transient_cost(plant, pattern, ctrl, X=X)
    assert tc.admissible, tc.reason
    primal, _ = pg.varrho(plant, res.X, res.U, Yp, Vp, res.P, res.Q)
    scale = res.details["cost_h2"] + primal
    assert tc.cost == pytest.approx(primal, rel=1e-6, abs=1e-9 * scale)
    assert tc.cost >= res.cost - 1e-9 * scale


@SETTINGS
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(PATTERN_KINDS),
)
def test_design_from_pi_uses_a_regulator_solution(seed, n, nu, ny, kind):
    rng = np.random.default_rng(seed)
    from conftest import random_lam

    Lam = random_lam(rng, kind)
    plant = random_plant(rng, n, nu, ny, Cp_rows=1)
    assume(riccati_conditioned(plant))
    base = pg.solve_regulator(plant, pg.TargetPattern(Lam))
    X0, U0 = base.point(rng.standard_normal(base.dimension))
    Pi = plant.Cp @ X0 + plant.Dp @ U0
    assume(np.linalg.norm(Pi) > 1e-3)
    pattern = pg.TargetPattern(Lam, Pi)
    res = design_or_reject(plant, pattern, verify="full")
    assert res.residuals["regulator"] <= 1e-9 and res.residuals["regulator_pi"] <= 1e-9
    assert np.linalg.norm(res.U) <= np.linalg.norm(U0) * (1 + 1e-9) + 1e-12  # min-norm U
    assert pg.check_admissible(plant, pattern, res.controller).admissible


def _standard_h2_cost(plant):
    """An independent LQG H2 norm: scipy CAREs, the closed loop, one Lyapunov equation."""
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    Xr = sla.solve_continuous_are(A, B2, C1.T @ C1, np.eye(plant.n_u))
    Yr = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, np.eye(plant.n_y))
    F2, L2 = -B2.T @ Xr, -Yr @ C2.T
    Acl = np.block([[A, B2 @ F2], [-L2 @ C2, A + B2 @ F2 + L2 @ C2]])
    Bcl = np.vstack([B1, -L2 @ D2])
    Ccl = np.hstack([C1, D1 @ F2])
    G = sla.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
    return float(np.trace(Ccl @ G @ Ccl.T))


@SETTINGS
@given(
    st.integers(0, 2**31 - 1),
    st.integers(1, 6),
    st.integers(1, 3),
    st.integers(1, 3),
    st.sampled_from(PATTERN_KINDS),
)
def test_zero_XU_gives_the_standard_h2_optimum(seed, n, nu, ny, kind):
    plant, pattern, X, U = random_problem(seed, n, nu, ny, kind)
    res = pg.design(plant, pattern, X=np.zeros_like(X), U=np.zeros_like(U))
    assert res.cost == pytest.approx(_standard_h2_cost(plant), rel=1e-8)
    assert np.allclose(res.Y, 0) and np.allclose(res.V, 0)


@pytest.mark.slycot
def test_zero_XU_matches_python_control_h2syn():
    pytest.importorskip("slycot")
    import control

    rng = np.random.default_rng(7)
    plant = random_plant(rng, 5, 2, 2)
    pattern = pg.TargetPattern([[0.0]])
    res = pg.design(plant, pattern, X=np.zeros((5, 1)), U=np.zeros((2, 1)))
    K = control.h2syn(plant.to_statespace(), 2, 2)
    h2 = control.norm(plant.to_statespace().lft(K), 2) ** 2
    assert res.cost == pytest.approx(h2, rel=1e-8)


def test_full_verification_is_recorded(double_integrator):
    plant, pattern, X, U = double_integrator
    res = pg.design(plant, pattern, X=X, U=U, verify="full")
    assert res.verification == "full"
    assert res.residuals["cost_independent"] <= 1e-10
    # the sliding block: closed form 2√2 of the optimum (only the position may settle anywhere)
    assert res.cost == pytest.approx(2 * np.sqrt(2), rel=1e-12)


def test_controller_is_a_named_statespace(double_integrator):
    plant, pattern, X, U = double_integrator
    ctrl = pg.design(plant, pattern, X=X, U=U).controller
    assert ctrl.state_labels == ["xhat[0]", "xhat[1]", "xi[0]"]
    assert ctrl.input_labels == ["y[0]"] and ctrl.output_labels == ["u[0]"]


def test_rho_o_predicts_the_steady_state_from_any_initial_state(double_integrator):
    """Theorem 2's ρ_o = (YB1 + VD2)w_o + Y(x(0) − x̂(0)) + ξ(0), against a simulation."""
    plant, pattern, X, U = double_integrator
    res = pg.design(plant, pattern, X=X, U=U)
    cl = pg.closed_loop(plant, res.controller)
    x0, xk0, w0 = np.array([0.3, -0.2]), np.array([0.1, 0.5, -0.4]), np.array([0.7, 0.2])
    state = sla.expm(cl.A * 60.0) @ (np.concatenate([x0, xk0]) + cl.B @ w0)
    rho = res.rho_o(w0, x0=x0, controller_state0=xk0)
    assert np.allclose(state[: plant.n], X @ rho, atol=1e-9)


# Three hard draws (r ≥ n: Λ absorbs every plant mode, the optimum needs a generator gain
# ‖Ṽ‖ of 1e6–1e9 ‖𝓕‖, and γ* ≪ the LQG cost). Which of "refused" or "returned with a
# warning and a large accuracy" happens is decided by the last bits of rounding (on one
# CPU 568 was returned, on another refused), so the tests assert the contract: never
# silently wrong (conftest.design_contract).
HARD_DRAWS = {
    "1494 unrealizable gains": (1494, 2, 1, 1, "double-oscillation"),
    "1228 huge gains": (1228, 3, 1, 1, "mixture"),
    "568 fragile": (568, 2, 1, 2, "double-oscillation"),
}


@pytest.mark.parametrize("draw", list(HARD_DRAWS))
def test_hard_draws_are_never_silently_wrong(draw):
    plant, pattern, X, U = random_problem(*HARD_DRAWS[draw])
    res, outcome = design_contract(plant, pattern, X=X, U=U)
    if res is None:  # refused with the reason named
        assert "generator gain" in str(outcome) or "disagrees" in str(outcome)
        return
    assert res.details["generator_gain_ratio"] > 1e4


def test_a_huge_gain_design_states_an_accuracy_that_covers_the_evaluation():
    """1228 (‖Ṽ‖ ≈ 1e9 ‖𝓕‖): γ* is known to ~1e-11 (extended precision agrees), while the
    independent transient_cost of the same loop is off by 7.6e-4 and says so (its own
    estimated error covers it): the design's accuracy is its own, not the evaluator's."""
    plant, pattern, X, U = random_problem(*HARD_DRAWS["1228 huge gains"])
    res, _ = design_contract(plant, pattern, X=X, U=U)
    if res is None:
        return
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert abs(tc.cost - res.cost) <= tc.error  # the evaluator knows it is the less accurate
