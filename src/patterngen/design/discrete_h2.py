"""The two discrete Riccati equations of the discrete Theorem 2 and the cost ϱ_d(Y, V, D).

For a regular discrete plant ``x⁺ = Ax + B1w + B2u`` with ``R_u = D1ᵀD1``,
``R_y = D2D2ᵀ`` (the discrete counterparts of (47), cross terms kept as in Lemma 5):

    𝒫 = Aᵀ𝒫A − (Aᵀ𝒫B2 + C1ᵀD1) R̃⁻¹ (B2ᵀ𝒫A + D1ᵀC1) + C1ᵀC1,  R̃ = R_u + B2ᵀ𝒫B2,
    𝒬 = A𝒬Aᵀ − (A𝒬C2ᵀ + B1D2ᵀ) S̃⁻¹ (C2𝒬Aᵀ + D2B1ᵀ) + B1B1ᵀ,  S̃ = R_y + C2𝒬C2ᵀ,
    𝒦 = −R̃⁻¹(B2ᵀ𝒫A + D1ᵀC1)  (u = 𝒦x),   𝓕 = −(A𝒬C2ᵀ + B1D2ᵀ)S̃⁻¹  (the predictor gain).

With ``T = I − XY``, ``B_o = TB1 − XVD2``, ``C_o = C1T − D1UY`` (38) and a direct term D,

    ϱ_d(Y, V, D) = tr(𝒫 B_D B_Dᵀ) + tr(R̃ K_D 𝒬 K_Dᵀ) + tr(R_u D R_y Dᵀ)        (primal)
                 = tr(𝒬 C_Dᵀ C_D) + tr(𝒫 F_D S̃ F_Dᵀ) + tr(R_u D R_y Dᵀ)        (dual)

    B_D = B_o + B2 D D2,   K_D = 𝒦T + UY − D C2,
    C_D = C_o + D1 D C2,   F_D = T𝓕 + XV − B2 D,

for every (Y, V) solving (25): the transient cost of (48d) (:mod:`patterngen.design.discrete`
proves both forms). As T → 0 (continuous limit) R̃ → R_u, D → 0 and these are Theorem 2's
two forms of ϱ(Y, V).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._arrays import frozen
from ..linalg.dare import DareSolution, dare
from ..normalize import RegularForm, regular_form
from ..plant import GeneralizedPlant

__all__ = ["DarePair", "dare_pair", "varrho_d"]


@dataclass(frozen=True, eq=False)
class DarePair:
    """The verified stabilizing solutions of the two DAREs and their gains.

    Attributes
    ----------
    form : RegularForm
        The normalization used (``D1ᵀD1 = I``, ``D2D2ᵀ = I`` in its signals).
    lqr, kal : DareSolution
        The LQR and (dual) Kalman equations in normalized signals.
    """

    form: RegularForm
    lqr: DareSolution
    kal: DareSolution

    @property
    def P(self) -> np.ndarray:
        """𝒫, the LQR DARE solution."""
        return self.lqr.P

    @property
    def Q(self) -> np.ndarray:
        """𝒬, the Kalman DARE solution (the one-step prediction error covariance)."""
        return self.kal.P

    @property
    def K_n(self) -> np.ndarray:
        """𝒦' = −(I + B2'ᵀ𝒫B2')⁻¹(B2'ᵀ𝒫A + D1'ᵀC1), for u'."""
        return self.lqr.K

    @property
    def F_n(self) -> np.ndarray:
        """𝓕' = −(A𝒬C2'ᵀ + B1D2'ᵀ)(I + C2'𝒬C2'ᵀ)⁻¹, for y'."""
        return self.kal.K.T

    @cached_property
    def K(self) -> np.ndarray:
        """𝒦 in the user's signals, ``u = 𝒦x`` (the paper's sign)."""
        return self.lqr.K if self.form.exact else frozen(self.form.S_u @ self.lqr.K)

    @cached_property
    def F(self) -> np.ndarray:
        """𝓕 in the user's signals, ``x̂⁺ = … + 𝓕(C2x̂ − y)``."""
        return self.F_n if self.form.exact else frozen(self.F_n @ self.form.S_y)

    @cached_property
    def cost_h2(self) -> float:
        """The standard discrete H2 optimum, ϱ_d at (X, U) = (0, 0) and the optimal D."""
        p = self.form.plant
        B1, B2, C2, D2 = p.B1, p.B2, p.C2, p.D2
        P, Q, K = self.P, self.Q, self.K_n
        Rt, St = self.lqr.R_tilde, self.kal.R_tilde
        K0 = -np.linalg.solve(Rt, B2.T @ P @ B1)  # full-information direct gain
        G = K @ Q @ C2.T + K0 @ D2.T
        lost = np.sum(G * np.linalg.solve(St, (Rt @ G).T).T)  # tr(R̃ G S̃⁻¹ Gᵀ)
        return float(np.sum(B1 * (P @ B1)) + np.sum(K * (Rt @ K @ Q)) - lost)


def dare_pair(
    plant: GeneralizedPlant, *, backend: str = "auto", form: RegularForm | None = None
) -> DarePair:
    """Solve the two DAREs (module docstring) for a regular discrete plant, verified.

    Raises
    ------
    RankDeficiencyError
        If the plant is singular (D1 or D2 rank deficient).
    RiccatiError
        If an equation has no verified stabilizing solution.
    """
    form = regular_form(plant) if form is None else form
    p = form.plant
    S_c, S_f = form.cross_terms  # C1ᵀD1', B1D2'ᵀ (None under Assumption 3)
    lqr = dare(p.A, p.B2, p.C1.T @ p.C1, None, S_c, backend=backend, name="DARE for 𝒫")
    kal = dare(p.A.T, p.C2.T, p.B1 @ p.B1.T, None, S_f, backend=backend, name="DARE for 𝒬")
    return DarePair(form, lqr, kal)


def varrho_d(plant, X, U, Y, V, D, P, Q) -> tuple[float, float]:
    """Both forms of ϱ_d(Y, V, D), ``(primal, dual)``, in the signals of ``plant``.

    The gains and weights (𝒦, 𝓕, R̃, S̃, R_u, R_y) are computed here from 𝒫, 𝒬 and the
    plant as it is (no normalization), so the function is an independent check of the
    normalized algebra of :mod:`patterngen.design.discrete_ls`. The two agree whenever
    (Y, V) solves (25) and 𝒫, 𝒬 solve the DAREs.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant = pg.GeneralizedPlant(A=[[1.0]], B1=[[1.0, 0.0]], B2=[[1.0]],
    ...     C1=[[1.0], [0.0]], D1=[[0.0], [1.0]], C2=[[1.0]], D2=[[0.0, 1.0]], dt=1.0)
    >>> pair = dare_pair(plant)
    >>> p, d = varrho_d(plant, *(np.zeros((1, 1)),) * 5, pair.P, pair.Q)
    >>> bool(abs(p - d) < 1e-12)
    True
    """
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    X, U, Y, V, D = (np.asarray(M, dtype=float) for M in (X, U, Y, V, D))
    Ru, Ry = D1.T @ D1, D2 @ D2.T
    Rt, St = Ru + B2.T @ P @ B2, Ry + C2 @ Q @ C2.T
    K = -np.linalg.solve(Rt, B2.T @ P @ A + D1.T @ C1)  # 𝒦
    F = -np.linalg.solve(St, C2 @ Q @ A.T + D2 @ B1.T).T  # 𝓕
    T = np.eye(plant.n) - X @ Y  # (38)
    BD = T @ B1 - X @ V @ D2 + B2 @ D @ D2  # B_o + B2 D D2
    KD = K @ T + U @ Y - D @ C2  # K_o − D C2
    CD = C1 @ T - D1 @ U @ Y + D1 @ D @ C2  # C_o + D1 D C2
    FD = T @ F + X @ V - B2 @ D  # F_o − B2 D
    direct = np.sum(D * (Ru @ D @ Ry))  # tr(R_u D R_y Dᵀ) = ‖D1 D D2‖²_F
    primal = np.sum(BD * (P @ BD)) + np.sum(KD * (Rt @ KD @ Q)) + direct
    dual = np.sum(CD * (CD @ Q)) + np.sum(FD * (P @ FD @ St)) + direct
    return float(primal), float(dual)
