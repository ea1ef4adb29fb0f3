"""Target patterns (Π, Λ) of eq. (2), their builders, and Assumption 1.

The closed loop must satisfy ``p(t) → Π e^{Λt} ρ_o`` (2) for some ``ρ_o`` that the
controller is free to choose; Λ (r × r) is the temporal pattern and Π (n_p × r) the
spatial one (Section II-B). A discrete-time pattern (``dt > 0``) asks for
``p_k → Π Λ^k ρ_o``; Assumption 1 then reads: no eigenvalue of Λ inside the unit circle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._arrays import as_matrix
from ..errors import DimensionError, PatternAssumptionError
from ..timebase import is_discrete, same_timebase, validate_dt

__all__ = [
    "TargetPattern",
    "combine",
    "constant",
    "exp_trajectory",
    "jordan",
    "oscillation",
    "power_trajectory",
    "ramp",
]

#: An eigenvalue of Λ with real part below ``−ASSUMPTION1_RTOL · max(1, ‖Λ‖)`` is stable
#: (discrete time: with modulus below ``1 − ASSUMPTION1_RTOL · max(1, ‖Λ‖)``).
ASSUMPTION1_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class TargetPattern:
    """A target pattern: Λ (r × r) with no stable eigenvalue, and optionally Π (n_p × r).

    Parameters
    ----------
    Lam : (r, r) array_like
        The pattern dynamics Λ. Assumption 1 (no eigenvalue with negative real part) is
        checked here.
    Pi : (n_p, r) array_like, optional
        The spatial pattern Π of the output ``p = Cp x + Dp u``. Without it, the pattern is
        fixed by an (X, U) that the user passes to the design.
    dt : float or True, optional
        The time base, as for :class:`~patterngen.GeneralizedPlant` (python-control's
        ``dt``): ``0`` (default) for ``p(t) → Π e^{Λt} ρ_o``, a sampling period for
        ``p_k → Π Λ^k ρ_o``. It must agree with the plant's.

    Raises
    ------
    PatternAssumptionError
        If Λ has an eigenvalue with negative real part (Assumption 1), or, in discrete
        time, an eigenvalue inside the unit circle (Assumption 1's discrete form).
    DimensionError, NonFiniteError
        For malformed matrices.

    Examples
    --------
    >>> pat = TargetPattern([[0.0, 2.0], [-2.0, 0.0]])
    >>> pat.r
    2
    >>> TargetPattern([[-1.0]])
    Traceback (most recent call last):
    ...
    patterngen.errors.PatternAssumptionError: Assumption 1 fails: Λ has the stable eigenvalue -1 ...
    >>> TargetPattern([[-1.0]], dt=0.1).discrete  # λ = −1 is on the unit circle: a pattern
    True
    """

    Lam: np.ndarray
    Pi: np.ndarray | None = None
    dt: float | bool = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt", validate_dt(self.dt))
        Lam = as_matrix(self.Lam, "Lam")
        r = Lam.shape[0]
        if Lam.shape != (r, r) or r == 0:
            raise DimensionError(f"matrix Lam (Λ) should be square and non-empty, got {Lam.shape}")
        eigs = np.linalg.eigvals(Lam)
        margin = ASSUMPTION1_RTOL * max(1.0, float(np.linalg.norm(Lam, 1)))
        if self.discrete:
            _assumption_1_discrete(eigs, margin)
        else:
            _assumption_1(eigs, margin)
        object.__setattr__(self, "Lam", Lam)
        if self.Pi is not None:
            object.__setattr__(
                self, "Pi", as_matrix(self.Pi, "Pi", (None, r), hint="columns of Π = r = rows of Λ")
            )

    @property
    def r(self) -> int:
        """The pattern order r (size of Λ)."""
        return self.Lam.shape[0]

    @property
    def discrete(self) -> bool:
        """Whether the pattern is a discrete-time one (``p_k → Π Λ^k ρ_o``)."""
        return is_discrete(self.dt)

    @property
    def n_p(self) -> int | None:
        """Rows of Π, or None when Π is not given."""
        return None if self.Pi is None else self.Pi.shape[0]

    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of Λ."""
        return np.linalg.eigvals(self.Lam)

    def trajectory(self, t: np.ndarray, rho_o: np.ndarray, M: np.ndarray | None = None):
        """Evaluate ``M e^{Λt} ρ_o`` at the times ``t`` (``M`` defaults to Π, else I).

        In discrete time, ``M Λ^k ρ_o`` at the samples ``k = t / dt`` (``t`` are sample
        indices when ``dt`` is True). Returns an array of shape ``(len(t), rows of M)``.

        Examples
        --------
        >>> osc = oscillation(1.0, [1.0], [0.0])
        >>> float(osc.trajectory([np.pi / 2], [0.0, 1.0])[0, 0])  # sin(π/2 + 0)
        1.0
        """
        M = (self.Pi if self.Pi is not None else np.eye(self.r)) if M is None else np.asarray(M)
        if self.discrete:
            return power_trajectory(self.Lam, sample_indices(t, self.dt), rho_o) @ M.T
        return exp_trajectory(self.Lam, t, rho_o) @ M.T


def _assumption_1(eigs, margin) -> None:
    """Assumption 1: no eigenvalue of Λ with ``Re λ < −margin``."""
    stable = eigs[eigs.real < -margin]
    if stable.size:
        lam = stable[np.argmin(stable.real)]
        txt = f"{lam.real:.6g}" if lam.imag == 0 else f"{lam:.6g}"
        raise PatternAssumptionError(
            f"Assumption 1 fails: Λ has the stable eigenvalue {txt} (real part < 0); a "
            "steady-state pattern cannot contain a decaying mode",
            assumption="1",
            matrix="Lam",
            mode=complex(lam),
        )


def _assumption_1_discrete(eigs, margin) -> None:
    """Assumption 1 in discrete time: no eigenvalue of Λ with ``|λ| < 1 − margin``."""
    inside = eigs[np.abs(eigs) < 1.0 - margin]
    if inside.size:
        lam = inside[np.argmin(np.abs(inside))]
        txt = f"{lam.real:.6g}" if lam.imag == 0 else f"{lam:.6g}"
        raise PatternAssumptionError(
            f"Assumption 1 (discrete time) fails: Λ has the eigenvalue {txt} inside the unit "
            f"circle (|λ| = {abs(lam):.6g} < 1); a steady-state pattern cannot contain a "
            "decaying mode",
            assumption="1",
            matrix="Lam",
            mode=complex(lam),
        )


def sample_indices(t, dt) -> np.ndarray:
    """The sample indices ``k = t / dt`` of the times ``t`` (``t`` itself when dt is True).

    Raises
    ------
    DimensionError
        If a time is not a non-negative multiple of ``dt`` (to 1e-9 of a period).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    k = t if dt is True else t / float(dt)
    idx = np.rint(k)
    if np.any(np.abs(k - idx) > 1e-9 * np.maximum(1.0, np.abs(k))) or np.any(idx < 0):
        raise DimensionError(
            f"discrete-time pattern: the times should be non-negative multiples of dt = {dt}"
        )
    return idx.astype(int)


def power_trajectory(Lam: np.ndarray, k, rho_o) -> np.ndarray:
    """``Λ^{k_j} ρ_o`` for every sample index ``k_j ≥ 0`` (rows): the discrete ``e^{Λt} ρ_o``.

    Examples
    --------
    >>> power_trajectory(np.array([[1.0, 1.0], [0.0, 1.0]]), [2, 0, 1], [1.0, 0.5]).tolist()
    [[2.0, 0.5], [1.0, 0.5], [1.5, 0.5]]
    """
    k = np.atleast_1d(np.asarray(k, dtype=int))
    Lam = np.asarray(Lam, dtype=float)
    rho = np.asarray(rho_o, dtype=float).reshape(Lam.shape[0])
    out = np.empty((k.size, rho.size))
    state, now = rho, 0
    for j in np.argsort(k, kind="stable"):
        for _ in range(int(k[j]) - now):
            state = Lam @ state  # ξ_{k+1} = Λ ξ_k
        now = int(k[j])
        out[j] = state
    return out


def exp_trajectory(Lam: np.ndarray, t, rho_o) -> np.ndarray:
    """``e^{Λ t_k} ρ_o`` for every ``t_k`` (rows), stepping through the sorted times.

    One matrix exponential per distinct time step (one in all on a uniform grid).

    Examples
    --------
    >>> exp_trajectory(np.array([[0.0, 1.0], [0.0, 0.0]]), [2.0, 0.0, 1.0], [1.0, 0.5]).tolist()
    [[2.0, 0.5], [1.0, 0.5], [1.5, 0.5]]
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    Lam = np.asarray(Lam, dtype=float)
    rho = np.asarray(rho_o, dtype=float).reshape(Lam.shape[0])
    order = np.argsort(t, kind="stable")
    out = np.empty((t.size, rho.size))
    cache: dict[float, np.ndarray] = {}
    state, now = rho, 0.0
    for k in order:
        step = float(t[k] - now)
        key = round(step, 12)
        if key not in cache:
            cache[key] = sla.expm(Lam * step)
        state, now = cache[key] @ state, float(t[k])
        out[k] = state
    return out


def oscillation(
    omega: float, amplitudes: Sequence[float], phases: Sequence[float]
) -> TargetPattern:
    """Oscillation ``p_i(t) → α a_i sin(ω t + b_i + τ)`` (Section II-B).

    ``Λ = [[0, ω], [−ω, 0]]`` and ``Π_i = [a_i cos b_i, a_i sin b_i]``; phases in radians.

    Examples
    --------
    >>> pat = oscillation(2.0, [1.0, 0.5], [0.0, np.pi])
    >>> pat.Pi.round(12).tolist()
    [[1.0, 0.0], [-0.5, 0.0]]
    """
    a = np.asarray(amplitudes, dtype=float).ravel()
    b = np.asarray(phases, dtype=float).ravel()
    if a.shape != b.shape:
        raise DimensionError(f"oscillation: {a.size} amplitudes but {b.size} phases")
    Lam = np.array([[0.0, omega], [-omega, 0.0]])
    Pi = np.column_stack([a * np.cos(b), a * np.sin(b)])
    return TargetPattern(Lam, Pi)


def constant(values: Sequence[float] | None = None) -> TargetPattern:
    """Constant pattern ``p(t) → α · values`` (Λ = [0]).

    Examples
    --------
    >>> constant([1.0, 2.0]).Pi.tolist()
    [[1.0], [2.0]]
    """
    Pi = None if values is None else np.asarray(values, dtype=float).reshape(-1, 1)
    return TargetPattern(np.zeros((1, 1)), Pi)


def jordan(order: int, eigenvalue: float = 0.0, Pi: np.ndarray | None = None) -> TargetPattern:
    """A real Jordan block of size ``order`` at ``eigenvalue`` ≥ 0 (polynomial growth).

    ``jordan(2)`` is Λ₂ = [[0, 1], [0, 0]] of Section V (a ramp ``β + γt``).

    Examples
    --------
    >>> jordan(2).Lam.tolist()
    [[0.0, 1.0], [0.0, 0.0]]
    """
    Lam = eigenvalue * np.eye(order) + np.diag(np.ones(order - 1), 1)
    return TargetPattern(Lam, Pi)


def ramp(direction: Sequence[float] | None = None) -> TargetPattern:
    """Ramp pattern ``p(t) → d (β + γ t)`` with free offset β and slope γ (Λ₂ of Section V).

    ``Λ₂ = [[0, 1], [0, 0]]``, ``e^{Λ₂t} ρ_o = (β + γt, γ)`` for ``ρ_o = (β, γ)``, and
    ``Π = [d, 0]``.

    Examples
    --------
    >>> ramp([1.0, 2.0]).Pi.tolist()
    [[1.0, 0.0], [2.0, 0.0]]
    """
    if direction is None:
        return jordan(2)
    d = np.asarray(direction, dtype=float).reshape(-1, 1)
    return jordan(2, 0.0, np.hstack([d, np.zeros_like(d)]))


def combine(*patterns: TargetPattern) -> TargetPattern:
    """Block-diagonal combination: ``Λ = diag(Λ₁, Λ₂, …)``, ``Π = [Π₁ Π₂ …]``.

    Either every part has a Π (with the same number of rows) or none has; all parts must
    have the same time base, which the combination keeps.

    Examples
    --------
    >>> pat = combine(oscillation(2.0, [1.0], [0.0]), ramp([1.0]))
    >>> pat.r, pat.Pi.shape
    (4, (1, 4))
    """
    if not patterns:
        raise DimensionError("combine() needs at least one pattern")
    dt = patterns[0].dt
    if not all(same_timebase(dt, p.dt) for p in patterns):
        raise DimensionError(
            f"combine(): the parts have different time bases {[p.dt for p in patterns]}"
        )
    Lam = sla.block_diag(*(p.Lam for p in patterns))
    with_pi = [p.Pi is not None for p in patterns]
    if all(with_pi):
        rows = {p.Pi.shape[0] for p in patterns}
        if len(rows) != 1:
            raise DimensionError(f"combine(): the parts' Π have different numbers of rows {rows}")
        return TargetPattern(Lam, np.hstack([p.Pi for p in patterns]), dt=dt)
    if any(with_pi):
        raise DimensionError("combine(): either every part has a Π or none has")
    return TargetPattern(Lam, dt=dt)
