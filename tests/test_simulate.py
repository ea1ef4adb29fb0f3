"""The simulators against independent integrations and Theorem 2's steady-state formula."""

from __future__ import annotations

import itertools

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import patterngen as pg
from conftest import random_problem
from patterngen.errors import AdmissibilityError, DimensionError, NonFiniteError, SimulationError
from patterngen.examples import double_integrator
from patterngen.problem.nonlinear import NonlinearPlant
from patterngen.simulate import simulate_linear, simulate_nonlinear
from patterngen.systems import cart_pendulum as cp


@pytest.fixture(scope="module")
def problem():
    """A random plant with D2 ≠ 0 in the impulse direction, sharing Λ's spectrum with A."""
    plant, pattern, X, U = random_problem(16, 5, 2, 2, "mixture", share=True)
    res = pg.design(plant, pattern, X, U)
    return plant, pattern, res


def reference_ode(plant, controller, t, impulses, x0, xk0):
    """Plant and controller integrated side by side with their own equations (no closed_loop).

    ``impulses`` must lie strictly inside (t[0], t[-1]); each one makes the plant jump by
    B1 w_o and the controller by B_K D2 w_o.
    """
    Ak, Bk, Ck, Dk = (
        np.asarray(M, float) for M in (controller.A, controller.B, controller.C, controller.D)
    )
    assert not np.any(Dk)  # (48) is strictly proper
    n = plant.n

    def f(tt, s):
        x, xk = s[:n], s[n:]
        y = plant.C2 @ x
        u = Ck @ xk
        return np.concatenate([plant.A @ x + plant.B2 @ u, Ak @ xk + Bk @ y])

    s = np.concatenate([x0, xk0])
    bounds = [t[0], *[tk for tk, _ in impulses], t[-1]]
    out_t, out_s = [], []
    for j, (a, b) in enumerate(itertools.pairwise(bounds)):
        sel = t[(t >= a) & ((t < b) if b < t[-1] else (t <= b))]
        sol = solve_ivp(f, (a, b), s, t_eval=np.unique(np.r_[sel, b]), rtol=1e-11, atol=1e-12)
        keep = sol.t < b if b < t[-1] else np.ones_like(sol.t, bool)
        out_t.append(sol.t[keep])
        out_s.append(sol.y.T[keep])
        s = sol.y[:, -1]
        if j < len(impulses):
            w = np.asarray(impulses[j][1], float)
            s = np.concatenate([s[:n] + plant.B1 @ w, s[n:] + Bk @ (plant.D2 @ w)])
    return np.concatenate(out_t), np.concatenate(out_s)


def test_exact_discretization_matches_an_ode_solver_with_off_grid_impulses(problem):
    plant, pattern, res = problem
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 6.0, 121)
    w1, w2 = rng.standard_normal(plant.n_w), rng.standard_normal(plant.n_w)
    x0, xk0 = rng.standard_normal(plant.n), rng.standard_normal(plant.n + pattern.r)
    impulses = [(0.73, w1), (3.3, w2)]  # neither on the grid (dt = 0.05)
    sim = simulate_linear(plant, res.controller, t, impulses=impulses, x0=x0, controller_state0=xk0)
    tr, sr = reference_ode(plant, res.controller, t, [(0.73, w1), (3.3, w2)], x0, xk0)
    assert np.allclose(tr, t)
    scale = np.abs(sr).max()
    assert np.abs(sim.x - sr[:, : plant.n]).max() < 1e-7 * scale
    assert np.abs(sim.x_K - sr[:, plant.n :]).max() < 1e-7 * scale
    assert sim.method == "expm" and len(sim.impulses) == 2


def test_impulse_response_matches_python_control_interconnection(problem):
    """z from our simulation against control.interconnect + control.impulse_response."""
    plant, _, res = problem
    P = plant.to_statespace()
    K = control.ss(
        res.controller.A,
        res.controller.B,
        res.controller.C,
        res.controller.D,
        inputs=[f"y[{k}]" for k in range(plant.n_y)],
        outputs=[f"u[{k}]" for k in range(plant.n_u)],
        name="K",
    )
    w_names = [f"w[{k}]" for k in range(plant.n_w)]
    z_names = [f"z[{k}]" for k in range(plant.n_z)]
    cl = control.interconnect(
        [P, K], inplist=w_names, outlist=z_names, inputs=w_names, outputs=z_names
    )
    t = np.linspace(0.0, 5.0, 101)
    for k in range(plant.n_w):
        ref = np.asarray(control.impulse_response(cl, T=t, input=k).outputs).reshape(-1, t.size)
        w_o = np.eye(plant.n_w)[k]
        sim = simulate_linear(plant, res.controller, t, impulses=[(0.0, w_o)])
        z = sim.x @ plant.C1.T + sim.u @ plant.D1.T
        assert np.allclose(z[1:], ref.T[1:], rtol=1e-6, atol=1e-8 * np.abs(ref).max())


def test_target_is_reached_and_equals_theorem_2_formula(problem):
    """ρ_o after the second impulse = (YB1 + VD2)w_o + Y(x − x̂) + ξ at t_k⁻ (Theorem 2)."""
    plant, pattern, res = problem
    rng = np.random.default_rng(5)
    w1, w2 = rng.standard_normal(plant.n_w), rng.standard_normal(plant.n_w)
    t = np.linspace(0.0, 60.0, 1201)
    sim = simulate_linear(
        plant, res.controller, t, impulses=[(0.0, w1), (10.0, w2)], pattern=pattern, X=res.X
    )
    assert len(sim.targets) == 2 and sim.target is sim.targets[-1]
    # Theorem 2 with the state just before the second impulse (from a run that stops there)
    pre = simulate_linear(plant, res.controller, t[t <= 10.0], impulses=[(0.0, w1)])
    n = plant.n
    x, xhat, xi = pre.x[-1], pre.x_K[-1, :n], pre.x_K[-1, n:]
    rho = (res.Y @ plant.B1 + res.V @ plant.D2) @ w2 + res.Y @ (x - xhat) + xi
    assert np.allclose(sim.target.rho_o, rho, rtol=1e-8, atol=1e-10)
    assert np.allclose(sim.targets[0].rho_o, res.W @ w1, rtol=1e-9, atol=1e-12)
    # and the simulation converges to the predicted X e^{Λ(t − t_k)} ρ_o
    late = sim.target.t > 45.0
    err = np.abs(sim.x[-late.sum() :] - sim.target.x[late]).max()
    assert err < 1e-5 * np.abs(sim.target.x[late]).max()


def test_nonlinear_simulator_on_the_linear_plant_matches_exact(problem):
    """Same trajectory from solve_ivp with jumps (incl. the controller jump B_K D2 w_o)."""
    plant, _, res = problem
    rng = np.random.default_rng(8)
    w1, w2 = rng.standard_normal(plant.n_w), rng.standard_normal(plant.n_w)
    assert np.linalg.norm(plant.D2 @ w2) > 0.1  # the controller jump matters here
    t = np.linspace(0.0, 8.0, 161)
    imps = [(0.0, w1), (4.0, w2)]
    a = simulate_linear(plant, res.controller, t, impulses=imps)
    b = simulate_nonlinear(
        NonlinearPlant.from_linear(plant), res.controller, t, impulses=imps, rtol=1e-10, atol=1e-12
    )
    scale = np.abs(a.x).max()
    assert np.allclose(a.t, b.t)
    assert np.abs(a.x - b.x).max() < 1e-7 * scale
    assert np.abs(a.x_K - b.x_K).max() < 1e-7 * np.abs(a.x_K).max()
    assert np.abs(a.u - b.u).max() < 1e-7 * np.abs(a.u).max()


def test_samples_are_right_continuous_at_impulses():
    plant, pattern, X, U = double_integrator()
    ctrl = pg.design(plant, pattern, X, U).controller
    t = np.linspace(0.0, 2.0, 21)
    sim = simulate_linear(plant, ctrl, t, impulses=[(1.0, [1.0, 0.0])])
    i = 10
    assert sim.x[i, 1] - sim.x[i - 1, 1] > 0.9  # the velocity jumped by ≈ 1 at t = 1.0
    nl = simulate_nonlinear(plant, ctrl, t, impulses=[(1.0, [1.0, 0.0]), (2.0, [1.0, 0.0])])
    assert np.allclose(nl.x[:-1], sim.x[:-1], atol=1e-6)
    assert nl.x[-1, 1] - sim.x[-1, 1] == pytest.approx(1.0)  # impulse at the final time


def test_stop_event_truncates():
    plant, pattern, X, U = double_integrator()
    ctrl = pg.design(plant, pattern, X, U).controller
    t = np.linspace(0.0, 10.0, 101)
    sim = simulate_nonlinear(
        plant, ctrl, t, impulses=[(0.0, [1.0, 0.0])], stop=lambda tt, x: 0.3 - x[0]
    )
    assert sim.stopped and 0 < sim.stopped_at < 10 and sim.t[-1] <= sim.stopped_at
    assert sim.x[-1, 0] <= 0.3 + 1e-9 and "stopped" in sim.message


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"t": [0.0, 0.1, 0.3]}, SimulationError, "uniform"),
        ({"t": [0.0, -0.1]}, SimulationError, "increasing"),
        ({"t": [[0.0, 0.1]]}, SimulationError, "1-D"),
        ({"t": [0.0, np.nan]}, NonFiniteError, "t"),
        ({"impulses": [(5.0, [1.0, 0.0])]}, SimulationError, "outside the grid"),
        ({"impulses": [(0.5, [1.0])]}, DimensionError, r"impulses\[0\].*n_w = 2"),
        ({"impulses": [0.5]}, SimulationError, r"impulses\[0\]"),
        ({"x0": [1.0, 2.0, 3.0]}, DimensionError, "x0"),
        ({"controller_state0": [1.0]}, DimensionError, "controller_state0"),
        ({"controller_state0": [np.inf] * 3}, NonFiniteError, "controller_state0"),
    ],
)
@pytest.mark.parametrize("simulator", [simulate_linear, simulate_nonlinear])
def test_bad_input_names_the_argument(simulator, kwargs, error, match):
    plant, pattern, X, U = double_integrator()
    ctrl = pg.design(plant, pattern, X, U).controller
    args = {"t": np.linspace(0.0, 1.0, 11), **kwargs}
    with pytest.raises(error, match=match):
        simulator(plant, ctrl, args.pop("t"), **args)


def test_bad_controller_and_plant():
    plant, pattern, _, _ = double_integrator()
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(DimensionError, match="controller B"):
        simulate_linear(plant, ([[0.0]], [[1.0, 1.0]], [[1.0]], [[0.0]]), t)
    with pytest.raises(DimensionError, match="plant"):
        simulate_linear("plant", ([[0.0]], [[1.0]], [[1.0]], [[0.0]]), t)
    with pytest.raises(AdmissibilityError, match="not admissible"):
        simulate_linear(plant, ([[0.0]], [[1.0]], [[1.0]], [[0.0]]), t, pattern=pattern)
    with pytest.raises(SimulationError, match="D_K D2"):  # static gain with feed-through
        simulate_nonlinear(plant, ((), (), (), [[-1.0]]), t, impulses=[(0.5, [0.0, 1.0])])
    bad = NonlinearPlant(
        rhs=lambda t, x, u: np.zeros(3), jump=lambda x, w: x, C2=plant.C2, D2=plant.D2, n_u=1
    )
    with pytest.raises(DimensionError, match="rhs"):
        simulate_nonlinear(bad, ([[0.0]], [[1.0]], [[1.0]], [[0.0]]), t)


def test_cart_pendulum_equivalent_families_simulate_identically():
    """Section V-B: (1,2,3), (4,5,6), (1,1,0) give the same cost and the same *simulated* motion."""
    p = cp.CartPendulum()
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    t = np.linspace(0.0, 8.0, 401)
    imp = [(0.0, cp.impulse(1.0, p))]
    runs = []
    for c in [(1, 1, 0), (1, 2, 3), (4, 5, 6)]:
        res = pg.design(plant, pattern, *cp.regulator_solution(c, p))
        sim = simulate_linear(plant, res.controller, t, impulses=imp, pattern=pattern, X=res.X)
        runs.append((res.cost, sim))
    cost0, sim0 = runs[0]
    for cost, sim in runs[1:]:
        assert cost == pytest.approx(cost0, rel=1e-9)
        assert np.abs(sim.x - sim0.x).max() < 1e-6 * np.abs(sim0.x).max()
        assert np.abs(sim.u - sim0.u).max() < 1e-6 * np.abs(sim0.u).max()
        assert np.abs(sim.target.x - sim0.target.x).max() < 1e-6 * np.abs(sim0.target.x).max()
    # a different pattern does give a different motion (the comparison can fail)
    other = pg.design(plant, pattern, *cp.regulator_solution("v", p))
    sim_v = simulate_linear(plant, other.controller, t, impulses=imp)
    assert np.abs(sim_v.x - sim0.x).max() > 1e-2 * np.abs(sim0.x).max()


def test_eigenvectors_48_give_theorem_2_rho_where_X_is_rank_deficient():
    """Table I (ii): X has rank 1, so only (48)'s own eigenvectors fix ρ_o = W w_o."""
    from patterngen.simulate import eigenvectors_48

    p = cp.CartPendulum()
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    res = pg.design(plant, pattern, *cp.regulator_solution("ii", p))
    t = np.linspace(0.0, 5.0, 101)
    w_o = cp.impulse(1.0, p)
    a = simulate_linear(
        plant,
        res.controller,
        t,
        impulses=[(0.0, w_o)],
        pattern=pattern,
        eigenvectors=eigenvectors_48(res.X, res.Y),
    )
    b = simulate_linear(plant, res.controller, t, impulses=[(0.0, w_o)], pattern=pattern, X=res.X)
    assert np.allclose(a.target.rho_o, res.W @ w_o, atol=1e-12)
    assert np.allclose(a.target.x, b.target.x, atol=1e-9)  # the motion is the same
    with pytest.raises(AdmissibilityError, match="eigenvectors"):  # wrong Y for this loop
        simulate_linear(
            plant,
            res.controller,
            t,
            pattern=pattern,
            eigenvectors=eigenvectors_48(res.X, 0 * res.Y),
        )
    with pytest.raises(DimensionError, match="X_cl"):
        simulate_linear(
            plant, res.controller, t, pattern=pattern, eigenvectors=(np.eye(3), res.Y_cl)
        )
    with pytest.raises(DimensionError, match="pattern"):
        simulate_linear(plant, res.controller, t, eigenvectors=eigenvectors_48(res.X, res.Y))


def test_predict_steady_state_matches_design_steady_state():
    """Repeated multiplication by e^{ΛΔt} against DesignResult.steady_state (expm per sample)."""
    from patterngen.simulate import predict_steady_state

    p = cp.CartPendulum()
    res = pg.design(cp.linear_plant(p), cp.pattern(p), *cp.regulator_solution("vi", p))
    rho = res.rho_o(cp.impulse(0.6, p))
    t = np.linspace(0.0, 30.0, 1501)
    mine = predict_steady_state(res.pattern.Lam, res.X, rho, t)
    ref = res.steady_state(t[::50], rho)
    assert np.allclose(mine.x[::50], ref["x"], rtol=1e-10, atol=1e-12)
    assert np.allclose(mine.xi[::50], ref["xi"], rtol=1e-10, atol=1e-12)
    late = predict_steady_state(res.pattern.Lam, res.X, rho, t, t_k=7.01)
    assert late.t[0] == pytest.approx(7.02) and late.t.size == 1501 - 351
    # the first sample after t_k = 7.01 is e^{Λ·0.01} ρ_o
    assert np.allclose(late.xi[0], res.steady_state([0.01], rho)["xi"][0], rtol=1e-12)


def test_controller_formats_agree_and_simulate_imports_no_matplotlib(problem):
    plant, _, res = problem
    C = res.controller
    t = np.linspace(0.0, 2.0, 41)
    imp = [(0.5, np.ones(plant.n_w))]
    ref = simulate_linear(plant, C, t, impulses=imp)
    for ctrl in ({k: getattr(C, k) for k in "ABCD"}, (C.A, C.B, C.C, C.D)):
        assert np.array_equal(simulate_linear(plant, ctrl, t, impulses=imp).x, ref.x)
    import subprocess
    import sys

    code = (
        "import sys, patterngen.simulate, patterngen.generators, "
        "patterngen.reproduce.cart_pendulum; print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "False", out.stderr
