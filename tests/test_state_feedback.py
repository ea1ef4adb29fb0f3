"""Corollary 1 (method="state-feedback") against Theorem 2 in the limit of perfect sensing.

The limit argument: the plant with ``y = x/ε + v`` (``C2 = I/ε``, ``D2 = [0, I]``, the
sensor noise v an extra disturbance channel, Assumption 3(iv) intact) is solved by the
independent Theorem 2 route. Its cost γ(ε) can never be below the state-feedback optimum
(an output-feedback controller of x/ε + v is, on the original channels, a state feedback)
and must converge to it; measured: γ(ε) − γ_sf = O(ε), first order, on every case below,
including Table I patterns where Xᵀ𝒫X is singular and Corollary 1's printed formula does
not apply.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import design_contract, random_lam, random_plant
from patterngen.design.state_feedback import (
    controller_49,
    full_information,
    full_information_plant,
    optimal_Y,
    state_feedback_plant,
)
from patterngen.examples import double_integrator as sliding_block
from patterngen.systems import cart_pendulum as cp

EPS = (1e-1, 1e-2, 1e-3, 1e-4)


def eps_plant(plant, eps):
    """y = x/ε + v: C2 = I/ε, D2 = [0, I], w ← col(w, v) with B1 ← [B1, 0]."""
    n = plant.n
    return pg.GeneralizedPlant(
        A=plant.A,
        B1=np.hstack([plant.B1, np.zeros((n, n))]),
        B2=plant.B2,
        C1=plant.C1,
        D1=plant.D1,
        C2=np.eye(n) / eps,
        D2=np.hstack([np.zeros((n, plant.n_w)), np.eye(n)]),
    )


def random_case(seed, n, nu, kind):
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    plant = random_plant(rng, n, nu, 1, nwp=n, nzp=n)
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


CASES = {
    "sliding block": sliding_block(),
    **{
        f"cart {k}": (cp.linear_plant(), cp.pattern(), *cp.regulator_solution(k))
        for k in ("ii", "iii", "iv", "v", "vi")  # ii–v: Xᵀ𝒫X singular
    },
    "random": random_case(11, 5, 2, "oscillation"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_output_feedback_with_vanishing_noise_converges_to_corollary_1(name):
    plant, pattern, X, U = CASES[name]
    sf = pg.design(plant, pattern, X=X, U=U, method="state-feedback")
    scale = sf.details["cost_49"]
    gaps = np.array([pg.design(eps_plant(plant, e), pattern, X=X, U=U).cost - sf.cost for e in EPS])
    assert np.all(gaps >= -1e-9 * scale)  # γ(ε) ≥ γ_sf: state feedback is a lower bound
    assert np.all(np.diff(gaps) < 0)  # monotone in ε
    assert gaps[-1] <= 1e-3 * scale  # converged (the constant of O(ε) is problem-dependent)
    if sf.cost > 1e-9 * scale:  # a first-order limit (γ_sf = 0 converges as ε²)
        order = -np.diff(np.log10(gaps))
        assert np.all(order[1:] > 0.9), order


def test_rank_deficient_X_in_table_i():
    """Patterns (ii)–(v) have zero columns in X: Xᵀ𝒫X is singular, yet the design is optimal."""
    plant, pattern = cp.linear_plant(), cp.pattern()
    X, U = cp.regulator_solution("ii")
    sf = pg.design(plant, pattern, X=X, U=U, method="state-feedback")
    assert np.linalg.matrix_rank(X.T @ sf.P @ X) < pattern.r
    assert np.allclose(sf.Y[:3], 0.0)  # ξ-components that do not move the plant
    assert sf.cost < sf.details["cost_49"]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 6),
    st.integers(1, 3),
    st.sampled_from(("oscillation", "constant", "jordan", "mixture")),
)
def test_costs_of_all_three_forms_and_of_49(seed, n, nu, kind):
    plant, pattern, X, U = random_case(seed, n, nu, kind)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.ConditioningWarning)  # tested below
        sf = pg.design(plant, pattern, X=X, U=U, method="state-feedback")
    assume(sf.accuracy <= 1e-8)  # the two hard draws below are pinned with what they do
    scale = sf.details["cost_49"]
    P, B1 = sf.P, plant.B1
    # γ* = tr(B1ᵀ𝒫ₓB1), and the paper's formula where Xᵀ𝒫X is invertible
    XPX = X.T @ P @ X
    if np.linalg.cond(XPX) < 1e8:
        Y_paper = np.linalg.solve(XPX, X.T @ P)
        assert np.allclose(sf.Y, Y_paper, atol=1e-8 * (1 + np.abs(Y_paper).max()))
        Px = P - P @ X @ Y_paper
        assert sf.cost == pytest.approx(np.trace(B1.T @ Px @ B1), rel=1e-8, abs=1e-10 * scale)
    # the η-form, evaluated independently on y = x
    sfp = state_feedback_plant(plant)
    tc = pg.transient_cost(sfp, pattern, sf.controller, X=X)
    assert tc.admissible, tc.reason
    assert tc.cost == pytest.approx(sf.cost, rel=1e-8, abs=1e-10 * scale)
    assert np.allclose(tc.W, sf.W, atol=1e-7 * (1 + np.abs(sf.W).max()))  # ρ_o = Y B1 w_o
    # the full-information form, evaluated on y = col(x, w)
    fi = pg.transient_cost(full_information_plant(plant), pattern, full_information(sf), X=X)
    assert fi.admissible, fi.reason
    assert fi.cost == pytest.approx(sf.cost, rel=1e-8, abs=1e-10 * scale)
    # (49): cost tr(B1ᵀ𝒫B1), never better, strictly worse when Xᵀ𝒫B1 ≠ 0
    c49 = pg.transient_cost(sfp, pattern, controller_49(plant, pattern, X, U, sf.K), X=X)
    assert c49.admissible, c49.reason
    assert c49.cost == pytest.approx(np.trace(B1.T @ P @ B1), rel=1e-8)
    assert c49.cost >= sf.cost - 1e-10 * scale
    if np.linalg.norm(X.T @ P @ B1) > 1e-6 * np.linalg.norm(P) * np.linalg.norm(B1):
        assert c49.cost > sf.cost
    # Appendix E's bound tr((TB1)ᵀ𝒫(TB1)), T = I − XY, is minimal at the returned Y
    rng = np.random.default_rng(seed)
    for size in (1e-3, 1.0):
        T = np.eye(n) - X @ (sf.Y + size * rng.standard_normal(sf.Y.shape))
        assert np.trace((T @ B1).T @ P @ (T @ B1)) >= sf.cost - 1e-9 * scale


def test_ignores_C2_and_D2_and_takes_x_as_input(double_integrator):
    plant, pattern, X, U = double_integrator
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "D1")}
    odd = pg.GeneralizedPlant(**kw, C2=[[0.0, 0.0]], D2=[[0.0, 0.0]])  # useless sensor
    a = pg.design(plant, pattern, X=X, U=U, method="state-feedback")
    b = pg.design(odd, pattern, X=X, U=U, method="state-feedback")
    assert a.cost == b.cost
    assert b.controller.input_labels == ["x[0]", "x[1]"]
    assert b.controller.state_labels == ["eta[0]"]


def test_regular_D1_equals_the_rescaled_plant(double_integrator):
    """D1ᵀD1 = 4 and a cross term: the same problem as the plant rescaled by hand."""
    plant, pattern, X, U = double_integrator
    kw = {k: getattr(plant, k) for k in ("A", "B1", "C2", "D2")}
    C1 = np.array([[1.0, 0.0], [0.3, 0.0]])  # z₂ = 0.3 x₁ + 2u: D1ᵀC1 ≠ 0, D1ᵀD1 = 4
    odd = pg.GeneralizedPlant(**kw, B2=plant.B2, C1=C1, D1=[[0.0], [2.0]])
    res = pg.design(odd, pattern, X=X, U=U, method="state-feedback")
    # scipy's CARE with R and S given directly (no normalization), then Corollary 1's 𝒫ₓ
    P = sla.solve_continuous_are(
        plant.A, plant.B2, odd.C1.T @ odd.C1, odd.D1.T @ odd.D1, s=odd.C1.T @ odd.D1
    )
    _, Px = optimal_Y(P, X)
    assert res.cost == pytest.approx(float(np.sum(odd.B1 * (Px @ odd.B1))), rel=1e-10)
    tc = pg.transient_cost(state_feedback_plant(odd), pattern, res.controller, X=X)
    assert tc.cost == pytest.approx(res.cost, rel=1e-8)


def test_needs_a_full_column_rank_D1(double_integrator):
    plant, pattern, X, U = double_integrator
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "C2", "D2")}
    bad = pg.GeneralizedPlant(**kw, D1=[[0.0], [0.0]])
    with pytest.raises(pg.errors.RankDeficiencyError, match=r"D1 has rank 0"):
        pg.design(bad, pattern, X=X, U=U, method="state-feedback")


def test_full_information_needs_a_state_feedback_result(double_integrator):
    res = pg.design(*double_integrator)
    with pytest.raises(ValueError, match="state-feedback"):
        full_information(res)


# Two hard draws found by make test-explore (‖Y‖ ≈ 2.5e7; a formula and an evaluation
# that differ by 6.8e-7 of γ*): refused or returned is decided by rounding, so they are
# pinned with the contract, never silently wrong (conftest.design_contract).
@pytest.mark.parametrize("draw", [(2184805, 6, 1, "mixture"), (12312, 6, 1, "jordan")])
def test_hard_draws_are_never_silently_wrong(draw):
    plant, pattern, X, U = random_case(*draw)
    res, outcome = design_contract(plant, pattern, X=X, U=U, method="state-feedback")
    if res is None:
        assert "disagrees" in str(outcome) or "independent check" in str(outcome)
