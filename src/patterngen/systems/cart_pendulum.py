"""The inverted pendulum on a cart of Section V: parameters (53), plant (51), (X, U), Table I.

Sign convention (SPEC-NOTES §1): the disturbance ``d`` is a horizontal force on the point
mass, positive to the right, θ is positive when the pendulum leans right, and ``x_c`` is
the cart position, positive to the right. Impulse units (SPEC-NOTES §2): the performance
input is ``w = col(d/ħ_d, v)``, so a physical impulse ``d(t) = a δ(t)`` is
``w_o = col(a/ħ_d, 0)``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..problem.pattern import TargetPattern, combine, jordan, oscillation
from ..problem.plant import GeneralizedPlant

__all__ = [
    "TABLE_I",
    "CartPendulum",
    "MotionParameters",
    "impulse",
    "linear_plant",
    "motion_parameters",
    "pattern",
    "regulator_solution",
]

#: Table I: motion categories (i)–(vi) and their (c_o, c_1, c_2).
TABLE_I: dict[str, tuple[float, float, float]] = {
    "i": (0.0, 0.0, 0.0),
    "ii": (0.0, 0.0, 1.0),
    "iii": (0.0, 1.0, 0.0),
    "iv": (1.0, 0.0, 0.0),
    "v": (1.0, 0.0, 1.0),
    "vi": (1.0, 1.0, 0.0),
}


@dataclass(frozen=True)
class CartPendulum:
    """Parameters (53) of the cart–pendulum and its design weights.

    Attributes
    ----------
    M, m : float
        Cart and pendulum masses [kg].
    ell : float
        Rod length ℓ [m].
    g : float
        Gravity [m/s²].
    omega : float
        Pattern frequency ω [rad/s].
    h_x, h_d : float
        Design weights ħ_x (on the state in z) and ħ_d (disturbance scaling in w).

    Examples
    --------
    >>> CartPendulum().with_weights(h_x=100.0).h_x
    100.0
    """

    M: float = 2.0
    m: float = 1.0
    ell: float = 4.0
    g: float = 9.8
    omega: float = 2.0
    h_x: float = 1.0
    h_d: float = 200.0

    def with_weights(self, **changes: float) -> CartPendulum:
        """A copy with some fields changed (e.g. ``h_x=100``)."""
        return replace(self, **changes)

    @property
    def ell_o(self) -> float:
        """ℓ_o = ℓ (1 + g / (ℓ ω²)), the θ-to-x_c amplitude ratio of (52)."""
        return self.ell * (1.0 + self.g / (self.ell * self.omega**2))

    @property
    def f_o(self) -> float:
        """f_o = (M + m) g + M ℓ ω², the input amplitude per unit c_o."""
        return (self.M + self.m) * self.g + self.M * self.ell * self.omega**2


def linear_plant(p: CartPendulum = CartPendulum()) -> GeneralizedPlant:
    """The generalized plant (51): ``x = (θ, θ̇, x_c, ẋ_c)``, ``w = (d/ħ_d, v)``, ``z = (ħ_x x, u)``.

    Examples
    --------
    >>> float(linear_plant().A[1, 0])  # (M + m) g / (M ℓ)
    3.6750000000000003
    """
    M, m, ell, g = p.M, p.m, p.ell, p.g
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [(M + m) * g / (M * ell), 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-m * g / M, 0.0, 0.0, 0.0],
        ]
    )
    B1 = np.array([[0.0, 0.0], [p.h_d / (m * ell), 0.0], [0.0, 0.0], [0.0, 0.0]])
    B2 = np.array([[0.0], [-1.0 / (M * ell)], [0.0], [1.0 / M]])
    C1 = np.vstack([p.h_x * np.eye(4), np.zeros((1, 4))])
    D1 = np.array([[0.0], [0.0], [0.0], [0.0], [1.0]])
    C2 = np.array([[0.0, 0.0, 1.0, 0.0]])
    D2 = np.array([[0.0, 1.0]])
    return GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2)


def pattern(p: CartPendulum = CartPendulum()) -> TargetPattern:
    """Λ = diag(Λ₁, Λ₂): the oscillation at ω and the rigid-body (Jordan) mode of Section V."""
    return combine(TargetPattern(oscillation(p.omega, [1.0], [0.0]).Lam), jordan(2))


def regulator_solution(
    c: tuple[float, float, float] | str, p: CartPendulum = CartPendulum()
) -> tuple[np.ndarray, np.ndarray]:
    """The (X, U) family of Section V-A in (c_o, c_1, c_2), or a Table I category name.

    Examples
    --------
    >>> X, U = regulator_solution("vi")
    >>> X.shape, U.shape
    ((4, 4), (1, 4))
    """
    co, c1, c2 = TABLE_I[c] if isinstance(c, str) else c
    w, lo = p.omega, p.ell_o
    X = np.array(
        [
            [co, 0.0, 0.0, 0.0],
            [0.0, co * w, 0.0, 0.0],
            [-co * lo, 0.0, c1, c2],
            [0.0, -co * lo * w, 0.0, c1],
        ]
    )
    U = np.array([[co * p.f_o, 0.0, 0.0, 0.0]])
    return X, U


def impulse(d: float, p: CartPendulum = CartPendulum()) -> np.ndarray:
    """``w_o`` for a physical impulse ``d δ(t)`` on the point mass: ``col(d/ħ_d, 0)``."""
    return np.array([d / p.h_d, 0.0])


@dataclass(frozen=True)
class MotionParameters:
    """The steady motion (52): ``θ = a_θ cos(ωt − φ)``, ``x_c = −ℓ_o θ + v_c t + o_c``.

    Attributes
    ----------
    a_theta : float
        θ amplitude a_θ = α c_o [rad].
    phi : float
        Phase φ [rad].
    v_c : float
        Average cart velocity v_c = c₁ γ [m/s].
    o_c : float
        Cart offset o_c = c₁ β + c₂ γ [m] (at the time origin of ρ_o).
    """

    a_theta: float
    phi: float
    v_c: float
    o_c: float


def motion_parameters(c: tuple[float, float, float] | str, rho_o) -> MotionParameters:
    """(52) from ρ_o = col(α cos φ, α sin φ, β, γ) for the family (c_o, c_1, c_2).

    Examples
    --------
    >>> m = motion_parameters("v", [0.3, 0.4, 2.0, 1.5])
    >>> round(m.a_theta, 12), m.v_c, m.o_c
    (0.5, 0.0, 1.5)
    """
    co, c1, c2 = TABLE_I[c] if isinstance(c, str) else c
    r1, r2, beta, gamma = (float(v) for v in np.ravel(rho_o))
    alpha, phi = float(np.hypot(r1, r2)), float(np.arctan2(r2, r1))
    return MotionParameters(
        a_theta=alpha * co,  # a_θ := α c_o (52)
        phi=phi,
        v_c=c1 * gamma,  # v_c := c₁ γ (52)
        o_c=c1 * beta + c2 * gamma,  # o_c := c₁ β + c₂ γ (52)
    )
