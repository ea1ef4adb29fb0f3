"""Theorem 2's residuals and cost in extended precision, for the ring's error models.

The dense error models (:mod:`patterngen.design.theorem2.accuracy`) cannot compute their
residuals more accurately than their own rounding, so they state that rounding as noise.
The ring's problems are tiny (m × m per frequency), so its models (:mod:`.accuracy`,
:mod:`.evaluate`) evaluate every residual, and Theorem 2's cost formula itself, in
``numpy.clongdouble``, *in the user's data*: the symbols computed in extended precision
from the offset blocks (:meth:`.symbols.RingSymbols.extended`), the weights R_u = D1ᴴD1,
R_y = D2D2ᴴ and cross terms as they are (no normalization), at the computed point (P̂, Q̂,
Ŷ, V̂) taken as exact. So the rounding of the double symbols, of the normalization and of
the design's own evaluation are all *in* these numbers and are computed, signed.
Numpy's extended types have no LAPACK: inverses are refined by Newton–Schulz
(:func:`ld_inv`); products are numpy's own loops (2–4× the time of double at m ≤ 3).

What stays unknown is the rounding of the extended evaluation itself, stated as a bound
``(m + 2)·EPS_X·(the Frobenius norms of the terms)`` (:func:`rounding`; the symbols to
:func:`symbol_error`). On x86-64 ``EPS_X`` = 1.1e-19, a thousandth of the errors it
accompanies; where ``longdouble`` is ``double`` (``EPS_X`` = EPS: macOS arm64, Windows) the
same code computes in double and the bound is the model's whole uncertainty.
"""

from __future__ import annotations

import numpy as np

from ..linalg.rounding import EPS

__all__ = [
    "ADJOINT_RTOL",
    "COVER",
    "EPS",
    "EPS_X",
    "Exact",
    "extended",
    "fro",
    "ld_inv",
    "rounding",
    "rtr",
]

#: Relative accuracy allowed for each term computed with an adjoint solution (a Kronecker
#: LU per frequency, accurate to κ(L)·eps: below this for κ(L) ≤ 10⁹).
ADJOINT_RTOL = 1e-6

#: The dense routes' COVER (the multiple of a noise's standard deviation they state); the
#: ring's bounds are bounds, and its consistency tests use this multiple of them.
COVER = 4.0
#: The unit roundoff of ``numpy.longdouble``: 1.1e-19 on x86-64 (80-bit), 1.9e-34 where it
#: is quad precision, EPS where it is double.
EPS_X = float(np.finfo(np.longdouble).eps)


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


def extended(M) -> np.ndarray:
    """``M`` (a computed double matrix, taken as exact) in ``numpy.clongdouble``."""
    return np.asarray(M).astype(np.clongdouble)


def fro(M) -> np.ndarray:
    """Frobenius norms over the last two axes, as float64 (batched; a norm needs no
    extended precision)."""
    M = np.asarray(M)
    if M.dtype in (np.longdouble, np.clongdouble):
        M = M.astype(complex)
    return np.sqrt(np.sum(np.square(np.abs(M)), axis=(-2, -1)))


def rtr(M) -> np.ndarray:
    """``Re tr M`` over the last two axes (batched, in M's precision)."""
    return np.real(np.einsum("...ii->...", M))


def ld_inv(R) -> np.ndarray:
    """``R⁻¹`` (batched) in ``numpy.clongdouble``: LAPACK's inverse in double refined by
    two Newton–Schulz steps ``X ← X + X(I − RX)`` (each squares the relative error: from
    κ·eps to below ``EPS_X`` for κ(R) ≲ 10⁶).

    Examples
    --------
    >>> R = np.array([[[4.0, 1.0], [1.0, 3.0]]])
    >>> bool(np.abs(ld_inv(R) @ extended(R) - np.eye(2)).max() < 1e-18)
    True
    """
    Rx = extended(R)
    X = extended(np.linalg.inv(np.asarray(R).astype(complex)))
    eye = np.eye(Rx.shape[-1])
    for _ in range(2):
        X = X + X @ (eye - Rx @ X)
    return X


def rounding(m: int, *terms) -> np.ndarray:
    """``(m + 2)·EPS_X·Σ terms``: the bound on the extended evaluation's rounding of a sum of
    products whose Frobenius-norm products are ``terms``, inner dimension at most m."""
    return (m + 2) * EPS_X * sum(np.asarray(t, dtype=float) for t in terms)


class CareResidual:
    """``R = AᴴP + PA − (PB + S)W⁻¹(BᴴP + Sᴴ) + Q`` at a computed P (batched, extended
    precision, the user's exact data), and for an adjoint Z the bound on what its
    evaluation leaves unknown in ``⟨Z, R⟩``: the arithmetic's rounding entrywise,
    ``(m + 2)·EPS_X·Σ|Z|∘(2|Aᴴ||P| + |PB + S||T| + |Q|)`` (T = W⁻¹(BᴴP + Sᴴ)), and the
    data's through the structure, ``2e_A‖PZ‖ + 2e_B‖PZTᴴ‖ + 2e_S‖ZTᴴ‖ + e_W‖TZTᴴ‖ +
    e_Q‖Z‖`` (δAᴴP + PδA; PδB T; δS T; Tᴴ δW T; δQ, each with its Hermitian part).
    """

    def __init__(self, A, B, Q, Winv, S, P, errors) -> None:
        Px = extended(P)
        AhP = _h(A) @ Px
        PBS = Px @ B + S
        T = Winv @ _h(PBS)
        self.R = (AhP + _h(AhP) - PBS @ T + Q).astype(complex)
        Td = T.astype(complex)
        absA = np.abs(_h(A).astype(complex))  # magnitudes need no extended precision
        self._mag = (2 * (absA @ np.abs(P)) + np.abs(PBS.astype(complex)) @ np.abs(Td)
                     + np.abs(Q.astype(complex)))  # fmt: skip
        self._P, self._T, self._m = P, Td, A.shape[-1]
        self._e = errors  # e_A, e_B, e_S, e_W, e_Q (Frobenius, per frequency or constant)

    def effect(self, Z) -> tuple[np.ndarray, np.ndarray]:
        """``(Re⟨Z_k, R_k⟩, bound_k)`` per frequency."""
        first = np.real(np.sum(np.conj(Z) * self.R, axis=(-2, -1)))
        e_A, e_B, e_S, e_W, e_Q = self._e
        ZT = Z @ _h(self._T)
        bound = rounding(self._m, np.sum(np.abs(Z) * self._mag, axis=(-2, -1))) + (
            2 * e_A * fro(self._P @ Z) + 2 * e_B * fro(self._P @ ZT) + 2 * e_S * fro(ZT)
            + e_W * fro(self._T @ ZT) + e_Q * fro(Z)
        )  # fmt: skip
        return first, bound


def _once(v):
    """A batch of symbols, kept once when it is the same at every frequency (an offset-0
    block): products of such symbols are formed once and broadcast."""
    return v[:1] if bool(np.all(v == v[:1])) else v


def _at(M, S):
    """``M`` at the frequencies S (all of them, once, for a batch of size 1)."""
    return M if M.shape[0] == 1 else M[S]


class Exact:
    """The user's symbols at the representatives in extended precision, with the weights
    and cross terms of (47), and bounds ``e[name]`` on their own rounding
    (``2·EPS_X·Σ_o‖M_o‖_F``: each phase and product to a few units)."""

    def __init__(self, sym) -> None:
        self.m = sym.A.shape[1]
        for name in ("A", "B1", "B2", "C1", "D1", "C2", "D2"):
            setattr(self, name, _once(sym.extended(name)))
        self.e = {name: 2 * EPS_X * sum(float(np.linalg.norm(B)) for B in blocks.values())
                  for name, blocks in sym.blocks.items()}  # fmt: skip
        self.Ru, self.Ry = _h(self.D1) @ self.D1, self.D2 @ _h(self.D2)
        self.Ru_inv, self.Ry_inv = ld_inv(self.Ru), ld_inv(self.Ry)
        self.Sc, self.Sf = _h(self.C1) @ self.D1, self.B1 @ _h(self.D2)  # cross terms

    def care_residuals(self, P, Q):
        """The residuals of (47 at k) at P̂ (LQR) and Q̂ (Kalman) in the user's data:
        ``(CareResidual, CareResidual)``."""
        e = self.e
        nD1, nC1, nD2, nB1 = fro(self.D1), fro(self.C1), fro(self.D2), fro(self.B1)
        lqr = CareResidual(self.A, self.B2, _h(self.C1) @ self.C1, self.Ru_inv, self.Sc, P,
                           (e["A"], e["B2"], e["C1"] * nD1 + nC1 * e["D1"], 2 * nD1 * e["D1"],
                            2 * nC1 * e["C1"]))  # fmt: skip
        kal = CareResidual(_h(self.A), _h(self.C2), self.B1 @ _h(self.B1), self.Ry_inv,
                           self.Sf, Q, (e["A"], e["C2"], e["B1"] * nD2 + nB1 * e["D2"],
                                        2 * nD2 * e["D2"], 2 * nB1 * e["B1"]))  # fmt: skip
        return lqr, kal

    def gains(self, P, Q):
        """The user-signal gains at P̂, Q̂: ``K = −R_u⁻¹(B2ᴴP + S_cᴴ)``,
        ``F = −(QC2ᴴ + S_f)R_y⁻¹``."""
        K = -self.Ru_inv @ (_h(self.B2) @ extended(P) + _h(self.Sc))
        F = -(extended(Q) @ _h(self.C2) + self.Sf) @ self.Ry_inv
        return K, F

    def costs(self, S, w, P, Q, X, U, Y, V):
        """Both forms of ϱ (:mod:`.vtilde`'s expansions, user signals) at (P̂, Q̂, Ŷ, V̂),
        in extended precision: ``((primal, dual), (bound_p, bound_d), pattern_size)`` —
        values as longdouble, bounds on their rounding, and the Frobenius size of the
        pattern terms (the scale of the double evaluation's cancellation)."""
        m = self.m
        K, F = self.gains(P, Q)
        Px, Qx = extended(P), extended(Q)
        B1, C1, Ru, Ry = self.B1, self.C1, self.Ru, self.Ry
        nP, nQ, nK, nF = fro(Px), fro(Qx), fro(K), fro(F)
        lqg_p = rtr(_h(B1) @ Px @ B1) + rtr(Ru @ K @ Qx @ _h(K))
        lqg_d = rtr(C1 @ Qx @ _h(C1)) + rtr(Ry @ _h(F) @ Px @ F)
        b_p = rounding(m, fro(B1) ** 2 * nP, fro(Ru) * nK**2 * nQ)
        b_d = rounding(m, fro(C1) ** 2 * nQ, fro(Ry) * nF**2 * nP)
        # the pattern's terms on S (X̂, Û, Ŷ, V̂ there)
        wS = w[S]
        p, q, k, f = Px[S], Qx[S], K[S], F[S]
        b1, c1, d1, d2, ru, ry = (_at(M, S) for M in (B1, C1, self.D1, self.D2, Ru, Ry))
        X, U, Y, V = (extended(M) for M in (X, U, Y, V))
        N = U - k @ X  # U − 𝒦X
        Dl = Y @ b1 + V @ d2  # Δ = YB1 + VD2
        Z = c1 @ X + d1 @ U  # (12)
        Vt = Y @ f - V  # Ṽ = Y𝓕 − V

        def gram(A, M, B):  # Σ_{l∈S} w_l Re(A_lᴴ M_l B_l)
            return np.real(np.einsum("l,lia,lij,ljb->ab", wS, np.conj(A), np.broadcast_to(
                M, (len(wS), A.shape[1], B.shape[1])), B))  # fmt: skip

        G_x, G_n, G_z = gram(X, p, X), gram(N, ru, N), gram(Z, np.eye(Z.shape[1]), Z)
        terms_p = (-2 * rtr(_h(b1) @ p @ X @ Dl), rtr(_h(Dl) @ G_x @ Dl),
                   2 * rtr(_h(k) @ ru @ N @ Y @ q), rtr(Y @ q @ _h(Y) @ G_n))  # fmt: skip
        terms_d = (-2 * rtr(Z @ Y @ q @ _h(c1)), rtr(Y @ q @ _h(Y) @ G_z),
                   -2 * rtr(ry @ _h(f) @ p @ X @ Vt), rtr(Vt @ ry @ _h(Vt) @ G_x))  # fmt: skip
        nX, nY, nD, nN, nZ, nV = fro(X), fro(Y), fro(Dl), fro(N), fro(Z), fro(Vt)
        size_p = (2 * fro(b1) * nP[S] * nX * nD + fro(G_x) * nD**2
                  + 2 * nK[S] * fro(ru) * nN * nY * nQ[S] + nY**2 * nQ[S] * fro(G_n))  # fmt: skip
        size_d = (2 * nZ * nY * nQ[S] * fro(c1) + nY**2 * nQ[S] * fro(G_z)
                  + 2 * fro(ry) * nF[S] * nP[S] * nX * nV + nV**2 * fro(ry) * fro(G_x))  # fmt: skip
        primal = np.sum(w * lqg_p) + np.sum(wS * sum(terms_p))
        dual = np.sum(w * lqg_d) + np.sum(wS * sum(terms_d))
        bounds = (float(np.sum(w * b_p) + np.sum(wS * rounding(m, size_p))),
                  float(np.sum(w * b_d) + np.sum(wS * rounding(m, size_d))))  # fmt: skip
        return (primal, dual), bounds, float(np.sum(wS * (size_p + size_d)))
