"""Theory-free references for the discrete Theorem 2, written without the library's algebra.

* :func:`sb10ed_cost` — SLICOT SB10ED's discrete H2-optimal controller and the H2 norm² of
  its closed loop, from our own discrete Lyapunov equation.
* :func:`controller_10` / :func:`random_theta` / :func:`cost_10` — the admissible
  controllers (10) ``[u; ξ⁺] = [U; Λ]ξ + Θ̊(y − C2Xξ)`` for any Θ̊ stabilizing the augmented
  plant (A, [B2, −X], C2), evaluated by the independent transient_cost.
* :func:`theta_48d` — the design's controller written in the form (10) (q = Xξ − x̂), so
  that its Θ can be perturbed.
* :func:`impulse_cost` — the transient cost as a truncated sum Σ_k ‖f(k) − f_u(k)‖²_F, with
  f_u(k) = Z Λ^{k−1} W from eigenvectors computed by ``scipy.linalg.eig`` (diagonalizable
  closed loops only): no Schur form, no Sylvester decoupling, no Lyapunov equation.
* :func:`best_theta` — a multi-start local minimization of cost_10 over Θ (n_q = n).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.optimize as so

import patterngen as pg
from patterngen.linalg.riccati import dare


def h2_discrete(A, B, C, D, *, max_steps=400_000) -> float:
    """Σ_k ‖f(k)‖²_F of a Schur-stable discrete system, summed sample by sample.

    The sum runs until ρ^{2k} < 1e-20 (ρ the spectral radius), in blocks of 64 steps. A sum
    of squares has no cancellation; solving W = AWAᵀ + BBᵀ (scipy's ``direct`` method) and
    forming tr(CWCᵀ) lost up to 2.6e-6 of the SB10ED loop's norm on a sampled plant with a
    closed-loop pole at 0.994 (tests/test_discrete_design.py), where this sum and the
    design agree to 4e-11.
    """
    rho = float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0))
    assert rho < 1
    steps = min(max_steps, int(np.ceil(np.log(1e-20) / (2 * np.log(max(rho, 1e-300))))) + 64)
    powers = [np.eye(A.shape[0])]
    for _ in range(63):
        powers.append(A @ powers[-1])
    block = np.stack(powers)  # A^0 … A^63
    A64 = A @ powers[-1]
    total, M = float(np.sum(D * D)), B
    for _ in range(0, steps, 64):
        F = np.einsum("zn,knm,mw->kzw", C, block, M)  # f(k+1) = C A^k B for 64 k at once
        total += float(np.sum(F * F))
        M = A64 @ M
    return total


def loop(plant, Ak, Bk, Ck, Dk):
    """The closed loop (A, B, C, D) from w to z, written out here (not the library's)."""
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    Acl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    Bcl = np.vstack([B1 + B2 @ Dk @ D2, Bk @ D2])
    Ccl = np.hstack([C1 + D1 @ Dk @ C2, D1 @ Ck])
    return Acl, Bcl, Ccl, D1 @ Dk @ D2


def sb10ed_cost(plant):
    """(H2 norm² of the SB10ED closed loop, its controller (A, B, C, D))."""
    import ctrlsys

    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    nw, nu, nz, ny = plant.n_w, plant.n_u, plant.n_z, plant.n_y
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[np.zeros((nz, nw)), D1], [D2, np.zeros((ny, nu))]])
    f = np.asfortranarray
    ak, bk, ck, dk, _, info = ctrlsys.sb10ed(
        plant.n, nw + nu, nz + ny, nu, ny, f(A), f(B), f(C), f(D)
    )
    assert info == 0, f"SB10ED info = {info}"
    K = tuple(np.array(M) for M in (ak, bk, ck, dk))
    return h2_discrete(*loop(plant, *K)), K


def controller_10(plant, pattern, X, U, theta):
    """(A_K, B_K, C_K, D_K) of (10) with states (q, ξ); theta = (Aθ, Bθ, Cθ1, Dθ1, Cθ2, Dθ2)."""
    At, Bt, C1t, D1t, C2t, D2t = theta
    C2, Lam = plant.C2, pattern.Lam
    Ak = np.block([[At, -Bt @ C2 @ X], [C2t, Lam - D2t @ C2 @ X]])  # ε = y − C2 X ξ
    Bk = np.vstack([Bt, D2t])
    Ck = np.hstack([C1t, U - D1t @ C2 @ X])
    return Ak, Bk, Ck, D1t


def augmented_stable(plant, X, theta) -> bool:
    """Whether Θ̊ stabilizes (A, [B2, −X], C2): the condition of (16), discrete."""
    At, Bt, C1t, D1t, C2t, D2t = theta
    A, B2, C2 = plant.A, plant.B2, plant.C2
    Bx = np.hstack([B2, -X])
    Dt, Ct = np.vstack([D1t, D2t]), np.vstack([C1t, C2t])
    M = np.block([[A + Bx @ Dt @ C2, Bx @ Ct], [Bt @ C2, At]])
    return bool(np.max(np.abs(np.linalg.eigvals(M))) < 1 - 1e-6)


def random_theta(rng, plant, X, *, spread=0.3, tries=200):
    """A random Θ̊ (order n) stabilizing (A, [B2, −X], C2): a random observer-based
    controller of that plant (random DARE weights) with a random perturbation of every
    matrix, a direct term included, kept only if the augmented loop is Schur stable (the
    perturbation is halved every 10 failed tries: sampled plants sit near |λ| = 1)."""
    A, B2, C2 = plant.A, plant.B2, plant.C2
    n = plant.n
    Bx = np.hstack([B2, -X])
    m, ny = Bx.shape[1], plant.n_y
    for attempt in range(tries):
        Qw = rng.standard_normal((n, n))
        Rw = rng.standard_normal((m, m))
        K = dare(A, Bx, Qw @ Qw.T + 1e-3 * np.eye(n), Rw @ Rw.T + np.eye(m)).K  # A + BxK
        Qf = rng.standard_normal((n, n))
        L = dare(A.T, C2.T, Qf @ Qf.T + 1e-3 * np.eye(n), np.eye(ny)).K.T  # A + LC2
        # observer χ̂⁺ = Aχ̂ + Bx v + L(C2χ̂ − ε), v = Kχ̂
        At, Bt, Ct, Dt = A + Bx @ K + L @ C2, -L, K, np.zeros((m, ny))
        s = spread * rng.uniform(0, 1) * 0.5 ** (attempt // 10)  # back off near instability
        At = At + s * rng.standard_normal(At.shape) * np.abs(At).mean()
        Bt = Bt + s * rng.standard_normal(Bt.shape) * (np.abs(Bt).mean() + 1e-3)
        Ct = Ct + s * rng.standard_normal(Ct.shape) * (np.abs(Ct).mean() + 1e-3)
        Dt = Dt + s * rng.standard_normal(Dt.shape) * (np.abs(Ct).mean() + 1e-3)
        nu = plant.n_u
        theta = (At, Bt, Ct[:nu], Dt[:nu], Ct[nu:], Dt[nu:])
        if augmented_stable(plant, X, theta):
            return theta
    raise AssertionError("no stabilizing Θ found")


def cost_10(plant, pattern, X, U, theta):
    """transient_cost of (10) with Θ̊ = theta (None if not admissible)."""
    ctrl = controller_10(plant, pattern, X, U, theta)
    return pg.transient_cost(plant, pattern, ctrl, X=X).cost


def theta_48d(res):
    """The design's (48d) in the form (10): q = Xξ − x̂, ε = y − C2Xξ (so ν = ε + C2q).

    u = Uξ + (−𝒦 + DC2) q + D ε,  ξ⁺ = Λξ − ṼC2 q − Ṽ ε,
    q⁺ = (A + B2𝒦 − B2DC2 + B_θC2) q + (B_θ − B2D) ε,  B_θ = T𝓕 + XV.
    """
    p = res.plant
    A, B2, C2 = p.A, p.B2, p.C2
    K, F, Vt, D = res.K, res.F, res.Vtilde, res.controller.D
    T = np.eye(p.n) - res.X @ res.Y
    Bth = T @ F + res.X @ res.V
    return (
        A + B2 @ K - B2 @ D @ C2 + Bth @ C2,
        Bth - B2 @ D,
        -K + D @ C2,
        np.array(D),
        -Vt @ C2,
        -np.array(Vt),
    )


def impulse_cost(plant, pattern, controller, *, max_steps=200_000):
    """Σ_k ‖f(k) − f_u(k)‖²_F with f_u from scipy.linalg.eig (module docstring), summed
    until ρ_s^{2k} < 1e-20, ρ_s the largest modulus among the transient modes."""
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, float)) for M in controller)
    A, B, C, D = loop(plant, Ak, Bk, Ck, Dk)
    w, vl, vr = sla.eig(A, left=True, right=True)
    order = np.argsort(-np.abs(w))
    idx = order[: pattern.r]  # the r pattern modes
    rho = float(np.abs(w[order[pattern.r]])) if w.size > pattern.r else 0.0
    steps = min(max_steps, int(np.ceil(np.log(1e-20) / (2 * np.log(max(rho, 1e-300))))) + 2)
    Vr = vr[:, idx]
    Vl = vl[:, idx].conj().T
    Vl = np.linalg.solve(Vl @ Vr, Vl)  # bi-orthonormal: Vl Vr = I
    Zp, Wp, lam = C @ Vr, Vl @ B, w[idx]
    total = float(np.sum(D * D))  # f(0) = D, f_u(0) = 0 (F_u strictly proper)
    M = B.copy()
    for k in range(1, steps):
        fk = C @ M  # f(k) = C A^{k−1} B
        fu = (Zp * lam ** (k - 1)) @ Wp
        total += float(np.sum(np.abs(fk - fu) ** 2))
        M = A @ M
    return total


def split_cost(plant, pattern, controller) -> float:
    """The cost (5) by a lean split, for the search: the r largest-modulus modes by an
    ordered Schur form, a Sylvester decoupling and a discrete Lyapunov equation (no
    admissibility tests: :func:`augmented_stable` guarantees admissibility, Lemma 2)."""
    A, B, C, D = loop(plant, *controller)
    r = pattern.r
    mod = np.sort(np.abs(np.linalg.eigvals(A)))[::-1]
    cut2 = ((mod[r - 1] + mod[r]) / 2) ** 2
    S, Q, sdim = sla.schur(A, output="real", sort=lambda re, im: re * re + im * im > cut2)
    if sdim != r:
        return np.inf
    Zs = sla.solve_sylvester(S[:r, :r], -S[r:, r:], -S[:r, r:])
    b, c = Q.T @ B, C @ Q
    return h2_discrete(S[r:, r:], b[r:], c[:, :r] @ Zs + c[:, r:], D)


def best_theta(plant, pattern, X, U, rng, *, starts=4, theta0=None):
    """Multi-start BFGS + Nelder–Mead over the entries of Θ (order n): the best cost found,
    confirmed by transient_cost."""
    n, nu, r, ny = plant.n, plant.n_u, pattern.r, plant.n_y
    shapes = [(n, n), (n, ny), (nu, n), (nu, ny), (r, n), (r, ny)]
    sizes = [a * b for a, b in shapes]

    def unpack(v):
        out, i = [], 0
        for (a, b), s in zip(shapes, sizes, strict=True):
            out.append(v[i : i + s].reshape(a, b))
            i += s
        return tuple(out)

    def f(v):
        theta = unpack(v)
        if not augmented_stable(plant, X, theta):
            return 1e30
        return split_cost(plant, pattern, controller_10(plant, pattern, X, U, theta))

    best, arg = np.inf, None
    inits = [] if theta0 is None else [np.concatenate([M.ravel() for M in theta0])]
    inits += [
        np.concatenate([M.ravel() for M in random_theta(rng, plant, X)]) for _ in range(starts)
    ]
    for v0 in inits:
        res = so.minimize(f, v0, method="BFGS", options={"gtol": 1e-10, "maxiter": 400})
        res = so.minimize(f, res.x, method="Nelder-Mead", options={"maxfev": 4000, "fatol": 1e-12})
        if res.fun < best:
            best, arg = res.fun, res.x
    confirmed = cost_10(plant, pattern, X, U, unpack(arg))  # the library's own evaluator
    assert confirmed is not None and abs(confirmed - best) <= 1e-8 * best
    return best
