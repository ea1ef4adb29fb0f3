"""The discrete Theorem 2 against references that do not trust its derivation.

(a) (X, U) = (0, 0): the cost is SLICOT SB10ED's discrete H2 optimum, whose closed loop we
    evaluate with our own discrete Lyapunov equation (tests/references_discrete.py).
(b) Random admissible controllers (10) with random stabilizing Θ never beat the design;
    perturbations of the design's own Θ never lower the cost; a multi-start minimization
    over Θ (theory-free) finds the design's cost and nothing below it.
(c) The design's cost is the independent transient_cost of the returned controller, and
    the truncated impulse-response sum Σ‖f(k) − f_u(k)‖² with eigenvectors from scipy.
Plus: the direct term is needed (D = 0 is strictly worse), both forms of ϱ_d agree with
cross terms, and the interfaces (discrete StateSpace, errors).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import design_contract
from discrete_problems import DISCRETE_KINDS, dare_conditioned, discrete_problem
from patterngen.design.theorem2.controller import controller_48
from patterngen.design.theorem2.cost import varrho as varrho_d
from patterngen.simulate import simulate_linear
from references_discrete import (
    best_theta,
    controller_10,
    cost_10,
    h2_discrete,
    impulse_cost,
    loop,
    random_theta,
    sb10ed_cost,
    theta_48d,
)

SETTINGS = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
problems = st.tuples(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(DISCRETE_KINDS),
    st.sampled_from(("random", "zoh")),
    st.booleans(),
)


#: Above this condition number of 𝒫 or 𝒬 the design may refuse (VerificationError: its
#: primal and dual costs disagree beyond 1e-7, e.g. 3e-5 at cond(𝒫) = 2e9 in
#: test_ill_conditioned_draw_is_refused), and nowhere below it.
REFUSAL_COND = 1e8


def designed(plant, pattern, X, U, **kw):
    """pg.design, or None when it refuses — which the test asserts happens only on an
    ill-conditioned draw (cond(𝒫) or cond(𝒬) above REFUSAL_COND)."""
    try:
        return pg.design(plant, pattern, X=X, U=U, **kw)
    except (pg.VerificationError, pg.RiccatiError) as e:
        assert not dare_conditioned(plant, REFUSAL_COND), f"refused a conditioned draw: {e}"
        return None


def accuracy(tc, res):
    """The relative accuracy to which two evaluations of one cost can agree: 1e-8, or ten
    times the a-posteriori estimates (the evaluator's rounding bound, the design's
    primal–dual disagreement), which a draw of the "randn" planting (‖A‖ = 243,
    non-normal) exceeded threefold: 2.7e-8 against 8.6e-9 and 4.9e-9."""
    estimates = (tc.admissibility.rounding_bound, res.residuals["cost_primal_dual"])
    return max(1e-8, 10 * max(estimates))


def floor(res):
    """Absolute tolerance floor, only where γ* = 0 is possible (r ≥ n: Λ absorbs all modes)."""
    return 1e-9 * res.details["cost_h2"] if res.pattern.r >= res.plant.n else 0.0


def standard_part(res):
    """The design's controller without its pattern generator (ξ): (48d) at (X, U) = 0."""
    n, C = res.plant.n, res.controller
    return C.A[:n, :n], C.B[:n], C.C[:, :n], C.D


@SETTINGS
@given(problems)
@example((1, 3, 1, 1, "rotation", "random", False))
@example((5, 4, 2, 2, "mixture", "zoh", False))
@example((707673291, 4, 2, 1, "mixture", "zoh", False))  # was 4e-8 off with a Gramian
@example((548, 3, 2, 1, "rotation", "zoh", False))  # was 4.4e-8 off: Hewer step on 𝒬 (dare.py)
@example((29974639, 4, 1, 1, "rotation", "zoh", False))  # evaluations differ by 3e-9
def test_h2_limit_is_sb10ed(params):
    """Every draw, ill-conditioned ones included (no planted unit-circle modes: SB10ED's
    own assumptions, see the INFO = 7 test below)."""
    seed, n, nu, ny, kind, family, _ = params
    plant, pattern, X, U = discrete_problem(seed, n, nu, ny, kind, family, False, True)
    res = pg.design(plant, pattern, X=X, U=U)
    ref, _ = sb10ed_cost(plant)
    ours = h2_discrete(*loop(plant, *standard_part(res)))  # our controller, same evaluator
    # 1e-8, or ten times the disagreement of two evaluations of our own controller (the
    # sum and transient_cost): 3e-9 on (29974639, 4, 1, 1, "rotation", "zoh"), γ = 1.5e8
    tc = pg.transient_cost(plant, pattern, res.controller, X=X).cost
    tol = max(1e-8, 10 * abs(ours - tc) / tc)
    assert abs(res.cost - ref) <= tol * ref, (res.cost, ref, tol)
    assert abs(ours - ref) <= tol * ref
    assert abs(res.details["cost_h2"] - res.cost) <= 1e-9 * ref


@pytest.mark.parametrize(
    "params",
    [
        (905934910, 3, 1, 1, "alternating", "zoh", False),  # cond(𝒫) 4e5, cond(𝒬) 3e5
        (1787108532, 4, 1, 1, "jordan", "zoh", False),  # cond(𝒫) 2.5e5
        (1971450609, 3, 1, 1, "constant", "zoh", False),  # closed-loop pole 0.994
    ],
)
def test_sb10ed_draws_that_broke_a_gramian_evaluation(params):
    """On these draws a Gramian evaluation of the SB10ED loop (scipy's direct Stein solve)
    was off by 1e-8 … 3e-6; the controllers coincide (frequency responses to 1e-9) and the
    sample-by-sample sum of references_discrete.h2_discrete agrees with the design to 1e-8."""
    import control

    plant, pattern, X, U = discrete_problem(*params, zero_xu=True)
    res = pg.design(plant, pattern, X=X, U=U, verify="full")
    ref, K = sb10ed_cost(plant)
    ours = control.ss(*standard_part(res), dt=plant.dt)
    theirs = control.ss(*K, dt=plant.dt)
    for z in (0.3, 1j, -0.5, 2.0, np.exp(0.7j)):
        assert abs(ours(z) - theirs(z)) <= 1e-9 * abs(theirs(z))
    assert abs(res.cost - ref) <= 1e-8 * ref
    assert abs(res.details["cost_independent"] - res.cost) <= 1e-10 * res.cost


def test_sb10ed_refuses_a_planted_unit_circle_mode_the_design_does_not():
    """A draw on which SB10ED returns INFO = 7 (its B2ᵀX2B2 test): the DAREs are fine, and
    the design agrees with our own evaluation of its controller and with the impulse sum."""
    plant, pattern, X, U = discrete_problem(1041361899, 4, 2, 2, "jordan", "random", True, True,
                                            planting="randn")  # fmt: skip
    with pytest.raises(AssertionError, match=r"info = 7"):
        sb10ed_cost(plant)
    res = pg.design(plant, pattern, X=X, U=U, verify="full")
    ours = h2_discrete(*loop(plant, *standard_part(res)))
    assert abs(ours - res.cost) <= 1e-8 * res.cost


@SETTINGS
@given(problems)
def test_cost_is_the_independent_cost_of_the_returned_controller(params):
    plant, pattern, X, U = discrete_problem(*params)
    res = designed(plant, pattern, X, U, verify="full")
    if res is None:
        return
    assert res.method == "riccati" and res.controller.dt == plant.dt
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.admissible
    assert abs(tc.cost - res.cost) <= accuracy(tc, res) * res.cost + floor(res)
    primal, dual = varrho_d(plant, X, U, res.Y, res.V, res.P, res.Q, res.controller.D)
    assert abs(primal - res.cost) <= 1e-9 * res.cost + floor(res)
    assert abs(dual - res.cost) <= 1e-8 * res.cost + floor(res)
    for key in ("riccati_P", "riccati_Q", "regulator", "dual_regulator"):
        assert res.residuals[key] <= 1e-9, (key, res.residuals[key])
    # the optimal direct term is the closed form of docs/discrete_theorem2.md §7, in the
    # user's signals: D* = (K_o𝒬C2ᵀ + 𝒦₀D2ᵀ)S̃⁻¹, 𝒦₀ = −R̃⁻¹B2ᵀ𝒫B_o
    _, B1, B2, _, D1, C2, D2 = plant.matrices
    P, Q, Y, V = res.P, res.Q, res.Y, res.V
    Rt = D1.T @ D1 + B2.T @ P @ B2
    St = D2 @ D2.T + C2 @ Q @ C2.T
    T = np.eye(plant.n) - X @ Y
    Bo, Ko = T @ B1 - X @ V @ D2, res.K @ T + U @ Y
    K0 = -np.linalg.solve(Rt, B2.T @ P @ Bo)
    Dstar = np.linalg.solve(St.T, (Ko @ Q @ C2.T + K0 @ D2.T).T).T
    D = res.controller.D
    assert np.linalg.norm(D - Dstar) <= 1e-6 * max(np.linalg.norm(D), 1e-6 * np.linalg.norm(res.K))


@SETTINGS
@given(problems.filter(lambda p: p[4] != "jordan" and p[4] != "mixture"))
def test_cost_is_the_truncated_impulse_response_sum(params):
    """Diagonalizable patterns: Σ_k ‖f(k) − Z Λ^{k−1} W‖² with scipy's eigenvectors."""
    plant, pattern, X, U = discrete_problem(*params)
    res = designed(plant, pattern, X, U)
    if res is None:
        return
    C = res.controller
    ref = impulse_cost(plant, pattern, (C.A, C.B, C.C, C.D))
    assert abs(ref - res.cost) <= 1e-7 * res.cost + floor(res), (ref, res.cost)


@SETTINGS
@given(problems)
@example((382256944, 4, 1, 1, "constant", "zoh", False))  # near-identity A: Θ search backs off
def test_random_admissible_controllers_never_beat_the_design(params):
    plant, pattern, X, U = discrete_problem(*params)
    res = designed(plant, pattern, X, U)
    if res is None:
        return
    rng = np.random.default_rng(params[0])
    for _ in range(3):
        c = cost_10(plant, pattern, X, U, random_theta(rng, plant, X))
        assert c is not None  # Lemma 2: every Θ stabilizing (A, [B2, −X], C2) is admissible
        assert c >= res.cost * (1 - 1e-9) - floor(res), (c, res.cost)


@SETTINGS
@given(problems)
def test_perturbations_of_the_design_theta_never_lower_the_cost(params):
    plant, pattern, X, U = discrete_problem(*params)
    res = designed(plant, pattern, X, U)
    if res is None:
        return
    theta = theta_48d(res)
    tc = pg.transient_cost(plant, pattern, controller_10(plant, pattern, X, U, theta), X=X)
    tol = accuracy(tc, res)  # the evaluation of this realization is only that accurate
    assert abs(tc.cost - res.cost) <= tol * res.cost + floor(res)
    rng = np.random.default_rng(params[0])
    scale = max(float(np.abs(M).max(initial=0.0)) for M in theta)
    for _ in range(4):
        d = [rng.standard_normal(M.shape) for M in theta]
        norm = np.sqrt(sum(np.sum(x * x) for x in d))
        for eps in (1e-3, -1e-3):
            pert = tuple(M + eps * scale * x / norm for M, x in zip(theta, d, strict=True))
            c = cost_10(plant, pattern, X, U, pert)
            if c is not None:  # a large step may leave the admissible set
                assert c >= res.cost * (1 - tol) - floor(res), (eps, c, res.cost)


@pytest.mark.parametrize(
    "params",
    [(11, 2, 1, 1, "constant", "random", False), (12, 2, 1, 1, "rotation", "zoh", False)],
)
def test_multistart_search_over_theta_finds_the_design_cost(params):
    """The theory-free reference: the best controller (10) found by local searches from
    random stabilizing Θ is the design's cost, never below it."""
    plant, pattern, X, U = discrete_problem(*params)
    res = pg.design(plant, pattern, X=X, U=U)
    best = best_theta(plant, pattern, X, U, np.random.default_rng(0), starts=2)
    assert best >= res.cost * (1 - 1e-9)
    assert best <= res.cost * (1 + 1e-6), (best, res.cost)  # measured: 3e-15, 3e-14


# Hard draws, pinned with the contract (conftest.design_contract) rather than the outcome
# that one CPU's rounding decided (refused on one machine, returned on another).
def test_ill_conditioned_draw_is_never_silently_wrong():
    """A sampled plant whose LQR weight barely sees an unstable mode, cond(𝒫) = 2e9."""
    plant, pattern, X, U = discrete_problem(0, 5, 1, 1, "jordan", "zoh", False)
    assert not dare_conditioned(plant, REFUSAL_COND)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.RiccatiFallbackWarning)
        res, outcome = design_contract(plant, pattern, X=X, U=U)
    if res is None:
        assert "\n" not in str(outcome)


def test_poorly_evaluable_draw_agrees_within_the_evaluators_error():
    """‖D‖ = 1.2e3, generator gain 1.2e2: the (10)-form evaluation of the same controller
    agrees with the design within the two stated errors."""
    plant, pattern, X, U = discrete_problem(931, 5, 1, 1, "mixture", "zoh", False)
    res, _ = design_contract(plant, pattern, X=X, U=U, verify="full")
    assert res is not None
    tc = pg.transient_cost(plant, pattern, controller_10(plant, pattern, X, U, theta_48d(res)))
    assert abs(tc.cost - res.cost) <= res.accuracy * res.cost + tc.error


@pytest.mark.parametrize("nu", [1, 2])
def test_strongly_non_normal_planted_plant(nu):
    """Hard draws of the S = randn + 2I planting (‖A‖ = 2.4e2)."""
    plant, pattern, X, U = discrete_problem(56580655, 5, nu, 1, "constant", "random", True,
                                            planting="randn")  # fmt: skip
    assert np.linalg.norm(plant.A) > 100
    design_contract(plant, pattern, X=X, U=U, verify="full")


def test_the_direct_term_is_needed():
    """(48d) with D = 0 and its best Ṽ (quadratic fit of transient_cost) is strictly worse;
    the optimal D differs from the standard current-estimator gain when X ≠ 0."""
    plant, pattern, X, U = discrete_problem(3, 3, 1, 1, "rotation", "random", False)
    res = pg.design(plant, pattern, X=X, U=U)
    D = res.controller.D
    assert np.linalg.norm(D) > 1e-2

    def cost(vt):  # (48d) with D = 0: transient_cost is quadratic in Ṽ
        ctrl = controller_48(plant, pattern, X, U, res.K, res.F, vt.reshape(res.Vtilde.shape))
        return pg.transient_cost(plant, pattern, ctrl, X=X).cost

    m = res.Vtilde.size
    E = np.eye(m)
    f0 = cost(np.zeros(m))
    g = np.array([(cost(E[i]) - cost(-E[i])) / 2 for i in range(m)])
    H = np.array(
        [[(cost(E[i] + E[j]) - cost(E[i] - E[j]) - cost(E[j] - E[i]) + cost(-E[i] - E[j])) / 4
          for j in range(m)] for i in range(m)]
    )  # fmt: skip
    best_d0 = cost(-np.linalg.solve(H, g))
    assert best_d0 > res.cost * (1 + 1e-3), (best_d0, res.cost)
    assert f0 > best_d0 * (1 - 1e-12)
    h2 = pg.design(plant, pattern, X=0 * X, U=0 * U)
    assert np.linalg.norm(h2.controller.D - D) > 1e-3 * np.linalg.norm(D)


def test_regular_plant_with_cross_terms_matches_user_signal_evaluation():
    plant, pattern, X, U = discrete_problem(21, 4, 2, 2, "mixture", "random", False)
    A3 = plant.assumptions()
    assert not A3.holds("3(iii)") and not A3.holds("3(iv)")
    res = pg.design(plant, pattern, X=X, U=U, verify="full")
    assert res.residuals["cost_user_signals"] <= 1e-10
    assert res.residuals["cost_independent"] <= 1e-8


def test_returned_controller_is_a_discrete_statespace_with_names():
    plant, pattern, X, U = discrete_problem(2, 3, 2, 1, "mixture", "random", False)
    res = pg.design(plant, pattern, X=X, U=U)
    C = res.controller
    assert C.dt == plant.dt and C.isdtime()
    assert list(C.input_labels) == ["y[0]"]
    assert list(C.output_labels) == ["u[0]", "u[1]"]
    assert [s.split("[")[0] for s in C.state_labels] == ["xhat"] * 3 + ["xi"] * 4
    assert "discrete time dt = 0.1" in res.summary()


def test_steady_state_after_an_impulse_is_the_predicted_pattern():
    plant, pattern, X, U = discrete_problem(4, 3, 1, 1, "mixture", "random", False)
    res = pg.design(plant, pattern, X=X, U=U)
    w = np.arange(plant.n_w, dtype=float) + 1.0
    t = np.arange(600) * plant.dt
    sim = simulate_linear(plant, res.controller, t, impulses=[(0.0, w)], pattern=pattern, X=X)
    rho = res.rho_o(w)
    assert np.allclose(sim.target.rho_o, rho, rtol=1e-8, atol=1e-10)
    target = res.steady_state(t, rho)["x"]
    assert np.allclose(sim.x[-50:], target[-50:], rtol=1e-6, atol=1e-8 * np.abs(target).max())
    # by hand: x_cl(k+1) = A_cl x_cl(k) + B_cl w(k)
    A, B, _, _ = loop(plant, res.controller.A, res.controller.B, res.controller.C,
                      res.controller.D)  # fmt: skip
    z = B @ w
    for _ in range(9):
        z = A @ z
    assert np.allclose(sim.x[10], z[: plant.n])


def test_routes_and_errors_in_discrete_time():
    plant, pattern, X, U = discrete_problem(6, 3, 1, 1, "rotation", "random", False)
    for method in ("lmi", "state-feedback"):
        with pytest.raises(pg.TimebaseError, match="not available in discrete time") as e:
            pg.design(plant, pattern, X=X, U=U, method=method)
        assert "\n" not in str(e.value)
    with pytest.raises(pg.TimebaseError, match="not available in discrete time"):
        pg.baseline(plant, pattern, X=X, U=U)
    with pytest.raises(pg.PatternAssumptionError, match="stable eigenvalue"):
        pg.TargetPattern(pattern.Lam)  # e^{iθ}, θ > π/2: Re λ < 0, a pattern only in discrete time
    with pytest.raises(pg.DimensionError, match=r"discrete time .* continuous time"):
        pg.design(plant, pg.TargetPattern([[0.0, 1.0], [-1.0, 0.0]]), X=X, U=U)
    with pytest.raises(ValueError, match="do not apply"):
        pg.design(plant, pattern, X=X, U=U, gap_rtol=1.0)
    singular = pg.GeneralizedPlant(*plant.matrices[:6], D2=0 * plant.D2, dt=plant.dt)
    with pytest.raises(pg.errors.RankDeficiencyError, match="no LMI route in discrete") as e:
        pg.design(singular, pattern, X=X, U=U)
    assert "method='lmi'" not in str(e.value)
    res = pg.design(plant, pattern, X=X, U=U)
    import control

    cont = control.ss(res.controller.A, res.controller.B, res.controller.C, res.controller.D)
    with pytest.raises(pg.TimebaseError, match="continuous time but the plant is discrete"):
        pg.transient_cost(plant, pattern, cont)
    other = control.ss(*(getattr(res.controller, k) for k in "ABCD"), dt=0.2)
    with pytest.raises(pg.TimebaseError, match=r"dt = 0.2\) but the plant is discrete"):
        pg.check_admissible(plant, pattern, other)
