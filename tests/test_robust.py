"""Robust pattern generation (issue 19): checks that do not trust the derivation.

* the returned controller's closed loop, perturbed by ε·direction, measured at ε and ε/10:
  the pattern eigenvalues move at second order (semisimple Λ), first order for the nominal
  design (the Jordan-block orders ε^{1/2} → ε in their own test);
* the cost equals the minimum of the independent ``transient_cost`` of (48) (of (48d) with
  its direct term) over the constrained solution set built here without the library's
  algebra: (25) by a Kronecker null space, the invariance equations from numpy's
  eigenvectors of Λ, the minimum by fitting and solving the quadratic of measured costs;
* never below the nominal optimum; ``robust_to=[]`` bit for bit the nominal design; an
  infeasible request refused.

Spec, CLI, directions and Problem 1 are in tests/test_robust_io.py.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

import patterngen as pg
from conftest import random_lam, random_plant, riccati_conditioned, well_conditioned

SETTINGS = settings(
    settings.get_profile(settings._current_profile),
    max_examples=12,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


# ---------------------------------------------------------------- independent helpers
def measured_drift(res, d, eps) -> float:
    """max |λ_cl − λ| over the pattern eigenvalues, the plant moved by ε·d (controller fixed)."""
    P = res.plant
    Ak, Bk, Ck, Dk = (
        np.asarray(M, dtype=float)
        for M in (res.controller.A, res.controller.B, res.controller.C, res.controller.D)
    )
    A, B2, C2 = P.A + eps * d["A"], P.B2 + eps * d["B2"], P.C2 + eps * d["C2"]
    Acl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    w = np.linalg.eigvals(Acl)
    lam = res.pattern.eigenvalues()
    D = np.abs(w[:, None] - lam[None, :])
    i, j = linear_sum_assignment(D)
    return float(D[i, j].max())


def random_directions(rng, plant, k):
    """k random directions of the plant's size (‖δ‖ = ‖(A, B2, C2)‖)."""
    scale = np.sqrt(sum(np.linalg.norm(M) ** 2 for M in (plant.A, plant.B2, plant.C2)))
    out = []
    for _ in range(k):
        d = {
            "A": rng.standard_normal(plant.A.shape),
            "B2": rng.standard_normal(plant.B2.shape),
            "C2": rng.standard_normal(plant.C2.shape),
        }
        size = np.sqrt(sum(np.linalg.norm(M) ** 2 for M in d.values()))
        out.append({key: M * scale / size for key, M in d.items()})
    return out


def invariance_rows(Lam, X, U, d, r, n, ny):
    """Real rows on vec(Y, V) (row-major) of (W⁻¹ΔW)_block = 0 for every eigenvalue group
    of a diagonalizable Λ, Δ = YδAX + YδB2U + VδC2X (numpy's eig, not the library's)."""
    w, W = np.linalg.eig(Lam)
    Wi = np.linalg.inv(W)
    M, N = d["A"] @ X + d["B2"] @ U, d["C2"] @ X
    rows = []
    for a in range(r):
        for b in range(r):
            if abs(w[a] - w[b]) > 1e-6 * max(1.0, abs(w[a])):
                continue
            # (W⁻¹ΔW)_ab = Wi[a] (Y M + V N) W[:, b] = Σ_ij Y_ij (Wi[a,i] (M W[:,b])_j) + ...
            gy = np.outer(Wi[a], M @ W[:, b]).ravel()
            gv = np.outer(Wi[a], N @ W[:, b]).ravel()
            g = np.concatenate([gy, gv])
            rows += [g.real, g.imag]
    return np.array(rows)


def constrained_set(plant, pattern, X, U, dirs):
    """An orthonormal basis of {(Y, V): (25) and the invariance equations}, by Kronecker."""
    n, ny, r = plant.n, plant.n_y, pattern.r
    Lam, A, C2 = pattern.Lam, plant.A, plant.C2
    # vec_row(ΛY − YA − VC2) = (Λ⊗I − I⊗Aᵀ) vec Y − (I⊗C2ᵀ) vec V
    K = np.hstack([np.kron(Lam, np.eye(n)) - np.kron(np.eye(r), A.T), -np.kron(np.eye(r), C2.T)])
    rows = [K] + [invariance_rows(Lam, X, U, d, r, n, ny) for d in dirs]
    Z = sla.null_space(np.vstack(rows), rcond=1e-9)
    return [(z[: r * n].reshape(r, n), z[r * n :].reshape(r, ny)) for z in Z.T]


def controller(plant, pattern, X, U, K, F, Y, V, D=None):
    """(48) / (48d) written out here: Ṽ = Y𝓕 − V, u = 𝒦x̂ + (U − 𝒦X)ξ + D(y − C2x̂)."""
    A, B2, C2 = plant.A, plant.B2, plant.C2
    Vt = Y @ F - V
    N = U - K @ X
    D = np.zeros((plant.n_u, plant.n_y)) if D is None else D
    Ak = np.block([[A + B2 @ K + F @ C2 - B2 @ D @ C2, B2 @ N], [Vt @ C2, pattern.Lam]])
    Bk = np.vstack([-F + B2 @ D, -Vt])
    Ck = np.hstack([K - D @ C2, N])
    return Ak, Bk, Ck, D


def quadratic_minimum(f, k, h):
    """Minimize a function of k variables that is a quadratic (fit from 1 + 2k + k(k−1)/2
    evaluations at steps h, checked on two more points), exactly; returns (value, point)."""
    f0 = f(np.zeros(k))
    E = h * np.eye(k)
    fp = np.array([f(E[i]) for i in range(k)])
    fm = np.array([f(-E[i]) for i in range(k)])
    g = (fp - fm) / 2  # in units of the step
    H = np.diag((fp + fm) / 2 - f0)
    for i in range(k):
        for j in range(i + 1, k):
            H[i, j] = H[j, i] = (f(E[i] + E[j]) - f0 - g[i] - g[j] - H[i, i] - H[j, j]) / 2
    q = lambda x: f0 + g @ x + x @ H @ x  # noqa: E731  (x in units of the step)
    for x in (np.full(k, 0.5), np.linspace(-1, 1, k)):
        assert abs(f(h * x) - q(x)) <= 1e-7 * max(abs(f0), abs(q(x))), "not a quadratic"
    x = np.linalg.lstsq(2 * H, -g, rcond=1e-12)[0]
    return f(h * x), h * x


def independent_optimum(res, dirs):
    """min of transient_cost of (48) over the constrained set (with D in discrete time);
    the set is built here, the library's (Y, V) only sets the step of the fit."""
    plant, pattern, X, U = res.plant, res.pattern, np.asarray(res.X), np.asarray(res.U)
    basis = constrained_set(plant, pattern, X, U, dirs)
    K, F = np.asarray(res.K), np.asarray(res.F)
    nd = plant.n_u * plant.n_y if plant.discrete else 0
    h = 0.3 * max(
        np.linalg.norm(res.Y), np.linalg.norm(res.V), np.linalg.norm(res.controller.D), 1e-3
    )

    def cost(x):
        Y = sum(c * Yi for c, (Yi, _) in zip(x, basis, strict=False))
        V = sum(c * Vi for c, (_, Vi) in zip(x, basis, strict=False))
        D = None if not nd else x[len(basis) :].reshape(plant.n_u, plant.n_y)
        tc = pg.transient_cost(plant, pattern, controller(plant, pattern, X, U, K, F, Y, V, D), X=X)
        assert tc.cost is not None and np.isfinite(tc.cost), tc.reason
        return tc.cost

    # the library's (Y, V) lies in the set built here
    Z = np.array([np.concatenate([Yi.ravel(), Vi.ravel()]) for Yi, Vi in basis]).T
    yv = np.concatenate([np.ravel(res.Y), np.ravel(res.V)])
    assert np.linalg.norm(yv - Z @ (Z.T @ yv)) <= 1e-8 * np.linalg.norm(yv)
    return quadratic_minimum(cost, len(basis) + nd, h)


def problem(seed, kind, n, nu, ny, dt=0.0):
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind) if isinstance(kind, str) else kind
    plant = random_plant(rng, n, nu, ny)
    pattern = pg.TargetPattern(Lam)
    if dt:
        plant, pattern = pg.c2d(plant, pattern, dt)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return rng, plant, pattern, X, U


def design_pair(plant, pattern, X, U, dirs, **kw):
    """(nominal, robust), both verified in full; draws the library flags fragile skipped."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.errors.ConditioningWarning)
        try:
            nom = pg.design(plant, pattern, X=X, U=U, verify="full")
            rob = pg.design(plant, pattern, X=X, U=U, robust_to=dirs, verify="full", **kw)
        except pg.errors.ConditioningWarning:
            assume(False)
    return nom, rob


# ---------------------------------------------------------------------- the orders
@SETTINGS
@given(
    seed=st.integers(0, 2**31 - 1),
    kind=st.sampled_from(["oscillation", "double-oscillation", "constant"]),
    dt=st.sampled_from([0.0, 0.1]),
)
def test_second_order_drift_measured(seed, kind, dt):
    """Semisimple Λ: drift(ε)/drift(ε/10) ≈ 100 robust, ≈ 10 nominal; the report's
    first-order drift of the nominal design matches the measured one."""
    rng, plant, pattern, X, U = problem(seed, kind, 5, 2, 3, dt)
    assume(riccati_conditioned(plant, 1e5))
    dirs = random_directions(rng, plant, 2)
    nom, rob = design_pair(plant, pattern, X, U, dirs)
    assume(well_conditioned(nom, 5e-2) and well_conditioned(rob, 5e-2))
    rep = rob.robustness
    for k, d in enumerate(dirs):
        slope = rep.nominal[k].largest  # the report's first-order drift of the nominal modes
        eps = first_order_regime(lambda e, d=d: measured_drift(nom, d, e), slope)
        n1, n2 = measured_drift(nom, d, eps), measured_drift(nom, d, eps / 10)
        assert 7 < n1 / n2 < 14  # first order
        assert_second_order(lambda e, d=d: measured_drift(rob, d, e), eps)
        assert rep.robust[k].drift <= 1e-8 * rep.nominal[k].drift


def assert_second_order(drift, eps):
    """drift(ε)/drift(ε/10) > 50 (≈ 100 for O(ε²)) at ε or a smaller decade: a first-order
    drift gives ≈ 10 at every ε and fails; one decade may show ≈ 10 by an accidental
    cancellation of the ε² and ε³ terms (seen: drift 2.7e-10, 2.8e-11, 3.1e-13 at
    ε = 1e-3, 1e-4, 1e-5), the next does not. Below rounding the draw is skipped."""
    floor = drift(0.0)
    while eps >= 1e-9:
        a, b = drift(eps), drift(eps / 10)
        assume(b > 100 * floor)  # a second-order drift below rounding cannot be measured
        if a / b > 50:
            return
        eps /= 10
    raise AssertionError(f"the drift is not of second order (ratio {a / b:.3g} at ε = {eps:.0e})")


def first_order_regime(drift, slope, *, rtol=0.1):
    """The largest ε = 10⁻ᵏ ≤ 1e-3 at which drift(ε) = slope·ε to ``rtol``: it exists as
    ε → 0 exactly when ``slope`` is the true first-order coefficient (a wrong slope fails
    here), unless rounding is reached first (then the draw is skipped)."""
    floor = drift(0.0)
    eps = 1e-3
    while abs(drift(eps) - slope * eps) > rtol * slope * eps:
        eps /= 10
        assume(slope * eps > 1e4 * floor)
    return eps


def two_oscillators(seed):
    w = float(np.random.default_rng(seed).uniform(0.5, 2.0))
    osc = np.array([[0.0, w], [-w, 0.0]])
    return sla.block_diag(osc, osc)


@pytest.mark.parametrize(
    "Lam", [two_oscillators(3), np.zeros((2, 2))], ids=["2 oscillators", "0 (r=2)"]
)
@pytest.mark.parametrize("dt", [0.0, 0.1])
def test_repeated_semisimple_second_order(Lam, dt):
    """Repeated semisimple eigenvalues: the block conditions give O(ε²) (the char-poly
    conditions alone would allow an O(ε) splitting, SPEC-NOTES §10)."""
    rng, plant, pattern, X, U = problem(11, Lam, 5, 2, 3, dt)
    (d,) = random_directions(rng, plant, 1)
    nom, rob = design_pair(plant, pattern, X, U, [d])
    eps = 1e-3
    assert measured_drift(nom, d, eps) / measured_drift(nom, d, eps / 10) < 14
    assert measured_drift(rob, d, eps) / measured_drift(rob, d, eps / 10) > 50
    # the full 2×2 block of the double eigenvalue: 4 complex (2 oscillators) or 4 real (0)
    assert rob.robustness.constraints == (8 if Lam.any() else 4)


@pytest.mark.parametrize("dt", [0.0, 0.1])
def test_jordan_block_order(dt):
    """A ramp (Jordan block of size 2): nominal ε^{1/2}, robust ε (= ε^{2/m})."""
    rng, plant, pattern, X, U = problem(5, "jordan", 5, 2, 3, dt)
    (d,) = random_directions(rng, plant, 1)
    nom, rob = design_pair(plant, pattern, X, U, [d])
    eps = 1e-4
    n1, n2 = measured_drift(nom, d, eps), measured_drift(nom, d, eps / 100)
    r1, r2 = measured_drift(rob, d, eps), measured_drift(rob, d, eps / 100)
    assert 6 < n1 / n2 < 16  # ε^{1/2}: a factor 10 per factor 100
    assert 60 < r1 / r2 < 160  # ε: a factor 100
    assert rob.robustness.order.tolist() == [[0.5, 1.0], [0.5, 1.0]]


# --------------------------------------------------- the cost, independently
@settings(SETTINGS, max_examples=8)
@given(
    seed=st.integers(0, 2**31 - 1),
    kind=st.sampled_from(["oscillation", "double-oscillation"]),
    dt=st.sampled_from([0.0, 0.1]),
    k=st.integers(1, 2),
)
def test_cost_is_the_independent_constrained_minimum(seed, kind, dt, k):
    rng, plant, pattern, X, U = problem(seed, kind, 4, 2, 3, dt)
    assume(riccati_conditioned(plant, 1e5))
    dirs = random_directions(rng, plant, k)
    nom, rob = design_pair(plant, pattern, X, U, dirs)
    assume(well_conditioned(rob, 5e-2))
    best, _ = independent_optimum(rob, dirs)
    tol = 1e-6 * rob.cost
    assert abs(best - rob.cost) <= tol  # no feasible controller (48) does better, nor worse
    assert rob.cost >= nom.cost * (1 - 1e-9)  # never below the nominal optimum
    tc = pg.transient_cost(rob.plant, rob.pattern, rob.controller, X=rob.X)
    assert abs(tc.cost - rob.cost) <= max(rob.accuracy, 1e-9) * rob.cost
    assert rob.residuals["optimality"] <= 1e-8


# ------------------------------------------------------------ nominal, refusals
@pytest.mark.parametrize("dt", [0.0, 0.1])
@pytest.mark.parametrize("empty", [[], ()])
def test_empty_robust_to_is_the_nominal_design_bit_for_bit(dt, empty):
    _, plant, pattern, X, U = problem(2, "oscillation", 4, 2, 2, dt)
    a = pg.design(plant, pattern, X=X, U=U)
    b = pg.design(plant, pattern, X=X, U=U, robust_to=empty)
    assert b.robustness is None and a.cost == b.cost
    for name in ("X", "U", "Y", "V", "Vtilde", "W", "closed_loop_poles"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    for name in ("A", "B", "C", "D"):
        assert np.array_equal(getattr(a.controller, name), getattr(b.controller, name))
    assert a.residuals == b.residuals and a.accuracy == b.accuracy


@pytest.mark.parametrize("dt", [0.0, 0.1])
def test_infeasible_request_refused(dt):
    """n_y = 1 and an oscillation: r·n_y = 2 free parameters, one generic direction imposes
    2 independent equations: only (Y, V) = (0, 0) is left."""
    rng, plant, pattern, X, U = problem(4, "oscillation", 4, 1, 1, dt)
    dirs = random_directions(rng, plant, 1)
    with pytest.raises(pg.PatterngenError, match=r"2 independent .* 2 free parameters") as e:
        pg.design(plant, pattern, X=X, U=U, robust_to=dirs)
    assert isinstance(e.value, pg.RobustnessError) and "robust_weight" in str(e.value)
    res = pg.design(plant, pattern, X=X, U=U, robust_to=dirs, robust_weight=1.0)  # a trade-off
    assert res.robustness.weight == 1.0


def test_other_routes_do_not_take_robust_to():
    _, plant, pattern, X, U = problem(2, "oscillation", 4, 2, 2)
    d = {"A": np.eye(4)}
    for method in ("lmi", "state-feedback"):
        with pytest.raises(ValueError, match="does not take robust_to"):
            pg.design(plant, pattern, X=X, U=U, method=method, robust_to=[d])
    with pytest.raises(ValueError, match="does not take robust_to"):
        pg.baseline(plant, pattern, X=X, U=U, robust_to=[d])


# ----------------------------------------------------------------- trade-off
def test_weight_interpolates_nominal_and_constrained():
    rng, plant, pattern, X, U = problem(7, "double-oscillation", 5, 2, 3)
    dirs = random_directions(rng, plant, 1)
    nom, rob = design_pair(plant, pattern, X, U, dirs)
    zero = pg.design(plant, pattern, X=X, U=U, robust_to=dirs, robust_weight=0.0)
    assert abs(zero.cost - nom.cost) <= 1e-9 * nom.cost
    curve = pg.robust_tradeoff(plant, pattern, dirs, X=X, U=U)
    assert np.isinf(curve.weights[-1]) and abs(curve.cost[-1] - rob.cost) <= 1e-9 * rob.cost
    assert np.all(np.diff(curve.cost) >= -1e-9 * rob.cost)  # cost rises with μ
    assert np.all(np.diff(curve.drift) <= 1e-9 * curve.drift[0])  # drift falls
    assert curve.cost[0] >= nom.cost * (1 - 1e-9) and curve.cost[-2] <= rob.cost * (1 + 1e-9)


@settings(SETTINGS, max_examples=6)
@given(seed=st.integers(0, 2**31 - 1), dt=st.sampled_from([0.0, 0.1]))
def test_first_order_formula_for_any_admissible_controller(seed, dt):
    """Λ(ε) = Λ + εΔ + O(ε²), Δ = YδAX + YδB2U + VδC2X, for (48) at a random (Y, V) of
    (25) (not the optimum) and, in discrete time, a random direct term: the measured
    eigenvalues minus those of Λ + εΔ shrink as ε² (a factor 100 per factor 10)."""
    rng, plant, pattern, X, U = problem(seed, "double-oscillation", 4, 2, 2, dt)
    assume(riccati_conditioned(plant, 1e5))
    nom = pg.design(plant, pattern, X=X, U=U)
    sol = pg.solve_dual_regulator(plant, pattern)
    c = rng.standard_normal(sol.dimension)
    Y, V = np.tensordot(c, sol.Y_basis, 1), np.tensordot(c, sol.V_basis, 1)
    D = 0.3 * rng.standard_normal((plant.n_u, plant.n_y)) if dt else None
    K, F = np.asarray(nom.K), np.asarray(nom.F)
    Ak, Bk, Ck, Dk = controller(plant, pattern, X, U, K, F, Y, V, D)
    assert pg.check_admissible(plant, pattern, (Ak, Bk, Ck, Dk), X=X).admissible
    (d,) = random_directions(rng, plant, 1)
    Delta = Y @ d["A"] @ X + Y @ d["B2"] @ U + V @ d["C2"] @ X

    def error(eps):
        A, B2, C2 = plant.A + eps * d["A"], plant.B2 + eps * d["B2"], plant.C2 + eps * d["C2"]
        w = np.linalg.eigvals(np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]]))
        pred = np.linalg.eigvals(pattern.Lam + eps * Delta)
        M = np.abs(w[:, None] - pred[None, :])
        i, j = linear_sum_assignment(M)
        lam = pattern.eigenvalues()
        P = np.abs(pred[:, None] - lam[None, :])
        k, m = linear_sum_assignment(P)
        return float(M[i, j].max()), float(P[k, m].max())  # error, first-order drift

    eps, floor = 1e-3, error(0.0)[0]
    while error(eps)[0] > 0.1 * error(eps)[1]:  # first order dominates as ε → 0 …
        eps /= 10
        assume(error(eps)[1] > 1e4 * floor)
    (e1, _), (e2, _) = error(eps), error(eps / 10)
    assume(e2 > 100 * floor)
    assert e1 / e2 > 50  # … and the error of Λ + εΔ is O(ε²)
