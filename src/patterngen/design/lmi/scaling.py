"""Preconditioning of the LMIs (45) of Theorem 1 (SPEC-NOTES §5): changes of coordinates only.

The transient cost is invariant under a state similarity ``x = T_s x̃``, diagonal scalings
of the control and measurement channels, ``u = S_u ũ`` and ``y = S_y ỹ``, and, up to the
factor ``c_w²``, under a scalar scaling of the disturbance ``w = w̃ / c_w``:

    Ã = T_s⁻¹ A T_s,  B̃1 = c_w T_s⁻¹ B1,  B̃2 = T_s⁻¹ B2 S_u,  C̃1 = C1 T_s,  D̃1 = D1 S_u,
    C̃2 = S_y⁻¹ C2 T_s,  D̃2 = c_w S_y⁻¹ D2,  X̃ = T_s⁻¹ X,  Ũ = S_u⁻¹ U,
    Ỹ = Y T_s,  Ṽ = V S_y,  γ̃ = c_w² γ.

What makes (45) hard for an interior-point solver is not the plant data but the spread of
the *solution*: on the cart–pendulum the optimal ``Q`` and ``P`` of (45) have eigenvalues
from 3e-4 to 4 and from 1e3 to 2e5 and the optimal ``G`` has entries ~1e4. A diagonal
scaling of A alone (``matrix_balance``) does not fix this (measured: Clarabel still fails
or stops 1e-4 from the optimum), a scaling that balances the solution does. We predict
the solution from the standard H2 problem ((X, U, Y, V) = 0, where the LMI optimum is
known in closed form, Appendix D): ``Q ≈ 𝒫₀⁻¹``, ``P ≈ 𝒫₀ + S₀`` with 𝒫₀ the LQR
Riccati solution (cross terms included), S₀ the observability Gramian of the estimation
error ``(𝒦₀, A + 𝓕₀C2)``, and choose

* ``T_s`` balancing the two predictions, ``T_s⁻¹ Q T_s⁻ᵀ = T_sᵀ P T_s = Σ`` diagonal (the
  construction of a balanced realization, with Q and P in the roles of the Gramians);
* ``S_u``, ``S_y`` making the rows of ``𝒦₀T_s`` and the columns of ``T_s⁻¹𝓕₀`` unit vectors,
  so that the LMI variables ``H ≈ 𝒦Q`` and ``G`` are of the size of Q and P;
* ``c_w`` making the predicted cost 1.

After a first solve the same construction is repeated with the LMI's own ``Q`` and ``P``
(:meth:`LmiScaling.rebalanced`). For a singular plant (D1ᵀD1 or D2D2ᵀ singular) the two
CAREs have no solution; we predict from the H2 problem with ``D1ᵀD1 + ε₁I`` and
``D2D2ᵀ + ε₂I``, ``ε = REGULARIZATION · input_weight²``, an upper bound on the singular
problem (``cost_h2`` is then that bound and ``regularized`` is True). Measured on 30
random singular plants (n ≤ 5): REGULARIZATION = 1e-4, 1e-6 and 1e-8 refused the same one
and returned similar gaps; 1e-6 is kept. When the H2 Riccati equations have no stabilizing
solution (e.g. an invariant zero on the imaginary axis), we fall back to a diagonal
balancing of A and unit channel scalings.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla

from ...errors import RiccatiError
from ...linalg.riccati import care

__all__ = ["LmiScaling", "ScaledData", "h2_preconditioner", "input_weight"]

#: Eigenvalues of the predicted Q and P are floored at this fraction of the largest.
EIG_FLOOR = 1e-12
#: :meth:`LmiScaling.whitened` floors the curvatures of ϱ at this fraction of the largest.
WHITEN_FLOOR = 1e-3
#: Singular plants: the prediction solves the H2 problem with D1ᵀD1 (D2D2ᵀ) + ε I.
REGULARIZATION = 1e-6


@dataclass(frozen=True)
class ScaledData:
    """The plant matrices and (X, U) in scaled coordinates (see the module docstring)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D1: np.ndarray
    C2: np.ndarray
    D2: np.ndarray
    X: np.ndarray
    U: np.ndarray
    F: np.ndarray | None  # an output injection with Ã + F C̃2 Hurwitz, when known


@dataclass(frozen=True)
class LmiScaling:
    """``x = T_s x̃``, ``u = S_u ũ``, ``y = S_y ỹ``, ``w = w̃ / c_w`` (module docstring).

    Attributes
    ----------
    Ts, Ts_inv : (n, n) ndarray
    su, sy : (n_u,), (n_y,) ndarray
        The diagonals of S_u and S_y.
    cw : float
    source : str
        ``"h2"`` (predicted from the standard H2 problem), ``"lmi"`` (rebalanced from an
        LMI solution) or ``"diagonal"`` (fallback: balancing of A).
    K, F : ndarray or None
        The gains (original coordinates) used for S_u and S_y.
    cost_h2 : float or None
        The standard H2 optimum ϱ(0, 0) when the Riccati equations were solved; for a
        singular plant that of the regularized problem, an upper bound on ϱ(0, 0).
    regularized : bool
        Whether D1ᵀD1 or D2D2ᵀ was regularized (a singular plant, REGULARIZATION).
    rho : tuple of ndarray or None
        ``(𝒫, 𝒬, R_u)`` of the prediction (original coordinates), for
        :meth:`whitened`; None for the diagonal fallback.
    """

    Ts: np.ndarray
    Ts_inv: np.ndarray
    su: np.ndarray
    sy: np.ndarray
    cw: float
    source: str
    K: np.ndarray | None = None
    F: np.ndarray | None = None
    cost_h2: float | None = None
    regularized: bool = False
    rho: tuple | None = None

    def apply(self, plant, X, U) -> ScaledData:
        """The scaled problem data."""
        Ti, Ts, cw = self.Ts_inv, self.Ts, self.cw
        iy = (1.0 / self.sy)[:, None]
        F = None if self.F is None else Ti @ self.F * self.sy[None, :]
        return ScaledData(
            A=Ti @ plant.A @ Ts,
            B1=cw * (Ti @ plant.B1),
            B2=Ti @ plant.B2 * self.su[None, :],
            C1=plant.C1 @ Ts,
            D1=plant.D1 * self.su[None, :],
            C2=iy * (plant.C2 @ Ts),
            D2=cw * iy * plant.D2,
            X=Ti @ X,
            U=U / self.su[:, None],
            F=F,
        )

    def controller(self, Ak, Bk, Ck, Dk, n):
        """A controller from ỹ to ũ with states (q̃, ξ) → from y to u with q = T_s q̃."""
        N = Ak.shape[0]
        L = np.eye(N)
        L[:n, :n] = self.Ts
        R = np.eye(N)
        R[:n, :n] = self.Ts_inv
        iy = 1.0 / self.sy
        return (
            L @ Ak @ R,
            (L @ Bk) * iy[None, :],
            self.su[:, None] * (Ck @ R),
            self.su[:, None] * Dk * iy[None, :],
        )

    def rebalanced(self, Q, P, cost: float) -> LmiScaling:
        """The same construction from an LMI solution ``(Q, P)`` given in scaled coordinates."""
        Qo = self.Ts @ Q @ self.Ts.T
        Po = self.Ts_inv.T @ P @ self.Ts_inv
        cost = max(cost, 1e-6 / self.cw**2)  # γ* ≈ 0 is no scale: keep ≥ 1e-6 of the old one
        new = _build(Qo, Po, self.K, self.F, cost, "lmi", self.cost_h2, self.su, self.sy)
        return replace(new, regularized=self.regularized, rho=self.rho)

    def whitened(self, Yb, Vb, X, U):
        """The basis ``(Yb, Vb)`` (scaled coordinates) of the solutions of (25), changed so
        that the predicted ϱ(Y, V) has unit curvature in every direction.

        ϱ(Y, V) = tr(𝒫B_oB_oᵀ) + tr(𝒬K_oᵀR_uK_o), B_o = TB1 − XVD2, K_o = 𝒦T + UY
        (Theorem 2 with cross terms, SPEC-NOTES §7) is, for a regular plant, the exact
        optimum of (45) at fixed (Y, V) (Appendix D); it is a quadratic in the coordinates
        c of (Y, V), with Hessian 2GᵀG. Measured (a cross-term plant, n = 5, Λ a Jordan
        block): eigenvalues 9e-11 … 0.17 in the orthonormal basis, and Clarabel's
        "optimal" (Y, V) 4e-6 above the optimum; in the whitened basis (c ↦ (GᵀG)^{-½}c,
        eigenvalues floored at WHITEN_FLOOR of the largest) it is within 1e-9.
        """
        m = Yb.shape[0]
        if self.rho is None or m == 0:
            return Yb, Vb
        Pc, Qk, Ru, K, B1, D2 = self.rho
        Fp, Fq, Rh = _factor(Pc), _factor(Qk), _factor(Ru).T
        G = np.column_stack(
            [
                np.concatenate(
                    [
                        (Fp.T @ (-X @ Y @ B1 - X @ V @ D2)).ravel(),  # B_o's linear part
                        (Rh @ (-K @ X @ Y + U @ Y) @ Fq).ravel(),  # K_o's linear part
                    ]
                )
                for Y, V in (
                    (Yk @ self.Ts_inv, Vk / self.sy[None, :]) for Yk, Vk in zip(Yb, Vb, strict=True)
                )
            ]
        )
        w, E = np.linalg.eigh(G.T @ G * self.cw**2)
        w = np.maximum(w, WHITEN_FLOOR * max(float(w[-1]), np.finfo(float).tiny))
        Wh = E / np.sqrt(w)[None, :]  # columns: the new directions in old coordinates
        return np.tensordot(Wh.T, Yb, 1), np.tensordot(Wh.T, Vb, 1)


def h2_preconditioner(plant) -> LmiScaling:
    """The scaling predicted from the standard H2 problem (module docstring).

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> s = h2_preconditioner(double_integrator()[0])
    >>> s.source, round(float(s.cost_h2 / np.sqrt(2)), 9)  # LQG cost 6√2 of the sliding block
    ('h2', 6.0)
    """
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    eps1, eps2 = _regularization(D1, C1, B2, A), _regularization(D2.T, B1.T, C2.T, A.T)
    R1 = D1.T @ D1 + eps1 * np.eye(plant.n_u)
    R2 = D2 @ D2.T + eps2 * np.eye(plant.n_y)
    try:
        lqr = care(A, B2, C1.T @ C1, R1, C1.T @ D1, name="H2 preconditioner (LQR)")
        kal = care(A.T, C2.T, B1 @ B1.T, R2, B1 @ D2.T, name="H2 preconditioner (Kalman)")
        K, F = lqr.K, kal.K.T
        S0 = sla.solve_continuous_lyapunov((A + F @ C2).T, -(K.T @ R1 @ K))
        S0 = (S0 + S0.T) / 2
    except (RiccatiError, np.linalg.LinAlgError, ValueError):
        return _diagonal(plant)
    Pc = lqr.P
    cost = float(np.sum(B1 * (Pc @ B1)) + np.sum((K @ kal.P) * (R1 @ K)))  # LQG optimum
    floor = _psd_floor(Pc)
    scaling = _build(np.linalg.inv(floor), Pc + S0, K, F, cost, "h2", cost)
    rho = (Pc, kal.P, R1, K, B1, D2)
    return replace(scaling, regularized=bool(eps1 or eps2), rho=rho)


def input_weight(D, C, B, A) -> float:
    """``max(‖D‖, ‖C‖‖B‖/‖A‖)``: the size of an input's effect on an output directly and
    through the plant in the band of its dynamics, the unit of a regularization weight."""
    nA = max(float(np.linalg.norm(A, 2)), np.finfo(float).tiny)
    return max(float(np.linalg.norm(D, 2)), float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2)) / nA)


def _regularization(D, C, B, A) -> float:
    """0 if D has full column rank, else ``REGULARIZATION · input_weight²``."""
    if np.linalg.matrix_rank(D) == D.shape[1]:
        return 0.0
    return REGULARIZATION * input_weight(D, C, B, A) ** 2


def _build(Q, P, K, F, cost, source, cost_h2, su=None, sy=None) -> LmiScaling:
    Lq, Lp = _factor(Q), _factor(P)
    W, sv, _ = np.linalg.svd(Lq.T @ Lp)
    sv = np.maximum(sv, np.finfo(float).tiny)
    Ts = Lq @ W / np.sqrt(sv)[None, :]  # T_s⁻¹ Q T_s⁻ᵀ = T_sᵀ P T_s = diag(sv)
    Ti = np.linalg.inv(Ts)
    if K is not None:  # else keep the channel scalings given (a diagonal fallback's ones)
        su = _unit(np.linalg.norm(K @ Ts, axis=1))
    if F is not None:
        sy = 1.0 / _unit(np.linalg.norm(Ti @ F, axis=0))
    cw = 1.0 / np.sqrt(cost) if cost > 0 and np.isfinite(cost) else 1.0
    return LmiScaling(Ts, Ti, su, sy, float(cw), source, K, F, cost_h2)


def _diagonal(plant) -> LmiScaling:
    _, (d, _) = sla.matrix_balance(plant.A, permute=False, separate=True)
    d = np.asarray(d, dtype=float)
    scale = float(np.linalg.norm(plant.B1) * max(np.linalg.norm(plant.C1), 1.0))
    cw = 1.0 / scale if scale > 0 else 1.0
    return LmiScaling(
        np.diag(d), np.diag(1.0 / d), np.ones(plant.n_u), np.ones(plant.n_y), cw, "diagonal"
    )


def _factor(M):
    """``L`` with ``L Lᵀ = M`` for a symmetric M ⪰ 0, its eigenvalues floored (EIG_FLOOR)."""
    w, E = np.linalg.eigh((M + M.T) / 2)
    w = np.maximum(w, EIG_FLOOR * max(float(w.max(initial=0.0)), np.finfo(float).tiny))
    return E * np.sqrt(w)[None, :]


def _psd_floor(M):
    L = _factor(M)
    return L @ L.T


def _unit(norms):
    """Channel scalings from gain norms; channels with a zero gain are left unscaled."""
    norms = np.asarray(norms, dtype=float)
    return np.where(norms > 0, norms, 1.0)
