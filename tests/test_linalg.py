"""Array kernels against independent computations: Sylvester, staircase, CARE."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import PATTERN_KINDS, random_lam
from patterngen.errors import RiccatiError, RiccatiFallbackWarning
from patterngen.linalg import (
    PatternSylvester,
    UnstableSubspaces,
    backends,
    care,
    care_residual,
    uncontrollable_modes,
    unobservable_modes,
)
from patterngen.linalg.riccati import BACKENDS

seeds = st.integers(0, 2**31 - 1)


@settings(max_examples=60, deadline=None)
@given(seeds, st.integers(1, 12), st.sampled_from(PATTERN_KINDS), st.integers(1, 4))
def test_pattern_sylvester_matches_scipy(seed, n, kind, m):
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    M = rng.standard_normal((n, n)) - (np.abs(rng.standard_normal()) + 3) * np.eye(n)
    R = rng.standard_normal((n, Lam.shape[0], m))
    X = PatternSylvester(M, Lam).solve(R)
    for k in range(m):
        ref = sla.solve_sylvester(M, -Lam, R[:, :, k])  # scipy: M X + X (−Λ) = R
        assert np.allclose(X[:, :, k], ref, rtol=1e-9, atol=1e-11 * np.abs(ref).max())
    assert X.dtype == float


def test_pattern_sylvester_refuses_overlapping_spectra():
    with pytest.raises(np.linalg.LinAlgError, match="spectra of M and Λ overlap"):
        PatternSylvester(np.array([[0.0, 1.0], [0.0, -1.0]]), np.zeros((1, 1)))


def _pbh_uncontrollable(A, B, tol=1e-8):
    """Independent reference: the PBH rank test at each (simple) eigenvalue."""
    out = []
    for lam in np.linalg.eigvals(A):
        s = np.linalg.svd(np.hstack([A - lam * np.eye(A.shape[0]), B]), compute_uv=False)
        if s[-1] < tol * max(1, s[0]):
            out.append(lam)
    return sorted(out, key=lambda z: (z.real, z.imag))


@settings(max_examples=60, deadline=None)
@given(seeds, st.integers(1, 8), st.integers(1, 3), st.integers(0, 3))
def test_staircase_finds_planted_uncontrollable_modes(seed, n, m, k):
    """Plant k uncontrollable modes by construction; compare with PBH and the projection."""
    rng = np.random.default_rng(seed)
    k = min(k, n)
    Ac = rng.standard_normal((n - k, n - k))
    Au = rng.standard_normal((k, k))
    A12 = rng.standard_normal((n - k, k))
    Bc = rng.standard_normal((n - k, m))
    T = rng.standard_normal((n, n)) + 3 * np.eye(n)
    Ti = np.linalg.inv(T)
    A = T @ np.block([[Ac, A12], [np.zeros((k, n - k)), Au]]) @ Ti
    B = T @ np.vstack([Bc, np.zeros((k, m))])
    modes = uncontrollable_modes(A, B)
    got = sorted((md.value for md in modes), key=lambda z: (z.real, z.imag))
    want = sorted(np.linalg.eigvals(Au), key=lambda z: (z.real, z.imag)) if k else []
    assert np.allclose(got, want, atol=1e-7)
    assert np.allclose(got, _pbh_uncontrollable(A, B), atol=1e-7)
    for md in modes:  # left eigenvectors: ℓᴴA = λℓᴴ, ℓᴴB = 0
        ell = md.vector
        assert np.allclose(ell.conj() @ A, md.value * ell.conj(), atol=1e-7 * np.abs(A).max())
        assert np.allclose(ell.conj() @ B, 0, atol=1e-7 * np.abs(B).max())
    # the projected test on the unstable subspace finds exactly the unstable ones
    unstable = sorted(
        (z for z in want if z.real >= -1e-6 * max(1, np.abs(A).sum(0).max())),
        key=lambda z: (z.real, z.imag),
    )
    proj = sorted(
        (md.value for md in UnstableSubspaces(A).uncontrollable(B)), key=lambda z: (z.real, z.imag)
    )
    assert np.allclose(proj, unstable, atol=1e-7)


def test_staircase_on_a_defective_unobservable_mode():
    """A Jordan block at 0 that C cannot see; PBH at split eigenvalues would be fragile."""
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    C = np.array([[0.0, 0.0, 1.0]])
    modes = unobservable_modes(C, A)
    assert sorted(abs(md.value) for md in modes) == pytest.approx([0.0, 0.0], abs=1e-12)
    for md in modes:
        assert np.allclose(A @ md.vector, md.value * md.vector, atol=1e-12)
        assert np.allclose(C @ md.vector, 0, atol=1e-12)
    assert len(UnstableSubspaces(A).unobservable(C)) == 2


@settings(max_examples=40, deadline=None)
@given(seeds, st.integers(1, 10), st.integers(1, 3))
def test_care_is_the_stabilizing_solution(seed, n, m):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n, n))
    sol = care(A, B, C.T @ C)
    assert sol.residual < 1e-10
    assert np.all(np.linalg.eigvals(A + B @ sol.K).real < 0)
    assert np.allclose(sol.K, -B.T @ sol.P)  # the paper's sign convention u = +Kx
    # uniqueness of the stabilizing solution: a Newton–Kleinman refinement stays put
    Ak = A + B @ sol.K
    P2 = sla.solve_continuous_lyapunov(Ak.T, -(C.T @ C + sol.K.T @ sol.K))
    assert np.allclose(P2, sol.P, rtol=1e-7, atol=1e-9 * np.abs(sol.P).max())
    assert care_residual(A, B, C.T @ C, P2) < 1e-8


@pytest.mark.parametrize("backend", BACKENDS)
def test_care_refuses_an_unstabilizable_pair(backend):
    """Every back end refuses; a fast one that fails first says so before scipy refuses."""
    if backend not in backends.available():
        pytest.skip(f"{backend} back end not installed")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with pytest.raises(RiccatiError, match="LQR test"):
            care(np.diag([1.0, -1.0]), [[0.0], [1.0]], np.eye(2), backend=backend, name="LQR test")
    fell_back = [w for w in seen if issubclass(w.category, RiccatiFallbackWarning)]
    assert all("falling back to scipy" in str(w.message) for w in fell_back)
    assert backend != "scipy" or not fell_back
