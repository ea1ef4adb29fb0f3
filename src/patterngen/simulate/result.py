"""Result types of the simulators: the sampled closed loop and its predicted target (11)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Simulation", "SteadyState"]


@dataclass(frozen=True, eq=False)
class SteadyState:
    """The target trajectory (11) predicted after the impulse (or start) at ``t_k``.

    If no further impulse arrives, the closed loop converges to
    ``x(t) → X e^{Λ(t − t_k)} ρ_o``, ``ξ_o(t) = e^{Λ(t − t_k)} ρ_o`` with
    ``ρ_o = Y_cl x_cl(t_k⁺)`` (Lemma 2, (7)); for the controller (48) this is Theorem 2's
    ``ρ_o = (Y B1 + V D2) w_o + Y (x(t_k) − x̂(t_k)) + ξ(t_k)``.

    Attributes
    ----------
    t_k : float
        Start of the segment (an impulse time, or the initial time).
    rho_o : (r,) ndarray
        The steady-state coordinate ρ_o, in the normalization of ``X``.
    Lam : (r, r) ndarray
    X : (n, r) ndarray
        The plant part of the closed-loop eigenvectors X_cl (= the design's X when given).
    t : (N_k,) ndarray
        The simulation's sample times with ``t ≥ t_k``.
    xi, x : (N_k, r), (N_k, n) ndarray
        ``ξ_o`` and the target plant state at those times.
    """

    t_k: float
    rho_o: np.ndarray
    Lam: np.ndarray
    X: np.ndarray
    t: np.ndarray
    xi: np.ndarray
    x: np.ndarray


@dataclass(frozen=True, eq=False)
class Simulation:
    """A sampled closed-loop trajectory.

    Samples are right-continuous: at an impulse time ``t_k`` on the grid they show the
    state just *after* the jump. ``u`` and ``y`` are the regular parts of the signals
    (the impulsive parts ``D_K D2 w_o δ`` and ``D2 w_o δ`` are not samples).

    Attributes
    ----------
    t : (N,) ndarray
        Sample times (uniform grid), truncated at ``stopped_at`` if a stop event fired.
    x : (N, n) ndarray
        Plant state.
    x_K : (N, n_K) ndarray
        Controller state (for (48): ``col(x̂, ξ)``).
    u, y : (N, n_u), (N, n_y) ndarray
        Control input and measured output.
    impulses : tuple of (float, ndarray)
        The impulses ``(t_k, w_o)`` that were applied, in time order.
    targets : tuple of SteadyState
        One predicted steady state per segment (start, then each impulse time); empty
        when no prediction was requested or possible (e.g. a nonlinear plant).
    method : str
        ``"expm"`` (exact discretization) or ``"solve_ivp:<method>"``.
    stopped_at : float or None
        Time at which the ``stop`` event fired, if it did.
    message : str
        One line on how the simulation ended.
    """

    t: np.ndarray
    x: np.ndarray
    x_K: np.ndarray
    u: np.ndarray
    y: np.ndarray
    impulses: tuple
    targets: tuple
    method: str
    stopped_at: float | None = None
    message: str = ""

    @property
    def target(self) -> SteadyState | None:
        """The predicted steady state after the last impulse (Theorem 2), if available."""
        return self.targets[-1] if self.targets else None

    @property
    def stopped(self) -> bool:
        """Whether a stop event ended the simulation early."""
        return self.stopped_at is not None

    def window(self, t_from: float, t_to: float | None = None) -> np.ndarray:
        """Boolean mask of the samples with ``t_from ≤ t ≤ t_to``."""
        hi = self.t[-1] if t_to is None else t_to
        return (self.t >= t_from - 1e-12) & (self.t <= hi + 1e-12)
