"""The nonlinear cart–pendulum (50) against (51), SPEC-NOTES §1 and mechanics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from patterngen.errors import DimensionError
from patterngen.problem.nonlinear import NonlinearPlant
from patterngen.systems import cart_pendulum as cp
from patterngen.systems import cart_pendulum_nonlinear as cpn

PARAMS = [cp.CartPendulum(), cp.CartPendulum(M=3.5, m=0.7, ell=1.3, g=9.81, h_d=17.0)]


def central_jacobian(f, x0, h=1e-6):
    x0 = np.asarray(x0, float)
    cols = []
    for k in range(x0.size):
        e = np.zeros_like(x0)
        e[k] = h
        cols.append((f(x0 + e) - f(x0 - e)) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("p", PARAMS)
def test_jacobian_at_upright_equals_51(p):
    """Central differences of (50) at the upright equilibrium reproduce A, B2 and B1 of (51)."""
    lin = cp.linear_plant(p)
    x0 = np.zeros(4)

    def field(x, u=0.0, d=0.0):
        th_dd, xc_dd = cpn.accelerations(x, u, d, p)
        return np.array([x[1], th_dd, x[3], xc_dd])

    A_num = central_jacobian(field, x0)
    B2_num = central_jacobian(lambda u: field(x0, u=u[0]), [0.0])
    # w = (d/ħ_d, v): a force d = ħ_d w_1, so ∂ẋ/∂w_1 = ħ_d ∂ẋ/∂d
    B1_num = p.h_d * central_jacobian(lambda d: field(x0, d=d[0]), [0.0])
    assert np.allclose(A_num, lin.A, rtol=1e-7, atol=1e-7)
    assert np.allclose(B2_num, lin.B2, rtol=1e-7, atol=1e-9)
    assert np.allclose(B1_num[:, 0], lin.B1[:, 0], rtol=1e-7, atol=1e-9)
    # rhs(t, x, u), the form the simulator uses, is the same field with d = 0
    assert np.allclose(central_jacobian(lambda x: cpn.rhs(0.0, x, [0.0], p), x0), lin.A, atol=1e-7)


@pytest.mark.parametrize("p", PARAMS)
def test_impulse_jump_at_upright_is_B1_w_o(p):
    lin = cp.linear_plant(p)
    for d in (0.6, -5.0):
        w_o = cp.impulse(d, p)
        jump = cpn.impulse_jump(np.zeros(4), w_o, p)
        assert np.allclose(jump, lin.B1 @ w_o, rtol=1e-12, atol=1e-15)
    # the noise channel does not move the plant
    assert np.allclose(cpn.impulse_jump(np.zeros(4), [0.0, 3.0], p), 0.0)


def test_accelerations_satisfy_the_two_equations_of_spec_notes():
    """Plug (θ̈, ẍ_c) into the printed equations of SPEC-NOTES §1 at random states."""
    rng = np.random.default_rng(0)
    for p in PARAMS:
        M, m, ell, g = p.M, p.m, p.ell, p.g
        for _ in range(20):
            th, thd = rng.uniform(-1.4, 1.4), rng.normal(0, 2)
            u, d = rng.normal(0, 10), rng.normal(0, 3)
            th_dd, xc_dd = cpn.accelerations([th, thd, 0.3, -1.0], u, d, p)
            s, c = np.sin(th), np.cos(th)
            e1 = (M + m * s**2) * xc_dd + m * g * s * c - m * ell * thd**2 * s - (u + d * s**2)
            e2 = m * ell * th_dd - m * g * s + m * xc_dd * c - d * c
            assert abs(e1) < 1e-10 * (1 + abs(u) + abs(d))
            assert abs(e2) < 1e-10 * (1 + abs(u) + abs(d))


def test_free_motion_conserves_energy():
    """With u = d = 0 the Lagrangian dynamics conserve T + V (a check on the Coriolis term)."""
    p = cp.CartPendulum()
    x0 = np.array([0.4, 1.5, 0.0, -0.7])
    sol = solve_ivp(lambda t, x: cpn.rhs(t, x, [0.0], p), (0, 2.0), x0, rtol=1e-11, atol=1e-12)
    E = [cpn.energy(sol.y[:, k], p) for k in range(sol.y.shape[1])]
    assert np.ptp(E) < 1e-7 * abs(E[0])
    # and the horizontal momentum (M + m) ẋ_c + m ℓ cos θ θ̇ (x_c is cyclic)
    mom = (p.M + p.m) * sol.y[3] + p.m * p.ell * np.cos(sol.y[0]) * sol.y[1]
    assert np.ptp(mom) < 1e-8


def test_impulse_jump_is_the_limit_of_a_short_force_pulse():
    """M(q)Δq̇ = (d, dℓcosθ) against integrating a force d/ε for ε = 1e-5 s, away from upright."""
    p = cp.CartPendulum()
    x0 = np.array([0.5, 0.3, 0.0, 0.2])
    d, eps = 0.8, 1e-5

    def pulse(t, x):
        th_dd, xc_dd = cpn.accelerations(x, 0.0, d / eps, p)
        return np.array([x[1], th_dd, x[3], xc_dd])

    sol = solve_ivp(pulse, (0, eps), x0, rtol=1e-12, atol=1e-14)
    jumped = cpn.impulse_jump(x0, cp.impulse(d, p), p)
    assert np.allclose(sol.y[[1, 3], -1], jumped[[1, 3]], rtol=1e-4, atol=1e-6)
    assert np.allclose(jumped[[0, 2]], x0[[0, 2]])  # positions do not jump


def test_fall_event_and_geometry():
    assert cpn.fall_event(0.0, [0.0, 0, 0, 0]) == pytest.approx(np.pi / 2)
    assert cpn.fall_event(0.0, [-np.pi / 2, 0, 0, 0]) == pytest.approx(0.0)
    xm, ym = cpn.point_mass_position(1.0, np.pi / 2)
    assert xm == pytest.approx(1.0 + cp.CartPendulum().ell) and ym == pytest.approx(0.0, abs=1e-12)


def test_nonlinear_plant_validation():
    P = cpn.nonlinear_plant()
    assert (P.n, P.n_y, P.n_w, P.n_u) == (4, 1, 2, 1)
    with pytest.raises(DimensionError, match="rhs"):
        NonlinearPlant(rhs=None, jump=P.jump, C2=P.C2, D2=P.D2, n_u=1)
    with pytest.raises(DimensionError, match="D2"):
        NonlinearPlant(rhs=P.rhs, jump=P.jump, C2=P.C2, D2=[[0.0], [1.0]], n_u=1)
    with pytest.raises(DimensionError, match="n_u"):
        NonlinearPlant(rhs=P.rhs, jump=P.jump, C2=P.C2, D2=P.D2, n_u=0)
