"""Exact discretization of a pattern-generation problem: ``pg.c2d(plant, pattern, T)``.

The plant (1) is sampled with a zero-order hold on u at the period T, and the pattern is
sampled exactly, ``Λ_d = e^{ΛT}``: a sampled oscillation ``e^{Λt}`` at t = kT is ``Λ_d^k``,
so the sampled pattern has exactly the continuous frequency (its eigenvalues are
``e^{λT}``). Π, Cp and Dp are kept, and the design recomputes (X, U) from Π: the continuous
X does **not** solve the discrete regulator equation ``X Λ_d = A_d X + B2d U`` in general,
because a held input cannot follow ``U e^{Λt}`` between samples
(``X e^{ΛT} − e^{AT} X = ∫₀ᵀ e^{A(T−s)} B2 U e^{Λs} ds``, not ``B2d U_d``).

**The scalings (``scaling="cost"``, the default).** With

    A_d = e^{AT},   Γ = ∫₀ᵀ e^{As} ds,   B2d = Γ B2,
    B1d = Γ B1 / √T,   D2d = D2 / √T,   C1d = C1,   D1d = D1,

the discrete cost Σ_k ‖f_s(k)‖²_F approximates the continuous ∫ ‖f_s(t)‖²_F dt, with an
error O(T) (measured in ``tests/test_discrete_convergence.py``). Derivation: for unit
white noise w, ``w_d(k) = T^{-1/2} ∫_{kT}^{(k+1)T} w dt`` is unit white in discrete time;
the state picks up ``∫ e^{A((k+1)T−s)} B1 w(s) ds = Γ B1 T^{-1/2} w_d(k) + O(T^{3/2})``
(noise: B1 → Γ B1/√T); a measurement through the integrate-and-dump (anti-aliasing)
prefilter ``y_k = T^{-1}∫ y dt`` carries ``D2 T^{-1/2} w_d(k)`` (noise: D2 → D2/√T); and the
samples z_k of the performance output have the stationary variance of z(t), so the
discrete H2 norm² E‖z_k‖² approximates the continuous E‖z(t)‖² with C1, D1 unchanged
(weights). Equivalently, in the impulse picture, an impulse ``w_o δ(t)`` is the sample
``w_d(0) = w_o/√T`` and ``Σ_k ‖z_k‖²`` is then T times the Riemann sum of ``∫ ‖z‖² dt``;
scaling w by 1/T and z by √T instead gives the same discrete costs. ``scaling="none"``
is the plain ZOH of [B1 B2] with D2, C1, D1 unchanged (a different weighting).

References
----------
C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 23(3),
1978. doi:10.1109/TAC.1978.1101743
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from ..errors import TimebaseError
from .pattern import TargetPattern
from .plant import GeneralizedPlant

__all__ = ["SCALINGS", "c2d", "zoh"]

#: The weightings of :func:`c2d`: cost-equivalent (default) or none.
SCALINGS = ("cost", "none")


def zoh(A, T: float) -> tuple[np.ndarray, np.ndarray]:
    """``(e^{AT}, ∫₀ᵀ e^{As} ds)`` from one exponential of ``[[A, I], [0, 0]] T`` (Van Loan).

    Examples
    --------
    >>> Ad, G = zoh(np.zeros((1, 1)), 0.5)
    >>> Ad.tolist(), G.tolist()
    ([[1.0]], [[0.5]])
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = A * T
    M[:n, n:] = np.eye(n) * T
    E = sla.expm(M)
    return E[:n, :n], E[:n, n:]


def c2d(
    plant: GeneralizedPlant, pattern: TargetPattern, T: float, *, scaling: str = "cost"
) -> tuple[GeneralizedPlant, TargetPattern]:
    """Sample a continuous problem at the period T: ZOH plant, ``Λ_d = e^{ΛT}`` (module doc).

    Parameters
    ----------
    plant : GeneralizedPlant
        A continuous plant (1).
    pattern : TargetPattern
        A continuous pattern; Π is kept, Λ becomes ``e^{ΛT}``.
    T : float
        The sampling period, > 0.
    scaling : {"cost", "none"}
        ``"cost"`` (default): ``B1d = ΓB1/√T``, ``D2d = D2/√T`` so that the discrete cost
        approximates the continuous one as T → 0; ``"none"``: plain ZOH of B1, D2 kept.

    Returns
    -------
    (GeneralizedPlant, TargetPattern)
        Both with ``dt = T``; Cp, Dp and Π unchanged, so that the design recomputes (X, U)
        from Π in discrete time.

    Raises
    ------
    TimebaseError
        If the plant or pattern is already discrete, or T is not a positive number.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> pd, patd = pg.c2d(plant, pattern, 0.1)
    >>> pd.dt, pd.A.round(12).tolist(), patd.Lam.tolist()
    (0.1, [[1.0, 0.1], [0.0, 1.0]], [[1.0]])
    """
    if plant.discrete or pattern.discrete:
        raise TimebaseError(
            f"c2d samples a continuous problem; the plant has dt = {plant.dt} and the "
            f"pattern dt = {pattern.dt}"
        )
    if scaling not in SCALINGS:
        raise ValueError(f"scaling should be one of {SCALINGS}, got {scaling!r}")
    try:
        T = float(T)
    except (TypeError, ValueError) as e:
        raise TimebaseError(f"the sampling period T should be a number > 0, got {T!r}") from e
    if not (math.isfinite(T) and T > 0):
        raise TimebaseError(f"the sampling period T should be a finite number > 0, got {T}")
    Ad, G = zoh(plant.A, T)
    s = 1.0 / math.sqrt(T) if scaling == "cost" else 1.0
    sampled = GeneralizedPlant(
        A=Ad,
        B1=(G @ plant.B1) * s,  # noise: w_d = T^{-1/2} ∫ w dt
        B2=G @ plant.B2,  # zero-order hold on u
        C1=plant.C1,  # weights: E‖z_k‖² ≈ E‖z(t)‖²
        D1=plant.D1,
        C2=plant.C2,
        D2=plant.D2 * s,  # integrate-and-dump measurement
        Cp=plant.Cp,
        Dp=plant.Dp,
        dt=T,
    )
    Lam_d = sla.expm(pattern.Lam * T)  # Λ_d = e^{ΛT}: the exact sampled pattern
    return sampled, TargetPattern(Lam_d, pattern.Pi, dt=T)
