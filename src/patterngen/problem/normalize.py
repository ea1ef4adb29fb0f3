"""Regular plants: the exact rescaling of u and y that gives D1ᵀD1 = I and D2D2ᵀ = I.

A plant (1) is *regular* when D1 has full column rank and D2 full row rank. With

    R_u = D1ᵀD1,  R_y = D2D2ᵀ,  u = S_u u',  y' = S_y y,  S_u = R_u^{-1/2},  S_y = R_y^{-1/2},

the plant in the signals (u', y') is

    B2' = B2 S_u,  D1' = D1 S_u,  Dp' = Dp S_u,  C2' = S_y C2,  D2' = S_y D2,

with ``D1'ᵀD1' = I`` and ``D2'D2'ᵀ = I``; the cross terms ``D1'ᵀC1`` and ``B1D2'ᵀ`` stay.
The transient cost (5) of a controller is the same in both signal sets (w and z are not
touched), so the problem is the same problem. The same holds in discrete time (the
normalized plant keeps the plant's ``dt``), where a direct term ``D_K' `` of the controller
maps as ``D_K = S_u D_K' S_y``. A solution of (9) maps as
``U' = S_u⁻¹ U`` (X unchanged); one of (25) as ``V = V' S_y`` (Y unchanged). A controller
``u' = K̊' y'`` is ``u = S_u K̊' S_y y`` in the user's signals.

Plants that satisfy Assumption 3(iii)–(iv) (to ``ORTHOGONALITY_RTOL``) are left exactly
as they are: :attr:`RegularForm.exact` is then True and the design takes the path of the
paper's Theorem 2 bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import frozen
from ..errors import RankDeficiencyError
from .plant import REGULAR_RTOL, GeneralizedPlant

__all__ = ["RegularForm", "is_regular", "regular_form", "require_regular"]


@dataclass(frozen=True, eq=False)
class RegularForm:
    """A regular plant in normalized signals and the scalings back to the user's.

    Attributes
    ----------
    plant : GeneralizedPlant
        The plant in the signals (u', y'): ``D1ᵀD1 = I``, ``D2D2ᵀ = I``, cross terms kept.
    S_u : (n_u, n_u) ndarray
        ``u = S_u u'`` (``R_u^{-1/2}``; the identity when ``exact``).
    S_y : (n_y, n_y) ndarray
        ``y' = S_y y`` (``R_y^{-1/2}``; the identity when ``exact``).
    S_u_inv, S_y_inv : ndarray
        Their inverses ``R_u^{1/2}``, ``R_y^{1/2}``.
    exact : bool
        True when the user's plant already satisfies Assumption 3(iii)–(iv): nothing was
        rescaled and there are no cross terms.
    """

    plant: GeneralizedPlant
    S_u: np.ndarray
    S_y: np.ndarray
    S_u_inv: np.ndarray
    S_y_inv: np.ndarray
    exact: bool

    @property
    def cross_terms(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """``(C1ᵀD1', B1D2'ᵀ)`` in normalized signals, or None where Assumption 3 holds."""
        if self.exact:
            return None, None
        p = self.plant
        return p.C1.T @ p.D1, p.B1 @ p.D2.T

    def controller_to_user(self, Ak, Bk, Ck, Dk):
        """A controller from y' to u' as one from y to u: ``(A, B S_y, S_u C, S_u D S_y)``."""
        if self.exact:
            return Ak, Bk, Ck, Dk
        return Ak, Bk @ self.S_y, self.S_u @ Ck, self.S_u @ Dk @ self.S_y


def _rank_check(plant: GeneralizedPlant, which=("D1", "D2")):
    for name, M, want, what, hint in (
        (
            "D1",
            plant.D1,
            plant.n_u,
            "column",
            "some control direction is not penalized in z = C1 x + D1 u; add a weight on "
            "every input (e.g. a row ε·I of D1 with a zero row of C1)",
        ),
        (
            "D2",
            plant.D2,
            plant.n_y,
            "row",
            "some measurement is noise-free; add measurement noise on every output "
            "(e.g. a column ε·I of D2 with a zero column of B1)",
        ),
    ):
        if name not in which:
            continue
        s = np.linalg.svd(M, compute_uv=False)
        rank = int(np.sum(s > REGULAR_RTOL * (s[0] if s.size else 0.0)))
        if rank < want:
            yield RankDeficiencyError(
                f"the plant is singular: matrix {name} has rank {rank}, not full {what} rank "
                f"{want}, so the Riccati route (Theorem 2) does not apply; {hint}, or use "
                "method='lmi' (Theorem 1) for small n",
                assumption="regular plant",
                matrix=name,
            )


def require_regular(plant: GeneralizedPlant, which: tuple[str, ...] = ("D1", "D2")) -> None:
    """Raise :class:`RankDeficiencyError` naming D1 or D2 if the plant is not regular.

    ``which=("D1",)`` checks D1 only (state feedback, where D2 is not used).
    """
    for error in _rank_check(plant, which):
        raise error


def is_regular(plant: GeneralizedPlant) -> bool:
    """Whether D1 has full column rank and D2 full row rank."""
    return next(_rank_check(plant), None) is None


def _sqrt_pair(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(R^{-1/2}, R^{1/2})``, both symmetric, for a symmetric positive definite R."""
    w, E = np.linalg.eigh((R + R.T) / 2)
    return frozen((E / np.sqrt(w)) @ E.T), frozen((E * np.sqrt(w)) @ E.T)


def regular_form(plant: GeneralizedPlant) -> RegularForm:
    """Normalize a regular plant exactly (module docstring).

    Raises
    ------
    RankDeficiencyError
        If D1 is not of full column rank or D2 not of full row rank (a singular plant);
        the message names the matrix, its rank and what to do.

    Examples
    --------
    >>> P = GeneralizedPlant(A=[[1.0]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...                      D1=[[0.0], [2.0]], C2=[[1.0]], D2=[[0.0, 0.1]])
    >>> f = regular_form(P)
    >>> f.exact, float(f.plant.D1[1, 0]), float(f.plant.D2[0, 1])
    (False, 1.0, 1.0)
    """
    require_regular(plant)
    if plant.assumptions(only=("3(iii)", "3(iv)")).holds("3(iii)", "3(iv)"):
        Iu, Iy = frozen(np.eye(plant.n_u)), frozen(np.eye(plant.n_y))
        return RegularForm(plant, Iu, Iy, Iu, Iy, True)
    S_u, S_u_inv = _sqrt_pair(plant.D1.T @ plant.D1)  # R_u^{-1/2}, R_u^{1/2}
    S_y, S_y_inv = _sqrt_pair(plant.D2 @ plant.D2.T)  # R_y^{-1/2}, R_y^{1/2}
    normalized = GeneralizedPlant(
        A=plant.A,
        B1=plant.B1,
        B2=plant.B2 @ S_u,
        C1=plant.C1,
        D1=plant.D1 @ S_u,
        C2=S_y @ plant.C2,
        D2=S_y @ plant.D2,
        Cp=plant.Cp,
        Dp=None if plant.Dp is None else plant.Dp @ S_u,
        dt=plant.dt,
    )
    return RegularForm(normalized, S_u, S_y, S_u_inv, S_y_inv, False)
