"""Theorem 1 (method="lmi") against independent computations.

Achieved accuracy (relative, verified cost of the returned controller):

* against Theorem 2 on the cart–pendulum (all six Table I patterns): ≤ 1.1e-7 (asserted: 5e-7);
* against Theorem 2 on random well-conditioned plants with n ≤ 5: median 2e-11, worst
  observed 2e-6 (asserted: 1e-5, the target of issue 4);
* on plants that violate Assumption 3 (no Theorem 2): the LMI's (Y, V) with the H2-optimal
  Φ of the augmented plant (37), computed by two cross-term Riccati equations, reproduce
  the cost to 1e-10 typically, 2e-6 at worst (asserted: 1e-5), and neither BFGS over the
  solution set of (25) nor random admissible controllers of the form (10) do better.

"Well-conditioned" excludes draws whose H2 Riccati solutions have condition numbers above
1e5 or transient poles within 0.05 of the imaginary axis: there Clarabel can stop at
"optimal" 1e-4..1e-3 above the optimum (a documented limitation of the route, design/lmi.py).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.optimize as so
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import random_lam, random_plant, well_conditioned
from patterngen.design import lmi as lmi_module
from patterngen.design import lmi_sdp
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


SETTINGS = lmi_settings(25)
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
    ref = pg.design(plant, pattern, X=X, U=U)
    assume(well_conditioned(ref, margin=0.05) and riccati_conditioning(plant) < COND_MAX)
    # not near the boundary det(I − XY) = 0 of (36), where (46) needs T⁻¹ (Lemma 3), and
    # not γ* ≪ the LQG cost (Λ nearly absorbs the plant, r = n), where the LMI optimum is
    # degenerate: at γ* = 1.75e-5 · LQG (seed 212989277, n = r = 4) Clarabel's objective
    # was 1 % off and the route refused with VerificationError, as documented in lmi.py
    assume(np.linalg.cond(np.eye(n) - X @ ref.Y) < 1e6)
    assume(ref.cost > 1e-4 * ref.details["cost_h2"])
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.method == "lmi" and res.verification == "full"
    assert res.cost == pytest.approx(ref.cost, rel=1e-5)
    assert res.details["lmi_gap"] <= 1e-5
    assert res.residuals["dual_regulator"] <= 1e-9
    # Lemma 5: the LMI's 𝒫̄ = Q⁻¹ bounds the LQR Riccati solution 𝒫 from above
    assert np.linalg.eigvalsh(res.P - ref.P).min() >= -1e-5 * np.linalg.norm(ref.P)


# ------------------------------------------------------ random plants, no Assumption 3
def _coordinates(dual_set, Y, V):
    """c with (Y, V) = Σ c_k (Y_k, V_k) (the basis is orthonormal)."""
    return np.tensordot(dual_set.Y_basis, Y, 2) + np.tensordot(dual_set.V_basis, V, 2)


@lmi_settings(15)
@given(
    st.integers(0, 2**31 - 1),
    st.integers(2, 4),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(KINDS),
)
def test_plants_without_assumption_3_are_optimal(seed, n, nu, ny, kind):
    plant, pattern, X, U = problem(seed, n, nu, ny, kind, cross=True)
    assume(pattern.r < n)  # r ≥ n: γ* = 0 on the boundary det(I − XY) = 0, see below
    assume(riccati_conditioning(plant) < COND_MAX)
    failing = {c.label for c in plant.assumptions(X).failures()}
    assert {"3(iii)", "3(iv)"} <= failing  # the test is about such plants
    with pytest.raises(pg.OrthogonalityError):
        pg.design(plant, pattern, X=X, U=U)  # Theorem 2 refuses them
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.admissible, tc.reason
    assert tc.cost == pytest.approx(res.details["lmi_objective"], rel=1e-5)
    # Lemma 4: with (Y, V) fixed the problem is a standard H2 problem for (37); its Riccati
    # optimum at the LMI's (Y, V) is the LMI's cost
    assert wp(plant, pattern, X, U, res.Y, res.V) == pytest.approx(res.cost, rel=1e-5)
    # ... and no (Y, V) of (25) does better: BFGS from (Y, V) = 0 and from the LMI's point
    dual_set = pg.solve_dual_regulator(plant, pattern)

    def f(c):
        Y = np.tensordot(c, dual_set.Y_basis, 1)
        V = np.tensordot(c, dual_set.V_basis, 1)
        try:
            return wp(plant, pattern, X, U, Y, V)
        except (np.linalg.LinAlgError, ValueError):
            return 1e300

    for c0 in (np.zeros(dual_set.dimension), _coordinates(dual_set, res.Y, res.V)):
        best = so.minimize(f, c0, method="BFGS", options={"gtol": 1e-9, "maxiter": 200}).fun
        assert best >= res.cost * (1 - 1e-5)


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


@lmi_settings(10)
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
    cands = lmi_module._two_passes(lmi_module._Run(cvxpy, plant, pattern, X, U, {}))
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
def test_rank_deficient_D1_and_D2_are_refused(double_integrator):
    plant, pattern, X, U = double_integrator
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    bad_d1 = pg.GeneralizedPlant(**{**kw, "D1": np.zeros((2, 1))})
    with pytest.raises(pg.errors.RankDeficiencyError, match=r"matrix D1 of full column rank"):
        pg.design(bad_d1, pattern, X=X, U=U, method="lmi")
    bad_d2 = pg.GeneralizedPlant(**{**kw, "D2": np.zeros((1, 2))})
    with pytest.raises(pg.errors.RankDeficiencyError, match=r"matrix D2 of full row rank"):
        pg.design(bad_d2, pattern, X=X, U=U, method="lmi")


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


def test_optimum_on_the_boundary_det_T_is_refused():
    """γ* = 0 with r > n: the infimum needs det(I − XY) → 0 (Lemma 3) and is not attained."""
    rng = np.random.default_rng(5)
    plant = random_plant(rng, 2, 1, 1, nwp=2, nzp=2)
    pattern = pg.TargetPattern(random_lam(rng, "double-oscillation"))
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    assert pg.design(plant, pattern, X=X, U=U).cost < 1e-12  # Theorem 2 attains 0 without T⁻¹
    with pytest.raises((pg.VerificationError, pg.errors.SolverError)):
        pg.design(plant, pattern, X=X, U=U, method="lmi")


def test_result_fields(double_integrator):
    plant, pattern, X, U = double_integrator
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.controller.state_labels == ["q[0]", "q[1]", "xi[0]"]
    assert res.controller.input_labels == ["y[0]"] and res.controller.output_labels == ["u[0]"]
    assert res.Q is None and res.F is None
    assert {"lmi_gap", "lmi_objective", "lmi_margin", "cost_h2"} <= set(res.details)
    assert res.cost == pytest.approx(2 * np.sqrt(2), rel=1e-7)
    # Appendix D: with Ỹ = Y the realization's generator gain is Ṽ = Y𝓕 − V of (48)
    ref = pg.design(plant, pattern, X=X, U=U)
    assert np.allclose(res.Vtilde, ref.Vtilde, rtol=1e-4, atol=1e-6)


def test_solver_options_reach_clarabel(double_integrator):
    res = pg.design(*double_integrator, method="lmi", solver_options={"max_threads": 1})
    assert res.cost == pytest.approx(2 * np.sqrt(2), rel=1e-7)
    with pytest.raises(ValueError, match="solver_options"):
        pg.design(*double_integrator, method="lmi", solver_options={"no_such_setting": 1})
