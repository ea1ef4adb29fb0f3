"""Theorem 2's cost ϱ(Y, V) and its minimization over the solution set of (25).

Everything here is in the normalized signals of :mod:`patterngen.normalize`
(``D1ᵀD1 = I``, ``D2D2ᵀ = I``, cross terms allowed), with the gains of
:mod:`patterngen.design.h2`.

**Why ϱ and (48) keep their form with cross terms.** Lemma 4 reduces Problem 2, for fixed
(Y, V), to the standard H2 problem of the augmented plant (37), which has the same
``B2, D1, C2, D2`` as (1) and ``B_o = TB1 − XVD2``, ``C_o = C1T − D1UY`` in place of B1
and C1. Its own Riccati equations would involve the cross terms ``C_oᵀD1`` and
``B_oD2ᵀ``; Appendix D shows that, after the change of state ``T χ_o``, the optimal cost of
(37) is the H2 cost of the central controller built from the Riccati pair of the plant
(1) itself — the Lemma-5 gains 𝒦 = −(B2ᵀ𝒫 + D1ᵀC1), 𝓕 = −(𝒬C2ᵀ + B1D2ᵀ) carry the cross
terms of (1), and the (Y, V)-dependent parts enter only through ``K_o = 𝒦T + UY`` and
``F_o = XV + T𝓕``, linearly. Nowhere does that algebra use ``D1ᵀC1 = 0`` or ``B1D2ᵀ = 0``:
only ``D1ᵀD1 = I`` and ``D2D2ᵀ = I``, which the normalization provides. So

    ϱ(Y, V) = tr(𝒫B_oB_oᵀ) + tr(𝒬K_oᵀK_o) = tr(𝒬C_oᵀC_o) + tr(𝒫F_oF_oᵀ)

with the cross-term gains, and (48) is optimal with them. This module does not rely on the
argument: ``tests/test_regular.py`` checks, on random regular plants with both cross
terms, that the two forms agree, that ϱ equals the independent ``transient_cost`` of (48)
for any (Y, V) solving (25), that it equals Theorem 1's LMI optimum, and that no random
admissible controller beats it.

**The minimization** (SPEC-NOTES §3). With Ṽ := Y𝓕 − V, (25) is
``Y(A + 𝓕C2) − ΛY = ṼC2``, so Y = Y(Ṽ) is linear and unique, and with
Δ := Y B_F − Ṽ D2 (B_F := B1 + 𝓕D2) and N := U − 𝒦X,
B_o = B1 − XΔ and K_o = 𝒦 + NY, so

    tr(𝒫B_oB_oᵀ) = tr(B1ᵀ𝒫B1) − ‖c‖² + ‖L_xᵀΔ − c‖²,   L_xL_xᵀ = Xᵀ𝒫X, L_x c = Xᵀ𝒫B1,
    tr(𝒬K_oᵀK_o) = tr(𝒦𝒬𝒦ᵀ) − ‖D‖² + ‖L_nᵀY L_q + D‖²,  L_nL_nᵀ = NᵀN, L_qL_qᵀ = 𝒬,
                                                       L_n D = Nᵀ𝒦L_q,

an unconstrained linear least-squares problem in the r·n_y entries of Ṽ.
:class:`VtildeProblem` computes the parts that do not depend on (X, U) once (the map
Ṽ ↦ Y, O(r n³)), so that each (X, U) costs O(r² n_y (n + n_w)) more — what Problem 1
needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

from ..errors import VerificationError
from ..regulator import dual_regulator_basis

__all__ = [
    "DualPart",
    "VtildeProblem",
    "VtildeSolution",
    "dual_part",
    "dual_part_after_kalman",
    "varrho_normalized",
]


def varrho_normalized(B1, C1, D1, D2, X, U, Y, V, P, Q, K, F) -> tuple[float, float]:
    """Both expressions of ϱ(Y, V), ``(primal, dual)``, in normalized signals.

    primal = tr(𝒫 B_o B_oᵀ + 𝒬 K_oᵀ K_o),  K_o = 𝒦T + UY,
    dual   = tr(𝒬 C_oᵀ C_o + 𝒫 F_o F_oᵀ),  F_o = XV + T𝓕,
    with T = I − XY, B_o = T B1 − X V D2, C_o = C1 T − D1 U Y (38).
    """
    T = np.eye(X.shape[0]) - X @ Y  # (38)
    Bo = T @ B1 - X @ V @ D2  # (38)
    Co = C1 @ T - D1 @ U @ Y  # (38)
    Ko = K @ T + U @ Y  # Theorem 2
    Fo = X @ V + T @ F  # Theorem 2
    primal = np.sum((P @ Bo) * Bo) + np.sum((Ko @ Q) * Ko)
    dual = np.sum((Co @ Q) * Co) + np.sum((P @ Fo) * Fo)
    return float(primal), float(dual)


@dataclass(frozen=True)
class VtildeSolution:
    """The optimal generator gain for one (X, U).

    Attributes
    ----------
    Vtilde : (r, n_y) ndarray
        Ṽ = Y𝓕 − V (normalized signals).
    Y : (r, n) ndarray
    objective : float
        ϱ at the optimum, from the least-squares residual.
    stationarity : float
        ‖Jᵀ(Jṽ − b)‖ relative to its rounding scale (0 at an exact minimizer).
    residual : ndarray
        ``J ṽ − b``, the least-squares residual (for gradients, Problem 1).
    """

    Vtilde: np.ndarray
    Y: np.ndarray
    objective: float
    stationarity: float
    residual: np.ndarray


@dataclass(frozen=True, eq=False)
class DualPart:
    """The parts of :class:`VtildeProblem` that need only 𝒬 and 𝓕' (not 𝒫, not (X, U)).

    A design computes them right after the Kalman equation, in the process that solved it
    (:func:`patterngen.linalg.care_pair.care_pair`'s ``then``).
    """

    Yb: np.ndarray  # (m, r, n): Y of (25) for Ṽ = E_ij
    Lq: np.ndarray  # 𝒬 = L_q L_qᵀ
    Delta: np.ndarray  # Δ for Ṽ = E_ij
    YLq: np.ndarray


def dual_part(A, B1, C2, D2, Lam, Q, F) -> DualPart:
    """:class:`DualPart` of the normalized data, 𝒬 and 𝓕'."""
    r, ny, nw = Lam.shape[0], C2.shape[0], B1.shape[1]
    m = r * ny
    Yb = dual_regulator_basis(A, C2, Lam, F)  # (m, r, n): Y for Ṽ = E_ij
    Lq = _psd_factor_large(Q)
    E = np.zeros((m, r, nw))
    for i in range(r):
        E[i * ny : (i + 1) * ny, i, :] = D2  # Ṽ D2 for Ṽ = E_ij
    return DualPart(Yb, Lq, Yb @ (B1 + F @ D2) - E, Yb @ Lq)  # Δ = Y(B1 + 𝓕'D2) − ṼD2


def dual_part_after_kalman(A, B1, C2, D2, Lam, kal) -> DualPart:
    """:func:`dual_part` from the Kalman equation's solution (𝒬 = P, 𝓕' = Kᵀ)."""
    return dual_part(A, B1, C2, D2, Lam, kal.P, kal.K.T)


class VtildeProblem:
    """min over Ṽ of ϱ for a fixed plant, pattern and Riccati pair (module docstring).

    Parameters
    ----------
    A, B1, C2, D2 : ndarray
        The (normalized) plant data.
    Lam : (r, r) ndarray
    P, K, Q, F : ndarray
        𝒫, 𝒦', 𝒬, 𝓕' (normalized signals).
    """

    def __init__(self, A, B1, C2, D2, Lam, P, K, Q, F, *, dual: DualPart | None = None):
        self.B1, self.D2, self.P, self.K, self.Q, self.F = B1, D2, P, K, Q, F
        self.shape = (Lam.shape[0], C2.shape[0])
        d = dual_part(A, B1, C2, D2, Lam, Q, F) if dual is None else dual
        self.Yb, self.Lq, self.Delta, self.YLq = d.Yb, d.Lq, d.Delta, d.YLq
        self._tr_p = np.sum(B1 * (P @ B1))  # tr(B1ᵀ𝒫B1)
        self._tr_q = np.sum(K * (K @ Q))  # tr(𝒦𝒬𝒦ᵀ)
        self.h2 = float(self._tr_p + self._tr_q)  # ϱ(0, 0)

    @cached_property
    def Lp(self) -> np.ndarray:
        """``L_p`` with ``𝒫 = L_pL_pᵀ`` (pivoted Cholesky; computed on first use)."""
        return _psd_factor_large(self.P)

    def system(self, X, U):
        """``(J, b, const)`` with ϱ(Ṽ) = const + ‖J vec Ṽ − b‖² at this (X, U)."""
        m = self.Yb.shape[0]
        N = U - self.K @ X
        Lx, Lx_pinv = _psd_factor(X.T @ self.P @ X)
        Ln, Ln_pinv = _psd_factor(N.T @ N)
        c = Lx_pinv @ (X.T @ self.P @ self.B1)
        D = Ln_pinv @ (N.T @ self.K @ self.Lq)
        J1 = np.einsum("rk,mrw->mkw", Lx, self.Delta).reshape(m, -1)
        J2 = np.einsum("rk,mrq->mkq", Ln, self.YLq).reshape(m, -1)
        J = np.hstack([J1, J2]).T
        b = np.concatenate([c.ravel(), -D.ravel()])
        const = self._tr_p - c.ravel() @ c.ravel() + self._tr_q - D.ravel() @ D.ravel()
        return J, b, float(const)

    def solve(self, X, U) -> VtildeSolution:
        """The minimizing Ṽ (minimum-norm where the minimizer is not unique)."""
        J, b, const = self.system(X, U)
        if J.shape[0] == 0 or not np.any(J):
            v = np.zeros(J.shape[1])
        else:
            v, *_ = sla.lstsq(J, b, lapack_driver="gelsd")
        res = J @ v - b
        grad = J.T @ res
        nJ = np.linalg.norm(J)
        scale = nJ * (nJ * np.linalg.norm(v) + np.linalg.norm(b))
        Y = np.tensordot(v, self.Yb, 1)
        return VtildeSolution(
            Vtilde=v.reshape(self.shape),
            Y=Y,
            objective=float(const + res @ res),
            stationarity=float(np.linalg.norm(grad) / scale) if scale > 0 else 0.0,
            residual=res,
        )


def _psd_factor(M):
    """``L`` (k columns) with ``M = L Lᵀ`` for a small PSD M, and the pseudo-inverse of L."""
    w, E = np.linalg.eigh((M + M.T) / 2)
    keep = w > max(w.max(initial=0.0), 0.0) * M.shape[0] * 1e-14
    L = E[:, keep] * np.sqrt(w[keep])
    return L, (E[:, keep] / np.sqrt(w[keep])).T


def _psd_factor_large(M):
    """``L`` with ``M = L Lᵀ`` for a large PSD M, by pivoted Cholesky (LAPACK ?pstrf)."""
    n = M.shape[0]
    c, piv, rank, info = lapack.dpstrf((M + M.T) / 2, lower=1)
    if info < 0:
        raise VerificationError(f"pivoted Cholesky of 𝒬 failed (info = {info})")
    L = np.tril(c)[:, :rank]
    out = np.zeros((n, rank))
    out[piv - 1] = L
    return out
