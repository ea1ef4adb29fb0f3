"""Section V facts about the cart–pendulum, checked against the paper's statements."""

from __future__ import annotations

import numpy as np
import pytest

import patterngen as pg
from patterngen.systems import cart_pendulum as cp

pytestmark = pytest.mark.fixed_input  # draws nothing: make test-perturbed skips it


@pytest.fixture(scope="module")
def table_costs():
    p = cp.CartPendulum()
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    return {
        name: pg.design(plant, pattern, *cp.regulator_solution(name, p), verify="full").cost
        for name in cp.TABLE_I
    }


def test_the_paper_family_solves_the_regulator_equation_exactly():
    p = cp.CartPendulum()
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    for c in [*cp.TABLE_I.values(), (1, 2, 3), (4, 5, 6), (0.3, -2.0, 7.0)]:
        X, U = cp.regulator_solution(c, p)
        assert np.allclose(X @ pattern.Lam, plant.A @ X + plant.B2 @ U, atol=1e-12)


def test_cost_falls_left_to_right_as_the_pattern_gains_freedom(table_costs):
    """Fig. 3: rows (i)-(iii) and (iv)-(vi); left to right = fixed, offset, travelling."""
    c = table_costs
    assert c["i"] > c["ii"] > c["iii"]
    assert c["iv"] > c["v"] > c["vi"]
    assert c["i"] > c["iv"] and c["ii"] > c["v"] and c["iii"] > c["vi"]  # oscillation helps


def test_equivalent_X_U_give_the_same_cost_and_trajectory():
    """Section V-B: (1,2,3), (4,5,6), (1,1,0) have different (X, U) but one optimal motion."""
    p = cp.CartPendulum()
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    w_o = cp.impulse(1.0, p)
    t = np.linspace(0.0, 5.0, 11)
    runs = []
    for c in [(1, 2, 3), (4, 5, 6), (1, 1, 0)]:
        res = pg.design(plant, pattern, *cp.regulator_solution(c, p))
        runs.append((res.cost, res.steady_state(t, res.rho_o(w_o))["x"]))
    for cost, traj in runs[1:]:
        assert cost == pytest.approx(runs[0][0], rel=1e-9)
        assert np.allclose(traj, runs[0][1], atol=1e-9)


def test_published_a_o_of_fig_6():
    """Caption of Fig. 6: a_o = √(ρ_o1² + ρ_o2²) = 0.132 for (1, 1, 0), ħ_x = 100, d = 0.6δ."""
    p = cp.CartPendulum().with_weights(h_x=100.0)
    res = pg.design(cp.linear_plant(p), cp.pattern(p), *cp.regulator_solution("vi", p))
    rho = res.rho_o(cp.impulse(0.6, p))
    assert np.hypot(rho[0], rho[1]) == pytest.approx(0.132, abs=5e-4)


@pytest.mark.parametrize("c", [*cp.TABLE_I.values(), (1.0, 2.0, 3.0), (0.5, -1.0, 0.7)])
def test_motion_parameters_52_describe_X_exp_Lambda_t_rho(c):
    """θ = a_θ cos(ωt − φ) and x_c = −ℓ_o θ + v_c t + o_c against x = X e^{Λt} ρ_o."""
    import scipy.linalg as sla

    p = cp.CartPendulum()
    X, _ = cp.regulator_solution(c, p)
    rho = np.array([0.3, -0.2, 1.7, -0.6])
    m = cp.motion_parameters(c, rho)
    for t in np.linspace(0.0, 7.0, 15):
        x = X @ sla.expm(cp.pattern(p).Lam * t) @ rho
        theta = m.a_theta * np.cos(p.omega * t - m.phi)
        assert x[0] == pytest.approx(theta, abs=1e-12)
        assert x[2] == pytest.approx(-p.ell_o * theta + m.v_c * t + m.o_c, abs=1e-11)
