"""transient_cost and check_admissible on controllers that are not ours."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

import patterngen as pg
from conftest import random_problem
from patterngen.systems import cart_pendulum as cp


def _impulse_cost_by_quadrature(plant, pattern, controller, tc, T=40.0, steps=20000):
    """Independent of Lemma 2: ∑_k ∫ ‖z(t) − Z e^{Λt} W e_k‖² dt on a fine grid, eq. (8)."""
    cl = pg.closed_loop(plant, controller)
    dt = T / steps
    Phi, PhiL = sla.expm(cl.A * dt), sla.expm(pattern.Lam * dt)
    total = 0.0
    for k in range(plant.n_w):
        x, rho = cl.B[:, k].copy(), tc.W[:, k].copy()
        err = np.empty(steps + 1)
        for i in range(steps + 1):
            err[i] = np.sum((cl.C @ x - tc.Z @ rho) ** 2)
            x, rho = Phi @ x, PhiL @ rho
        total += np.trapezoid(err, dx=dt)
    return total


def test_cost_equals_the_time_domain_integral(double_integrator):
    plant, pattern, X, U = double_integrator
    res = pg.design(plant, pattern, X=X, U=U)
    tc = pg.transient_cost(plant, pattern, res.controller)
    assert tc.cost == pytest.approx(
        _impulse_cost_by_quadrature(plant, pattern, res.controller, tc), rel=1e-4
    )


def test_time_domain_integral_on_the_cart_pendulum_jordan_case():
    p = cp.CartPendulum()
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    X, U = cp.regulator_solution("vi", p)
    res = pg.design(plant, pattern, X=X, U=U)
    tc = pg.transient_cost(plant, pattern, res.controller)
    quad = _impulse_cost_by_quadrature(plant, pattern, res.controller, tc, T=60.0, steps=60000)
    assert tc.cost == pytest.approx(quad, rel=1e-3)


def test_a_stabilizing_lqg_controller_is_not_admissible_for_a_nontrivial_pattern():
    plant, pattern, X, U = random_problem(11, 4, 1, 1, "oscillation")
    lqg = pg.design(plant, pg.TargetPattern(pattern.Lam), X=0 * X, U=0 * U)
    # drop the (decoupled) pattern generator: a plain LQG controller, Hurwitz closed loop
    C = lqg.controller
    n = plant.n
    plain = (C.A[:n, :n], C.B[:n], C.C[:, :n], C.D)
    tc = pg.transient_cost(plant, pattern, plain)
    assert tc.cost is None and not tc.admissible
    assert tc.admissibility.condition == "pattern modes"
    assert "not admissible" in tc.reason


def test_an_extra_unstable_mode_is_reported():
    plant, pattern, X, U = cp.linear_plant(), cp.pattern(), *cp.regulator_solution("vi")
    res = pg.design(plant, pattern, X=X, U=U)
    C = res.controller
    Ak = C.A.copy()
    Ak[0, 0] += 50.0  # destabilize the observer
    rep = pg.check_admissible(plant, pattern, (Ak, C.B, C.C, C.D))
    assert not rep.admissible and rep.condition in ("spectrum", "pattern modes")


def test_wrong_pattern_output_is_reported(double_integrator):
    plant, pattern, X, U = double_integrator
    res = pg.design(plant, pattern, X=X, U=U)
    other = pg.TargetPattern(pattern.Lam, [[0.0]])  # asks p → 0, the controller lets it drift
    rep = pg.check_admissible(plant, other, res.controller)
    assert not rep.admissible and rep.condition == "pattern output"
    rep = pg.check_admissible(plant, pattern, res.controller, X=2 * X)
    assert not rep.admissible and rep.condition in ("pattern output", "state pattern")


def test_direct_feedthrough_gives_infinite_cost():
    """A static gain u = D_K y with D1 D_K D2 ≠ 0 puts an impulse into z."""
    plant = pg.GeneralizedPlant(
        A=[[-1.0]],
        B1=[[1.0, 0.0]],
        B2=[[1.0]],
        C1=[[1.0], [0.0]],
        D1=[[0.0], [1.0]],
        C2=[[1.0]],
        D2=[[0.0, 1.0]],
    )
    pattern = pg.TargetPattern([[0.0]])
    # controller with an integrator (the pattern mode) and a direct term
    ctrl = ([[0.0]], [[0.0]], [[0.0]], [[-0.5]])
    tc = pg.transient_cost(plant, pattern, ctrl)
    assert tc.admissible
    assert tc.cost == math.inf and "direct term" in tc.reason


def test_jordan_patterns_are_separated_by_count_not_sign():
    """SPEC-NOTES §4: the Λ₂ block shows up as ±√eps eigenvalues; costs stay finite."""
    p = cp.CartPendulum()
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    for name in ("iii", "vi"):
        X, U = cp.regulator_solution(name, p)
        res = pg.design(plant, pattern, X=X, U=U)
        tc = pg.transient_cost(plant, pattern, res.controller)
        assert tc.admissible
        assert tc.cost == pytest.approx(res.cost, rel=1e-8)
        assert tc.cost < 1e8


def test_controller_inputs_are_validated(double_integrator):
    plant, pattern, *_ = double_integrator
    with pytest.raises(pg.DimensionError, match="controller B has 2 columns, expected 1"):
        pg.transient_cost(plant, pattern, ([[0.0]], [[1.0, 2.0]], [[1.0]], [[0.0]]))
    with pytest.raises(pg.DimensionError, match="missing the matrices"):
        pg.transient_cost(plant, pattern, {"A": [[0.0]]})
    with pytest.raises(pg.NonFiniteError, match="controller A"):
        pg.transient_cost(plant, pattern, ([[np.nan]], [[1.0]], [[1.0]], [[0.0]]))


def _badly_scaled_plant(n=120, seed=1):
    """A dense random plant with n/4 disturbance and error channels: ‖A_cl‖₁ ~ 1e5."""
    rng = np.random.default_rng(seed)
    nu = ny = n // 10
    nw = n // 4
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    plant = pg.GeneralizedPlant(
        A=A,
        B1=np.hstack([rng.standard_normal((n, nw)), np.zeros((n, ny))]),
        B2=rng.standard_normal((n, nu)),
        C1=np.vstack([rng.standard_normal((nw, n)), np.zeros((nu, n))]),
        D1=np.vstack([np.zeros((nw, nu)), np.eye(nu)]),
        C2=rng.standard_normal((ny, n)),
        D2=np.hstack([np.zeros((ny, nw)), np.eye(ny)]),
        Cp=rng.standard_normal((1, n)),
        Dp=np.zeros((1, nu)),
    )
    Lam = sla.block_diag(*([[0.0, w], [-w, 0.0]] for w in (1.3, 2.1)))
    return plant, pg.TargetPattern(Lam, np.array([[1.0, 0.0, 0.5, 0.2]]))


def test_eigenvectors_of_a_large_norm_closed_loop_are_found():
    """Regression: with ‖A_cl‖ large, one stacked least-squares solve let the Π rows pull
    M off the eigenvectors and a correct design was called non-admissible (n = 120)."""
    plant, pattern = _badly_scaled_plant()
    res = pg.design(plant, pattern, verify="full")
    rep = pg.check_admissible(plant, pattern, res.controller, X=res.X)
    assert rep.admissible, rep.reason
    assert res.residuals["cost_independent"] <= max(1e-7, rep.rounding_bound)
    # the tolerance, widened to the rounding bound (2.6e-3 here), still rejects a state
    # pattern that is wrong by 10 % in a random direction
    E = np.random.default_rng(0).standard_normal(res.X.shape)
    Xw = res.X + 0.1 * np.linalg.norm(res.X) * E / np.linalg.norm(E)
    wrong = pg.check_admissible(plant, pattern, res.controller, X=Xw)
    assert not wrong.admissible and wrong.condition == "state pattern"
    assert 1e-7 < rep.rounding_bound < 1e-2


def test_a_nearly_singular_transient_lyapunov_equation_is_said_in_our_words():
    import warnings

    from patterngen.errors import ConditioningWarning
    from patterngen.timebase import CONTINUOUS as ContinuousSplit

    As = np.array([[-1e-18, 1.0], [-1.0, -1e-18]])  # stable, λ + λ̄ below rounding
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ContinuousSplit.h2(As, np.eye(2), np.eye(2), np.zeros((2, 2)), 1.0)
    kinds = [w.category for w in caught]
    assert kinds == [ConditioningWarning], [str(w.message) for w in caught]
    assert "nearly singular" in str(caught[0].message)
