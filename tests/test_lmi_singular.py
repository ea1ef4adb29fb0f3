"""Theorem 1 on singular plants (D1 not of full column rank, D2 not of full row rank).

The infimum is not attained (cheap control, noise-free measurements), so there is no
exact reference. The independent references here:

* the regularized problems: z ← (z, ε w₁ u), y ← y + ε w₂ w' on *all* channels (not the
  route's choice of the singular ones), a regular plant whose optimum γ*_ε (Theorem 2 with
  cross terms: the least squares of tests/test_lmi_references.py) decreases to γ* as
  ε → 0 and bounds it from above, since any controller costs at least as much on the
  regularized plant;
* their optimal controllers (the H2 controller of (37) at their (Y, V), by scipy's CARE),
  and random observer-based controllers of the form (10) with a random direct term
  D_K ∈ {D1 D_K D2 = 0}, all evaluated on the singular plant by transient_cost.

Asserted: every returned design is verified (transient_cost, a finite cost, so
D1 D_K D2 = 0); no competitor beats it by more than the reported lmi_gap; γ*_ε decreases
with ε and stays above the LMI optimum β (the LMI's lower bound) on the named cases.
Measured on the 30 singular plants of benchmarks/bench_lmi_refusals.py: 29 returned,
median lmi_gap 1.3e-6 (see design/lmi.py for the distribution and the refused one).
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import event, example, given
from hypothesis import strategies as st

import patterngen as pg
from conftest import design_contract, random_lam
from patterngen.design.lmi.controller import controller_10, theta_40
from patterngen.design.lmi.sdp import direct_term_basis
from test_lmi_references import KINDS, _observer_theta, lmi_settings, theorem2_cross

pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")
pytestmark = pytest.mark.lmi

WHICH = ("D1", "D2", "D1,D2")
EPS = (1e-3, 1e-4, 1e-5)


def singular_problem(seed, n, nu, ny, kind, which):
    """Dense random plant with the first column of D1 and/or the first row of D2 zeroed."""
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    nw, nz = n // 2 + ny, n // 2 + nu
    D1 = rng.standard_normal((nz, nu))
    D2 = rng.standard_normal((ny, nw))
    if "D1" in which:
        D1[:, 0] = 0.0
    if "D2" in which:
        D2[0, :] = 0.0
    plant = pg.GeneralizedPlant(
        A=rng.standard_normal((n, n)),
        B1=rng.standard_normal((n, nw)),
        B2=rng.standard_normal((n, nu)),
        C1=rng.standard_normal((nz, n)),
        D1=D1,
        C2=rng.standard_normal((ny, n)),
        D2=D2,
    )
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


def regularize(plant, eps):
    """All inputs penalized and all measurements noisy, with weight ε (module docstring)."""
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    n, nu, ny = plant.n, plant.n_u, plant.n_y
    nA = np.linalg.norm(A, 2)
    w1 = eps * max(np.linalg.norm(D1, 2), np.linalg.norm(C1, 2) * np.linalg.norm(B2, 2) / nA)
    w2 = eps * max(np.linalg.norm(D2, 2), np.linalg.norm(C2, 2) * np.linalg.norm(B1, 2) / nA)
    return pg.GeneralizedPlant(
        A=A,
        B1=np.hstack([B1, np.zeros((n, ny))]),
        B2=B2,
        C1=np.vstack([C1, np.zeros((nu, n))]),
        D1=np.vstack([D1, w1 * np.eye(nu)]),
        C2=C2,
        D2=np.hstack([D2, w2 * np.eye(ny)]),
    )


def optimal_controller(plant, pattern, X, U, Y, V):
    """The H2-optimal controller of (37) at (Y, V) (scipy), as (10) through (40), Ỹ = 0."""

    class Phi:
        pass

    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    T = np.eye(plant.n) - X @ Y
    Ti = np.linalg.inv(T)
    Bo, Co = T @ B1 - X @ V @ D2, (C1 @ T - D1 @ U @ Y) @ Ti
    Aa, C2a = (A - X @ pattern.Lam @ Y) @ Ti, C2 @ Ti
    Xr = sla.solve_continuous_are(Aa, B2, Co.T @ Co, D1.T @ D1, s=Co.T @ D1)
    Yr = sla.solve_continuous_are(Aa.T, C2a.T, Bo @ Bo.T, D2 @ D2.T, s=Bo @ D2.T)
    F = -np.linalg.solve(D1.T @ D1, B2.T @ Xr + D1.T @ Co)
    L = -np.linalg.solve(D2 @ D2.T, C2a @ Yr + D2 @ Bo.T).T
    phi = Phi()
    phi.A_phi, phi.B_phi, phi.C_phi = Aa + B2 @ F + L @ C2a, -L, F
    phi.D_phi = np.zeros((plant.n_u, plant.n_y))
    th = theta_40(phi, B2, C2, pattern.Lam, X, U, Y, V, np.zeros_like(Y))
    return controller_10(th, C2, pattern.Lam, X, U)


def random_controller(plant, pattern, X, U, rng):
    """A random admissible controller (10): an observer-based Θ (tests/test_lmi.py) with
    a small random direct term D_θ1 ∈ {D1 L D2 = 0}."""
    theta = list(_observer_theta(plant, pattern, X, rng))
    Lb = direct_term_basis(plant.D1, plant.D2)
    if Lb.shape[0]:
        theta[3] = np.tensordot(0.1 * rng.standard_normal(Lb.shape[0]), Lb, 1)
    return controller_10(tuple(theta), plant.C2, pattern.Lam, X, U)


def competitors(plant, pattern, X, U, seed):
    """(label, controller) pairs: the regularized optima for EPS and three random (10)."""
    out = []
    for eps in EPS:
        reg = regularize(plant, eps)
        gamma, Y, V = theorem2_cross(reg, pattern, X, U)
        try:
            out.append(
                (
                    f"regularized ε = {eps:.0e} (γ*_ε = {gamma:.6g})",
                    optimal_controller(reg, pattern, X, U, Y, V),
                )
            )
        except (np.linalg.LinAlgError, ValueError):
            pass
    rng = np.random.default_rng(seed)
    out += [(f"random {k}", random_controller(plant, pattern, X, U, rng)) for k in range(3)]
    return out


def design(plant, pattern, X, U):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pg.errors.ConditioningWarning)
        res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    warned = any(  # the optimality warning (accuracy.py's one is about evaluation)
        issubclass(w.category, pg.errors.ConditioningWarning)
        and "the LMI optimum" in str(w.message)
        for w in caught
    )
    return res, warned


def assert_verified_and_unbeaten(res, warned, plant, pattern, X, U, seed):
    """The properties every returned design of a singular plant must have.

    Where the verified cost is below the LMI optimum β (Clarabel ended above the
    infimum; lmi_bound_ok = 0) the route must say so; otherwise β is taken as the lower
    bound and no competitor may beat the design by more than the reported lmi_gap.
    """
    d = res.details
    s, gap = d["lmi_scale"], d["lmi_gap"]
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.admissible, tc.reason
    assert tc.cost == pytest.approx(res.cost, rel=1e-9)
    Dk = np.asarray(res.controller.D)
    direct = np.linalg.norm(plant.D1 @ Dk @ plant.D2)  # the transient's direct term (45)
    assert direct <= 1e-9 * max(
        1.0, np.linalg.norm(plant.D1) * np.linalg.norm(Dk) * np.linalg.norm(plant.D2)
    )
    assert warned == (gap > 1e-6)
    if not d["lmi_bound_ok"]:  # the verified cost is below β: it admits β is no bound
        assert warned and res.cost < d["lmi_objective"]
        return "β above a verified cost (flagged)"
    slack = 1e-6 * s + 1e-9 * abs(res.cost)
    for label, ctrl in competitors(plant, pattern, X, U, seed):
        other = pg.transient_cost(plant, pattern, ctrl, X=X)
        if other.cost is None:  # a random Θ may leave the pattern modes uncontrollable
            continue
        assert other.cost >= res.cost - gap * s - slack, label  # not beaten beyond the gap
    return "β a lower bound, not beaten beyond lmi_gap"


@lmi_settings(6)
@example(seed=2000, n=4, nu=1, ny=1, kind="oscillation", which="D1,D2")  # D1 = 0, D2 = 0
@example(seed=3013, n=2, nu=1, ny=2, kind="constant", which="D2")
@example(seed=3008, n=5, nu=2, ny=2, kind="oscillation", which="D1,D2")
@example(seed=150, n=4, nu=1, ny=2, kind="constant", which="D1,D2")  # β 1.3e-3 too high
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 4),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(KINDS),
    st.sampled_from(WHICH),
)
def test_singular_plants_are_verified_and_not_beaten(seed, n, nu, ny, kind, which):
    plant, pattern, X, U = singular_problem(seed, n, nu, ny, kind, which)
    try:
        res, warned = design(plant, pattern, X, U)
    except pg.VerificationError as e:  # the route's one refusal, with its reason
        assert "no solve of (45), no back-off from its boundary and no regularization" in str(e)
        event("refused: VerificationError")
        return
    event("returned, warned" if warned else "returned, lmi_gap ≤ 1e-6")
    event(assert_verified_and_unbeaten(res, warned, plant, pattern, X, U, seed))


@pytest.mark.parametrize(
    "args",
    [
        pytest.param((2000, 4, 1, 1, "oscillation", "D1,D2"), id="D1=0,D2=0,SISO"),
        pytest.param((3012, 5, 1, 2, "oscillation", "D1"), id="unpenalized-input"),
        pytest.param((3001, 5, 2, 2, "constant", "D2"), id="noise-free-measurement"),
    ],
)
def test_regularized_optima_decrease_to_the_lmi_optimum(args):
    """γ*_ε ≥ β for every ε (β is a lower bound), decreasing, and within 1e-4 of β at
    ε = 1e-5; the returned design is within its gap of the infimum (named cases)."""
    plant, pattern, X, U = singular_problem(*args)
    res, warned = design(plant, pattern, X, U)
    beta = res.details["lmi_objective"]
    # β is the SDP's value: a lower bound only to the solver's accuracy, which the design
    # states (its gap to the realized cost, and the realized cost's own accuracy): β was
    # 843.859 here and 843.900 on another machine; rounding decides where in it β lands
    tol = res.details["lmi_gap"] + res.accuracy + 1e-9
    gammas = [theorem2_cross(regularize(plant, eps), pattern, X, U)[0] for eps in EPS]
    assert all(a > b for a, b in itertools.pairwise(gammas))
    assert min(gammas) >= beta * (1 - tol)
    assert gammas[-1] <= beta * (1 + 1e-4 + tol)
    assert res.cost <= gammas[-1] * (1 + 1e-6 + res.accuracy)  # as good as the ε = 1e-5 one
    assert_verified_and_unbeaten(res, warned, plant, pattern, X, U, 0)


def test_direct_term_is_used_and_harmless():
    """D_φ = L of (46): a singular plant's controller may feed y through; D1 D_K D2 = 0."""
    plant, pattern, X, U = singular_problem(2000, 4, 1, 1, "oscillation", "D1,D2")
    res, _ = design(plant, pattern, X, U)
    assert direct_term_basis(plant.D1, plant.D2).shape[0] == 1  # D1 = 0, D2 = 0: L is free
    assert np.isfinite(res.cost)


@pytest.mark.filterwarnings('ignore:Input "a" has an eigenvalue pair:RuntimeWarning')  # scipy,
def test_known_refusal():  # on candidates whose closed loop is not resolvable
    """A singular plant with γ* = 0 (r = 4 > n = 2 and a noise-free measurement): the
    LMI's points, Lemma 4 and the back-off give controllers whose closed loop is barely
    resolvable. Never silently wrong: refused with VerificationError, or returned with a
    warning and an accuracy that covers the independent evaluation (design_contract)."""
    plant, pattern, X, U = singular_problem(3007, 2, 1, 1, "mixture", "D2")
    res, warned = design_contract(plant, pattern, X=X, U=U, method="lmi")
    if res is None:
        assert isinstance(warned, pg.VerificationError) and "LMI" in str(warned)
    else:  # γ* = 0: the cost is zero to working accuracy, or uncertain beyond 1e-6 (warned)
        assert abs(res.cost) <= 1e-12 * res.details.get("cost_h2", 0.0) or warned
