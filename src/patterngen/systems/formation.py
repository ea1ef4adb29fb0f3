"""A heterogeneous formation: N agents on a line that must move as a travelling wave.

Agent i has mass m_i and damping c_i (different for every agent, drawn from a seed), a
force input u_i and a noisy position measurement y_i; neighbours may be joined by springs
of stiffness k (a free–free chain: the formation's centre is not held anywhere):

    m_i q̈_i = −c_i q̇_i − k (L q)_i + u_i + h_d d_i,     y_i = q_i + σ v_i,

with x = (q, q̇) (n = 2N), w = (d, v) (n_w = 2N), z = (h_q q, h_v q̇, u). The pattern
output is p = q (Cp = [I 0]) and the target pattern a travelling wave with a free centre,

    q_i(t) → a sin(ωt − 2π i/N + τ) + β,

every agent at ω with the same amplitude and a phase lag 2π/N behind its predecessor, the
amplitude and phase (α, τ) and the offset β free: Λ = diag([[0, ω], [−ω, 0]], 0) (r = 3),
``pg.combine(pg.oscillation(ω, a·1, −2π i/N), pg.constant(1))``. The regulator equation
(9) has the exact solution X = [Π; ΠΛ], U = M ΠΛ² + C ΠΛ + k L Π
(:func:`regulator_solution`).

The plant is regular (D1ᵀD1 = I, D2D2ᵀ = σ²I) and Theorem 2 applies for every N.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..problem.pattern import TargetPattern, combine, constant, oscillation
from ..problem.plant import GeneralizedPlant

__all__ = [
    "Formation",
    "formation",
    "impulse",
    "linear_plant",
    "pattern",
    "phase_fit",
    "problem",
    "regulator_solution",
]


@dataclass(frozen=True)
class Formation:
    """The parameters of a formation (see the module docstring).

    Attributes
    ----------
    masses, damping : tuple of float
        m_i [kg] and c_i [N s/m] of each agent.
    spring : float
        Neighbour spring stiffness k [N/m] (0: independent agents).
    omega : float
        Frequency of the wave [rad/s].
    amplitude : float
        The relative amplitude a of Π (the actual amplitude α·a is free).
    h_q, h_v, h_d, noise : float
        Position and velocity weights in z, force-disturbance gain, and σ of the
        position sensors [m].
    """

    masses: tuple[float, ...]
    damping: tuple[float, ...]
    spring: float = 0.0
    omega: float = 1.0
    amplitude: float = 1.0
    h_q: float = 3.0
    h_v: float = 0.5
    h_d: float = 1.0
    noise: float = 0.05

    @property
    def N(self) -> int:
        """Number of agents."""
        return len(self.masses)

    def with_masses(self, masses) -> Formation:
        """The same formation with other masses (e.g. for a robustness study)."""
        return replace(self, masses=tuple(float(m) for m in masses))


def formation(
    N: int,
    *,
    seed: int = 0,
    mass_range: tuple[float, float] = (0.5, 2.0),
    damping_range: tuple[float, float] = (0.05, 0.5),
    **params,
) -> Formation:
    """N agents with masses and damping drawn uniformly from the ranges (``seed``).

    Other keywords (``spring``, ``omega``, ``amplitude``, ``h_q``, ``h_v``, ``h_d``,
    ``noise``) are the :class:`Formation` fields.

    Examples
    --------
    >>> f = formation(6, seed=1)
    >>> f.N, len(set(f.masses))
    (6, 6)
    """
    if N < 2:
        raise ValueError(f"a formation needs N ≥ 2 agents, got {N}")
    rng = np.random.default_rng(seed)
    m = rng.uniform(*mass_range, N)
    c = rng.uniform(*damping_range, N)
    return Formation(tuple(map(float, m)), tuple(map(float, c)), **params)


def _laplacian(N: int) -> np.ndarray:
    """The free–free path Laplacian: (L q)_i = Σ over neighbours j of (q_i − q_j)."""
    L = np.diag(np.r_[1.0, 2.0 * np.ones(N - 2), 1.0]) - np.eye(N, k=1) - np.eye(N, k=-1)
    return L


def linear_plant(f: Formation) -> GeneralizedPlant:
    """The generalized plant (1) of the formation, with Cp = positions.

    Examples
    --------
    >>> P = linear_plant(formation(4))
    >>> P.n, P.n_u, P.n_y, P.n_w, P.n_z, P.n_p
    (8, 4, 4, 8, 12, 4)
    """
    N = f.N
    Minv = np.diag(1.0 / np.asarray(f.masses))
    C = np.diag(f.damping)
    E, Z = np.eye(N), np.zeros((N, N))
    A = np.block([[Z, E], [-f.spring * Minv @ _laplacian(N), -Minv @ C]])
    B2 = np.vstack([Z, Minv])
    B1 = np.block([[Z, Z], [f.h_d * Minv, Z]])  # w = (d, v)
    C1 = np.block([[f.h_q * E, Z], [Z, f.h_v * E], [Z, Z]])
    D1 = np.vstack([Z, Z, E])
    C2 = np.hstack([E, Z])
    D2 = np.hstack([Z, f.noise * E])
    return GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2, Cp=C2)


def pattern(f: Formation) -> TargetPattern:
    """The travelling wave with a free centre: Λ = diag(oscillation at ω, 0), r = 3.

    Examples
    --------
    >>> pat = pattern(formation(4))
    >>> pat.r, pat.Pi.shape
    (3, (4, 3))
    """
    lags = -2.0 * np.pi * np.arange(f.N) / f.N  # agent i lags agent i − 1 by 2π/N
    return combine(oscillation(f.omega, f.amplitude * np.ones(f.N), lags), constant(np.ones(f.N)))


def regulator_solution(f: Formation) -> tuple[np.ndarray, np.ndarray]:
    """The exact (X, U) of (9) with Cp X = Π: positions Π, velocities ΠΛ (a unique U).

    Examples
    --------
    >>> import patterngen as pg
    >>> f = formation(5)
    >>> X, U = regulator_solution(f)
    >>> res = pg.regulator_residual(linear_plant(f), pattern(f), X, U)
    >>> max(res.values()) < 1e-14
    True
    """
    pat = pattern(f)
    Pi, Lam = pat.Pi, pat.Lam
    M, C = np.diag(f.masses), np.diag(f.damping)
    X = np.vstack([Pi, Pi @ Lam])
    U = M @ Pi @ Lam @ Lam + C @ Pi @ Lam + f.spring * _laplacian(f.N) @ Pi  # (9)
    return X, U


def problem(N: int = 6, *, seed: int = 0, **params):
    """``(plant, pattern, X, U)`` of :func:`formation` (picklable, for sweeps).

    Examples
    --------
    >>> plant, pat, X, U = problem(3, omega=2.0)
    >>> plant.n, pat.r, X.shape
    (6, 3, (6, 3))
    """
    f = formation(N, seed=seed, **params)
    return (linear_plant(f), pattern(f), *regulator_solution(f))


def impulse(f: Formation, agent: int, force: float = 1.0) -> np.ndarray:
    """``w_o`` of a force impulse ``force · δ(t)`` [N s] on one agent (w = (d, v), d in
    units of h_d)."""
    w = np.zeros(2 * f.N)
    w[agent] = force / f.h_d
    return w


def phase_fit(t: np.ndarray, q: np.ndarray, omega: float) -> dict[str, np.ndarray]:
    """Least-squares fit ``q_i(t) ≈ β_i + α_i sin(ωt + φ_i)`` of each column of q.

    Returns ``{"phase": φ (rad), "amplitude": α, "offset": β, "residual": relative}``.

    Examples
    --------
    >>> t = np.linspace(0, 10, 500)
    >>> fit = phase_fit(t, np.c_[np.sin(2 * t + 0.3), 1 + 2 * np.sin(2 * t - 1.0)], 2.0)
    >>> np.round(fit["phase"], 6).tolist(), np.round(fit["amplitude"], 6).tolist()
    ([0.3, -1.0], [1.0, 2.0])
    """
    G = np.column_stack([np.ones_like(t), np.sin(omega * t), np.cos(omega * t)])
    coef, *_ = np.linalg.lstsq(G, q, rcond=None)
    beta, s, c = coef  # α sin(ωt + φ) = α cos φ sin ωt + α sin φ cos ωt
    res = np.linalg.norm(G @ coef - q, axis=0) / np.maximum(
        np.linalg.norm(q - beta, axis=0), 1e-300
    )
    return {"phase": np.arctan2(c, s), "amplitude": np.hypot(s, c), "offset": beta, "residual": res}
