"""Every Riccati back end on the same problems, including CAREX-style hard cases."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from carex import cases
from patterngen.errors import RiccatiFallbackWarning
from patterngen.linalg import backends as cb
from patterngen.linalg import care, care_residual
from patterngen.linalg.riccati import choose_backend

BACKENDS = [
    pytest.param(
        b, marks=pytest.mark.skipif(b not in cb.available(), reason=f"{b} back end not installed")
    )
    for b in ("scipy", "slicot", "sign")
]
CASES = cases()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_hard_cases_solve_to_schur_accuracy(backend, case):
    _, A, B, Q, R, _ = case
    with warnings.catch_warnings():
        warnings.simplefilter("error", RiccatiFallbackWarning)
        sol = care(A, B, Q, R, backend=backend)  # a fallback would be an error here
    ref = care(A, B, Q, R, backend="scipy")
    assert sol.backend == backend
    assert sol.residual <= max(1e-11, 10 * ref.residual)
    assert np.all(sol.closed_loop_eigenvalues.real < 0)
    # the stabilizing solution is unique: back ends must agree, to its conditioning; with
    # a closed-loop pole at distance δ from the axis it is only determined to ~eps/δ
    margin = np.min(np.abs(ref.closed_loop_eigenvalues.real)) / max(1.0, np.linalg.norm(A, 1))
    rel = np.linalg.norm(sol.P - ref.P) / np.linalg.norm(ref.P)
    assert rel <= max(1e-6, 1e-10 / margin), (rel, margin)


def _random_scaled(seed, n, m, k):
    rng = np.random.default_rng(seed)
    A, B, C = rng.standard_normal((n, n)), rng.standard_normal((n, m)), rng.standard_normal((2, n))
    t = 10.0 ** rng.uniform(-k, k, n)  # a diagonal similarity with cond(T) up to 10^(2k)
    return A * t[:, None] / t[None, :], B * t[:, None], (C / t).T @ (C / t)


def _well_posed(A, B, Q):
    """The CARE and the stability of its closed loop are decidable in double precision.

    Bauer–Fike: forming A + BK perturbs its eigenvalues by up to κ(V)·eps·(‖A‖ + ‖BK‖);
    the stability margin must exceed that bound (nearly uncontrollable random pairs give
    ‖K‖ ~ 1e11 and fail it even without any scaling).
    """
    try:
        sol = care(A, B, Q, backend="scipy")
    except pg.RiccatiError:
        return False
    Ak = A + B @ sol.K
    lam, V = np.linalg.eig(Ak)
    bound = np.linalg.cond(V) * 1e2 * np.finfo(float).eps * np.linalg.norm(Ak, 2)
    return bool(bound < 0.1 * np.min(np.abs(lam.real)))


@pytest.mark.parametrize("backend", BACKENDS)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    seed=st.integers(0, 2**31 - 1), n=st.integers(1, 25), m=st.integers(1, 3), k=st.floats(0.0, 1.0)
)
def test_moderately_scaled_problems_need_no_fallback(backend, seed, n, m, k):
    A, B, Q = _random_scaled(seed, n, m, k)
    assume(_well_posed(A, B, Q))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RiccatiFallbackWarning)
        sol = care(A, B, Q, backend=backend)
    ref = care(A, B, Q, backend="scipy")  # the Schur method's accuracy on this problem
    assert sol.residual <= max(1e-12, 10 * ref.residual)
    assert np.all(sol.closed_loop_eigenvalues.real < 0)
    assert care_residual(A, B, Q, sol.P) == pytest.approx(sol.residual)


@pytest.mark.parametrize("backend", BACKENDS)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 25), k=st.floats(1.0, 3.0))
def test_badly_scaled_problems_are_solved_or_refused_never_wrong(backend, seed, n, k):
    """cond(T) up to 1e6: even scipy can fail; the contract is 'verified or an error'.

    Stability is certified by the computed eigenvalues of A + BK; where that eigenproblem
    is itself ill-conditioned (eigenvector condition > 1e8) no certificate is possible in
    double precision and the case is skipped (README: known limitation).
    """
    A, B, Q = _random_scaled(seed, n, 1, k)
    assume(_well_posed(A, B, Q))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RiccatiFallbackWarning)
        try:
            sol = care(A, B, Q, backend=backend)
        except pg.RiccatiError:
            return
    assert care_residual(A, B, Q, sol.P) <= 1e-9
    assert np.all(np.linalg.eigvals(A - B @ B.T @ sol.P).real < 0)


def test_a_failing_fast_back_end_falls_back_with_a_warning(monkeypatch):
    A, B, Q = np.array([[1.0, 2.0], [0.0, -1.0]]), np.array([[0.0], [1.0]]), np.eye(2)
    real = cb.solve

    def broken(backend, *args):
        if backend == "sign":
            return -real("scipy", *args)  # symmetric, finite, wrong: not stabilizing
        return real(backend, *args)

    monkeypatch.setattr(cb, "solve", broken)
    with pytest.warns(RiccatiFallbackWarning, match="sign Riccati back end failed"):
        sol = care(A, B, Q, backend="sign")
    assert sol.backend == "scipy" and sol.residual < 1e-12


def test_a_failing_back_end_inside_a_design_is_reported(monkeypatch):
    from patterngen.examples import double_integrator

    plant, pattern, X, U = double_integrator()
    ref = pg.design(plant, pattern, X=X, U=U, riccati_backend="scipy")
    monkeypatch.setattr(cb, "_sign", lambda A, G, Q: np.full_like(A, np.nan))
    with pytest.warns(RiccatiFallbackWarning):
        res = pg.design(plant, pattern, X=X, U=U, riccati_backend="sign")
    assert res.cost == pytest.approx(ref.cost, rel=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_designs_agree_across_back_ends(backend):
    from patterngen.systems.chain import oscillator_chain

    plant, pattern = oscillator_chain(30)
    ref = pg.design(plant, pattern, riccati_backend="scipy")
    res = pg.design(plant, pattern, riccati_backend=backend, verify="full")
    assert res.cost == pytest.approx(ref.cost, rel=1e-9)
    assert max(res.residuals[k] for k in ("riccati_P", "riccati_Q")) < 1e-12


def test_auto_choice_follows_the_thresholds():
    from patterngen.linalg.riccati import AUTO_SCIPY_BELOW as small

    if "slicot" in cb.available():
        assert {choose_backend(n) for n in (1, small - 1, small, 5000)} == {"slicot"}
    else:
        assert choose_backend(small - 1) == "scipy"
        assert choose_backend(small) == choose_backend(5000) == "sign"
    with pytest.raises(ValueError, match="unknown Riccati backend"):
        care(np.eye(1), np.eye(1), np.eye(1), backend="magic")
