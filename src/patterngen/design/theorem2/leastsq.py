"""Theorem 2's cost ϱ minimized over the solution set of (25): one linear least squares.

Everything here is in the normalized signals of :mod:`patterngen.problem.normalize`
(``D1ᵀD1 = I``, ``D2D2ᵀ = I``, cross terms allowed), with the gains of
:mod:`patterngen.design.theorem2.riccati`, for both time bases.

**The unknowns** (SPEC-NOTES §3). With Ṽ := Y𝓕 − V, (25) is ``Y(A + 𝓕C2) − ΛY = ṼC2``,
which fixes Y = Y(Ṽ) linearly and uniquely even when spec(A) ∩ spec(Λ) ≠ ∅, because
A + 𝓕C2 is stable and Λ has no stable eigenvalue. With Δ := Y B_F − Ṽ D2
(B_F := B1 + 𝓕D2) and N := U − 𝒦X, ``B_o = TB1 − XVD2 = B1 − XΔ`` and
``K_o = 𝒦T + UY = 𝒦 + NY`` (38). In discrete time a second unknown is the direct term D
of (48d) (n_u × n_y); the cost is (cost.py)

    ϱ = ‖L_pᵀ(B1 − GΞ)‖²_F + ‖D‖²_F + ‖L_rᵀ(𝒦 + NY − DC2)L_q‖²_F,
    G = [X, B2],  Ξ = [Δ; −D D2],  𝒫 = L_pL_pᵀ,  𝒬 = L_qL_qᵀ,  R̃ = L_rL_rᵀ,

and in continuous time the same with D = 0, R̃ = I and G = X (Theorem 2's
``tr(𝒫B_oB_oᵀ) + tr(𝒬K_oᵀK_o)``). It is linear in θ = (vec Ṽ[, vec D]):
``ϱ = const + ‖Jθ − b‖²``.

**Accuracy of the reduction.** The first term is reduced with the QR factorization of
L_pᵀG, ``‖L_pᵀB1 − QRΞ‖² = ‖L_pᵀB1‖² − ‖c‖² + ‖RΞ − c‖²`` with ``c = QᵀL_pᵀB1``, and in
continuous time the last one with the QR factorization of N. An earlier reduction through
the Gram matrix GᵀPG lost the directions of G that 𝒫 weighs little: with cond(Xᵀ𝒫X) =
2e12 (a random n = 200 plant, X from a random U through (9)) its minimizer was 2.3e-10
worse than the optimum in extended precision (tests/precise.py); the QR form is exact
there to the last digit. Only ``const`` cancels (it does not move the minimizer, and the
reported cost is the primal ϱ, not the least-squares objective).

Why ϱ and (48) keep their form with cross terms: Lemma 4 reduces Problem 2, for fixed
(Y, V), to the standard H2 problem of the augmented plant (37), which has the same
``B2, D1, C2, D2`` as (1) and ``B_o``, ``C_o`` in place of B1 and C1; Appendix D's algebra
uses only ``D1ᵀD1 = I`` and ``D2D2ᵀ = I``, which the normalization provides, never
``D1ᵀC1 = 0`` or ``B1D2ᵀ = 0``. ``tests/test_regular.py`` checks it against scipy's
cross-term CAREs, SLICOT SB10HD, Theorem 1's LMI and random controllers.

:class:`LeastSquares` computes the parts that do not depend on (X, U) once (the map
Ṽ ↦ Y, O(r n³)), so that each (X, U) costs O(r² n_y (n + n_w)) more — what Problem 1 needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

from ...errors import VerificationError
from ...problem.regulator import dual_regulator_basis

__all__ = [
    "LSTSQ_RCOND",
    "DualPart",
    "LeastSquares",
    "LeastSquaresSolution",
    "dual_part",
    "dual_part_after_kalman",
    "psd_factor",
]

#: Singular values of J below this fraction of the largest are rounding: a direction of
#: (Ṽ, D) that does not reach the cost (e.g. the row of Ṽ for a coordinate of ρ that is
#: invisible in both X and U − 𝒦X, as in Table I (v), where X has a zero column), whose
#: computed column is ~1e-16·‖J‖ of noise. The minimum-norm solution leaves it at zero;
#: with LAPACK's default cutoff (eps) it picked up a component ~1e12 and broke the
#: self-checks on the sampled cart–pendulum.
LSTSQ_RCOND = 1e-12


@dataclass(frozen=True)
class LeastSquaresSolution:
    """The optimal generator gain (and direct term) for one (X, U), normalized signals.

    Attributes
    ----------
    Vtilde : (r, n_y) ndarray
        Ṽ = Y𝓕 − V.
    D : (n_u, n_y) ndarray or None
        The direct term of (48d) (discrete time); None in continuous time.
    Y : (r, n) ndarray
    objective : float
        ϱ at the optimum, from the least-squares residual (``const`` cancels: an algebra
        check, not the reported cost).
    stationarity : float
        ‖Jᵀ(Jθ − b)‖ relative to its rounding scale (0 at an exact minimizer).
    residual : ndarray
        ``J θ − b``, the least-squares residual (for gradients, Problem 1).
    singular_values : ndarray
        Those of J (its conditioning).
    objective_scale : float
        The size of the terms that cancel in ``objective`` (the scale of its rounding).
    unrealized : (float, float)
        ``(decrease, norm)``: how much lower the objective would be, and the norm θ would
        need, along the directions that the ``LSTSQ_RCOND`` cutoff dropped (``(0, 0)``
        when none was dropped). A decrease that is not rounding means the optimum needs a
        generator gain that floating point cannot realize (the pipeline refuses it).
    """

    Vtilde: np.ndarray
    D: np.ndarray | None
    Y: np.ndarray
    objective: float
    stationarity: float
    residual: np.ndarray
    singular_values: np.ndarray
    objective_scale: float = 0.0
    unrealized: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True, eq=False)
class DualPart:
    """The parts of :class:`LeastSquares` that need only 𝒬 and 𝓕' (not 𝒫, not (X, U)).

    A design computes them right after the Kalman equation, in the process that solved it
    (:func:`patterngen.linalg.care_pair.care_pair`'s ``then``).
    """

    Yb: np.ndarray  # (m, r, n): Y of (25) for Ṽ = E_ij
    Lq: np.ndarray  # 𝒬 = L_q L_qᵀ
    Delta: np.ndarray  # Δ for Ṽ = E_ij
    YLq: np.ndarray
    sylvester: object = None  # the PatternSylvester of (25)'s map (accuracy.py)


def dual_part(A, B1, C2, D2, Lam, Q, F) -> DualPart:
    """:class:`DualPart` of the normalized data, 𝒬 and 𝓕'."""
    r, ny, nw = Lam.shape[0], C2.shape[0], B1.shape[1]
    m = r * ny
    Yb, S = dual_regulator_basis(A, C2, Lam, F, solver=True)  # (m, r, n): Y for Ṽ = E_ij
    Lq = psd_factor(Q)
    E = np.zeros((m, r, nw))
    for i in range(r):
        E[i * ny : (i + 1) * ny, i, :] = D2  # Ṽ D2 for Ṽ = E_ij
    return DualPart(Yb, Lq, Yb @ (B1 + F @ D2) - E, Yb @ Lq, S)  # Δ = Y(B1 + 𝓕'D2) − ṼD2


def dual_part_after_kalman(A, B1, C2, D2, Lam, kal) -> DualPart:
    """:func:`dual_part` from the Kalman equation's solution (𝒬 = P, 𝓕' = Kᵀ)."""
    return dual_part(A, B1, C2, D2, Lam, kal.P, kal.K.T)


class LeastSquares:
    """min over θ = (Ṽ[, D]) of ϱ for a fixed plant, pattern and Riccati pair (module doc).

    Parameters
    ----------
    A, B1, B2, C2, D2 : ndarray
        The (normalized) plant data.
    Lam : (r, r) ndarray
    P, K, Q, F : ndarray
        𝒫, 𝒦', 𝒬, 𝓕' (normalized signals).
    R_tilde : (n_u, n_u) ndarray or None
        R̃ = I + B2'ᵀ𝒫B2' with ``direct`` (discrete time).
    direct : bool
        Whether the direct term D of (48d) is an unknown (discrete time).
    dual : DualPart, optional
        Precomputed (:func:`dual_part`).
    """

    def __init__(
        self, A, B1, B2, C2, D2, Lam, P, K, Q, F, *, R_tilde=None, direct=False, dual=None
    ):
        self.B1, self.B2, self.C2, self.D2 = B1, B2, C2, D2
        self.P, self.K, self.Q, self.F = P, K, Q, F
        self.direct = bool(direct)
        self.r, self.ny, self.nu = Lam.shape[0], C2.shape[0], B2.shape[1]
        self.shape = (self.r, self.ny)
        d = dual_part(A, B1, C2, D2, Lam, Q, F) if dual is None else dual
        self.Yb, self.Lq, self.Delta, self.YLq = d.Yb, d.Lq, d.Delta, d.YLq
        self.Lr = np.linalg.cholesky((R_tilde + R_tilde.T) / 2) if self.direct else None
        self.KLq = K @ self.Lq

    @cached_property
    def Lp(self) -> np.ndarray:
        """``L_p`` with ``𝒫 = L_pL_pᵀ`` (pivoted Cholesky; computed on first use)."""
        return psd_factor(self.P)

    @cached_property
    def _LpB1(self) -> np.ndarray:
        return self.Lp.T @ self.B1

    @cached_property
    def h2(self) -> float:
        """tr(B1ᵀ𝒫B1) + tr(𝒦𝒬𝒦ᵀ): ϱ(0, 0) in continuous time."""
        return float(np.sum(self._LpB1 * self._LpB1) + np.sum(self.KLq * self.KLq))

    def system(self, X, U):
        """``(J, b, const)`` with ϱ(θ) = const + ‖Jθ − b‖² at this (X, U)."""
        return self._system(X, U)[:3]

    def _system(self, X, U):
        """:meth:`system` and the size of the terms that cancel in ``const``."""
        m_v, r = self.Yb.shape[0], self.r
        G = np.hstack([X, self.B2]) if self.direct else X
        Qg, Rg = np.linalg.qr(self.Lp.T @ G)  # L_pᵀG = QR: no Gram matrix (module doc)
        c = Qg.T @ self._LpB1
        N = U - self.K @ X
        # Ṽ = E_ij: Ξ = [Δ_ij; 0]
        rows1 = np.einsum("ka,maw->mkw", Rg[:, :r], self.Delta).reshape(m_v, -1)
        const = float(np.sum(self._LpB1 * self._LpB1) - np.sum(c * c))
        scale = float(np.sum(self._LpB1 * self._LpB1) + np.sum(c * c))
        if not self.direct:
            Qn, Rn = np.linalg.qr(N)  # ‖(𝒦 + NY)L_q‖² reduced through N = QR
            Dn = Qn.T @ self.KLq
            rows3 = np.einsum("ka,maq->mkq", Rn, self.YLq).reshape(m_v, -1)
            J = np.hstack([rows1, rows3]).T
            b = np.concatenate([c.ravel(), -Dn.ravel()])
            const += float(np.sum(self.KLq * self.KLq) - np.sum(Dn * Dn))
            scale += float(np.sum(self.KLq * self.KLq) + np.sum(Dn * Dn))
            return J, b, const, scale
        nu, ny = self.nu, self.ny
        m_d = nu * ny
        LrT = self.Lr.T
        rows3 = np.einsum("ua,maq->muq", LrT @ N, self.YLq).reshape(m_v, -1)
        Ed = np.eye(m_d).reshape(m_d, nu, ny)  # D = E_kl: Ξ = [0; −E_kl D2]
        d1 = -np.einsum("ka,maw->mkw", Rg[:, r:], Ed @ self.D2).reshape(m_d, -1)
        d3 = -np.einsum("ua,maq->muq", LrT, Ed @ (self.C2 @ self.Lq)).reshape(m_d, -1)
        J = np.vstack(
            [
                np.hstack([rows1, np.zeros((m_v, m_d)), rows3]),
                np.hstack([d1, Ed.reshape(m_d, -1), d3]),
            ]
        ).T
        b = np.concatenate([c.ravel(), np.zeros(m_d), -(LrT @ self.KLq).ravel()])
        return J, b, const, scale

    def solve(self, X, U) -> LeastSquaresSolution:
        """The minimizer θ (minimum-norm where it is not unique)."""
        J, b, const, scale_c = self._system(X, U)
        theta, sv, unrealized = _min_norm(J, b)
        res = J @ theta - b
        grad = J.T @ res
        nJ = np.linalg.norm(J)
        scale = nJ * (nJ * np.linalg.norm(theta) + np.linalg.norm(b))
        m_v = self.Yb.shape[0]
        v = theta[:m_v]
        return LeastSquaresSolution(
            Vtilde=v.reshape(self.shape),
            D=theta[m_v:].reshape(self.nu, self.ny) if self.direct else None,
            Y=np.tensordot(v, self.Yb, 1),
            objective=float(const + res @ res),
            stationarity=float(np.linalg.norm(grad) / scale) if scale > 0 else 0.0,
            residual=res,
            singular_values=np.asarray(sv),
            objective_scale=scale_c + float(np.sum(b * b)),
            unrealized=unrealized,
        )


def _min_norm(J, b):
    """The minimum-norm least-squares solution with the ``LSTSQ_RCOND`` cutoff, by SVD.

    Unknowns whose column of J is at rounding level against the largest (an exactly zero
    column, or one of ~1e-16·‖J‖: a coordinate of ρ that neither X nor U − 𝒦X sees, as in
    Table I (ii)–(v)) do not reach the cost and are left at zero. Among the others, a
    singular value below the cutoff is a near-dependency of unknowns that do reach the
    cost: the decrease of the objective along it, (uᵢᵀb)², is what the optimum would need
    a gain of ~|uᵢᵀb|/σᵢ for (e.g. X nearly losing rank on a Jordan block of Λ, the trap of
    Problem 1). Returns ``(θ, singular values, (decrease, gain))``.
    """
    theta = np.zeros(J.shape[1])
    norms = np.linalg.norm(J, axis=0)
    if J.shape[0] == 0 or not np.any(norms):
        return theta, np.zeros(0), (0.0, 0.0)
    reach = norms > LSTSQ_RCOND * norms.max()
    Uu, sv, Vt = sla.svd(J[:, reach], full_matrices=False, lapack_driver="gesdd")
    keep = sv > LSTSQ_RCOND * sv[0]
    proj = Uu.T @ b
    theta[reach] = Vt[keep].T @ (proj[keep] / sv[keep])
    lost = proj[~keep]
    gain = float(np.linalg.norm(lost / np.maximum(sv[~keep], np.finfo(float).tiny)))
    return theta, sv, (float(lost @ lost), gain if lost.size else 0.0)


def psd_factor(M):
    """``L`` with ``M = L Lᵀ`` for a PSD M (k = rank columns), by pivoted Cholesky (?pstrf)."""
    n = M.shape[0]
    c, piv, rank, info = lapack.dpstrf((M + M.T) / 2, lower=1)
    if info < 0:
        raise VerificationError(f"pivoted Cholesky of a Riccati solution failed (info = {info})")
    L = np.tril(c)[:, :rank]
    out = np.zeros((n, rank))
    out[piv - 1] = L
    return out
