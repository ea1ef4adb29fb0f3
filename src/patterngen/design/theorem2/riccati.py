"""The two Riccati equations (47) of a regular plant, with the cross terms of Lemma 5.

In the normalized signals of :mod:`patterngen.problem.normalize` (``D1ᵀD1 = I``,
``D2D2ᵀ = I``), in continuous time (SPEC-NOTES §7):

    Aᵀ𝒫 + 𝒫A − (𝒫B2 + C1ᵀD1)(B2ᵀ𝒫 + D1ᵀC1) + C1ᵀC1 = 0,   𝒦' = −(B2ᵀ𝒫 + D1ᵀC1),
    A𝒬 + 𝒬Aᵀ − (𝒬C2ᵀ + B1D2ᵀ)(C2𝒬 + D2B1ᵀ) + B1B1ᵀ = 0,   𝓕' = −(𝒬C2ᵀ + B1D2ᵀ),

which are (47) when Assumption 3(iii)–(iv) holds; in discrete time (the sampled-data
Theorem 2, ``docs/discrete_theorem2.md``) their counterparts

    𝒫 = Aᵀ𝒫A − (Aᵀ𝒫B2 + C1ᵀD1) R̃⁻¹ (B2ᵀ𝒫A + D1ᵀC1) + C1ᵀC1,  R̃ = I + B2ᵀ𝒫B2,
    𝒬 = A𝒬Aᵀ − (A𝒬C2ᵀ + B1D2ᵀ) S̃⁻¹ (C2𝒬Aᵀ + D2B1ᵀ) + B1B1ᵀ,  S̃ = I + C2𝒬C2ᵀ,
    𝒦' = −R̃⁻¹(B2ᵀ𝒫A + D1ᵀC1),   𝓕' = −(A𝒬C2ᵀ + B1D2ᵀ)S̃⁻¹  (the predictor gain).

The time base (:mod:`patterngen.timebase`) says which pair is solved; both are solved by
:func:`~patterngen.linalg.care_pair.care_pair` (at the same time, in two processes, when
that pays). 𝒫 and 𝒬 are the same in the user's signals; the gains there are
``𝒦 = S_u𝒦'`` (``u = 𝒦x``) and ``𝓕 = 𝓕'S_y``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..._arrays import frozen
from ...linalg.care_pair import Later, RiccatiProblem, care_pair
from ...linalg.riccati import RiccatiSolution
from ...problem.normalize import RegularForm, regular_form
from ...problem.plant import GeneralizedPlant

__all__ = ["RiccatiPair", "riccati_pair", "riccati_pair_then", "user_K"]


@dataclass(frozen=True, eq=False)
class RiccatiPair:
    """The verified stabilizing solutions of (47) (or of the DAREs) and the gains.

    Attributes
    ----------
    form : RegularForm
        The normalization used.
    lqr, kal : RiccatiSolution
        The LQR and (dual) Kalman equations in normalized signals; their ``residual`` is
        the relative residual of the equation with the cross term.
    discrete : bool
        Whether these are the DAREs of a sampled-data plant.
    """

    form: RegularForm
    lqr: RiccatiSolution
    kal: RiccatiSolution
    discrete: bool = False

    @property
    def P(self) -> np.ndarray:
        """𝒫, the LQR Riccati solution."""
        return self.lqr.P

    @property
    def Q(self) -> np.ndarray:
        """𝒬, the Kalman Riccati solution (discrete: the one-step prediction covariance)."""
        return self.kal.P

    @property
    def K_n(self) -> np.ndarray:
        """𝒦', for u' (normalized signals)."""
        return self.lqr.K

    @property
    def F_n(self) -> np.ndarray:
        """𝓕', for y' (normalized signals)."""
        return self.kal.K.T

    @cached_property
    def R_tilde(self) -> np.ndarray:
        """R̃ = I + B2'ᵀ𝒫B2' (discrete); the identity R_u' in continuous time."""
        nu = self.lqr.K.shape[0]
        return np.eye(nu) if self.lqr.R_tilde is None else self.lqr.R_tilde

    @cached_property
    def K(self) -> np.ndarray:
        """𝒦 in the user's signals, ``u = 𝒦x`` (the paper's sign)."""
        return user_K(self.form, self.lqr)

    @cached_property
    def F(self) -> np.ndarray:
        """𝓕 in the user's signals, ``x̂' = … + 𝓕(C2x̂ − y)``."""
        return self.F_n if self.form.exact else frozen(self.F_n @ self.form.S_y)

    @cached_property
    def cost_h2(self) -> float:
        """The standard H2 (LQG) optimum ϱ(0, 0): tr(B1ᵀ𝒫B1) + tr(𝒦'𝒬𝒦'ᵀ), and in discrete
        time with the optimal direct term, ``tr(B1ᵀ𝒫B1) + tr(R̃𝒦'𝒬𝒦'ᵀ) −
        tr(R̃ G S̃⁻¹ Gᵀ)``, ``G = 𝒦'𝒬C2ᵀ + 𝒦₀D2ᵀ``, ``𝒦₀ = −R̃⁻¹B2ᵀ𝒫B1``."""
        p = self.form.plant
        B1, P, Q, K = p.B1, self.P, self.Q, self.K_n
        if not self.discrete:
            return float(np.sum(B1 * (P @ B1)) + np.sum(K * (K @ Q)))
        Rt, St = self.R_tilde, self.kal.R_tilde
        K0 = -np.linalg.solve(Rt, p.B2.T @ P @ B1)  # full-information direct gain
        G = K @ Q @ p.C2.T + K0 @ p.D2.T
        lost = np.sum(G * np.linalg.solve(St, (Rt @ G).T).T)  # tr(R̃ G S̃⁻¹ Gᵀ)
        return float(np.sum(B1 * (P @ B1)) + np.sum(K * (Rt @ K @ Q)) - lost)


def riccati_pair(
    plant: GeneralizedPlant, *, backend: str = "auto", form: RegularForm | None = None
) -> RiccatiPair:
    """Solve (47) with cross terms (the DAREs for a discrete plant), verified.

    Raises
    ------
    RankDeficiencyError
        If the plant is singular (D1 or D2 rank deficient).
    RiccatiError
        If an equation has no verified stabilizing solution.
    """
    return riccati_pair_then(plant, (None, None), backend=backend, form=form)[0]


#: The largest relative residual of (47) a design accepts. A residual above the linalg
#: default (1e-9) is no failure: the computed 𝒫 (𝒬) is the exact solution of an equation
#: that close (a backward error), as large non-normal or badly scaled plants give in double
#: precision; its effect on the cost enters the first-order error model (``accuracy``,
#: warned above 1e-6). Beyond this the first-order model would not describe the error.
RESIDUAL_ACCEPT = 1e-6


def riccati_pair_then(
    plant: GeneralizedPlant,
    then: tuple,
    *,
    backend: str = "auto",
    form: RegularForm | None = None,
) -> tuple[RiccatiPair, Later | None, Later | None]:
    """:func:`riccati_pair`, and ``then = (after 𝒫, after 𝒬)`` run on each normalized
    :class:`~patterngen.linalg.RiccatiSolution` in the process that solved it
    (:func:`~patterngen.linalg.care_pair.care_pair`); their outcomes as two ``Later``."""
    form = regular_form(plant) if form is None else form
    p, discrete = form.plant, plant.discrete
    S_c, S_f = form.cross_terms  # C1ᵀD1', B1D2'ᵀ (None under Assumption 3)
    kind = "DARE" if discrete else "Riccati equation (47)"
    lqr, kal, after_lqr, after_kal = care_pair(
        RiccatiProblem(
            p.A, p.B2, p.C1.T @ p.C1, None, S_c, f"{kind} for 𝒫", discrete, RESIDUAL_ACCEPT
        ),
        RiccatiProblem(
            p.A.T, p.C2.T, p.B1 @ p.B1.T, None, S_f, f"{kind} for 𝒬", discrete, RESIDUAL_ACCEPT
        ),
        backend=backend,
        then=then,
    )
    return RiccatiPair(form, lqr, kal, discrete), after_lqr, after_kal


def user_K(form: RegularForm, lqr: RiccatiSolution) -> np.ndarray:
    """𝒦 in the user's signals from the normalized LQR solution (``𝒦 = S_u𝒦'``)."""
    return lqr.K if form.exact else frozen(form.S_u @ lqr.K)
