"""Baselines of Sections IV-B and V-C: admissible, never better than Theorem 2, as claimed."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import PATTERN_KINDS, design_or_reject, random_problem, well_conditioned
from patterngen.design import baseline
from patterngen.design.state_feedback import optimal_Y
from patterngen.systems import cart_pendulum as cp
from test_design_riccati import _standard_h2_cost

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def kalman_plus_corollary_1(plant, pattern, X, U, K, F, P):
    """Section IV-B built literally: the Kalman filter feeding Corollary 1's η-form."""
    Yo, _ = optimal_Y(P, X)
    Vo = pattern.Lam @ Yo - Yo @ plant.A  # Corollary 1's V for Y_o
    N = U - K @ X
    r = pattern.r
    # states (x̂, η); u = (U − 𝒦X)(Y_o x̂ − η) + 𝒦 x̂ = Cu_x x̂ + Cu_e η
    Cx, Ce = N @ Yo + K, -N
    A, B2, C2 = plant.A, plant.B2, plant.C2
    Ak = np.block(
        [
            [A + F @ C2 + B2 @ Cx, B2 @ Ce],  # x̂' = A x̂ + B2 u + 𝓕(C2 x̂ − y)
            [Yo @ B2 @ Cx - Vo, pattern.Lam + Yo @ B2 @ Ce],  # η' = Λη + Y_o B2 u − V_o x̂
        ]
    )
    Bk = np.vstack([-F, np.zeros((r, plant.n_y))])
    return control.ss(Ak, Bk, np.hstack([Cx, Ce]), np.zeros((plant.n_u, plant.n_y)))


@SETTINGS
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 6),
    st.integers(1, 3),
    st.integers(1, 3),
    st.sampled_from(PATTERN_KINDS),
    st.booleans(),
)
def test_baselines_are_admissible_and_never_beat_theorem_2(seed, n, nu, ny, kind, share):
    plant, pattern, X, U = random_problem(seed, n, nu, ny, kind, share)
    opt = design_or_reject(plant, pattern, X=X, U=U)
    assume(well_conditioned(opt, margin=0.05))  # incl. the Kalman poles eig(A + 𝓕C2)
    # a huge Y_o (X nearly singular) makes the separation loop too ill-conditioned for a
    # 1e-6 agreement of ϱ and transient_cost; the baseline then raises VerificationError
    assume(np.abs(optimal_Y(opt.P, X)[0]).max() < 1e3)
    assume(np.linalg.cond(opt.P) < 1e6 and np.linalg.cond(opt.Q) < 1e6)
    scale = opt.details["cost_h2"]
    for kind_ in ("regulator", "separation"):
        res = baseline(plant, pattern, X=X, U=U, kind=kind_)
        assert res.method == kind_
        tc = pg.transient_cost(plant, pattern, res.controller, X=X)
        assert tc.admissible, tc.reason
        assert tc.cost == pytest.approx(res.cost, rel=1e-8, abs=1e-9 * scale)
        assert res.cost >= opt.cost - 1e-8 * scale  # Theorem 2 is optimal
        assert res.residuals["dual_regulator"] <= 1e-9
    # (Y, V) = (0, 0): ϱ(0, 0) is the standard LQG cost whatever (X, U) is
    reg = baseline(plant, pattern, X=X, U=U, kind="regulator")
    assert reg.cost == pytest.approx(_standard_h2_cost(plant), rel=1e-7)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.sampled_from(PATTERN_KINDS),
)
def test_separation_is_the_kalman_filter_plus_corollary_1(seed, n, nu, kind):
    """Section IV-B: with ξ := Y x̂ − η the two are one controller, of one cost."""
    plant, pattern, X, U = random_problem(seed, n, nu, 1, kind)
    opt = design_or_reject(plant, pattern, X=X, U=U)
    # Kalman poles near eig(Λ) make the separation Y (from a Sylvester equation) huge
    assume(well_conditioned(opt, margin=0.05))
    assume(np.abs(optimal_Y(opt.P, X)[0]).max() < 1e3)
    assume(np.linalg.cond(opt.P) < 1e6 and np.linalg.cond(opt.Q) < 1e6)
    sep = baseline(plant, pattern, X=X, U=U, kind="separation")
    literal = kalman_plus_corollary_1(plant, pattern, X, U, sep.K, sep.F, sep.P)
    tc = pg.transient_cost(plant, pattern, literal, X=X)
    assert tc.admissible, tc.reason
    assert tc.cost == pytest.approx(sep.cost, rel=1e-6, abs=1e-9 * sep.details["cost_h2"])
    # its Y_o is Corollary 1's Y
    sf = pg.design(plant, pattern, X=X, U=U, method="state-feedback")
    assert np.allclose(sep.Vtilde, sf.Y @ sep.F, atol=1e-8 * (1 + np.abs(sep.Vtilde).max()))


def test_separation_principle_fails_on_the_cart_pendulum():
    """Section IV-B's claim on pattern (1, 1, 0): Kalman filter + optimal state feedback
    is strictly worse than Theorem 2 (measured: 31 % more cost)."""
    plant, pattern = cp.linear_plant(), cp.pattern()
    X, U = cp.regulator_solution("vi")
    opt = design_or_reject(plant, pattern, X=X, U=U)
    sep = pg.baseline(plant, pattern, X=X, U=U, kind="separation")
    assert sep.cost > 1.1 * opt.cost
    reg = pg.baseline(plant, pattern, X=X, U=U, kind="regulator")
    assert reg.cost > opt.cost  # Section V-C: the classical regulator is worse too


def test_bad_kind_regular_and_singular_plants(double_integrator):
    plant, pattern, X, U = double_integrator
    with pytest.raises(ValueError, match="unknown baseline kind"):
        pg.baseline(plant, pattern, X=X, U=U, kind="lqg")
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "C2", "D2")}
    odd = pg.GeneralizedPlant(**kw, D1=[[0.5], [1.0]])  # regular, D1ᵀC1 ≠ 0: accepted
    opt = pg.design(odd, pattern, X=X, U=U)
    sep = pg.baseline(odd, pattern, X=X, U=U, kind="separation")  # verified inside
    assert sep.cost >= opt.cost * (1 - 1e-9)
    bad = pg.GeneralizedPlant(**kw, D1=[[0.0], [0.0]])
    with pytest.raises(pg.errors.RankDeficiencyError, match="D1"):
        pg.baseline(bad, pattern, X=X, U=U, kind="separation")
