"""The two Riccati equations (47) of a regular plant, with the cross terms of Lemma 5.

In the normalized signals of :mod:`patterngen.normalize` (``D1ᵀD1 = I``, ``D2D2ᵀ = I``):

    Aᵀ𝒫 + 𝒫A − (𝒫B2 + C1ᵀD1)(B2ᵀ𝒫 + D1ᵀC1) + C1ᵀC1 = 0,   𝒦' = −(B2ᵀ𝒫 + D1ᵀC1),
    A𝒬 + 𝒬Aᵀ − (𝒬C2ᵀ + B1D2ᵀ)(C2𝒬 + D2B1ᵀ) + B1B1ᵀ = 0,   𝓕' = −(𝒬C2ᵀ + B1D2ᵀ),

which are (47) when Assumption 3(iii)–(iv) holds (SPEC-NOTES §7). 𝒫 and 𝒬 are the same in
the user's signals; the gains there are ``𝒦 = S_u𝒦'`` (``u = 𝒦x``) and ``𝓕 = 𝓕'S_y``, that
is ``𝒦 = −R_u⁻¹(B2ᵀ𝒫 + D1ᵀC1)`` and ``𝓕 = −(𝒬C2ᵀ + B1D2ᵀ)R_y⁻¹``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._arrays import frozen
from .._timebase import require_continuous
from ..linalg.care_pair import CareProblem, Later, care_pair
from ..linalg.riccati import CareSolution
from ..normalize import RegularForm, regular_form
from ..plant import GeneralizedPlant

__all__ = ["RiccatiPair", "riccati_pair", "riccati_pair_then", "user_K"]


@dataclass(frozen=True, eq=False)
class RiccatiPair:
    """The verified stabilizing solutions of (47) and the gains, in both signal sets.

    Attributes
    ----------
    form : RegularForm
        The normalization used.
    lqr, kal : CareSolution
        The LQR and (dual) Kalman equations in normalized signals; their ``residual`` is
        the relative residual of the equation with the cross term.
    """

    form: RegularForm
    lqr: CareSolution
    kal: CareSolution

    @property
    def P(self) -> np.ndarray:
        """𝒫, the LQR Riccati solution."""
        return self.lqr.P

    @property
    def Q(self) -> np.ndarray:
        """𝒬, the Kalman Riccati solution."""
        return self.kal.P

    @property
    def K_n(self) -> np.ndarray:
        """𝒦' = −(B2'ᵀ𝒫 + D1'ᵀC1), for u'."""
        return self.lqr.K

    @property
    def F_n(self) -> np.ndarray:
        """𝓕' = −(𝒬C2'ᵀ + B1D2'ᵀ), for y'."""
        return self.kal.K.T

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
        """ϱ(0, 0) = tr(B1ᵀ𝒫B1) + tr(𝒦'𝒬𝒦'ᵀ), the standard H2 (LQG) optimum."""
        B1, K = self.form.plant.B1, self.K_n
        return float(np.sum(B1 * (self.P @ B1)) + np.sum(K * (K @ self.Q)))


def riccati_pair(
    plant: GeneralizedPlant, *, backend: str = "auto", form: RegularForm | None = None
) -> RiccatiPair:
    """Solve (47) with cross terms for a regular plant (module docstring).

    Raises
    ------
    RankDeficiencyError
        If the plant is singular (D1 or D2 rank deficient).
    RiccatiError
        If an equation has no verified stabilizing solution.
    TimebaseError
        If the plant is discrete (its pair is :func:`~patterngen.design.discrete_h2.dare_pair`).
    """
    return riccati_pair_then(plant, (None, None), backend=backend, form=form)[0]


def riccati_pair_then(
    plant: GeneralizedPlant,
    then: tuple,
    *,
    backend: str = "auto",
    form: RegularForm | None = None,
) -> tuple[RiccatiPair, Later | None, Later | None]:
    """:func:`riccati_pair`, and ``then = (after 𝒫, after 𝒬)`` run on each normalized
    :class:`~patterngen.linalg.CareSolution` in the process that solved it
    (:func:`~patterngen.linalg.care_pair.care_pair`); their outcomes as two ``Later``."""
    require_continuous(plant, "continuous Theorem 2 (the CARE pair (47))")
    form = regular_form(plant) if form is None else form
    p = form.plant
    S_c, S_f = form.cross_terms  # C1ᵀD1', B1D2'ᵀ (None under Assumption 3)
    lqr, kal, after_lqr, after_kal = care_pair(
        CareProblem(p.A, p.B2, p.C1.T @ p.C1, None, S_c, "Riccati equation (47) for 𝒫"),
        CareProblem(p.A.T, p.C2.T, p.B1 @ p.B1.T, None, S_f, "Riccati equation (47) for 𝒬"),
        backend=backend,
        then=then,
    )
    return RiccatiPair(form, lqr, kal), after_lqr, after_kal


def user_K(form: RegularForm, lqr: CareSolution) -> np.ndarray:
    """𝒦 in the user's signals from the normalized LQR solution (``𝒦 = S_u𝒦'``)."""
    return lqr.K if form.exact else frozen(form.S_u @ lqr.K)
