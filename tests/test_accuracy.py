"""DesignResult.accuracy: relative to the cost itself, covering the true error, and tight.

The true error is measured against γ* in extended precision (tests/precise.py) and
against the independent transient_cost of the returned controller (with that
evaluation's own estimated error). The contract on every draw (conftest.design_contract):
the accuracy covers both, and the ConditioningWarning fires exactly when the accuracy is
above 1e-6 (a cost that is zero to working accuracy is a correct answer, stated absolutely in
the summary, and not warned about). Tightness: on ordinary plants the
estimate follows the error, so no design whose true error is below 1e-9 is warned about.

The cases of the reliability issues, rebuilt from their descriptions:

* γ* ≪ LQG with shared spectra: the pattern's modes are planted into A and made nearly
  uncontrollable (B2's modal rows × 1e-3), so the LQG cost is huge (7e10) while the
  pattern lets those modes persist (γ* ≈ 1.4e3): an accuracy measured against ϱ(0, 0)
  would call every error small;
* random plants with n = 20 … 100, 10 % inputs, measurements and disturbances, an
  oscillation plus a ramp, and X from a random U through (9) — the draws on which the
  former structural bound (eigenvector condition numbers) stated 1e-6 … 1e+1 against true
  errors of 1e-12 … 1e-11, warning on half of the correct designs and refusing some.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import patterngen as pg
import precise
from conftest import (
    PATTERN_KINDS,
    design_contract,
    random_lam,
    random_plant,
    random_regular_plant,
)
from scale_plants import draw

needs_precision = pytest.mark.skipif(
    not precise.AVAILABLE, reason="this platform's longdouble is no more precise than double"
)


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


def user_plant(seed, n):
    """The issue's random plants (module docstring): A = randn/√n, D1, D2 of full rank
    with weights, Λ = an oscillation and a ramp, X from a random U through (9)."""
    rng = np.random.default_rng(seed)
    m = max(1, n // 10)
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B1 = np.hstack([rng.standard_normal((n, m)), np.zeros((n, m))])
    B2 = rng.standard_normal((n, m))
    C1 = np.vstack([rng.standard_normal((m, n)), np.zeros((m, n))])
    D1 = np.vstack([np.zeros((m, m)), np.eye(m)]) @ (np.eye(m) + 0.3 * rng.standard_normal((m, m)))
    C2 = rng.standard_normal((m, n))
    D2 = (np.eye(m) + 0.3 * rng.standard_normal((m, m))) @ np.hstack([np.zeros((m, m)), np.eye(m)])
    plant = pg.GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2)
    w = float(rng.uniform(0.3, 3.0))
    Lam = sla.block_diag([[0.0, w], [-w, 0.0]], [[0.0, 1.0], [0.0, 0.0]])
    U = rng.standard_normal((m, 4))
    X = sla.solve_sylvester(-A, Lam, B2 @ U)  # XΛ − AX = B2U (9)
    return plant, pg.TargetPattern(Lam), X, U


def true_error(res):
    g, _ = precise.gamma_star(res.plant, res.pattern, res.X, res.U)
    return abs(res.cost - g) / max(abs(g), 1e-12 * res.details["cost_h2"])


@needs_precision
def test_a_cost_far_below_the_lqg_cost_is_judged_against_itself():
    plant, pattern, X, U = far_below_lqg()
    res, _ = design_contract(plant, pattern, X=X, U=U)
    assert res.cost < 1e-6 * res.details["cost_h2"]  # γ* ≪ ϱ(0, 0)
    # relative to ϱ(0, 0) the same error would look 5e7 times smaller than it is
    assert res.accuracy >= true_error(res)


def test_a_cost_the_evaluation_contradicts_is_covered():
    """A large cost (2.9e13) whose controller the independent evaluation prices 0.2 % lower,
    with an estimated error of its own that covers the difference: the design states its
    own accuracy, which covers γ* (a random mixture pattern with shared spectra)."""
    plant, pattern, X, U = soak_like(13411852)
    res, _ = design_contract(plant, pattern, X=X, U=U)
    assert res is not None


def test_a_cost_that_is_zero_to_working_accuracy_says_so():
    rng = np.random.default_rng(1)  # r = 4 > n = 2: Λ absorbs every plant mode
    plant = random_plant(rng, 2, 1, 2)
    pattern = pg.TargetPattern(random_lam(rng, "mixture"))
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    res, warned = design_contract(plant, pattern, X=X, U=U)
    if res is None:  # the other honest outcome: an unrealizable gain
        assert "generator gain" in str(warned) or "disagrees" in str(warned)
        return
    zero = abs(res.cost) <= 1e-12 * res.details["cost_h2"]
    assert zero or warned  # zero to working accuracy, or its error is said to be larger
    if zero:  # a correct answer, stated absolutely (design_contract: warned iff > 1e-6)
        assert "zero to working accuracy" in res.summary()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1))
def test_the_accuracy_covers_the_true_error_and_the_warning_follows_it(seed):
    try:
        plant, pattern, X, U = soak_like(seed)
    except pg.PatterngenError:
        return  # no (X, U): not this test's subject
    try:
        design_contract(plant, pattern, X=X, U=U, refusals=(pg.PatterngenError,))
    except precise.ReferenceError:
        pass


@needs_precision
@pytest.mark.parametrize("n", [20, 40, 100])
def test_correct_designs_of_user_plants_are_not_warned_about(n):
    """The issue's plants: the estimate follows the true error (tight), so a design right to
    1e-9 is neither refused nor warned about; and it covers the error (never below)."""
    for seed in range(2):
        res, warned = design_contract(*user_plant(seed, n)[:2], *user_plant(seed, n)[2:])
        err = true_error(res)
        assert err <= res.accuracy
        if err < 1e-9:
            assert not warned and res.accuracy <= 1e-6
        if err > 1e-14:
            assert res.accuracy <= 1e4 * err  # within a few decades, not 1e3–1e8 above


@needs_precision
@pytest.mark.parametrize("seed", [0, 2])
def test_badly_scaled_control_weights_do_not_inflate_the_accuracy(seed):
    """cond(D1ᵀD1) ≈ 1e9 (input weights from 1 to 3e-5): solving with R is backward stable,
    so its rounding is a perturbation of R weighed by the exact derivative, not the forward
    bound eps·cond(R)·|R⁻¹b| — which stated 1e-5 against true errors of 5e-9."""
    plant, pattern, X, U = user_plant(seed, 20)
    m = plant.B2.shape[1]
    plant = dataclasses.replace(plant, D1=plant.D1 @ np.diag(np.logspace(0, -4.5, m)))
    assert np.linalg.cond(plant.D1.T @ plant.D1) > 1e8
    res, warned = design_contract(plant, pattern, X=X, U=U, refusals=())
    err = true_error(res)
    assert err <= res.accuracy <= 100 * max(err, 1e-13)
    if err < 1e-7:
        assert not warned


@needs_precision
def test_the_accuracy_is_within_about_100x_of_the_error_on_ordinary_plants():
    """The issue's tightness target, as a statistic that holds on any machine: over six
    user plants (n = 20, 40) the median of stated accuracy / true error is at most 100
    (measured 7 … 34); a single ratio may be larger where the true error is small by
    chance (704 was seen at n = 100 with a true error of 5e-14), never below 1."""
    ratios = []
    for n in (20, 40):
        for seed in range(3):
            res, _ = design_contract(*user_plant(seed, n)[:2], *user_plant(seed, n)[2:])
            err = max(true_error(res), 1e-15)
            assert err <= res.accuracy
            ratios.append(res.accuracy / err)
    assert np.median(ratios) <= 100, ratios


@pytest.mark.parametrize("route", ["state-feedback", "regulator", "separation", "lmi"])
def test_every_route_states_its_accuracy(double_integrator, route):
    plant, pattern, X, U = double_integrator
    if route == "lmi":
        pytest.importorskip("cvxpy")
    if route in ("state-feedback", "lmi"):
        res, _ = design_contract(plant, pattern, X=X, U=U, method=route)
    else:
        res, _ = design_contract(plant, pattern, X=X, U=U, baseline=route)
    assert 0.0 <= res.accuracy < 1e-8


def test_transient_cost_states_an_error_that_covers_its_own():
    """The evaluator's own estimate (analysis/accuracy.py) against γ* of optimal loops."""
    if not precise.AVAILABLE:
        pytest.skip("this platform's longdouble is no more precise than double")
    for seed in range(12):
        plant, pattern, X, U = soak_like(seed)
        res = pg.design(plant, pattern, X=X, U=U)
        g, _ = precise.gamma_star(plant, pattern, X, U)
        tc = pg.transient_cost(plant, pattern, res.controller, X=X)
        floor = 1e-12 * res.details["cost_h2"]
        assert abs(tc.cost - g) <= tc.error + tc.realization + 4e-16 * max(abs(g), floor * 1e12)


def test_an_evaluation_that_cannot_certify_the_loop_is_no_evidence():
    """``transient_cost`` may be unable to certify a large non-normal loop stable (its
    slowest transient mode closer to the axis than eps·‖A_cl‖·κ): inconclusive, so the
    route's estimate stands; with disagreeing self-checks it is a refusal."""
    from types import SimpleNamespace

    from patterngen.design.accuracy import independent_check

    adm = SimpleNamespace(condition="uncertified")
    tc = SimpleNamespace(cost=None, reason="not admissible: ...", admissibility=adm)
    accuracy, gap = independent_check("Theorem 2", 10.0, 1e-9, tc, 0.0)
    assert gap is None and accuracy == pytest.approx(1e-10)
    with pytest.raises(pg.VerificationError, match="independent check"):
        independent_check("Theorem 2", 10.0, 1e-9, tc, 0.0, " (self-checks disagree)")
    proven = SimpleNamespace(cost=None, reason="not admissible", admissibility=SimpleNamespace(
        condition="spectrum"))  # fmt: skip
    with pytest.raises(pg.VerificationError):
        independent_check("Theorem 2", 10.0, 1e-9, proven, 0.0)


@needs_precision
@pytest.mark.parametrize("seed", [846447763])  # n = 120, a ramp; cost 6.5e20
def test_a_loop_floating_point_cannot_place_is_returned_within_its_accuracy(seed):
    """A soak-at-scale draw (tests/scale_plants.py) once refused as "not admissible": the
    242-state loop is so non-normal that its slowest transient mode is
    known to ±13 (eps·‖A_cl‖·κ) and was computed at Re λ = +7.5e-4. A mode unstable by less
    than the accuracy of its computed value is not proven unstable: no evidence, so the
    design is returned (and its stated accuracy covers the error against γ*); a mode
    unstable beyond it is still a refusal (test_analysis)."""
    plant, pattern, X, U, _ = draw(seed)
    res, _ = design_contract(plant, pattern, X=X, U=U, refusals=(), reference=False)
    g, _ = precise.gamma_star(plant, pattern, X, U)
    assert abs(res.cost - g) <= res.accuracy * abs(res.cost)
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.cost is not None or tc.admissibility.condition == "uncertified", tc.reason


@pytest.mark.slow
def test_the_n400_user_plant_is_returned_unwarned_with_its_cost_verified():
    """The issue's n = 400 plant (40 inputs, measurements, disturbances; an oscillation and
    a ramp), once refused as "known only to 1e+01": its cost is right to ~1e-9. Returned
    and not warned under ``verify="full"``; ``design_contract`` checks the cost against the
    independent evaluation (which may be unable to certify the 804-state loop stable on its
    own: no evidence either way, the test above)."""
    res, warned = design_contract(*user_plant(0, 400), verify="full")
    assert res is not None and not warned and res.accuracy <= 1e-6
