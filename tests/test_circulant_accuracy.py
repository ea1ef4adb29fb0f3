"""CirculantDesignResult.accuracy: the ring route's first-order error model (circulant/accuracy.py).

References that share none of the model's arithmetic: γ* in extended precision at the
ring's own (X, U) (tests/precise.py, through circulant_problems.extended_reference), the
dense Theorem 2 route at that (X, U), the dense transient_cost of the returned controller
and the evaluation through the transform (ring_cost), each with its own error estimate
(circulant_problems.ring_contract). Beyond covering the error, each term of the model is
checked to be the error it names: perturb what it measures by a known amount and the
cost moves by what the term says.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import patterngen as pg
import patterngen.circulant.design as route
import patterngen.circulant.vtilde as vtilde
from circulant_problems import (
    assert_ring_covered,
    random_ring,
    ring_contract,
    ring_problem,
    rings,
    true_error,
)
from patterngen.circulant import mass_spring_ring, ring_cost
from patterngen.circulant.locality import truncate, truncated_controller
from patterngen.circulant.regulator import pi_hat
from patterngen.circulant.riccati import care_batch

EPS = float(np.finfo(float).eps)
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
#: The stated accuracy is within this factor of the true error (issue 17: "about 100×";
#: measured on 300 random rings: at most 11×, median 2×).
TIGHT = 100.0


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


def _evaluate(res):
    g = res.gains
    Pi = pi_hat(res.plant, res.pattern)[g.support]
    return ring_cost(res.symbols, g.support, g.K, g.F, g.Vtilde_hat, res.hats["X"],
                     res.hats["U"], res.pattern.Lam, Pi)  # fmt: skip


@SETTINGS
@given(rings)
def test_the_contract_and_the_tightness_on_random_rings(draw):
    """Refused with a specific error, or covered against every reference and warned iff
    above 1e-6; and within TIGHT of the true error (floored at 2 eps: the rounding of the
    reference and of the cost themselves)."""
    ring, wave = ring_problem(draw)
    res, _ = ring_contract(ring, wave, refusals=(pg.PatterngenError,))
    if res is None:
        return
    err = true_error(res)
    if err is not None:
        assert res.accuracy <= TIGHT * max(err, 2 * EPS), (res.accuracy, err)


def _perturbed_care(which: str, size: float, seed: int = 3):
    """care_batch with P̂ of the LQR (``"P"``) or the Kalman equation (``"Q"``) moved by a
    random Hermitian δ of relative size ``size`` at every frequency (gains recomputed)."""
    calls = []

    def solve(A, B, Q, S=None):
        sol = care_batch(A, B, Q, S)
        calls.append(None)
        if (len(calls) == 1) != (which == "P"):
            return sol
        rng = np.random.default_rng(seed)
        E = rng.standard_normal(sol.P.shape) + 1j * rng.standard_normal(sol.P.shape)
        P = sol.P + size * np.abs(sol.P).max() * (E + _h(E)) / 2
        return dataclasses.replace(sol, P=P, K=-(_h(B) @ P + _h(S)))

    return solve


@pytest.mark.parametrize("which", ["P", "Q"])
def test_the_riccati_terms_are_the_errors_they_name(which, monkeypatch):
    """Move each frequency's P̂ (Q̂) by δ ~ 1e-8: the reported cost moves by ⟨G, δ⟩ to first
    order, the true γ* does not, so the 𝒫 (𝒬) term of the model must move by as much; the
    dual form's terms must too, or the two corrected forms would disagree."""
    ring, wave = random_ring(11, 6, 2, 1, 2, (0, 1, -1)), pg.travelling_wave(6, 1.1)
    base = pg.design(ring, wave)
    monkeypatch.setattr(route, "care_batch", _perturbed_care(which, 1e-8))
    res = pg.design(ring, wave)
    name = "error_𝒫" if which == "P" else "error_𝒬"
    moved = res.cost - base.cost
    predicted = res.details[name] - base.details[name]
    assert abs(moved) > 1e-10 * base.cost  # the perturbation is visible
    assert abs(moved - predicted) <= 1e-5 * abs(moved) + 1e-13 * base.cost, (moved, predicted)
    assert res.residuals["cost_primal_dual"] <= 1e-13  # the dual's model moved alike
    assert "cost_independent" not in res.residuals  # nothing was inconsistent
    assert res.accuracy >= abs(moved) / res.cost  # and the error is covered


def test_the_dual_regulator_term_is_the_error_it_names(monkeypatch):
    """Solve (25) with a basis Y(Ṽ) off by 1e-10: Ŷ misses (25) by that much, the cost moves
    to first order and the (25) term of the model must move by as much."""
    ring, wave = random_ring(5, 7, 2, 1, 1, (0, 1)), pg.travelling_wave(7, 0.8, wave_number=2)
    base = pg.design(ring, wave)
    basis = vtilde._y_basis

    def off(A_F, C2, Lam):
        Yb = basis(A_F, C2, Lam)
        rng = np.random.default_rng(1)
        return Yb * (1 + 1e-10 * rng.standard_normal(Yb.shape))

    monkeypatch.setattr(vtilde, "_y_basis", off)
    res = pg.design(ring, wave)
    moved = res.cost - base.cost
    predicted = res.details["error_(25)"] - base.details["error_(25)"]
    assert abs(moved) > 1e-13 * base.cost
    assert abs(moved - predicted) <= 1e-3 * abs(moved) + 1e-14 * base.cost, (moved, predicted)
    assert res.residuals["cost_primal_dual"] <= 1e-13


def test_the_stated_accuracy_does_not_grow_with_n():
    """The showcase ring at N = 40 … 4000: the accuracy covers the disagreement with the
    evaluation through the transform and stays at the level of the cost's own rounding
    (the former block-wise bound grew like √N: 2.3e-10 at N = 10⁶ against ~1e-15)."""
    accuracies = []
    for N in (40, 400, 4000):
        ring, wave = mass_spring_ring(N), pg.travelling_wave(N, 1.0, wave_number=1)
        res = pg.design(ring, wave)
        ev = _evaluate(res)
        gap = abs(ev.cost - res.cost)
        assert gap <= res.accuracy * res.cost + ev.error + ev.realization
        accuracies.append(res.accuracy)
    assert max(accuracies) <= 1e-14 and accuracies[-1] <= 3 * accuracies[0], accuracies


def test_a_disagreement_beyond_both_errors_is_refused(monkeypatch):
    real = route.ring_cost

    def wrong(*args):
        ev = real(*args)
        return dataclasses.replace(ev, cost=ev.cost * (1 + 1e-9))

    monkeypatch.setattr(route, "ring_cost", wrong)
    with pytest.raises(pg.VerificationError, match="disagrees with its evaluation through"):
        pg.design(mass_spring_ring(8), pg.travelling_wave(8, 1.0), verify="full")


def test_a_disagreement_within_the_evaluations_error_is_not_evidence(monkeypatch):
    """An evaluation 1e-9 off that says it may be 2e-9 off confirms the design: returned,
    with the route's own accuracy (the evaluation's agreement does not replace it)."""
    real = route.ring_cost

    def vague(*args):
        ev = real(*args)
        return dataclasses.replace(ev, cost=ev.cost * (1 + 1e-9), error=2e-9 * ev.cost)

    monkeypatch.setattr(route, "ring_cost", vague)
    res = pg.design(mass_spring_ring(8), pg.travelling_wave(8, 1.0), verify="full")
    assert 0.5e-9 < res.residuals["cost_independent"] < 2e-9
    assert res.accuracy < 1e-13


def test_a_large_estimate_is_warned_about_not_refused(monkeypatch):
    """An estimate above 1 is no evidence: the independent evaluation runs, agrees, and the
    design is returned with a ConditioningWarning stating the number."""
    real = route.ring_errors

    def loose(*args):
        (primal, dual), size = real(*args)
        cost = args[-1][0]
        return (dataclasses.replace(primal, bound=primal.bound + 10 * cost), dual), size

    monkeypatch.setattr(route, "ring_errors", loose)
    with pytest.warns(pg.errors.ConditioningWarning, match="known only to a relative accuracy"):
        res = pg.design(mass_spring_ring(6), pg.travelling_wave(6, 1.0))
    assert res.accuracy > 1 and res.residuals["cost_independent"] < 1e-13


def test_verify_full_checks_both_evaluations_and_states_the_realization():
    ring, wave = random_ring(2, 5, 2, 1, 1, (0, 1, -1)), pg.travelling_wave(5, 1.3)
    quick = pg.design(ring, wave)
    full = pg.design(ring, wave, verify="full")
    assert {"cost_independent", "cost_dense"} <= set(full.residuals)
    assert full.cost == quick.cost and full.accuracy >= quick.accuracy - 2 * EPS
    assert_ring_covered(full)


@pytest.mark.parametrize("keep", [0, 1])
def test_the_evaluation_through_the_transform_covers_its_own_error(keep):
    """ring_cost of a truncated (not optimal) controller against the dense transient_cost
    of the same controller: within both evaluations' errors."""
    ring, wave = random_ring(4, 9, 2, 1, 1, (0, 1, -1)), pg.travelling_wave(9, 1.2)
    res = pg.design(ring, wave)
    g = truncate(res, keep)
    Pi = pi_hat(ring, wave)[g.support]
    ev = ring_cost(res.symbols, g.support, g.K, g.F, g.Vtilde_hat, res.hats["X"],
                   res.hats["U"], wave.Lam, Pi)  # fmt: skip
    tc = pg.transient_cost(ring.dense(), wave, truncated_controller(res, keep), X=res.X)
    if not tc.admissible:
        assert not ev.admissible
        return
    assert abs(ev.cost - tc.cost) <= ev.error + tc.error + ev.realization + tc.realization
    assert ev.accuracy < 1e-12


def test_an_ill_conditioned_weight_is_covered_where_the_reference_is_repaired():
    """cond(D1ᵀD1) = 2.2e3: tests/precise.py rounded its weights to double and was off by
    3e-14 (circulant_problems.extended_reference); the ring's estimate, ~1e-14, covers the
    error against the repaired reference and against every other evaluation."""
    ring = random_ring(1882235553, 3, 1, 2, 1, (0, -1, 2))
    wave = pg.travelling_wave(3, 0.5 + (1882235553 % 7) / 4, wave_number=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.errors.ConditioningWarning)
        res = pg.design(ring, wave)
    assert_ring_covered(res)
    assert res.accuracy < 1e-13
