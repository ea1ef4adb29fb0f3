"""Regulator equation (9) and its dual (25): solution sets against dense Kronecker forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import PATTERN_KINDS, random_lam, random_plant
from patterngen.problem.regulator import dual_regulator_residual

seeds = st.integers(0, 2**31 - 1)


def _kron_null_dim(G, tol=1e-9):
    s = np.linalg.svd(G, compute_uv=False)
    return G.shape[1] - int(np.sum(s > tol * max(1.0, s[0])))


def _span_equal(B1, B2):
    """Two (k, ...) stacks of basis elements span the same subspace."""
    M1 = B1.reshape(B1.shape[0], -1).T
    M2 = B2.reshape(B2.shape[0], -1).T
    r1 = np.linalg.matrix_rank(M1, 1e-8)
    return r1 == np.linalg.matrix_rank(M2, 1e-8) == np.linalg.matrix_rank(np.hstack([M1, M2]), 1e-8)


@settings(max_examples=50, deadline=None)
@given(
    seeds,
    st.integers(1, 6),
    st.integers(1, 3),
    st.integers(0, 2),
    st.sampled_from(PATTERN_KINDS),
    st.booleans(),
)
def test_feedback_and_kron_solution_sets_agree(seed, n, nu, npr, kind, share):
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    plant = random_plant(rng, n, nu, 1, share=Lam if share else None, Cp_rows=npr)
    base = pg.solve_regulator(plant, pg.TargetPattern(Lam))
    X0, U0 = base.point(rng.standard_normal(base.dimension))
    Pi = plant.Cp @ X0 + plant.Dp @ U0 if npr else None
    pattern = pg.TargetPattern(Lam, Pi)
    fb = pg.solve_regulator(plant, pattern, method="feedback")
    kr = pg.solve_regulator(plant, pattern, method="kron")
    assert fb.residual < 1e-9 and kr.residual < 1e-9
    assert fb.dimension == kr.dimension
    # dimension = nullity of the Kronecker operator of (9), computed independently here
    r = Lam.shape[0]
    G = np.hstack(
        [np.kron(np.eye(n), Lam.T) - np.kron(plant.A, np.eye(r)), -np.kron(plant.B2, np.eye(r))]
    )
    if npr:
        G = np.vstack([G, np.hstack([np.kron(plant.Cp, np.eye(r)), np.kron(plant.Dp, np.eye(r))])])
    assert fb.dimension == _kron_null_dim(G)
    if fb.dimension:
        stack_f = np.concatenate(
            [fb.X_basis.reshape(fb.dimension, -1), fb.U_basis.reshape(fb.dimension, -1)], axis=1
        )
        stack_k = np.concatenate(
            [kr.X_basis.reshape(kr.dimension, -1), kr.U_basis.reshape(kr.dimension, -1)], axis=1
        )
        assert _span_equal(stack_f, stack_k)
        for k in range(fb.dimension):  # homogeneous solutions
            Xk, Uk = fb.X_basis[k], fb.U_basis[k]
            assert np.allclose(Xk @ Lam, plant.A @ Xk + plant.B2 @ Uk, atol=1e-9)
    # the same minimum ‖U‖_F, and it is no larger than that of the random solution
    assert np.linalg.norm(fb.U) == pytest.approx(np.linalg.norm(kr.U), rel=1e-6, abs=1e-9)
    if npr:
        assert np.linalg.norm(fb.U) <= np.linalg.norm(U0) + 1e-9


def test_min_norm_u_against_a_kkt_solve():
    """Independent: minimize ‖U‖² subject to (9) with the dense KKT system."""
    rng = np.random.default_rng(3)
    Lam = np.array([[0.0, 1.5], [-1.5, 0.0]])
    plant = random_plant(rng, 4, 3, 1, Cp_rows=1)
    base = pg.solve_regulator(plant, pg.TargetPattern(Lam))
    X0, U0 = base.point(rng.standard_normal(base.dimension))
    pattern = pg.TargetPattern(Lam, plant.Cp @ X0 + plant.Dp @ U0)
    sol = pg.solve_regulator(plant, pattern)
    n, nu, r = 4, 3, 2
    G = np.vstack(
        [
            np.hstack(
                [
                    np.kron(np.eye(n), Lam.T) - np.kron(plant.A, np.eye(r)),
                    -np.kron(plant.B2, np.eye(r)),
                ]
            ),
            np.hstack([np.kron(plant.Cp, np.eye(r)), np.kron(plant.Dp, np.eye(r))]),
        ]
    )
    g = np.concatenate([np.zeros(n * r), pattern.Pi.ravel()])
    H = np.diag(np.r_[np.full(n * r, 1e-10), np.ones(nu * r)])  # ‖U‖² (+ tiny ‖X‖² tie-break)
    kkt = np.block([[H, G.T], [G, np.zeros((G.shape[0], G.shape[0]))]])
    z = np.linalg.lstsq(kkt, np.r_[np.zeros(H.shape[0]), g], rcond=None)[0]
    U_ref = z[n * r : (n + nu) * r].reshape(nu, r)
    assert np.allclose(sol.U, U_ref, atol=1e-6)


def test_spectra_overlap_in_the_cart_pendulum():
    """A and Λ share eigenvalue 0 (twice): (9) and (25) still solve exactly."""
    from patterngen.systems import cart_pendulum as cp

    plant, pattern = cp.linear_plant(), cp.pattern()
    assert np.min(np.abs(np.linalg.eigvals(plant.A))) < 1e-12
    sol = pg.solve_regulator(plant, pattern)
    assert sol.dimension == 4  # Section V: (X, U) free in (c_o, c_1, c_2) and ρ-absorbable U
    for c in cp.TABLE_I.values():  # the paper's (X, U) family is in the solution set
        X, U = cp.regulator_solution(c)
        assert pg.regulator_residual(plant, pattern, X, U)["regulator"] < 1e-15
        coef = np.linalg.lstsq(
            np.concatenate([sol.X_basis.reshape(4, -1), sol.U_basis.reshape(4, -1)], axis=1).T,
            np.concatenate([X.ravel(), U.ravel()]),
            rcond=None,
        )[0]
        Xs, Us = sol.point(coef)
        assert np.allclose(Xs, X, atol=1e-8) and np.allclose(Us, U, atol=1e-8)
    dual = pg.solve_dual_regulator(plant, pattern)
    assert dual.dimension == pattern.r * plant.n_y and dual.residual < 1e-12


@settings(max_examples=40, deadline=None)
@given(seeds, st.integers(1, 6), st.integers(1, 3), st.sampled_from(PATTERN_KINDS), st.booleans())
def test_dual_solution_set_is_the_whole_null_space(seed, n, ny, kind, share):
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    plant = random_plant(rng, n, 1, ny, share=Lam if share else None)
    dual = pg.solve_dual_regulator(plant, pg.TargetPattern(Lam))
    r = Lam.shape[0]
    # Kronecker form of ΛY − YA − VC2 = 0 in (vec Y, vec V): its nullity is the dimension
    G = np.hstack(
        [np.kron(Lam, np.eye(n)) - np.kron(np.eye(r), plant.A.T), -np.kron(np.eye(r), plant.C2.T)]
    )
    assert dual.dimension == _kron_null_dim(G) == r * ny
    for k in range(dual.dimension):
        assert (
            dual_regulator_residual(plant.A, plant.C2, Lam, dual.Y_basis[k], dual.V_basis[k])
            < 1e-10
        )
    gram = np.concatenate(
        [dual.Y_basis.reshape(dual.dimension, -1), dual.V_basis.reshape(dual.dimension, -1)], axis=1
    )
    assert np.allclose(gram @ gram.T, np.eye(dual.dimension), atol=1e-10)
