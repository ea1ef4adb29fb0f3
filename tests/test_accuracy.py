"""DesignResult.accuracy: relative to the cost itself, covering the observed error.

The two cases of the reliability issue, rebuilt from their description:

* γ* ≪ LQG with shared spectra: the pattern's modes are planted into A and made nearly
  uncontrollable (B2's modal rows × 1e-3), so the LQG cost is huge (7e10) while the
  pattern lets those modes persist (γ* ≈ 1.4e3). An accuracy measured against ϱ(0, 0)
  calls every error small; against γ* it warns.
* a large cost (2.9e13) whose controller the independent evaluation prices 0.7 % lower
  (a random mixture pattern with shared spectra, tests/conftest's generators): it warns.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import PATTERN_KINDS, random_lam, random_plant, random_regular_plant
from patterngen.design.accuracy import WARN_ABOVE


def far_below_lqg(seed=0, delta=1e-3, n=6):
    """Λ's modes planted into A and made nearly uncontrollable from u (module docstring)."""
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, "mixture")
    k = Lam.shape[0]
    A0 = rng.standard_normal((n - k, n - k))
    S = rng.standard_normal((n, n)) + 2 * np.eye(n)
    A = S @ sla.block_diag(Lam, A0) @ np.linalg.inv(S)
    Bm = rng.standard_normal((n, 1))
    Bm[:k] *= delta
    base = random_plant(rng, n, 1, 1)
    kw = {m: getattr(base, m) for m in ("B1", "C1", "D1", "C2", "D2")}
    plant = pg.GeneralizedPlant(A=A, B2=S @ Bm, **kw)
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


def soak_like(seed):
    """The generator of the accuracy search (one draw per seed)."""
    rng = np.random.default_rng(seed)
    n, nu, ny = int(rng.integers(2, 9)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    Lam = random_lam(rng, PATTERN_KINDS[int(rng.integers(5))])
    share, regular = bool(rng.integers(2)), bool(rng.integers(2))
    make = random_regular_plant if regular else random_plant
    plant = make(rng, n, nu, ny, share=Lam if share else None)
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


def design_warned(plant, pattern, X, U, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = pg.design(plant, pattern, X=X, U=U, **kw)
    return res, [w for w in caught if issubclass(w.category, pg.errors.ConditioningWarning)]


def test_a_cost_far_below_the_lqg_cost_is_judged_against_itself():
    plant, pattern, X, U = far_below_lqg()
    res, warned = design_warned(plant, pattern, X, U)
    assert res.cost < 1e-6 * res.details["cost_h2"]  # γ* ≪ ϱ(0, 0)
    assert res.accuracy > WARN_ABOVE and warned
    assert f"{res.accuracy:.1e}" in str(warned[0].message)
    # relative to ϱ(0, 0) the same disagreement looks 5e7 times smaller than it is
    assert res.residuals["cost_primal_dual"] * res.cost / res.details["cost_h2"] < 1e-10
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert abs(tc.cost - res.cost) <= (res.accuracy + tc.admissibility.rounding_bound) * res.cost


def test_a_cost_the_evaluation_contradicts_is_flagged():
    plant, pattern, X, U = soak_like(13411852)
    res, warned = design_warned(plant, pattern, X, U)
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert abs(tc.cost - res.cost) > 1e-3 * res.cost  # 0.7 % apart
    assert warned and res.accuracy >= abs(tc.cost - res.cost) / res.cost


def test_a_cost_that_is_zero_to_working_accuracy_says_so():
    rng = np.random.default_rng(1)  # r = 4 > n = 2: Λ absorbs every plant mode
    plant = random_plant(rng, 2, 1, 2)
    pattern = pg.TargetPattern(random_lam(rng, "mixture"))
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    try:
        res, warned = design_warned(plant, pattern, X, U)
    except pg.VerificationError as e:  # the other honest outcome: an unrealizable gain
        assert "generator gain" in str(e)
        return
    assert warned and (res.cost <= 1e-12 * res.details["cost_h2"] or res.accuracy > 1e-6)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1))
def test_the_bound_covers_the_observed_error_and_the_warning_follows_it(seed):
    try:
        plant, pattern, X, U = soak_like(seed)
        res, warned = design_warned(plant, pattern, X, U)
    except pg.PatterngenError:
        return  # refusals are the soak's subject (benchmarks/soak.py)
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.cost is not None, tc.reason
    scale = max(abs(res.cost), 1e-12 * res.details["cost_h2"])
    observed = abs(tc.cost - res.cost) / scale
    assert observed <= res.accuracy + tc.admissibility.rounding_bound + 1e-12
    zero = abs(res.cost) <= 1e-12 * res.details["cost_h2"]
    fragile = res.details["generator_gain_ratio"] > 1e4
    assert bool(warned) == (res.accuracy > WARN_ABOVE or zero or fragile)


@pytest.mark.parametrize("route", ["state-feedback", "regulator", "separation", "lmi"])
def test_every_route_states_its_accuracy(double_integrator, route):
    plant, pattern, X, U = double_integrator
    if route == "lmi":
        pytest.importorskip("cvxpy")
    if route in ("state-feedback", "lmi"):
        res = pg.design(plant, pattern, X=X, U=U, method=route)
    else:
        res = pg.baseline(plant, pattern, X=X, U=U, kind=route)
    assert 0.0 <= res.accuracy < 1e-8
    tc = pg.transient_cost(
        plant if route != "state-feedback" else _sf(plant), pattern, res.controller, X=X
    )
    assert abs(tc.cost - res.cost) <= (res.accuracy + 1e-15) * res.cost


def _sf(plant):
    from patterngen.design.state_feedback import state_feedback_plant

    return state_feedback_plant(plant)
