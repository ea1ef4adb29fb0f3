"""Random discrete-time problems for the property tests (hypothesis draws sizes and a seed).

Two families, so that the tests do not rely on one construction:

* ``"random"``: A with a random spectral radius in [0.5, 1.4] (unstable modes included),
  spec(Λ) planted into A when ``share`` (A = S diag(Λ, A₀) S⁻¹ with cond(S) ≤ 4; the
  ``S = randn + 2I`` of tests/conftest.py, ``planting="randn"``, can make ‖A‖ ~ 250 and the
  costs evaluable only to ~3e-7: test_discrete_design.py keeps two such draws explicitly),
  and a regular (D1, D2) with both cross terms when ``regular``.
* ``"zoh"``: pg.c2d of a random continuous plant of tests/conftest.py at a random period,
  with the cost scalings (D2D2ᵀ = I/T: Assumption 3(iv) fails by the scale).

Discrete patterns: a rotation by an angle in [0.2, 2.9] rad (eigenvalues with negative
real part when the angle exceeds π/2: the reason TargetPattern needs dt), the constant
(λ = 1), the alternating (λ = −1), the Jordan block at 1 and the cart–pendulum's mixture.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

import patterngen as pg
from conftest import random_orthogonal, random_plant

DISCRETE_KINDS = ("rotation", "constant", "alternating", "jordan", "mixture")


def random_discrete_lam(rng, kind):
    """A random discrete Λ of the requested kind (|λ| ≥ 1: Assumption 1, discrete form)."""
    a = float(rng.uniform(0.2, 2.9))
    rot = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    if kind == "rotation":
        return rot
    if kind == "constant":
        return np.ones((1, 1))
    if kind == "alternating":
        return -np.ones((1, 1))
    if kind == "jordan":
        return np.array([[1.0, float(rng.uniform(0.1, 1.0))], [0.0, 1.0]])
    return sla.block_diag(rot, [[1.0, float(rng.uniform(0.1, 1.0))], [0.0, 1.0]])


def random_discrete_plant(
    rng, n, nu, ny, *, share=None, regular=False, dt=0.1, planting="conditioned"
):
    """A random discrete plant (module docstring, family ``"random"``)."""
    nwp, nzp = max(1, n // 2), max(1, n // 2)
    A0 = rng.standard_normal((n, n))
    A = A0 * (float(rng.uniform(0.5, 1.4)) / max(np.abs(np.linalg.eigvals(A0))))
    if share is not None and share.shape[0] <= n:
        k = share.shape[0]
        A1 = rng.standard_normal((n - k, n - k))
        if n > k:
            A1 = A1 * (float(rng.uniform(0.3, 1.2)) / max(np.abs(np.linalg.eigvals(A1))))
        if planting == "randn":
            S = rng.standard_normal((n, n)) + 2 * np.eye(n)
        else:
            S = random_orthogonal(rng, n) * rng.uniform(0.5, 2.0, n) @ random_orthogonal(rng, n)
        A = S @ sla.block_diag(share, A1) @ np.linalg.inv(S)
    B2 = rng.standard_normal((n, nu))
    C2 = rng.standard_normal((ny, n))
    Ow = random_orthogonal(rng, nwp + ny)
    Oz = random_orthogonal(rng, nzp + nu)
    B1 = np.hstack([rng.standard_normal((n, nwp)), np.zeros((n, ny))]) @ Ow
    D2 = np.hstack([np.zeros((ny, nwp)), np.eye(ny)]) @ Ow
    C1 = Oz @ np.vstack([rng.standard_normal((nzp, n)), np.zeros((nu, n))])
    D1 = Oz @ np.vstack([np.zeros((nzp, nu)), np.eye(nu)])
    if regular:  # D1ᵀD1 ≠ I, D1ᵀC1 ≠ 0, D2D2ᵀ ≠ I, B1D2ᵀ ≠ 0 (generically)
        Su = np.eye(nu) + 0.5 * rng.standard_normal((nu, nu))
        Sy = np.eye(ny) + 0.5 * rng.standard_normal((ny, ny))
        C1 = C1 + D1 @ (0.5 * rng.standard_normal((nu, n)))
        B1 = B1 + (0.5 * rng.standard_normal((n, ny))) @ D2
        D1, D2 = D1 @ Su, Sy @ D2
    return pg.GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2, dt=dt)


def discrete_problem(
    seed, n, nu, ny, kind, family="random", share=False, zero_xu=False, planting="conditioned"
):
    """(plant, pattern, X, U): a random discrete problem, (X, U) a random member of (9)'s set.

    ``family`` is ``"random"`` (``regular=True`` unless ``share``) or ``"zoh"``;
    ``zero_xu`` gives (X, U) = (0, 0) (the standard discrete H2 problem).
    """
    rng = np.random.default_rng(seed)
    Lam = random_discrete_lam(rng, kind)
    if family == "zoh":
        T = float(rng.uniform(0.05, 0.5))
        plant, _ = pg.c2d(random_plant(rng, n, nu, ny), pg.TargetPattern([[0.0]]), T)
        pattern = pg.TargetPattern(Lam, dt=T)
    else:
        plant = random_discrete_plant(
            rng, n, nu, ny, share=Lam if share else None, regular=True, planting=planting
        )
        pattern = pg.TargetPattern(Lam, dt=plant.dt)
    r = pattern.r
    if zero_xu:
        return plant, pattern, np.zeros((n, r)), np.zeros((nu, r))
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


def dare_conditioned(plant, limit=1e6) -> bool:
    """Whether both DARE solutions have condition numbers below ``limit`` (scipy, raw data)."""
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    try:
        P = sla.solve_discrete_are(A, B2, C1.T @ C1, D1.T @ D1, s=C1.T @ D1)
        Q = sla.solve_discrete_are(A.T, C2.T, B1 @ B1.T, D2 @ D2.T, s=B1 @ D2.T)
    except (np.linalg.LinAlgError, ValueError):
        return False
    return bool(np.linalg.cond(P) < limit and np.linalg.cond(Q) < limit)
