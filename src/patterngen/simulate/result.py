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
    u : (N_k, n_u) ndarray or None
        The target control input ``u → C_u X_cl ξ_o`` (``= U ξ_o`` for (48)), when the
        simulator knows the controller's part of ``X_cl`` (:func:`simulate_linear` does).
    """

    t_k: float
    rho_o: np.ndarray
    Lam: np.ndarray
    X: np.ndarray
    t: np.ndarray
    xi: np.ndarray
    x: np.ndarray
    u: np.ndarray | None = None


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
    z, p : (N, n_z), (N, n_p) ndarray or None
        Performance output ``z = C1 x + D1 u`` and pattern output ``p = Cp x + Dp u``
        (regular parts), when the simulator knows them (:func:`simulate_linear`; ``p``
        only for a plant with ``Cp``).
    n_w : int or None
        The size of the disturbance w (for the input labels of :meth:`to_timeresponse`).
    controller_states : tuple of str
        The controller's state names (e.g. ``xhat[0]``, ``xi[0]``), when it has them.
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
    z: np.ndarray | None = None
    p: np.ndarray | None = None
    n_w: int | None = None
    controller_states: tuple[str, ...] = ()

    @property
    def target(self) -> SteadyState | None:
        """The predicted steady state after the last impulse (Theorem 2), if available."""
        return self.targets[-1] if self.targets else None

    @property
    def stopped(self) -> bool:
        """Whether a stop event ended the simulation early."""
        return self.stopped_at is not None

    @property
    def signals(self) -> dict[str, np.ndarray]:
        """The sampled signals by name, in the column order of ``patterngen simulate``.

        ``{"x[0]": ..., "xhat[0]": ..., "u[0]": ..., "y[0]": ..., "z[0]": ..., "p[0]": ...}``:
        plant states, controller states, then u, y and (when known) z and p, each a
        ``(N,)`` array.
        """
        out = dict(zip(self.state_labels, np.hstack([self.x, self.x_K]).T, strict=True))
        for name, M in (("u", self.u), ("y", self.y), ("z", self.z), ("p", self.p)):
            if M is not None:
                out.update({f"{name}[{i}]": M[:, i] for i in range(M.shape[1])})
        return out

    @property
    def state_labels(self) -> list[str]:
        """``x[i]`` of the plant, then the controller's state names (``xK[i]`` if unnamed)."""
        nk = self.x_K.shape[1]
        ctrl = list(self.controller_states)
        if len(ctrl) != nk or any(c.startswith("x[") for c in ctrl):
            ctrl = [f"xK[{i}]" for i in range(nk)]
        return [f"x[{i}]" for i in range(self.x.shape[1])] + ctrl

    def to_timeresponse(self, *, title: str | None = None):
        """This simulation as a python-control ``TimeResponseData``, with named signals.

        The response is that of the closed loop of
        :meth:`~patterngen.DesignResult.closed_loop`: outputs ``z[i]`` (when known),
        ``y[k]``, ``u[l]``, ``p[j]`` (when known), states ``x[i]`` then the controller's
        (:attr:`state_labels`), inputs ``w[i]``. The impulses ``w_o δ(t − t_k)`` are not
        samples: the input samples are zero (they are kept in :attr:`impulses`) and
        ``plot()`` draws the outputs only. ``.plot()``, ``resp.outputs["u[0]"]``,
        ``resp.to_pandas()`` and the rest of python-control work on it.

        Examples
        --------
        >>> import patterngen as pg
        >>> from patterngen.examples import double_integrator
        >>> from patterngen.simulate import simulate_linear
        >>> plant, pattern, X, U = double_integrator()
        >>> res = pg.design(plant, pattern, X=X, U=U)
        >>> sim = simulate_linear(plant, res.controller, np.linspace(0, 10, 101),
        ...                       impulses=[(0.0, [1.0, 0.0])])
        >>> resp = sim.to_timeresponse()
        >>> resp.output_labels
        ['z[0]', 'z[1]', 'y[0]', 'u[0]', 'p[0]']
        >>> resp.outputs["y[0]"].shape, resp.state_labels[2]
        ((101,), 'xhat[0]')
        """
        import control

        outs, labels = [], []
        for name, M in (("z", self.z), ("y", self.y), ("u", self.u), ("p", self.p)):
            if M is not None:
                outs.append(M)
                labels += [f"{name}[{i}]" for i in range(M.shape[1])]
        n_w = self.n_w
        if n_w is None:
            n_w = self.impulses[0][1].size if self.impulses else 0
        inputs = np.zeros((n_w, self.t.size)) if n_w else None
        return control.TimeResponseData(
            self.t,
            np.hstack(outs).T,
            np.hstack([self.x, self.x_K]).T,
            inputs,
            issiso=False,
            output_labels=labels,
            state_labels=self.state_labels,
            input_labels=[f"w[{i}]" for i in range(n_w)] if n_w else None,
            title=title or f"closed-loop response ({self.method})",
            sysname="closed loop",
            plot_inputs=False,
            message=self.message,
        )

    def window(self, t_from: float, t_to: float | None = None) -> np.ndarray:
        """Boolean mask of the samples with ``t_from ≤ t ≤ t_to``."""
        hi = self.t[-1] if t_to is None else t_to
        return (self.t >= t_from - 1e-12) & (self.t <= hi + 1e-12)
