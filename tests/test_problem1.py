"""Problem 1 (xu="optimal"): the optimal (X, U) over the solution set of (9) with Π.

References: finite differences for the envelope gradient; Theorem 2 designs (pg.design
with X, U given) at ≥ 50 random feasible (X, U); the independent transient_cost of the
returned controller; Table I of the paper on the cart–pendulum.
"""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import PATTERN_KINDS, random_lam, random_regular_plant, riccati_conditioned
from patterngen.design.problem1 import gamma_star
from patterngen.design.theorem2.pipeline import prepare
from patterngen.systems import cart_pendulum as cp

SETTINGS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
problems = st.tuples(
    st.integers(0, 2**31 - 1),
    st.integers(3, 5),
    st.integers(2, 3),
    st.integers(1, 2),
    st.sampled_from(PATTERN_KINDS),
    st.booleans(),
)


def multi_input_problem(seed, n, nu, ny, kind, share):
    """A random regular multi-input plant whose Π fixes one output p = Cp x + Dp u."""
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    plant = random_regular_plant(rng, n, nu, ny, share=Lam if share else None, Cp_rows=1)
    return plant, pg.TargetPattern(Lam, rng.standard_normal((1, Lam.shape[0])))


def optimal(plant, pattern, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
        return pg.design(plant, pattern, xu="optimal", **kw)


@SETTINGS
@given(problems)
def test_the_envelope_gradient_matches_finite_differences(params):
    plant, pattern = multi_input_problem(*params)
    assume(riccati_conditioned(plant))
    setup = prepare(plant, pattern)
    sol = pg.solve_regulator(plant, pattern, K=setup.pair.K)
    assume(sol.dimension > 0)
    rng = np.random.default_rng(params[0])
    theta = rng.standard_normal(sol.dimension)
    X, U = sol.point(theta)
    f0, GX, GU = gamma_star(setup, X, U)
    assert f0 == pytest.approx(pg.design(plant, pattern, X=X, U=U).cost, rel=1e-9)
    for _ in range(3):
        d = rng.standard_normal(sol.dimension)
        dX, dU = sol.point(d)[0] - sol.X, sol.point(d)[1] - sol.U
        h = 1e-5 * (1 + np.linalg.norm(theta))
        fp = gamma_star(setup, X + h * dX, U + h * dU)[0]
        fm = gamma_star(setup, X - h * dX, U - h * dU)[0]
        fd = (fp - fm) / (2 * h)
        an = np.sum(GX * dX) + np.sum(GU * dU)
        assert an == pytest.approx(fd, rel=1e-4, abs=1e-6 * abs(f0) / (1 + np.linalg.norm(theta)))


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems, st.integers(0, 2**31 - 1))
def test_the_optimum_beats_min_norm_and_random_feasible_xu(params, rseed):
    plant, pattern = multi_input_problem(*params)
    assume(riccati_conditioned(plant))
    try:
        mn = pg.design(plant, pattern)  # xu="min-norm"
    except pg.VerificationError:
        assume(False)  # a fragile min-norm point: not what this test is about
    res = optimal(plant, pattern, starts=8)
    rep = res.xu
    # (9) and Π = Cp X + Dp U at the returned point
    for key, value in pg.regulator_residual(plant, pattern, res.X, res.U).items():
        assert value <= 1e-10, (key, value)
    # the returned controller's cost, evaluated independently
    tc = pg.transient_cost(plant, pattern, res.controller, X=res.X)
    assert tc.admissible and abs(tc.cost - res.cost) <= res.accuracy * res.cost + tc.error
    # never worse than the min-norm design, which the report states beside it
    both = (mn.accuracy + res.accuracy) * mn.cost  # the two costs' stated errors
    assert abs(rep.cost_min_norm - mn.cost) <= both
    assert res.cost <= mn.cost + both
    # ... nor than 50 random feasible (X, U): their Theorem 2 optimum γ*(X, U) (the first
    # three also as full designs, which must agree with the formula)
    setup = prepare(plant, pattern)
    sol = pg.solve_regulator(plant, pattern)
    rng = np.random.default_rng(rseed)
    scale = np.sqrt(np.sum(sol.X**2) + np.sum(sol.U**2))
    for i in range(50 if sol.dimension else 1):
        X, U = sol.point(rng.standard_normal(sol.dimension) * scale * 10 ** rng.uniform(-1, 1))
        value = gamma_star(setup, X, U)[0]
        if i < 3:  # the formula against a full design at the same point, within its accuracy
            try:
                at = pg.design(plant, pattern, X=X, U=U)
            except pg.VerificationError:
                continue  # a fragile random point (huge generator gain) is refused as a design
            assert abs(at.cost - value) <= 2 * at.accuracy * at.cost
            assert res.cost <= value + (res.accuracy + at.accuracy) * max(value, res.cost)
        else:  # γ*(X, U) by the formula: rounding on the scale of the design's accuracy
            assert res.cost <= value * (1 + 1e-7) + res.accuracy * res.cost
    if sol.dimension == 0:  # no free coordinates: Problem 1 is Problem 2
        assert res.cost == pytest.approx(mn.cost, rel=1e-12)


def test_no_free_coordinates_gives_problem_2():
    plant, pattern = multi_input_problem(5, 3, 1, 1, "oscillation", False)  # one input
    sol = pg.solve_regulator(plant, pattern)
    assert sol.dimension == 0
    res = optimal(plant, pattern)
    assert res.xu.dimension == 0 and res.cost == pg.design(plant, pattern).cost


@pytest.mark.parametrize("state", range(4))
def test_cart_pendulum_with_pi_on_one_state_gives_table_i_vi(state):
    """Π on any single state: Problem 1's optimum is Table I's (vi), (c_o, c₁, c₂) = (1, 1, 0).

    The solution set of (9) alone is 4-dimensional, the commutant of Λ (X = X_vi S); Π on one
    state fixes the oscillation part of S, and every (c₁, c₂) with c₁ ≠ 0 is (vi) up to the
    symmetry S = diag(I, [[c₁, c₂], [0, c₁]]), which leaves Π unchanged: the cost is flat
    along it (the paper's remark that (1,2,3), (4,5,6) and (1,1,0) give one trajectory).
    """
    base = cp.linear_plant()
    Xvi, _ = cp.regulator_solution("vi")
    Cp = np.eye(4)[[state]]
    plant = pg.GeneralizedPlant(*base.matrices, Cp=Cp)
    pattern = pg.TargetPattern(cp.pattern().Lam, Cp @ Xvi)
    vi = pg.design(base, cp.pattern(), *cp.regulator_solution("vi")).cost
    res = optimal(plant, pattern)
    assert res.cost == pytest.approx(vi, rel=1e-8)
    assert pg.solve_regulator(base, cp.pattern()).dimension == 4  # the commutant of Λ
    assert res.xu.symmetries == res.xu.dimension  # every free direction is a symmetry here


def test_the_trap_rank_loss_on_the_jordan_block_is_never_returned():
    """Near c₁ = 0 (X loses rank on Λ₂) the formula still evaluates, but the design needs a
    generator gain floating point cannot realize; the search must not return such a point."""
    base = cp.linear_plant()
    X0, U0 = cp.regulator_solution((1.0, 1e-7, 1.0))  # c₁ → 0 under Λ₂
    setup = prepare(base, cp.pattern())
    formula = gamma_star(setup, X0, U0)[0]
    with pytest.raises(pg.VerificationError, match="generator gain"):
        pg.design(base, cp.pattern(), X=X0, U=U0)  # the design itself is refused
    Cp = np.eye(4)[[0]]
    plant = pg.GeneralizedPlant(*base.matrices, Cp=Cp)
    pattern = pg.TargetPattern(cp.pattern().Lam, Cp @ X0)
    res = optimal(plant, pattern)
    vi = pg.design(base, cp.pattern(), *cp.regulator_solution("vi")).cost
    assert res.cost == pytest.approx(vi, rel=1e-8) and formula >= vi * (1 - 1e-6)
    assert res.details["generator_gain_ratio"] < 1e4
    tc = pg.transient_cost(plant, pattern, res.controller, X=res.X)
    assert tc.cost == pytest.approx(res.cost, rel=1e-8)


def test_symmetries_that_change_pi_do_not_fool_the_search():
    """(X, U) → (XS, US), SΛ = ΛS: the same γ*, but Π becomes ΠS ≠ Π, so it is not a
    point of the solution set: the search stays on Π, and the report counts no symmetry."""
    plant, pattern = multi_input_problem(11, 4, 2, 1, "oscillation", False)
    res = optimal(plant, pattern, starts=8)
    w = pattern.Lam[0, 1]
    S = 1.7 * np.array([[np.cos(0.4), np.sin(0.4)], [-np.sin(0.4), np.cos(0.4)]])
    assert np.allclose(S @ pattern.Lam, pattern.Lam @ S) and w != 0
    XS, US = res.X @ S, res.U @ S
    free = pg.TargetPattern(pattern.Lam)  # the same problem without the Π constraint
    assert pg.design(plant, free, X=XS, U=US).cost == pytest.approx(res.cost, rel=1e-8)
    with pytest.raises(pg.RegulatorEquationError, match="Π = Cp X"):
        pg.design(plant, pattern, X=XS, U=US)  # ΠS ≠ Π: not in the solution set
    assert res.xu.symmetries == 0
    assert pg.regulator_residual(plant, pattern, res.X, res.U)["regulator_pi"] <= 1e-10


def test_an_infimum_at_infinity_is_said_and_warned():
    """A plant (found by the search) whose γ* keeps falling along a ray ‖X‖ → ∞ from most
    starts. With few starts the best end point may lie on the search box (which of the
    two starts ends where is decided by rounding): then it is said and warned. With the
    default search the interior minimum is found, never above the few-start one."""
    rng = np.random.default_rng(1021)
    n, nu, ny = (int(rng.integers(3, 8)), int(rng.integers(2, 4)), int(rng.integers(1, 3)))
    Lam = random_lam(rng, "mixture")
    plant = random_regular_plant(rng, n, nu, ny, Cp_rows=1)
    pattern = pg.TargetPattern(Lam, rng.standard_normal((1, Lam.shape[0])))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = pg.design(plant, pattern, xu="optimal", starts=2, max_starts=2)
    said = [w for w in caught if re.search("as ‖X‖ grows|refused", str(w.message))]
    assert bool(said) == bool(res.xu.unbounded or res.xu.refused)
    assert np.max(np.abs(res.xu.theta)) <= res.xu.radius
    best = optimal(plant, pattern)
    assert not best.xu.unbounded and best.cost <= res.cost * (1 + 1e-9)


def test_given_xu_wins_and_bad_options_are_refused(double_integrator):
    plant, pattern, X, U = double_integrator
    a = pg.design(plant, pattern, X=X, U=U, xu="optimal")
    assert a.xu is None and a.cost == pg.design(plant, pattern, X=X, U=U).cost
    with pytest.raises(ValueError, match="xu should be"):
        pg.design(plant, pattern, xu="best")
    with pytest.raises(pg.DimensionError, match="needs the pattern's Π"):
        pg.design(plant, pg.TargetPattern([[0.0]]), xu="optimal")
    with pytest.raises(ValueError, match="Riccati route"):
        pg.design(plant, pattern, xu="optimal", method="lmi")


def test_cli_xu_optimal(tmp_path, capsys):
    from patterngen.cli import main

    plant, pattern = multi_input_problem(2, 4, 2, 1, "oscillation", False)
    spec = {k: getattr(plant, k).tolist() for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    spec.update(Cp=plant.Cp.tolist(), Dp=plant.Dp.tolist(), Lam=pattern.Lam.tolist())
    spec.update(Pi=pattern.Pi.tolist())
    path = tmp_path / "s.json"
    path.write_text(json.dumps(spec))
    assert main(["design", str(path), "--xu", "optimal", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    res = optimal(plant, pattern)
    assert data["cost"] == pytest.approx(res.cost, rel=1e-9)
    assert data["xu"]["cost_min_norm"] >= data["cost"]
    assert data["xu"]["dimension"] == res.xu.dimension and len(data["xu"]["starts"]) >= 1
    X, U = np.array(data["X"]), np.array(data["U"])
    assert pg.regulator_residual(plant, pattern, X, U)["regulator_pi"] <= 1e-10
    assert main(["design", str(path), "--xu", "optimal"]) == 0
    assert "Problem 1" in capsys.readouterr().out
