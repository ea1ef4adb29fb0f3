"""The nonlinear cart–pendulum of Section V, eq. (50), in the reading of SPEC-NOTES §1.

Generalized coordinates ``q = (x_c, θ)``; the point mass sits at
``(x_c + ℓ sin θ, ℓ cos θ)``. Kinetic and potential energy

    T = ½ (M + m) ẋ_c² + m ℓ cos θ ẋ_c θ̇ + ½ m ℓ² θ̇²,     V = m g ℓ cos θ,

give, with the generalized forces ``(u + d, d ℓ cos θ)`` of a horizontal force ``d`` on
the point mass (positive to the right), the mass-matrix form

    M(q) q̈ = (u + d + m ℓ θ̇² sin θ,  m g ℓ sin θ + d ℓ cos θ),
    M(q)   = [[M + m, m ℓ cos θ], [m ℓ cos θ, m ℓ²]].

Eliminating θ̈ gives the two equations of SPEC-NOTES §1 (the corrected (50)):

    (M + m sin²θ) ẍ_c + m g sinθ cosθ − m ℓ θ̇² sinθ = u + d sin²θ,
    m ℓ θ̈ − m g sin θ + m ẍ_c cos θ = d cos θ.

An impulsive force ``d δ(t − t_k)`` makes the velocities jump by ``M(q) Δq̇ = (d, d ℓ cos θ)``
with q unchanged. The state ordering is that of (51), ``x = (θ, θ̇, x_c, ẋ_c)``, and the
impulse is given in the units of w: ``w_o = col(d/ħ_d, v_o)`` (SPEC-NOTES §2).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Section V.
"""

from __future__ import annotations

import numpy as np

from ..problem.nonlinear import NonlinearPlant
from .cart_pendulum import CartPendulum, linear_plant

__all__ = [
    "FALL_ANGLE",
    "PAPER",
    "accelerations",
    "energy",
    "fall_event",
    "impulse_jump",
    "mass_matrix",
    "nonlinear_plant",
    "point_mass_position",
    "rhs",
]

#: The parameters (53), the default of every function here.
PAPER = CartPendulum()

#: The pendulum counts as fallen when ``|θ|`` reaches π/2 (the rod is horizontal).
FALL_ANGLE = np.pi / 2


def mass_matrix(theta: float, p: CartPendulum = PAPER) -> np.ndarray:
    """M(q) on ``q = (x_c, θ)``: ``[[M + m, m ℓ cos θ], [m ℓ cos θ, m ℓ²]]``.

    Examples
    --------
    >>> mass_matrix(0.0).tolist()  # (53): M = 2, m = 1, ℓ = 4
    [[3.0, 4.0], [4.0, 16.0]]
    """
    c = np.cos(theta)
    return np.array([[p.M + p.m, p.m * p.ell * c], [p.m * p.ell * c, p.m * p.ell**2]])


def accelerations(x, u: float, d: float = 0.0, p: CartPendulum = PAPER):
    """``(θ̈, ẍ_c)`` from M(q) q̈ = generalized forces − Coriolis − gravity, for a force d.

    Examples
    --------
    >>> th_dd, xc_dd = accelerations([0.0, 0.0, 0.0, 0.0], u=2.0)
    >>> round(th_dd, 12), round(xc_dd, 12)  # B2 of (51): (−1/(Mℓ), 1/M)·u
    (-0.25, 1.0)
    """
    theta, theta_dot = float(x[0]), float(x[1])
    s, c = np.sin(theta), np.cos(theta)
    forces = np.array(
        [
            u + d + p.m * p.ell * theta_dot**2 * s,  # x_c: u + d, Coriolis/centrifugal
            p.m * p.g * p.ell * s + d * p.ell * c,  # θ: gravity, torque of d about the pivot
        ]
    )
    # M(q)⁻¹ in closed form: det M(q) = m ℓ² (M + m sin²θ) > 0
    m_ell = p.m * p.ell
    det = p.m * p.ell**2 * (p.M + p.m * s**2)
    xc_dd = (p.m * p.ell**2 * forces[0] - m_ell * c * forces[1]) / det
    theta_dd = (-m_ell * c * forces[0] + (p.M + p.m) * forces[1]) / det
    return float(theta_dd), float(xc_dd)


def rhs(t: float, x, u, p: CartPendulum = PAPER) -> np.ndarray:
    """ẋ of the nonlinear plant (50) with d = 0 between impulses; ``x = (θ, θ̇, x_c, ẋ_c)``.

    Examples
    --------
    >>> rhs(0.0, [0.1, 0.0, 0.0, 0.0], [0.0]).round(4).tolist()  # (51) gives 0.3675, -0.49
    [0.0, 0.3651, 0.0, -0.4843]
    """
    theta_dd, xc_dd = accelerations(x, float(np.ravel(u)[0]), 0.0, p)
    return np.array([x[1], theta_dd, x[3], xc_dd])


def impulse_jump(x, w_o, p: CartPendulum = PAPER) -> np.ndarray:
    """The state after ``w = w_o δ(t − t_k)``: ``M(q) Δq̇ = (d, d ℓ cos θ)``, ``d = ħ_d w_o[0]``.

    The noise component ``w_o[1]`` does not act on the plant (it enters y through D2).

    Examples
    --------
    >>> from patterngen.systems.cart_pendulum import impulse
    >>> impulse_jump([0.0] * 4, impulse(0.6)).round(6).tolist()  # Δθ̇ = d/(mℓ)
    [0.0, 0.15, 0.0, 0.0]
    """
    x = np.array(x, dtype=float)
    d = p.h_d * float(np.ravel(w_o)[0])
    dq = np.linalg.solve(mass_matrix(x[0], p), [d, d * p.ell * np.cos(x[0])])
    x[3] += dq[0]  # Δẋ_c
    x[1] += dq[1]  # Δθ̇
    return x


def energy(x, p: CartPendulum = PAPER) -> float:
    """Total mechanical energy T + V, conserved when u = d = 0 (a check on the Coriolis terms).

    Examples
    --------
    >>> energy([0.0, 0.0, 0.0, 0.0])  # m g ℓ
    39.2
    """
    theta, theta_dot, xc_dot = float(x[0]), float(x[1]), float(x[3])
    qd = np.array([xc_dot, theta_dot])
    return float(0.5 * qd @ mass_matrix(theta, p) @ qd + p.m * p.g * p.ell * np.cos(theta))


def point_mass_position(x_c, theta, p: CartPendulum = PAPER):
    """Horizontal and vertical position of the point mass, ``(x_c + ℓ sin θ, ℓ cos θ)``."""
    return np.asarray(x_c) + p.ell * np.sin(theta), p.ell * np.cos(theta)


def fall_event(t: float, x) -> float:
    """Zero when ``|θ|`` reaches :data:`FALL_ANGLE`; pass as ``stop=`` to stop a simulation."""
    return FALL_ANGLE - abs(float(x[0]))


def nonlinear_plant(p: CartPendulum = PAPER) -> NonlinearPlant:
    """The nonlinear plant (50) with the measurement of (51), ``y = x_c + v``.

    Examples
    --------
    >>> P = nonlinear_plant()
    >>> P.n, P.n_u, P.n_w
    (4, 1, 2)
    """
    lin = linear_plant(p)
    return NonlinearPlant(
        rhs=lambda t, x, u: rhs(t, x, u, p),
        jump=lambda x, w_o: impulse_jump(x, w_o, p),
        C2=lin.C2,
        D2=lin.D2,
        n_u=1,
        name="cart–pendulum (50)",
    )
