"""Discrete time below the design: DARE, unit-circle structure, patterns, evaluator, simulator.

References: scipy's ``solve_discrete_are`` against SLICOT SB02OD, the DARE residual, a
hand-written discrete H2 norm and impulse-response sums, and explicit recursions.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import patterngen as pg
from discrete_problems import random_discrete_plant
from patterngen.errors import RiccatiError, RiccatiFallbackWarning
from patterngen.linalg import backends as backends_mod
from patterngen.linalg.riccati import dare, dare_residual
from patterngen.linalg.structure import UnstableSubspaces
from patterngen.simulate import simulate_linear
from references_discrete import h2_discrete, impulse_cost, loop

SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def dare_data(seed, n, m, *, normalize=True):
    """A regular DARE (R > 0, cross term): A with spectral radius in [0.3, 1.5] when
    ``normalize``, else ``randn · U(0.3, 1.5)`` (radius up to ~4: the hard draws below)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) * rng.uniform(0.3, 1.5)
    if normalize:
        A = A / max(np.abs(np.linalg.eigvals(A)).max(), 1e-12) * rng.uniform(0.3, 1.5)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n + m, n))
    D = rng.standard_normal((n + m, m))
    return A, B, C.T @ C, D.T @ D, C.T @ D


def check_against_scipy(A, B, Q, R, S):
    """Both back ends against scipy, to the accuracy the problem allows: a backward-stable
    answer is off by ≲ eps·‖A‖²/σ_min of the closed-loop Stein operator X ↦ X − A_KᵀXA_K."""
    n = A.shape[0]
    ref = sla.solve_discrete_are(A, B, Q, R, s=S)
    for backend in ("slicot", "scipy"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", RiccatiFallbackWarning)  # SLICOT must succeed
            sol = dare(A, B, Q, R, S, backend=backend)
        assert sol.residual <= 1e-11
        assert np.max(np.abs(sol.closed_loop_eigenvalues)) < 1
        Ak = A + B @ sol.K
        sep = np.linalg.svd(np.eye(n * n) - np.kron(Ak.T, Ak.T), compute_uv=False)[-1]
        tol = 1e-10 + 100 * np.finfo(float).eps * (np.linalg.norm(A, 2) ** 2 + 1) / sep
        assert np.linalg.norm(sol.P - ref) <= tol * max(np.linalg.norm(ref), np.linalg.norm(Q))
        Rt = R + B.T @ sol.P @ B  # the gain and weight, from the definition
        K = -np.linalg.solve(Rt, B.T @ sol.P @ A + S.T)
        assert np.allclose(sol.K, K, rtol=1e-9, atol=1e-9 * np.abs(K).max())
        assert np.allclose(sol.R_tilde, Rt)


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(1, 8), st.integers(1, 3))
def test_dare_backends_agree_with_scipy_and_are_verified(seed, n, m):
    check_against_scipy(*dare_data(seed, n, m))


def test_dare_hard_draws():
    """Draws of the unnormalized construction. (6, 6, 1): every open-loop mode unstable,
    cond(𝒫) 6e7, the back ends differ by 1.5e-6 — within the bound. (69646, 8, 1): cond(𝒫)
    6e11; SB02OD's answer had residual 5e-8 after the Hewer steps through scipy's bilinear
    Stein solver, 7e-12 through the Schur method (linalg/riccati.py). The contract, not the
    outcome: refused with the residual named, or returned verified (residual ≤ 1e-9, A + BK
    inside the unit circle)."""
    check_against_scipy(*dare_data(6, 6, 1, normalize=False))
    A, B, Q, R, S = dare_data(69646, 8, 1, normalize=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RiccatiFallbackWarning)
        try:
            sol = dare(A, B, Q, R, S, backend="slicot")
        except RiccatiError as e:
            assert "residual" in str(e) or "stabilizing" in str(e)
            return
    assert dare_residual(A, B, Q, sol.P, R, S) <= 1e-9
    assert np.max(np.abs(np.linalg.eigvals(A + B @ sol.K))) < 1


def test_dare_refuses_an_unstabilizable_pair_and_falls_back_with_a_warning(monkeypatch):
    A = np.diag([1.5, 0.5])
    B = np.array([[0.0], [1.0]])  # the mode 1.5 is uncontrollable
    with pytest.raises(RiccatiError, match=r"not inside the unit circle|scipy"):
        dare(A, B, np.eye(2), backend="scipy")

    def broken(*args):
        raise np.linalg.LinAlgError("SLICOT SB02OD returned info = 3")

    monkeypatch.setattr(backends_mod, "_slicot_dare", broken)
    A = np.array([[1.2, 1.0], [0.0, 0.9]])
    B = np.array([[0.0], [1.0]])
    with pytest.warns(RiccatiFallbackWarning, match="falling back to scipy"):
        sol = dare(A, B, np.eye(2), backend="slicot")
    assert sol.backend == "scipy" and dare_residual(A, B, np.eye(2), sol.P) <= 1e-12


def test_unit_circle_stabilizability_and_detectability():
    A = np.diag([-1.2, 0.95, 1.0])  # |−1.2| > 1 with Re < 0: unstable only in discrete time
    B = np.array([[0.0], [1.0], [1.0]])
    sub = UnstableSubspaces(A, discrete=True)
    bad = [m.value for m in sub.uncontrollable(B)]
    assert bad == [(-1.2 + 0j)]
    assert UnstableSubspaces(A).uncontrollable(B) == []  # continuous: −1.2 is stable
    kw = dict(B1=[[1.0, 0.0]] * 3, B2=B, C1=np.vstack([np.eye(3), np.zeros((1, 3))]),
              D1=[[0.0]] * 3 + [[1.0]], C2=[[0.0, 1.0, 1.0]], D2=[[0.0, 1.0]])  # fmt: skip
    plant = pg.GeneralizedPlant(A=A, **kw, dt=0.5)
    with pytest.raises(pg.StabilizabilityError, match="not inside the unit circle") as e:
        plant.assumptions().require("3(ii)")
    assert e.value.mode == pytest.approx(-1.2)
    with pytest.raises(pg.DetectabilityError, match="not inside the unit circle"):
        plant.assumptions().require("2(ii)")
    assert pg.GeneralizedPlant(A=A, **kw).assumptions().holds("3(ii)")  # same data, dt = 0


def test_target_pattern_in_discrete_time():
    rot = np.array([[np.cos(2.5), np.sin(2.5)], [-np.sin(2.5), np.cos(2.5)]])  # Re λ < 0
    with pytest.raises(pg.PatternAssumptionError, match="real part < 0"):
        pg.TargetPattern(rot)
    pat = pg.TargetPattern(rot, dt=0.1)
    assert pat.discrete and pat.dt == 0.1
    with pytest.raises(pg.PatternAssumptionError, match="inside the unit circle") as e:
        pg.TargetPattern(0.99 * rot, dt=0.1)
    assert e.value.assumption == "1" and "\n" not in str(e.value)
    assert pg.TargetPattern([[1.05]], dt=True).discrete  # growing: allowed (Assumption 1)
    x = pat.trajectory([0.0, 0.3], [1.0, 0.0], M=np.eye(2))
    assert np.allclose(x[1], np.linalg.matrix_power(rot, 3) @ [1.0, 0.0])
    with pytest.raises(pg.DimensionError, match="multiples of dt"):
        pat.trajectory([0.05], [1.0, 0.0])
    with pytest.raises(pg.DimensionError, match="different time bases"):
        pg.combine(pat, pg.TargetPattern([[0.0]]))
    assert pg.combine(pat, pg.TargetPattern([[1.0]], dt=0.1)).dt == 0.1
    with pytest.raises(pg.TimebaseError, match="sampling period"):
        pg.TargetPattern([[1.0]], dt=-1.0)


def test_transient_cost_at_zero_pattern_is_the_plain_discrete_h2_norm():
    """(X, U) = (0, 0) and a controller that ignores ξ: F_u = 0, the cost is ‖F‖²₂ with its
    direct term (the convention F_u strictly proper)."""
    rng = np.random.default_rng(7)
    plant = random_discrete_plant(rng, 3, 1, 1, regular=True)
    pattern = pg.TargetPattern([[1.0]], dt=plant.dt)
    res = pg.design(plant, pattern, X=np.zeros((3, 1)), U=np.zeros((1, 1)))
    n, C = plant.n, res.controller
    K = (C.A[:n, :n], C.B[:n], C.C[:, :n], C.D)
    assert np.linalg.norm(C.D) > 1e-3  # the direct term is in the cost, not in F_u
    full = h2_discrete(*loop(plant, *K))
    tc = pg.transient_cost(plant, pattern, C)
    assert tc.cost == pytest.approx(full, rel=1e-10)
    assert np.allclose(tc.Z, 0.0)


def test_transient_cost_of_an_arbitrary_admissible_controller_is_the_impulse_sum():
    """Not a design: (48d) with arbitrary Ṽ and D; the evaluator against Σ‖f − f_u‖²."""
    rng = np.random.default_rng(3)
    plant = random_discrete_plant(rng, 3, 1, 2, regular=True)
    a = 2.0
    pattern = pg.TargetPattern([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]], dt=plant.dt)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    res = pg.design(plant, pattern, X=X, U=U)
    from patterngen.design.theorem2.controller import controller_48

    Vt = rng.standard_normal(res.Vtilde.shape)
    D = rng.standard_normal(res.controller.D.shape)
    ctrl = controller_48(plant, pattern, X, U, res.K, res.F, Vt, D=D)
    tc = pg.transient_cost(plant, pattern, ctrl, X=X)
    assert tc.admissible
    ref = impulse_cost(plant, pattern, (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    assert tc.cost == pytest.approx(ref, rel=1e-8)
    assert tc.cost > res.cost


def test_evaluator_rejects_loops_without_the_pattern_and_unstable_loops():
    rng = np.random.default_rng(5)
    plant = random_discrete_plant(rng, 3, 1, 1, regular=True)
    pattern = pg.TargetPattern([[-1.0]], dt=plant.dt)  # the alternating pattern
    h2 = pg.design(plant, pg.TargetPattern([[1.0]], dt=plant.dt), X=np.zeros((3, 1)),
                   U=np.zeros((1, 1)))  # fmt: skip
    n, C = plant.n, h2.controller
    stab = (C.A[:n, :n], C.B[:n], C.C[:, :n], C.D)  # stabilizing, no −1 mode
    rep = pg.check_admissible(plant, pattern, stab)
    assert not rep.admissible and rep.condition == "pattern modes"
    unstable = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1)))
    if np.max(np.abs(np.linalg.eigvals(plant.A))) > 1 + 1e-3:
        rep = pg.check_admissible(plant, pattern, unstable)
        assert not rep.admissible and "inside the unit circle" in rep.reason


def test_jordan_pattern_is_separated_by_count_and_gap():
    """Λ_d = e^{Λ₂T} (a Jordan block at 1) on a plant sharing it: split ±√eps apart."""
    from patterngen.systems import cart_pendulum as cp

    plant_d, pattern_d = pg.c2d(cp.linear_plant(), cp.pattern(), 0.02)
    from patterngen.reproduce.sampled_data import sampled_regulator_solution

    X, U = sampled_regulator_solution("vi", 0.02)
    res = pg.design(plant_d, pattern_d, X=X, U=U, verify="full")
    tc = pg.transient_cost(plant_d, pattern_d, res.controller, X=X)
    assert tc.admissible
    assert np.allclose(np.sort(np.abs(tc.admissibility.pattern_eigenvalues)), 1.0, atol=1e-6)


def test_discrete_simulation_is_the_recursion_and_checks_its_grid():
    rng = np.random.default_rng(9)
    plant = random_discrete_plant(rng, 2, 1, 1, regular=True, dt=0.25)
    K = (np.array([[0.5]]), np.array([[1.0]]), np.array([[-0.2]]), np.array([[0.1]]))
    t = np.arange(8) * 0.25
    w = np.array([1.0, -2.0])
    sim = simulate_linear(plant, K, t, impulses=[(0.5, w)], x0=[1.0, 0.0])
    A, B, _, _ = loop(plant, *K)
    z = np.array([1.0, 0.0, 0.0])
    for k in range(8):
        assert np.allclose(sim.x[k], z[:2])
        wk = w if k == 2 else np.zeros(2)
        yk = plant.C2 @ z[:2] + plant.D2 @ wk
        assert np.allclose(sim.y[k], yk)
        assert np.allclose(sim.u[k], K[2] @ z[2:] + K[3] @ yk)
        z = A @ z + B @ wk
    with pytest.raises(pg.errors.SimulationError, match="grid step"):
        simulate_linear(plant, K, np.arange(8) * 0.1)
    with pytest.raises(pg.errors.SimulationError, match="not a sample"):
        simulate_linear(plant, K, t, impulses=[(0.3, w)])


def test_continuous_path_is_untouched_by_the_split():
    """The continuous evaluator gives the Theorem 2 cost as before (test_analysis.py keeps
    the direct-term ∞ case); a continuous pattern on a discrete plant is refused."""
    from patterngen.examples import double_integrator

    plant, pattern, X, U = double_integrator()
    res = pg.design(plant, pattern, X=X, U=U)
    assert pg.transient_cost(plant, pattern, res.controller).cost == pytest.approx(
        res.cost, rel=1e-10
    )
    sampled, _ = pg.c2d(plant, pattern, 0.1)
    with pytest.raises(pg.TimebaseError, match="continuous time"):
        pg.check_admissible(sampled, pattern, res.controller)


def test_plant_statespace_round_trip_keeps_dt():
    rng = np.random.default_rng(2)
    plant = random_discrete_plant(rng, 3, 1, 2, regular=True, dt=0.02)
    sys_ = plant.to_statespace()
    assert sys_.dt == 0.02
    back = pg.GeneralizedPlant.from_statespace(sys_, nmeas=2, ncon=1)
    assert back.dt == 0.02 and back.discrete and np.array_equal(back.A, plant.A)
    lqg = pg.GeneralizedPlant.from_lqg(plant.A, plant.B2, plant.C2, Q=np.eye(3), R=np.eye(1),
                                       QN=np.eye(3), RN=np.eye(2), dt=0.02)  # fmt: skip
    assert lqg.dt == 0.02
    with pytest.raises(pg.TimebaseError, match="sampling period"):
        pg.GeneralizedPlant(*plant.matrices, dt=float("inf"))
