"""The minimization of ϱ_d(Y, V, D) over (25) and the direct term: one linear least squares.

Everything here is in the normalized signals of :mod:`patterngen.normalize`
(``D1ᵀD1 = I``, ``D2D2ᵀ = I``), with the DARE gains of
:mod:`patterngen.design.discrete_h2`. It mirrors :mod:`patterngen.design.vtilde`, the
continuous least squares, and differs from it in two places.

**Same algebra.** With Ṽ := Y𝓕 − V, (25) is ``Y(A + 𝓕C2) − ΛY = ṼC2`` (SPEC-NOTES §3);
A + 𝓕C2 is Schur stable and Λ has no eigenvalue inside the unit circle, so the spectra are
disjoint and Y = Y(Ṽ) is linear and unique (:func:`~patterngen.regulator.dual_regulator_basis`,
unchanged). As in vtilde, with Δ := Y B_F − Ṽ D2 (B_F := B1 + 𝓕D2) and N := U − 𝒦X,
``B_o = B1 − XΔ`` and ``K_o = 𝒦T + UY = 𝒦 + NY``.

**Difference 1: a second unknown, the direct term D** (n_u × n_y). The primal form is

    ϱ_d = ‖𝒫^{1/2}(B1 − GΞ)‖²_F + ‖D‖²_F + ‖R̃^{1/2}(𝒦 + NY − DC2)𝒬^{1/2}‖²_F,
    G := [X, B2],  Ξ := [Δ; −D D2],

linear in θ = (vec Ṽ, vec D), so it is ``const + ‖Jθ − b‖²`` with r·n_y + n_u·n_y
unknowns. The first term is reduced as in vtilde, with G in place of X:
``tr(B1ᵀ𝒫B1) − ‖c‖² + ‖L_gᵀΞ − c‖²``, ``L_gL_gᵀ = Gᵀ𝒫G``, ``L_g c = Gᵀ𝒫B1``.

**Difference 2: the weight R̃ = I + B2ᵀ𝒫B2** (the continuous limit is I) in the third
term, which is therefore kept as it is (n_u rows per column of 𝒬^{1/2}) rather than
reduced through NᵀN: D enters it through −DC2, beside NY.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..regulator import dual_regulator_basis
from .vtilde import _psd_factor, _psd_factor_large

__all__ = ["LSTSQ_RCOND", "DiscreteLeastSquares", "DiscreteSolution"]

#: Singular values of J below this fraction of the largest are rounding: a direction of
#: (Ṽ, D) that does not reach the cost (e.g. the row of Ṽ for a coordinate of ρ that is
#: invisible in both X and U − 𝒦X, as in Table I (v), where X has a zero column), whose
#: computed column is ~1e-16·‖J‖ of noise. The minimum-norm solution leaves it at zero;
#: with LAPACK's default cutoff (eps) it picked up a component ~1e12 and broke the
#: self-checks on the sampled cart–pendulum.
LSTSQ_RCOND = 1e-12


@dataclass(frozen=True)
class DiscreteSolution:
    """The optimal generator gain and direct term for one (X, U) (normalized signals).

    Attributes
    ----------
    Vtilde : (r, n_y) ndarray
        Ṽ = Y𝓕 − V.
    D : (n_u, n_y) ndarray
        The direct term of (48d), from the innovation y − C2x̂ to u.
    Y : (r, n) ndarray
    objective : float
        ϱ_d at the optimum, from the least-squares residual.
    stationarity : float
        ‖Jᵀ(Jθ − b)‖ relative to its rounding scale (0 at an exact minimizer).
    """

    Vtilde: np.ndarray
    D: np.ndarray
    Y: np.ndarray
    objective: float
    stationarity: float


class DiscreteLeastSquares:
    """min over (Ṽ, D) of ϱ_d for a fixed discrete plant, pattern and DARE pair.

    Parameters
    ----------
    A, B1, B2, C2, D2 : ndarray
        The (normalized) plant data.
    Lam : (r, r) ndarray
    P, K, Rt, Q, F : ndarray
        𝒫, 𝒦', R̃ = I + B2'ᵀ𝒫B2', 𝒬, 𝓕' (normalized signals).
    """

    def __init__(self, A, B1, B2, C2, D2, Lam, P, K, Rt, Q, F):
        r, ny, nw, nu = Lam.shape[0], C2.shape[0], B1.shape[1], B2.shape[1]
        self.B1, self.B2, self.C2, self.D2 = B1, B2, C2, D2
        self.P, self.K, self.Q, self.F = P, K, Q, F
        self.r, self.ny, self.nu = r, ny, nu
        self.Yb = dual_regulator_basis(A, C2, Lam, F)  # (m_v, r, n): Y for Ṽ = E_ij
        m_v = r * ny
        E = np.zeros((m_v, r, nw))
        for i in range(r):
            E[i * ny : (i + 1) * ny, i, :] = D2  # Ṽ D2 for Ṽ = E_ij
        self.Delta = self.Yb @ (B1 + F @ D2) - E  # Δ for Ṽ = E_ij (as in vtilde)
        self.Lq = _psd_factor_large(Q)
        self.Lr = np.linalg.cholesky((Rt + Rt.T) / 2)  # R̃ = L_r L_rᵀ
        self.YLq = self.Yb @ self.Lq
        self._tr_p = float(np.sum(B1 * (P @ B1)))  # tr(B1ᵀ𝒫B1)

    def system(self, X, U):
        """``(J, b, const)`` with ϱ_d(θ) = const + ‖J θ − b‖², θ = (vec Ṽ, vec D)."""
        r, ny, nu = self.r, self.ny, self.nu
        m_v, m_d = r * ny, nu * ny
        G = np.hstack([X, self.B2])  # [X, B2]
        Lg, Lg_pinv = _psd_factor(G.T @ self.P @ G)
        c = Lg_pinv @ (G.T @ self.P @ self.B1)  # L_g c = Gᵀ𝒫B1
        N = U - self.K @ X
        LrT = self.Lr.T
        # columns for Ṽ = E_ij: Ξ = [Δ_ij; 0]
        t1v = np.einsum("ak,maw->mkw", Lg[:r], self.Delta)  # L_gᵀ [Δ; 0]
        t3v = np.einsum("ua,maq->muq", LrT @ N, self.YLq)  # L_rᵀ N Y L_q
        # columns for D = E_kl: Ξ = [0; −E_kl D2]
        Ed = np.eye(m_d).reshape(m_d, nu, ny)
        EdD2 = Ed @ self.D2  # (m_d, nu, nw)
        t1d = -np.einsum("ak,maw->mkw", Lg[r:], EdD2)  # L_gᵀ [0; −E D2]
        t3d = -np.einsum("ua,maq->muq", LrT, Ed @ (self.C2 @ self.Lq))  # −L_rᵀ E C2 L_q
        J = np.vstack(
            [
                np.hstack([t1v.reshape(m_v, -1), np.zeros((m_v, m_d)), t3v.reshape(m_v, -1)]),
                np.hstack([t1d.reshape(m_d, -1), Ed.reshape(m_d, -1), t3d.reshape(m_d, -1)]),
            ]
        ).T
        b = np.concatenate([c.ravel(), np.zeros(m_d), -(LrT @ self.K @ self.Lq).ravel()])
        const = self._tr_p - float(c.ravel() @ c.ravel())
        return J, b, const

    def solve(self, X, U) -> DiscreteSolution:
        """The minimizing (Ṽ, D) (minimum-norm where the minimizer is not unique)."""
        J, b, const = self.system(X, U)
        theta, *_ = sla.lstsq(J, b, cond=LSTSQ_RCOND, lapack_driver="gelsd")
        res = J @ theta - b
        grad = J.T @ res
        nJ = np.linalg.norm(J)
        scale = nJ * (nJ * np.linalg.norm(theta) + np.linalg.norm(b))
        m_v = self.r * self.ny
        v, d = theta[:m_v], theta[m_v:]
        return DiscreteSolution(
            Vtilde=v.reshape(self.r, self.ny),
            D=d.reshape(self.nu, self.ny),
            Y=np.tensordot(v, self.Yb, 1),
            objective=float(const + res @ res),
            stationarity=float(np.linalg.norm(grad) / scale) if scale > 0 else 0.0,
        )
