"""Pattern generators (54): limit cycles, rate regulation, and the controller they replace."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import patterngen as pg
from patterngen.errors import DimensionError, GeneratorError, NonFiniteError
from patterngen.generators import (
    GeneratorController,
    HopfBlock,
    LinearBlock,
    PatternGenerator,
    RateBlock,
    augment,
)
from patterngen.simulate import simulate_linear, simulate_nonlinear
from patterngen.systems import cart_pendulum as cp

pytestmark = pytest.mark.fixed_input  # draws nothing: make test-perturbed skips it


@pytest.mark.parametrize("r0", [0.02, 0.4])
def test_hopf_block_converges_to_its_limit_cycle(r0):
    gen = PatternGenerator([HopfBlock(omega=2.0, mu=50.0, a_o=0.15)])
    sol = solve_ivp(
        lambda t, x: gen(x), (0, 10), [r0, 0.0], rtol=1e-10, atol=1e-12, dense_output=True
    )
    late = sol.sol(np.linspace(8, 10, 50))
    assert np.allclose(np.hypot(*late), 0.15, rtol=1e-6)
    # and it turns like Λ₁ = [[0, ω], [−ω, 0]]: ξ₁ ∝ cos(ωt − φ), ξ₂ ∝ −sin(ωt − φ)
    phase = np.unwrap(np.arctan2(-late[1], late[0]))
    assert np.allclose(np.diff(phase) / np.diff(np.linspace(8, 10, 50)), 2.0, rtol=1e-6)


def test_rate_block_drives_the_rate_to_v_o():
    gen = PatternGenerator([RateBlock(mu=3.0, v_o=0.5)])
    sol = solve_ivp(lambda t, x: gen(x), (0, 20), [1.0, 0.05], rtol=1e-10, atol=1e-12)
    assert sol.y[1, -1] == pytest.approx(0.5, rel=1e-8)
    still = PatternGenerator([RateBlock(mu=0.0, v_o=0.5)])  # μ = 0: the Jordan block Λ₂
    assert np.allclose(still.O([1.0, 0.3]), [[0.0, 1.0], [0.0, 0.0]])


def test_sigma_zero_gives_lambda_and_O_is_block_diagonal():
    gen = PatternGenerator([HopfBlock(2.0, 0.0, 0.1), LinearBlock([[0.0]]), RateBlock(0.0, 1.0)])
    assert gen.r == 5
    xi = np.array([0.3, -0.2, 4.0, 1.0, 0.7])
    assert np.allclose(gen.O(xi), gen.Lam) and np.allclose(gen(xi), gen.Lam @ xi)
    lam = cp.pattern().Lam
    assert np.allclose(PatternGenerator([HopfBlock(2.0, 9.0, 1.0), RateBlock(4.0, 2.0)]).Lam, lam)


def test_generator_with_mu_zero_reproduces_the_linear_closed_loop():
    """augment(…) with σ ≡ 0 must be (48) itself: solve_ivp run = exact linear run."""
    p = cp.CartPendulum().with_weights(h_x=100.0)
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    res = pg.design(plant, pattern, *cp.regulator_solution("vi", p))
    gen = PatternGenerator([HopfBlock(p.omega, 0.0, 0.1), RateBlock(0.0, 0.0)])
    ctrl = augment(res.controller, gen)
    assert isinstance(ctrl, GeneratorController) and ctrl.xi == (4, 5, 6, 7)
    t = np.linspace(0.0, 6.0, 301)
    imps = [(0.0, cp.impulse(0.6, p)), (3.0, cp.impulse(-0.4, p))]
    a = simulate_linear(plant, res.controller, t, impulses=imps)
    b = simulate_nonlinear(plant, ctrl, t, impulses=imps, rtol=1e-10, atol=1e-12)
    assert np.abs(a.x - b.x).max() < 1e-6 * np.abs(a.x).max()


def test_hopf_augmentation_changes_the_generator_state():
    """With μ₁ > 0 and a_o ≠ |ρ|, the generator's (ξ₁, ξ₂) radius moves toward a_o."""
    p = cp.CartPendulum().with_weights(h_x=100.0)
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    res = pg.design(plant, pattern, *cp.regulator_solution("vi", p))
    w_o = cp.impulse(0.6, p)
    radius = float(np.hypot(*res.rho_o(w_o)[:2]))
    gen = PatternGenerator([HopfBlock(p.omega, 100.0, 2 * radius), RateBlock(0.0, 0.0)])
    t = np.linspace(0.0, 10.0, 501)
    b = simulate_nonlinear(plant, augment(res.controller, gen), t, impulses=[(0.0, w_o)])
    xi = b.x_K[:, 4:6]
    assert np.hypot(*xi[-1]) == pytest.approx(2 * radius, rel=1e-3)
    last_period = b.t >= b.t[-1] - np.pi / p.omega * 2
    assert np.abs(b.x[last_period, 0]).max() == pytest.approx(2 * radius, rel=2e-2)  # θ ≈ ξ₁


def test_bad_generators_and_mismatches():
    with pytest.raises(GeneratorError, match="a_o"):
        HopfBlock(2.0, 1.0, -0.1)
    with pytest.raises(NonFiniteError, match="omega"):
        HopfBlock(np.inf, 1.0, 0.1)
    with pytest.raises(GeneratorError, match="mu"):
        RateBlock("fast", 1.0)
    with pytest.raises(DimensionError, match="square"):
        LinearBlock([[0.0, 1.0]])
    with pytest.raises(GeneratorError, match="at least one"):
        PatternGenerator([])
    with pytest.raises(GeneratorError, match=r"blocks\[1\]"):
        PatternGenerator([HopfBlock(1.0, 1.0, 1.0), np.eye(2)])
    gen = PatternGenerator([HopfBlock(2.0, 1.0, 0.1), RateBlock(0.0, 0.0)])
    with pytest.raises(DimensionError, match="r = 4"):
        gen(np.zeros(3))
    res = pg.design(cp.linear_plant(), cp.pattern(), *cp.regulator_solution("vi"))
    wrong = PatternGenerator([HopfBlock(3.0, 1.0, 0.1), RateBlock(0.0, 0.0)])  # ω ≠ 2
    with pytest.raises(GeneratorError, match="ξ-block"):
        augment(res.controller, wrong)
    swapped = PatternGenerator([RateBlock(0.0, 0.0), HopfBlock(2.0, 1.0, 0.1)])  # wrong order
    with pytest.raises(GeneratorError, match="order"):
        augment(res.controller, swapped)
    with pytest.raises(DimensionError, match="xi"):
        augment(res.controller, gen, xi=[0, 1, 2])
    with pytest.raises(GeneratorError, match="PatternGenerator"):
        augment(res.controller, "hopf")
    # a plain tuple controller: ξ defaults to the last r states
    C = res.controller
    assert augment((C.A, C.B, C.C, C.D), gen).xi == (4, 5, 6, 7)
