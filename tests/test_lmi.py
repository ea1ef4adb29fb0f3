"""Theorem 1 (method="lmi") against independent computations: regular plants.

Achieved accuracy (relative, verified cost of the returned controller):

* against Theorem 2 on the cart–pendulum (all six Table I patterns): ≤ 1.1e-7 (asserted: 5e-7);
* against Theorem 2 on random well-conditioned plants with n ≤ 5: median 2e-11, worst
  observed 2e-6 (asserted: 1e-5, the target of issue 4);
* on plants that violate Assumption 3 (cross terms, D1ᵀD1 ≠ I, D2D2ᵀ ≠ I): against
  Theorem 2 with cross terms (:func:`theorem2_cross`, min of ϱ over (25) by least
  squares) ≤ 1e-9 typically, asserted 1e-6; and the H2 optimum of the augmented plant (37)
  at the LMI's (Y, V) (Lemma 4) agrees; random admissible controllers do no better.

"Well-conditioned" excludes draws whose H2 Riccati solutions have condition numbers above
1e5 or transient poles within 0.05 of the imaginary axis: there Clarabel can stop at
"optimal" 1e-4..1e-3 above the optimum (a documented limitation of the route, design/lmi.py).
Draws on the boundary of (45) (γ* ≪ the LQG cost, det(I − XY) → 0) are not skipped: the
route backs off and the tests assert that the reported lmi_gap bounds the suboptimality.
Singular plants: tests/test_lmi_singular.py; the back-off itself: tests/test_lmi_boundary.py.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, Phase, assume, example, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import random_lam, random_plant, well_conditioned
from patterngen.design import lmi as lmi_module
from patterngen.design import lmi_boundary, lmi_candidates, lmi_sdp
from patterngen.design.lmi_controller import controller_10
from patterngen.linalg import care
from patterngen.systems import cart_pendulum as cp

pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")
pytestmark = pytest.mark.lmi

#: Each example costs two conic solves (~0.2 s); shrinking a failure would take minutes, and
#: the seed hypothesis prints reproduces it, so we do not shrink.
PHASES = (Phase.explicit, Phase.reuse, Phase.generate)


def lmi_settings(n):
    return settings(
        max_examples=n, deadline=None, phases=PHASES, suppress_health_check=[HealthCheck.too_slow]
    )


SETTINGS = lmi_settings(10)
KINDS = ("oscillation", "constant", "jordan", "mixture")


# ------------------------------------------------------------------------ problem makers
def problem(seed, n, nu, ny, kind, *, share=False, cross=False):
    """A random (plant, pattern, X, U); ``cross=True`` breaks Assumption 3(iii) and (iv)."""
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    b = random_plant(rng, n, nu, ny, nwp=n, nzp=n, share=Lam if share else None)
    if cross:  # D1ᵀC1 = SuᵀKc ≠ 0, D1ᵀD1 = SuᵀSu ≠ I, B1D2ᵀ = Lc Syᵀ ≠ 0, D2D2ᵀ ≠ I
        Su = np.eye(nu) + 0.5 * rng.standard_normal((nu, nu))
        Sy = np.eye(ny) + 0.5 * rng.standard_normal((ny, ny))
        Kc = 0.5 * rng.standard_normal((nu, n))
        Lc = 0.5 * rng.standard_normal((n, ny))
        b = pg.GeneralizedPlant(
            A=b.A,
            B1=b.B1 + Lc @ b.D2,
            B2=b.B2,
            C1=b.C1 + b.D1 @ Kc,
            D1=b.D1 @ Su,
            C2=b.C2,
            D2=Sy @ b.D2,
        )
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(b, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return b, pattern, X, U


def h2_optimum(A, B1, B2, C1, D1, C2, D2):
    """The standard H2 optimum with cross terms: scipy CAREs, LQG loop, one Lyapunov solve."""
    R1, S1, R2, S2 = D1.T @ D1, C1.T @ D1, D2 @ D2.T, B1 @ D2.T
    Xr = sla.solve_continuous_are(A, B2, C1.T @ C1, R1, s=S1)
    Yr = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, R2, s=S2)
    Fx = -np.linalg.solve(R1, B2.T @ Xr + S1.T)
    Lx = -np.linalg.solve(R2, C2 @ Yr + S2.T).T
    Acl = np.block([[A, B2 @ Fx], [-Lx @ C2, A + B2 @ Fx + Lx @ C2]])
    if np.linalg.eigvals(Acl).real.max() >= 0:
        return np.inf
    Bcl = np.vstack([B1, -Lx @ D2])
    Ccl = np.hstack([C1, D1 @ Fx])
    G = sla.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
    return float(np.trace(Ccl @ G @ Ccl.T))


def wp(plant, pattern, X, U, Y, V):
    """℘(Y, V) of Lemma 4: the H2 optimum of the augmented plant (37) in x_a = T χ_o."""
    T = np.eye(plant.n) - X @ Y  # (38)
    Ti = np.linalg.inv(T)
    Bo = T @ plant.B1 - X @ V @ plant.D2  # (38)
    Co = plant.C1 @ T - plant.D1 @ U @ Y  # (38)
    A_a = (plant.A - X @ pattern.Lam @ Y) @ Ti
    return h2_optimum(A_a, Bo, plant.B2, Co @ Ti, plant.D1, plant.C2 @ Ti, plant.D2)


#: Draws whose H2 Riccati solutions (cross terms included) are worse conditioned than this
#: are skipped: there (e.g. one input, one output, four unstable modes, H2 cost 1e9) the
#: LMI route's accuracy drops to 1e-4 (design/lmi.py, "Accuracy").
COND_MAX = 1e5


def riccati_conditioning(plant):
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    Xr = sla.solve_continuous_are(A, B2, C1.T @ C1, D1.T @ D1, s=C1.T @ D1)
    Yr = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, D2 @ D2.T, s=B1 @ D2.T)
    return max(np.linalg.cond(Xr), np.linalg.cond(Yr))


# ------------------------------------------------------------------------ cart–pendulum
@pytest.mark.parametrize("name", list(cp.TABLE_I))
def test_cart_pendulum_table_i_matches_theorem_2(name):
    """SPEC-NOTES §5: on the raw data Clarabel fails; preconditioned, all six patterns agree.

    Achieved: |γ_lmi − γ_ric| / γ_ric and lmi_gap ≤ 1.1e-7 on every pattern. Which
    patterns come out at 1e-7 rather than 1e-10 depends on rounding in the preconditioner
    (its two CAREs by scipy, SLICOT or the sign function move Clarabel's end point), so
    the assertions leave a factor 5.
    """
    plant, pattern = cp.linear_plant(), cp.pattern()
    X, U = cp.regulator_solution(name)
    ref = pg.design(plant, pattern, X=X, U=U)
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.cost == pytest.approx(ref.cost, rel=5e-7)
    assert res.details["lmi_objective"] == pytest.approx(ref.cost, rel=5e-7)
    assert res.details["lmi_gap"] <= 5e-7
    # an independent re-evaluation of the returned controller
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.cost == pytest.approx(res.cost, rel=1e-9)
    # Section V-B: the optimal target trajectory x = X e^{Λt} W w_o is unique
    obs = np.vstack([X @ np.linalg.matrix_power(pattern.Lam, k) for k in range(pattern.r)])
    scale = np.abs(obs @ ref.W).max(initial=1.0)
    assert np.allclose(obs @ res.W, obs @ ref.W, atol=1e-5 * scale)


# -------------------------------------------------------- random plants, Assumption 3
@SETTINGS
@example(seed=903750, n=2, nu=2, ny=2, kind="mixture", share=False)  # γ* = 0, β = 1e-10
@example(seed=212989277, n=4, nu=1, ny=1, kind="mixture", share=False)  # γ* = 1.75e-5 LQG
@example(seed=5566, n=4, nu=1, ny=1, kind="mixture", share=True)  # γ* = 0, β = 1.6e-8 LQG
@example(seed=3962, n=5, nu=1, ny=1, kind="mixture", share=False)  # β 2e-4 above γ
@example(seed=4988, n=2, nu=1, ny=1, kind="mixture", share=True)  # γ* = 0: needs δ = 1
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(KINDS),
    st.booleans(),
)
def test_random_plants_match_theorem_2(seed, n, nu, ny, kind, share):
    plant, pattern, X, U = problem(seed, n, nu, ny, kind, share=share)
    with warnings.catch_warnings():  # Theorem 2's own fragility warning: not under test
        warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
        ref = pg.design(plant, pattern, X=X, U=U)
    assume(well_conditioned(ref, margin=0.05) and riccati_conditioning(plant) < COND_MAX)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pg.errors.ConditioningWarning)
        res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.method == "lmi" and res.verification == "full"
    assert res.residuals["dual_regulator"] <= 1e-9
    assert_honest(res, ref.cost, caught)
    boundary = (
        np.linalg.cond(np.eye(n) - X @ ref.Y) > 1e6 or ref.cost < 1e-4 * ref.details["cost_h2"]
    )
    if not boundary:  # away from the boundary of (45): Theorem 2's cost to 1e-5
        assert res.cost == pytest.approx(ref.cost, rel=1e-5)
        # β itself can be off (seed 3962: γ_LQG = 3e8, β 2e-4 above a cost within 7e-8
        # of γ*): then the route says so (lmi_bound_ok = 0, a warning); else it is tight
        assert res.details["lmi_gap"] <= 1e-5 or not res.details["lmi_bound_ok"]
        # Lemma 5: the LMI's 𝒫̄ = Q⁻¹ bounds the LQR Riccati solution 𝒫 from above
        assert np.linalg.eigvalsh(res.P - ref.P).min() >= -1e-5 * np.linalg.norm(ref.P)


def assert_honest(res, optimum, caught=(), *, lqg=None):
    """The verified cost is attained and not below the optimum, and the reported lmi_gap
    bounds its distance to the optimum up to 1e-6 of the unit lmi_scale and the absolute
    accuracy of the LMI optimum β, 1e-7 γ_LQG (Clarabel stops at 1e-9 in the scaling where
    γ_LQG is 1; measured worst: β = 1.6e-8 γ_LQG at γ* = 0, seed 5566 below; this matters
    only where γ* ≈ 0); a design more than 1e-6 from β came with a ConditioningWarning."""
    s, gap = res.details["lmi_scale"], res.details["lmi_gap"]
    slack = 1e-6 * s + 1e-7 * (res.details["cost_h2"] if lqg is None else lqg)
    tc = pg.transient_cost(res.plant, res.pattern, res.controller, X=res.X)
    assert tc.admissible, tc.reason
    assert tc.cost == pytest.approx(res.cost, rel=1e-9, abs=1e-12 * s)
    assert res.cost >= optimum - slack - 1e-9 * abs(optimum)  # no controller beats γ*
    assert res.cost - optimum <= gap * s + slack
    warned = any(issubclass(w.category, pg.errors.ConditioningWarning) for w in caught)
    assert warned == (gap > lmi_module.WARN_RTOL)


# ------------------------------------------------------ random plants, no Assumption 3
def _factor(M):
    w, E = np.linalg.eigh((M + M.T) / 2)
    return E * np.sqrt(np.maximum(w, 0.0))[None, :]


def theorem2_cross(plant, pattern, X, U):
    """γ* by Theorem 2 with cross terms (SPEC-NOTES §7), for a regular plant.

    With R_u = D1ᵀD1, R_y = D2D2ᵀ: 𝒫 from Aᵀ𝒫 + 𝒫A − (𝒫B2 + C1ᵀD1)R_u⁻¹(B2ᵀ𝒫 + D1ᵀC1) +
    C1ᵀC1 = 0, 𝒦 = −R_u⁻¹(B2ᵀ𝒫 + D1ᵀC1), 𝒬 from the dual equation with B1D2ᵀ, and
    ϱ(Y, V) = tr(𝒫B_oB_oᵀ) + tr(𝒬K_oᵀR_uK_o) with B_o = TB1 − XVD2, K_o = 𝒦T + UY, T = I − XY
    (rescaling u by R_u^½ and y by R_y^½ reduces this to §7's D1ᵀD1 = I, D2D2ᵀ = I).
    ϱ is a convex quadratic in the coordinates c of (Y, V) in a basis of (25); its minimum
    is a linear least-squares problem. Returns (ϱ*, Y*, V*). No LMI, no cvxpy.
    """
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    Ru, Ry = D1.T @ D1, D2 @ D2.T
    Pc = sla.solve_continuous_are(A, B2, C1.T @ C1, Ru, s=C1.T @ D1)
    Qk = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, Ry, s=B1 @ D2.T)
    Kc = -np.linalg.solve(Ru, B2.T @ Pc + D1.T @ C1)
    Fp, Fq, Rh = _factor(Pc), _factor(Qk), _factor(Ru).T
    dual_set = pg.solve_dual_regulator(plant, pattern)

    def residual(Y, V, T):  # the vector whose squared norm is ϱ, affine in (Y, V)
        Bo = T @ B1 - X @ V @ D2
        Ko = Kc @ T + U @ Y
        return np.concatenate([(Fp.T @ Bo).ravel(), (Rh @ Ko @ Fq).ravel()])

    r, n = pattern.r, plant.n
    zero_Y, zero_V = np.zeros((r, n)), np.zeros((r, plant.n_y))
    b0 = residual(zero_Y, zero_V, np.eye(n))
    G = np.column_stack(
        [
            residual(Yk, Vk, -X @ Yk)
            for Yk, Vk in zip(dual_set.Y_basis, dual_set.V_basis, strict=True)
        ]
        or [np.zeros_like(b0)]
    )
    c = np.linalg.lstsq(G, -b0, rcond=None)[0]
    res = b0 + G @ c
    c = c[: dual_set.dimension]
    Y = np.tensordot(c, dual_set.Y_basis, 1) if dual_set.dimension else zero_Y
    V = np.tensordot(c, dual_set.V_basis, 1) if dual_set.dimension else zero_V
    return float(res @ res), Y, V


def general_problem(seed, n, nu, ny, kind):
    """A random regular plant without Assumption 3: dense random D1 (full column rank,
    D1ᵀD1 ≠ I, D1ᵀC1 ≠ 0) and D2 (full row rank, B1D2ᵀ ≠ 0)."""
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    nw, nz = n // 2 + ny, n // 2 + nu
    plant = pg.GeneralizedPlant(
        A=rng.standard_normal((n, n)),
        B1=rng.standard_normal((n, nw)),
        B2=rng.standard_normal((n, nu)),
        C1=rng.standard_normal((nz, n)),
        D1=rng.standard_normal((nz, nu)),
        C2=rng.standard_normal((ny, n)),
        D2=rng.standard_normal((ny, nw)),
    )
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


def test_theorem2_cross_is_theorem_2_under_assumption_3():
    """The reference is right where Theorem 2 applies (so it can be trusted without it)."""
    for seed in range(3):
        plant, pattern, X, U = problem(seed, 4, 2, 1, "mixture")
        assert theorem2_cross(plant, pattern, X, U)[0] == pytest.approx(
            pg.design(plant, pattern, X=X, U=U).cost, rel=1e-9
        )


@lmi_settings(8)
@example(seed=1, n=3, nu=1, ny=1, kind="oscillation", dense=False)  # also used below
@example(seed=212, n=4, nu=1, ny=2, kind="oscillation", dense=True)
@example(seed=9959331, n=5, nu=1, ny=2, kind="jordan", dense=False)  # 4e-6 until whitening
@example(seed=631384339, n=4, nu=2, ny=2, kind="jordan", dense=True)  # (46) 3.5e-6 off
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(KINDS),
    st.booleans(),
)
def test_plants_without_assumption_3_are_optimal(seed, n, nu, ny, kind, dense):
    make = general_problem if dense else lambda *a: problem(*a, cross=True)
    plant, pattern, X, U = make(seed, n, nu, ny, kind)
    assume(riccati_conditioning(plant) < COND_MAX)
    failing = {c.label for c in plant.assumptions(X).failures()}
    assert {"3(iii)", "3(iv)"} <= failing  # the test is about such plants
    optimum, Y_opt, _ = theorem2_cross(plant, pattern, X, U)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pg.errors.ConditioningWarning)
        res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert_honest(res, optimum, caught)
    try:  # the Riccati route takes regular plants with cross terms on main (normalize.py)
        riccati = pg.design(plant, pattern, X=X, U=U, method="riccati").cost
    except pg.OrthogonalityError:  # … and refused them before
        riccati = None
    if riccati is not None:
        assert riccati == pytest.approx(optimum, rel=1e-6)  # the reference, independently
    if np.linalg.cond(np.eye(n) - X @ Y_opt) < 1e6 and optimum > 1e-4 * res.details["cost_h2"]:
        assert res.cost == pytest.approx(optimum, rel=1e-6)
        # Lemma 4: at the LMI's (Y, V) the H2 optimum of the augmented plant (37) is its cost
        assert wp(plant, pattern, X, U, res.Y, res.V) == pytest.approx(res.cost, rel=1e-6)


def _observer_theta(plant, pattern, X, rng):
    """A random stabilizing Θ for the augmented plant (A, [B2, −X], C2): an observer."""
    n = plant.n
    Bx = np.hstack([plant.B2, -X])
    Mq = rng.standard_normal((n, n))
    Mf = rng.standard_normal((n, n))
    Kx = care(plant.A, Bx, Mq @ Mq.T + 0.1 * np.eye(n)).K
    Fx = care(plant.A.T, plant.C2.T, Mf @ Mf.T + 0.1 * np.eye(n)).K.T
    A_th = plant.A + Bx @ Kx + Fx @ plant.C2
    nu = plant.n_u
    return (
        A_th,
        -Fx,
        Kx[:nu],
        np.zeros((nu, plant.n_y)),
        Kx[nu:],
        np.zeros((pattern.r, plant.n_y)),
    )


@lmi_settings(6)
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 4),
    st.sampled_from(KINDS),
    st.integers(0, 2**31 - 1),
)
def test_no_random_admissible_controller_beats_the_lmi(seed, n, kind, cseed):
    plant, pattern, X, U = problem(seed, n, 1, 1, kind, cross=True)
    assume(pattern.r < n and riccati_conditioning(plant) < COND_MAX)
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    rng = np.random.default_rng(cseed)
    for _ in range(5):
        theta = _observer_theta(plant, pattern, X, rng)
        tc = pg.transient_cost(
            plant, pattern, controller_10(theta, plant.C2, pattern.Lam, X, U), X=X
        )
        assert tc.admissible, tc.reason  # Lemma 2: any stabilizing Θ gives an admissible (10)
        assert tc.cost >= res.cost * (1 - 1e-9)


def test_local_perturbations_of_theta_do_not_lower_the_cost():
    """The returned controller is (10); small random changes of its Θ cost more."""
    plant, pattern, X, U = problem(3, 3, 1, 1, "oscillation", cross=True)
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    n = plant.n
    Ak, Bk, Ck, Dk = (
        np.asarray(M)
        for M in (res.controller.A, res.controller.B, res.controller.C, res.controller.D)
    )
    theta = (Ak[:n, :n], Bk[:n], Ck[:, :n], Dk, Ak[n:, :n], Bk[n:])  # invert (10)
    rebuilt = controller_10(theta, plant.C2, pattern.Lam, X, U)
    for M, M0 in zip(rebuilt, (Ak, Bk, Ck, Dk), strict=True):  # the controller is of form (10)
        assert np.allclose(M, M0, rtol=1e-10, atol=1e-10 * np.abs(M0).max(initial=1.0))
    rng = np.random.default_rng(0)
    for eps in (1e-4, 1e-3, 1e-2):
        for _ in range(4):
            pert = tuple(
                M if k == 3 else M + eps * np.abs(M).max(initial=1.0) * rng.standard_normal(M.shape)
                for k, M in enumerate(theta)
            )  # D_θ1 stays 0: a direct term D1 D_θ1 D2 would make the cost infinite
            tc = pg.transient_cost(plant, pattern, controller_10(pert, plant.C2, pattern.Lam, X, U))
            if tc.cost is not None:  # a large perturbation may destabilize Θ
                assert tc.cost >= res.cost * (1 - 1e-8)


def test_printed_J_of_46_fails_when_D1tD1_is_not_identity():
    """lmi_controller's docstring: (46)'s J needs D1ᵀD1 K where the paper prints K."""
    import cvxpy

    from patterngen.design.lmi_controller import Reconstruction, theta_40

    plant, pattern, X, U = problem(1, 3, 1, 1, "oscillation", cross=True)
    cands = lmi_module._two_passes(lmi_candidates.Run(cvxpy, plant, pattern, X, U, {}))
    best = min(cands, key=lambda c: abs(c["cost"] - c["objective"]))
    sol, phi, scaling = best["sol"], best["phi"], best["scaling"]
    d = scaling.apply(plant, X, U)
    T = np.eye(plant.n) - d.X @ sol["Y"]
    Ti = np.linalg.inv(T)
    R = Ti.T @ sol["P"] @ Ti - phi.Pbar
    extra = phi.C_phi.T @ (np.eye(plant.n_u) - d.D1.T @ d.D1) @ phi.K  # J_printed − J
    assert np.linalg.norm(d.D1.T @ d.D1 - np.eye(plant.n_u)) > 0.1
    printed = Reconstruction(
        phi.A_phi + np.linalg.solve(R, extra),
        phi.B_phi,
        phi.C_phi,
        phi.D_phi,
        phi.K,
        phi.Pbar,
        0.0,
        0.0,
        0.0,
    )
    costs = []
    for p in (phi, printed):
        th = theta_40(p, d.B2, d.C2, pattern.Lam, d.X, d.U, sol["Y"], sol["V"], sol["Y"])
        ctrl = scaling.controller(*controller_10(th, d.C2, pattern.Lam, d.X, d.U), plant.n)
        costs.append(pg.transient_cost(plant, pattern, ctrl, X=X).cost)
    assert costs[0] == pytest.approx(best["objective"], rel=1e-7)
    assert costs[1] is None or abs(costs[1] - best["objective"]) > 1e-3 * best["objective"]


# ------------------------------------------------------------------------ bad input
def test_rank_deficient_D1_and_D2_are_designed(double_integrator):
    """Singular plants are no longer refused (tests/test_lmi_singular.py for accuracy)."""
    plant, pattern, X, U = double_integrator
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    for bad in ({"D1": np.zeros((2, 1))}, {"D2": np.zeros((1, 2))}):
        singular = pg.GeneralizedPlant(**{**kw, **bad})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
            res = pg.design(singular, pattern, X=X, U=U, method="lmi")
        tc = pg.transient_cost(singular, pattern, res.controller, X=X)
        assert tc.admissible and tc.cost == pytest.approx(res.cost, rel=1e-9)
        # cheaper than with the penalty (D1) or the noise (D2) that was removed
        assert res.cost <= 2 * np.sqrt(2) * (1 + 1e-9)


def test_unstabilizable_plant_is_refused(double_integrator):
    plant = double_integrator[0]
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    bad = pg.GeneralizedPlant(**{**kw, "A": np.eye(2), "B2": [[1.0], [0.0]]})
    with pytest.raises(pg.StabilizabilityError, match=r"\(A, B2\)"):
        pg.design(
            bad, pg.TargetPattern([[0.0]]), X=np.zeros((2, 1)), U=np.zeros((1, 1)), method="lmi"
        )


def test_missing_cvxpy_names_the_extra(double_integrator, monkeypatch):
    monkeypatch.setitem(sys.modules, "cvxpy", None)  # import cvxpy → ImportError
    with pytest.raises(pg.errors.MissingDependencyError, match=r"pip install 'patterngen\[lmi\]'"):
        pg.design(*double_integrator, method="lmi")


def test_solver_status_is_checked(double_integrator, monkeypatch):
    monkeypatch.setattr(lmi_sdp, "MAX_ITER", 2)  # Clarabel stops at its iteration limit
    with pytest.raises(pg.errors.SolverError, match=r"status") as info:
        pg.design(*double_integrator, method="lmi")
    assert isinstance(info.value, np.linalg.LinAlgError)


def test_optimum_on_the_boundary_det_T_is_backed_off():
    """γ* = 0 with r > n: the infimum needs det(I − XY) → 0 (Lemma 3) and is not attained.

    The route used to refuse (VerificationError). Now it backs off (lmi_boundary): the
    returned controller is verified and costs at most β + δ·s, δ = lmi_backoff.
    """
    rng = np.random.default_rng(5)
    plant = random_plant(rng, 2, 1, 1, nwp=2, nzp=2)
    pattern = pg.TargetPattern(random_lam(rng, "double-oscillation"))
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    assert pg.design(plant, pattern, X=X, U=U).cost < 1e-12  # Theorem 2 attains 0 without T⁻¹
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pg.errors.ConditioningWarning)
        res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    d = res.details
    assert d["lmi_backoff"] in lmi_boundary.BACKOFFS
    assert d["lmi_objective"] == pytest.approx(0.0, abs=1e-9 * d["cost_h2"])
    assert 0.0 <= res.cost <= d["lmi_objective"] + d["lmi_backoff"] * d["lmi_scale"] * (1 + 1e-6)
    assert res.cost <= 1e-6 * d["cost_h2"]  # s = max(|β|, 1e-6 γ_LQG) at γ* = 0
    assert_honest(res, 0.0, caught)


def test_result_fields(double_integrator):
    plant, pattern, X, U = double_integrator
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.controller.state_labels == ["q[0]", "q[1]", "xi[0]"]
    assert res.controller.input_labels == ["y[0]"] and res.controller.output_labels == ["u[0]"]
    assert res.Q is None and res.F is None
    keys = {"lmi_gap", "lmi_objective", "lmi_margin", "cost_h2", "lmi_backoff", "lmi_scale"}
    assert keys <= set(res.details)
    assert res.details["lmi_backoff"] == 0.0 and res.details["lmi_regularization"] == 0.0
    assert res.cost == pytest.approx(2 * np.sqrt(2), rel=1e-7)
    # Appendix D: with Ỹ = Y the realization's generator gain is Ṽ = Y𝓕 − V of (48)
    ref = pg.design(plant, pattern, X=X, U=U)
    assert np.allclose(res.Vtilde, ref.Vtilde, rtol=1e-4, atol=1e-6)


def test_solver_options_reach_clarabel(double_integrator):
    res = pg.design(*double_integrator, method="lmi", solver_options={"max_threads": 1})
    assert res.cost == pytest.approx(2 * np.sqrt(2), rel=1e-7)
    with pytest.raises(ValueError, match="solver_options"):
        pg.design(*double_integrator, method="lmi", solver_options={"no_such_setting": 1})
