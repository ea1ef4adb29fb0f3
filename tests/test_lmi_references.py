"""Independent references for the LMI route's tests, and their own checks.

Problem makers (seeded, so every failing draw is reproducible from the seed hypothesis
prints), the hypothesis settings, the cross-term Theorem 2 (:func:`theorem2_cross`, no LMI,
no cvxpy), the H2 optimum of the augmented plant (37) at a given (Y, V) (:func:`wp`,
Lemma 4) and random admissible controllers of the form (10) (:func:`_observer_theta`).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, Phase, settings

import patterngen as pg
from conftest import random_lam, random_plant
from patterngen.linalg import care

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
