"""How accurately a ring design knows its cost: a first-order error model of ϱ, per frequency.

The dense Theorem 2 route states the error of its cost as a first-order model computed
from the residuals of its equations (:mod:`patterngen.design.theorem2.accuracy`). This is
the same model in the frequency basis of the ring, where every quantity is a batch of small
complex Hermitian problems (normalized signals unless said otherwise; weights w_k = 2 for a
conjugate pair {k, N − k}, 1 for k ≡ −k; X̂, Ŷ, N̂ = Û' − K̂X̂, Δ̂ = ŶB̂_F − Ṽ̂D̂2 and
Ẑ = Ĉ1X̂ + D̂1'Û' vanish off the support S, :mod:`.vtilde`). With γ_x the cost formula
evaluated exactly in the user's data at the computed point (P̂, Q̂, Ŷ, V̂), the reported γ
differs from γ* by

    γ − γ* = (γ − γ_x) + Σ_k w_k Re⟨Ẑ_P, R̂_P⟩ + Σ_k w_k Re⟨Ẑ_Q, R̂_Q⟩
             − Σ_{l∈S} w_l Re⟨Ĥ_l, R̂_Y,l⟩ + O(second order),

every term *computed*, signed, in extended precision (:mod:`.extended`):

1. **The evaluation**, ``γ − γ_x``: the double rounding of the design's sums of traces,
   of its symbols and of the normalization (γ_x: :meth:`.extended.Exact.costs`).
2. **The Riccati solutions.** T𝒫Tᴴ = blockdiag(P̂_k), so a gradient G = ∂γ/∂𝒫 of the
   dense cost enters only through its diagonal blocks Ĝ_k, and the dense ⟨Z, R⟩ becomes
   ``Σ_k w_k Re⟨Ẑ_k, R̂_k⟩`` with R̂_k the residual of (47 at k) in the user's exact
   symbols and Ẑ_k the adjoint Lyapunov solution ``Ā_k Ẑ + Ẑ Ā_kᴴ = Ĝ_k``,
   ``Ā_k = Â + B̂2'K̂'`` (``Â_fᴴ`` for 𝒬, ``Â_f = Â + F̂'Ĉ2'``). The diagonal blocks of the
   dense gradients (Y, V fixed: the envelope theorem) are, with the r × r Gram matrices
   G_Δ = ΔΔᵀ, G_yq = Y𝒬Yᵀ, G_x = Xᵀ𝒫X, G_n = NᵀN, G_z = ZᵀZ, G_v = ṼṼᵀ
   (``Σ_{l∈S} w_l Re(·)``) and herm(M) = (M + Mᴴ)/2:

   * primal 𝒫: ``B̂1B̂1ᴴ − 2herm(X̂Δ̂B̂1ᴴ) + X̂G_ΔX̂ᴴ − 2herm(M̂B̂2'ᴴ)``,
     ``M̂ = Q̂K̂ᴴ + Q̂ŶᴴN̂ᴴ − X̂ŶQ̂K̂ᴴ − X̂G_yqN̂ᴴ`` (the diagonal block of T𝒬K_oᵀ);
   * primal 𝒬: ``K̂ᴴK̂ + 2herm(K̂ᴴN̂Ŷ) + ŶᴴG_nŶ``;
   * dual 𝒫: ``F̂F̂ᴴ − 2herm(X̂Ṽ̂F̂ᴴ) + X̂G_vX̂ᴴ``;
   * dual 𝒬: ``Ĉ1ᴴĈ1 − 2herm(Ĉ1ᴴẐŶ) + ŶᴴG_zŶ − 2herm(Ĉ2'ᴴM̂')``,
     ``M̂' = F̂ᴴP̂ − F̂ᴴP̂X̂Ŷ − Ṽ̂ᴴX̂ᴴP̂ + Ṽ̂ᴴG_xŶ`` (of C2ᵀF_oᵀ𝒫T)

   — off S the gradients of the per-frequency LQG costs.
3. **(25) on S.** ``ΛŶ − ŶÂ − V̂Ĉ2 = R̂_Y`` (user signals, exact symbols; V̂ = ŶF̂' − Ṽ̂'
   as the design defined it) moves γ by ``−w_l Re⟨Ĥ_l, R̂_Y⟩`` with the adjoint Sylvester
   solution ``Ĥ Â_fᴴ − ΛᵀĤ = Ĝ_Y`` (the Ṽ-parametrization of SPEC-NOTES §3),
   ``Ĝ_Y = 2(G_xΔ̂ − X̂ᴴP̂B̂1)B̂_Fᴴ + 2(N̂ᴴK̂ + G_nŶ)Q̂`` (primal), ``2(G_zŶ − ẐᴴĈ1)Q̂`` (dual).
4. **The least squares** on each frequency of S, second order (stationary at its
   minimizer): ``w_l (eps(σ₁‖ṽ‖ + ‖r‖ + κ‖r‖))²``, the dense route's term.

Unknown are the extended evaluation's own rounding (bounds, :mod:`.extended`: a
thousandth of the terms on x86-64, the whole double-precision uncertainty where longdouble
is double) and the accuracy of the adjoint solutions, which only scale the computed terms
(``ADJOINT_RTOL`` of each). The stated error is ``|first order| + bounds + second order``;
each frequency's terms are signed and the sums keep the signs, so it follows the true error
as N grows. Measured against an extended-precision γ* on random rings the true error lies
between 1/80 of it and all of it (``tests/test_circulant_accuracy.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .extended import ADJOINT_RTOL, EPS, Exact, extended, fro, rounding
from .riccati import KRON_MAX_M

__all__ = ["RingCostError", "ring_errors"]


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


def _herm(M):
    return (M + _h(M)) / 2


@dataclass(frozen=True)
class RingCostError:
    """The first-order error model of one computed ring cost (absolute units of the cost).

    Attributes
    ----------
    first_order : float
        The signed error computed from the residuals: the cost is about γ* + first_order.
    bound : float
        A bound on what the extended evaluation's rounding and the adjoint solutions leave
        unknown.
    second_order : float
        The least-squares term (nonnegative).
    parts : dict
        ``{source: (first_order, bound)}`` for the evaluation, 𝒫, 𝒬 and (25).
    """

    first_order: float
    bound: float
    second_order: float
    parts: dict

    @property
    def size(self) -> float:
        """``|first_order| + bound + second_order``: the stated error."""
        return abs(self.first_order) + self.bound + self.second_order


def ring_errors(sym, lqr, kal, S, Xh, Uh, Un, corr, Lam, costs):
    """The first-order error models of the primal and dual ring cost: ``(primal, dual)``.

    Parameters
    ----------
    sym : RingSymbols
    lqr, kal : BatchCare
        𝒫 and 𝒬 of (47) at every representative (normalized signals).
    S : ndarray of int
        The support's indices; ``Xh``, ``Uh``, ``Un``: X̂, Û and Û' = Ŝ_u⁻¹Û there.
    corr : Correction
        The Ṽ least squares on S (:mod:`.vtilde`).
    Lam : ndarray
    costs : (float, float)
        The primal and dual cost as the design computed them.
    """
    w, P, Q, Kn = sym.weight, lqr.P, kal.P, lqr.K
    Fn = _h(kal.K)
    B1, C1, B2n, C2n = sym.B1, sym.C1, sym.B2n, sym.C2n
    # the per-frequency LQG costs' gradients, at every frequency (module docstring, off S)
    G = {
        ("𝒫", "primal"): B1 @ _h(B1) - 2 * _herm(Q @ _h(Kn) @ _h(B2n)),
        ("𝒬", "primal"): _h(Kn) @ Kn,
        ("𝒫", "dual"): Fn @ _h(Fn),
        ("𝒬", "dual"): _h(C1) @ C1 - 2 * _herm(_h(C2n) @ _h(Fn) @ P),
    }
    # the pattern's terms, on S only
    wS, X, U, Y, Vt = w[S], Xh, Un, corr.Y, corr.Vtilde
    p, q, k, f, b1, c1, b2, c2 = P[S], Q[S], Kn[S], Fn[S], B1[S], C1[S], B2n[S], C2n[S]
    N = U - k @ X
    BF = b1 + f @ sym.D2n[S]
    Dl = Y @ BF - Vt @ sym.D2n[S]  # Δ̂
    Z = c1 @ X + sym.D1n[S] @ U  # Ẑ (12)

    def cols(A, M=None):  # Σ_{l∈S} w_l Re(A_lᴴ M_l A_l) of column-type A: r × r
        return np.real(np.einsum("l,lia,lib->ab", wS, np.conj(A), A if M is None else M @ A))

    def rows(A, M=None):  # Σ_{l∈S} w_l Re(A_l M_l A_lᴴ) of row-type A: r × r
        return np.real(np.einsum("l,lai,lbi->ab", wS, A if M is None else A @ M, np.conj(A)))

    G_D, G_yq, G_v = rows(Dl), rows(Y, q), rows(Vt)
    G_x, G_n, G_z = cols(X, p), cols(N), cols(Z)
    M = q @ _h(Y) @ _h(N) - X @ Y @ q @ _h(k) - X @ G_yq @ _h(N)  # T𝒬K_oᵀ beyond Q̂K̂ᴴ
    Mq = -_h(f) @ p @ X @ Y - _h(Vt) @ _h(X) @ p + _h(Vt) @ G_x @ Y  # C2ᵀF_oᵀ𝒫T, beyond
    on_S = {
        ("𝒫", "primal"): -2 * _herm(X @ Dl @ _h(b1)) + X @ G_D @ _h(X) - 2 * _herm(M @ _h(b2)),
        ("𝒬", "primal"): 2 * _herm(_h(k) @ N @ Y) + _h(Y) @ G_n @ Y,
        ("𝒫", "dual"): -2 * _herm(X @ Vt @ _h(f)) + X @ G_v @ _h(X),
        ("𝒬", "dual"): -2 * _herm(_h(c1) @ Z @ Y) + _h(Y) @ G_z @ Y - 2 * _herm(_h(c2) @ Mq),
    }
    for key, extra in on_S.items():
        G[key][S] += extra
    x = Exact(sym)
    parts = {"primal": {}, "dual": {}}
    _riccati_parts(parts, x, sym, P, Q, Kn, Fn, G, w)
    # (Ŷ, V̂) in the user's signals as the design defined them: V' = ŶF̂' − Ṽ̂', V = V'Ŝ_y
    Vu = (extended(Y) @ extended(f) - extended(Vt)) @ extended(sym.S_y[S])
    G_Y = {
        "primal": 2 * (G_x @ Dl - _h(X) @ p @ b1) @ _h(BF) + 2 * (_h(N) @ k + G_n @ Y) @ q,
        "dual": 2 * (G_z @ Y - _h(Z) @ c1) @ q,
    }
    _dual_regulator_parts(parts, x, S, sym.A[S] + f @ c2, Lam, Y, Vu, G_Y, wS)
    # the dual equals the primal only where (X, U) solves (9): its gradient in (X, U')
    KQY = k @ q @ _h(Y) + N @ G_yq  # K_o𝒬Yᵀ on S
    CQY = c1 @ q @ _h(Y) - Z @ G_yq  # C_o𝒬Yᵀ on S
    g_X = -2 * (p @ b1 @ _h(Dl) - p @ X @ G_D) - 2 * _h(k) @ KQY  # ∂primal/∂X̂ on S
    g_U = 2 * KQY  # ∂primal/∂Û'
    d_X = g_X + 2 * _h(c1) @ CQY + 2 * (p @ f @ _h(Vt) - p @ X @ G_v)  # ∂(primal − dual)
    d_U = g_U + 2 * _h(sym.D1n[S]) @ CQY
    parts["dual"]["(9)"] = _regulator_part(x, S, sym.B2n[S], sym.A[S], Lam, Xh, Uh, d_X, d_U, wS)
    # the returned X, U are the inverse transforms of X̂, Û: ‖δX‖ ≤ (log₂N + 2)·eps·‖X‖
    g_Uu = _h(sym.S_u_inv[S]) @ g_U  # ∂/∂Û = Ŝ_u⁻ᴴ ∂/∂Û'
    fft = (np.log2(max(sym.N, 2)) + 2) * EPS
    norm = lambda M: float(np.sqrt(np.sum(wS * fro(M) ** 2)))  # noqa: E731  (Parseval)
    transform = fft * (norm(g_X) * norm(Xh) + norm(g_Uu) * norm(Uh))
    for form in parts:
        parts[form]["transform"] = (0.0, transform)
    values, bounds, size = x.costs(S, w, P, Q, Xh, Uh, Y, Vu)
    second = _least_squares_term(corr, wS)
    out = []
    for form, cost, value, bound in zip(parts, costs, values, bounds, strict=True):
        parts[form]["evaluation"] = (float(np.longdouble(cost) - value), bound)
        first = sum(e for e, _ in parts[form].values())
        total = sum(b for _, b in parts[form].values())
        out.append(RingCostError(float(first), float(total), second, parts[form]))
    return tuple(out), size


def _adjoint(M, Gs):
    """``Z_i`` with ``M Z_i + Z_i Mᴴ = G_i`` at every frequency, for each G_i: one LU of the
    Kronecker form per frequency (m ≤ ``KRON_MAX_M``), in chunks; Bartels–Stewart beyond."""
    K, m, _ = M.shape
    out = [np.empty((K, m, m), dtype=complex) for _ in Gs]
    if m > KRON_MAX_M:
        for j in range(K):
            for Zi, Gi in zip(out, Gs, strict=True):
                Zi[j] = sla.solve_continuous_lyapunov(M[j], Gi[j])
        return out
    eye = np.eye(m)
    step = max(1, 2**22 // m**4)  # ~64 MB of Kronecker matrices per chunk
    for lo in range(0, K, step):
        sl = slice(lo, min(K, lo + step))
        L = np.einsum("kij,ab->kiajb", M[sl], eye) + np.einsum("ij,kab->kiajb", eye, np.conj(M[sl]))
        L = L.reshape(-1, m * m, m * m)  # row-major vec: M⊗I + I⊗conj(M)
        rhs = np.stack([Gi[sl].reshape(-1, m * m) for Gi in Gs], axis=-1)
        sol = np.linalg.solve(L, rhs)
        for i, Zi in enumerate(out):
            Zi[sl] = sol[..., i].reshape(-1, m, m)
    return out


def _riccati_parts(parts, x, sym, P, Q, Kn, Fn, G, w) -> None:
    """``parts[form]["𝒫" | "𝒬"] = (ε, bound)``: the residuals in the user's exact data, the
    adjoint Lyapunov equations of both forms with one factorization per frequency."""
    residuals = dict(zip(("𝒫", "𝒬"), x.care_residuals(P, Q), strict=True))
    loops = {"𝒫": sym.A + sym.B2n @ Kn, "𝒬": _h(sym.A + Fn @ sym.C2n)}  # Ā; A_fᴴ
    for name, res in residuals.items():
        with np.errstate(all="ignore"):
            Zs = _adjoint(loops[name], [G[(name, "primal")], G[(name, "dual")]])
        for form, Zf in zip(("primal", "dual"), Zs, strict=True):
            first, bound = res.effect((Zf + _h(Zf)) / 2)
            b = np.sum(w * bound) + ADJOINT_RTOL * np.sum(w * np.abs(first))
            parts[form][name] = (float(np.sum(w * first)), float(b))


def _dual_regulator_parts(parts, x, S, Af, Lam, Y, Vu, G_Y, wS) -> None:
    """``parts[form]["(25)"] = (ε, bound)``: (25) on S in extended precision (the user's
    exact A and C2, Ŷ and V̂ given), the adjoint Sylvester equation per frequency of S
    (``Af`` the normalized A + F̂'Ĉ2' there)."""
    A, C2 = (M if M.shape[0] == 1 else M[S] for M in (x.A, x.C2))
    Yx, Lx = extended(Y), extended(Lam)
    RY = (Lx @ Yx - Yx @ A - Vu @ C2).astype(complex)
    nY = fro(Yx)
    bound = rounding(x.m, fro(Lx) * nY, nY * fro(A), fro(Vu) * fro(C2)) + (
        nY * x.e["A"] + fro(Vu) * x.e["C2"]
    )
    r, m = Y.shape[1], Y.shape[2]
    for form, GY in G_Y.items():
        first = bnd = 0.0
        for j in range(len(S)):
            L = np.kron(np.eye(r), np.conj(Af[j])) - np.kron(Lam.T, np.eye(m))
            H = np.linalg.solve(L, GY[j].reshape(-1)).reshape(r, m)  # H A_fᴴ − ΛᵀH = G_Y
            e = -wS[j] * float(np.real(np.vdot(H, RY[j])))
            first += e
            bnd += wS[j] * float(np.linalg.norm(H)) * float(bound[j]) + ADJOINT_RTOL * abs(e)
        parts[form]["(25)"] = (first, bnd)


def _regulator_part(x, S, B2n, A, Lam, Xh, Uh, d_X, d_U, wS):
    """``(ε, bound)`` of the dual form for the residual R₉ = X̂Λ − ÂX̂ − B̂2Û of (9) on S
    (extended precision, the user's exact symbols): primal − dual vanishes on the solutions
    of (9), so to first order it is ``Re⟨Γ, R₉⟩`` with ``L₉*(Γ) = ∇(primal − dual)``, L₉ the
    map (X, U') ↦ XΛ − AX − B2'U' at each frequency (a consistent least squares)."""
    Ax, B2x = (M if M.shape[0] == 1 else M[S] for M in (x.A, x.B2))
    Xx, Ux, Lx = extended(Xh), extended(Uh), extended(Lam)
    R9 = (Xx @ Lx - Ax @ Xx - B2x @ Ux).astype(complex)
    nX, nU = fro(Xx), fro(Ux)
    bound = rounding(x.m, nX * fro(Lx), fro(Ax) * nX, fro(B2x) * nU) + (
        nX * x.e["A"] + nU * x.e["B2"]
    )
    m, r = Xh.shape[1], Xh.shape[2]
    first = bnd = 0.0
    for j in range(len(S)):  # row-major vec: vec(XΛ) = (I ⊗ Λᵀ) vec X
        L9 = np.hstack([np.kron(np.eye(m), Lam.T) - np.kron(A[j], np.eye(r)),
                        -np.kron(B2n[j], np.eye(r))])  # fmt: skip
        g = np.concatenate([d_X[j].reshape(-1), d_U[j].reshape(-1)])
        G, *_ = sla.lstsq(L9.conj().T, g)
        e = float(np.real(np.vdot(G.reshape(m, r), R9[j])))
        first -= wS[j] * e  # dual ≈ primal − Re⟨Γ, R₉⟩
        bnd += wS[j] * float(np.linalg.norm(G)) * float(bound[j]) + ADJOINT_RTOL * abs(e)
    return first, bnd


def _least_squares_term(corr, wS) -> float:
    """``Σ_l w_l ‖J δθ‖²`` of backward-stable least-squares solves (second order)."""
    total = 0.0
    for (s, vnorm, rnorm), wl in zip(corr.lstsq, wS, strict=True):
        if s.size == 0 or not s[0] > 0:
            continue
        kappa = s[0] / s[-1]
        total += float(wl) * (EPS * (s[0] * vnorm + rnorm + kappa * rnorm)) ** 2
    return total
