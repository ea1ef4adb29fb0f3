"""The pieces of the LMI route that handle the boundary of (45) and singular plants.

Kernels (lmi_sdp, lmi_boundary) against their defining properties, the split form of (45)
against the full one, and the route's decisions: an "optimal_inaccurate" answer that
verifies is returned, a design more than 1e-6 from the LMI optimum is returned with a
ConditioningWarning that gives the number, and a design that does not verify is refused.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import patterngen as pg
from patterngen.design import lmi as lmi_module
from patterngen.design.lmi import candidates as lmi_candidates
from patterngen.design.lmi import sdp as lmi_sdp
from patterngen.design.lmi.boundary import BACKOFFS, polar_direction
from patterngen.design.lmi.scaling import h2_preconditioner
from patterngen.design.lmi.sdp import direct_term_basis, lift, solve_theorem1
from test_lmi import general_problem, lmi_settings, theorem2_cross

cvxpy = pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")
pytestmark = pytest.mark.lmi

FAST = lmi_settings(40)  # pure numpy: no conic solve


def _rank_deficient(rng, rows, cols, rank):
    return rng.standard_normal((rows, rank)) @ rng.standard_normal((rank, cols))


# ------------------------------------------------------------------------ kernels
@FAST
@given(
    st.integers(0, 2**31 - 1),
    st.integers(1, 3),
    st.integers(1, 3),
    st.integers(0, 3),
    st.integers(0, 3),
)
def test_direct_term_basis_is_the_whole_space_D1_L_D2_eq_0(seed, nu, ny, r1, r2):
    rng = np.random.default_rng(seed)
    r1, r2 = min(r1, nu), min(r2, ny)
    D1 = _rank_deficient(rng, nu + 2, nu, r1)
    D2 = _rank_deficient(rng, ny, ny + 2, r2)
    B = direct_term_basis(D1, D2)
    assert B.shape == (nu * ny - r1 * r2, nu, ny)
    flat = B.reshape(B.shape[0], nu * ny)
    assert np.allclose(flat @ flat.T, np.eye(B.shape[0]), atol=1e-12)  # orthonormal
    for L in B:
        assert np.linalg.norm(D1 @ L @ D2) <= 1e-12 * max(
            1.0, np.linalg.norm(D1) * np.linalg.norm(D2)
        )
    # complete: the projection of a random L onto {D1 L D2 = 0} lies in the span
    K = np.kron(D1, D2.T)  # row-major vec(D1 L D2) = (D1 ⊗ D2ᵀ) vec L
    _, s, Vt = np.linalg.svd(K)
    null = Vt[int(np.sum(s > 1e-10 * max(s[0], 1.0))) :]
    L = null.T @ rng.standard_normal(null.shape[0])
    assert np.allclose(flat.T @ (flat @ L), L, atol=1e-10)


@FAST
@given(st.integers(0, 2**31 - 1), st.integers(2, 6), st.integers(1, 3))
def test_lift_makes_the_inequality_strict(seed, m, k):
    """Finsler: Ψ ≺ 0 on ker Nᵀ ⇒ Ψ − ρNNᵀ ≺ 0 for the ρ that lift returns."""
    rng = np.random.default_rng(seed)
    k = min(k, m - 1)
    N = rng.standard_normal((m, k))
    W = np.linalg.svd(N)[0][:, k:]  # ker Nᵀ
    G = rng.standard_normal((m, m))
    Psi = -W @ (np.eye(m - k) + np.diag(rng.uniform(0, 5, m - k))) @ W.T + 10 * (G + G.T)
    Psi = Psi - W @ (W.T @ Psi @ W + np.eye(m - k)) @ W.T  # now Wᵀ Ψ W = −I
    rho = lift(Psi, N)
    assert np.linalg.eigvalsh(Psi - rho * N @ N.T)[-1] < 0
    with pytest.raises(np.linalg.LinAlgError):
        lift(-Psi + 2 * W @ W.T, N)  # positive on ker Nᵀ: no ρ exists


@FAST
@given(st.integers(0, 2**31 - 1), st.integers(1, 5), st.floats(1e-8, 1.0))
def test_polar_direction_bounds_sigma_min(seed, n, sigma):
    """He(Ω T_σ) = 2|T_σ| ⪰ 2σ_min(T_σ)I for T_σ = (1 − σ)T* + σI (lmi_boundary)."""
    rng = np.random.default_rng(seed)
    T = _rank_deficient(rng, n, n, n - 1) if n > 1 else np.zeros((1, 1))  # a singular T*
    Om = polar_direction(T, sigma)
    Ts = (1 - sigma) * T + sigma * np.eye(n)
    assert np.allclose(Om @ Om.T, np.eye(n), atol=1e-12)
    He = Om @ Ts + (Om @ Ts).T
    smin = np.linalg.svd(Ts, compute_uv=False)[-1]
    assert np.linalg.eigvalsh(He)[0] >= 2 * smin * (1 - 1e-9) - 1e-12


# ------------------------------------------------------------------------ the split form
@pytest.mark.parametrize("seed", [0, 1])
def test_split_form_has_the_optimum_of_the_full_form(seed):
    """On a regular plant the split form ((58), M eliminated) is the same problem."""
    plant, pattern, X, U = general_problem(seed, 3, 1, 2, "oscillation")
    scaling = h2_preconditioner(plant)
    d = scaling.apply(plant, X, U)
    full = solve_theorem1(cvxpy, d, pattern, 1e-9, False, split=False)
    split = solve_theorem1(cvxpy, d, pattern, 1e-9, False, split=True)
    optimum = theorem2_cross(plant, pattern, X, U)[0] * scaling.cw**2
    assert full["value"] == pytest.approx(optimum, rel=1e-7)
    assert split["value"] == pytest.approx(optimum, rel=1e-7)


# ------------------------------------------------------------------------ decisions
def test_optimal_inaccurate_is_returned_when_it_verifies(monkeypatch):
    """Clarabel's "optimal_inaccurate" is reconstructed and checked, not refused."""
    plant, pattern, X, U = general_problem(1, 3, 1, 1, "oscillation")
    exact = pg.design(plant, pattern, X=X, U=U, method="lmi").cost
    real = lmi_candidates.solve_theorem1

    def inaccurate(*args, **kwargs):
        out = real(*args, **kwargs)
        if out["status"] == "optimal":
            out["status"] = "optimal_inaccurate"
        return out

    monkeypatch.setattr(lmi_candidates, "solve_theorem1", inaccurate)
    res = pg.design(plant, pattern, X=X, U=U, method="lmi")
    assert res.cost == pytest.approx(exact, rel=1e-7)
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.cost == pytest.approx(res.cost, rel=1e-9)


def test_a_design_far_from_the_optimum_warns_with_the_number():
    """γ* = 0 (r = 4 > n = 2): the back-off's design is lmi_gap ~ 1e-4 from β (above or
    below it, as rounding decides); some ConditioningWarning gives that number and the δ
    used (which warning comes first is not the contract). Or the route refuses."""
    plant, pattern, X, U = general_problem(6, 2, 1, 1, "mixture")
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        try:
            res = pg.design(plant, pattern, X=X, U=U, method="lmi")
        except pg.VerificationError as e:  # the other honest outcome
            assert "LMI" in str(e)
            return
    gap, delta = res.details["lmi_gap"], res.details["lmi_backoff"]
    assert gap > 1e-6 and delta in BACKOFFS
    said = [str(w.message) for w in rec if issubclass(w.category, pg.errors.ConditioningWarning)]
    assert any(f"{gap:.1e}" in m and f"δ = {delta:.0e}" in m for m in said), said


@pytest.mark.parametrize("delta", [1e-4, 1e-2])
def test_back_off_points_obey_theorem_1(delta):
    """The margin program at tr(℧) ≤ β + δs: its point is strictly inside (45) (computed
    margin > 0), σ_min(T) ≥ t, and the controller (46) costs ≤ tr(℧) there (Theorem 1)."""
    plant, pattern, X, U = general_problem(1, 3, 1, 1, "oscillation")
    run = lmi_candidates.Run(cvxpy, plant, pattern, X, U, {})
    ref = lmi_module._reference(lmi_module._two_passes(run))
    run.set_reference(ref)
    scaling = ref["scaling"]
    d = scaling.apply(plant, X, U)
    T_opt = np.eye(plant.n) - d.X @ ref["sol"]["Y"]
    level = (ref["objective"] + delta * run.scale) * scaling.cw**2
    Omega = polar_direction(T_opt, run.sigma(ref, delta))
    c = run.solve(scaling, 1e-9, False, kind="margin", delta=delta, level=level, Omega=Omega)
    t = c["sol"]["t"]
    assert t > 0 and c["sol"]["margin"] > 0  # (the ℧ block's margin is weighted)
    T = np.eye(plant.n) - d.X @ c["sol"]["Y"]
    assert np.linalg.svd(T, compute_uv=False)[-1] >= t * (1 - 1e-6)
    assert c["objective"] <= (ref["objective"] + delta * run.scale) * (1 + 1e-9)
    assert c["cost"] is not None and c["cost"] <= c["objective"] * (1 + 1e-9)
    assert c["cost"] >= theorem2_cross(plant, pattern, X, U)[0] * (1 - 1e-9)


def test_a_controller_that_does_not_verify_is_refused(monkeypatch):
    """If no candidate passes transient_cost the route raises instead of returning."""
    plant, pattern, X, U = general_problem(1, 3, 1, 1, "oscillation")
    real = lmi_candidates.transient_cost

    def never(*args, **kwargs):
        tc = real(*args, **kwargs)
        return type(tc)(None, "not admissible: (monkeypatched)", tc.admissibility)

    monkeypatch.setattr(lmi_candidates, "transient_cost", never)
    with pytest.raises(pg.VerificationError, match=r"monkeypatched"):
        pg.design(plant, pattern, X=X, U=U, method="lmi")


def test_singular_directions_change_the_form():
    """The route picks the split form exactly for singular plants (lmi_sdp.Singular)."""
    plant, pattern, X, U = general_problem(1, 3, 2, 1, "oscillation")
    assert not lmi_candidates.Run(cvxpy, plant, pattern, X, U, {}).split
    D1 = plant.D1.copy()
    D1[:, 1] = 0.0
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "C2", "D2")}
    singular = pg.GeneralizedPlant(**kw, D1=D1)
    assert lmi_candidates.Run(cvxpy, singular, pattern, X, U, {}).split
    s = lmi_sdp.singular_structure(D1, plant.D2, plant.B2, plant.C2)
    assert s.N1.shape == (2, 1) and np.allclose(D1 @ s.N1, 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
        res = pg.design(singular, pattern, X=X, U=U, method="lmi")
    tc = pg.transient_cost(singular, pattern, res.controller, X=X)
    assert tc.admissible and tc.cost == pytest.approx(res.cost, rel=1e-9)
