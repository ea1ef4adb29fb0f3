"""The result type shared by every design route (Theorem 2, Theorem 1, Corollary 1, baselines)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .._arrays import frozen
from .._display import Summarized, accuracy_line
from ..problem.pattern import TargetPattern, exp_trajectory, power_trajectory, sample_indices
from ..problem.plant import GeneralizedPlant, state_feedback_plant
from .accuracy import cost_floor

__all__ = ["DesignResult", "generator_fields", "loop_fields"]


@dataclass(frozen=True, eq=False, repr=False, kw_only=True)
class DesignResult(Summarized):
    """A verified pattern-generation controller and everything the theory says about it.

    Matrices use the paper's symbols; ``P, Q, K, F`` are 𝒫, 𝒬, 𝒦, 𝓕 of (47), with the
    paper's sign convention ``u = +𝒦 x`` (``𝒦 = −B2ᵀ𝒫``, ``𝓕 = −𝒬C2ᵀ``).

    Attributes
    ----------
    plant : GeneralizedPlant
    pattern : TargetPattern
    method : str
        ``"riccati"`` (Theorem 2), ``"lmi"`` (Theorem 1), ``"state-feedback"``
        (Corollary 1), ``"regulator"`` or ``"separation"`` (baselines).
    cost : float
        The transient cost γ(K̊) = ‖𝔉_s‖²₂ of the returned controller; for the optimal
        routes this is γ* = ϱ*.
    X, U : ndarray
        The regulator solution (9) used.
    Y, V : ndarray
        The dual regulator solution (25).
    Vtilde : ndarray
        The generator gain ``Ṽ = Y𝓕 − V`` of (48). For ``"lmi"`` the gain −D_θ2 from y
        into ξ̇ of its realization (equal to Ṽ at the optimum under Assumption 3); for
        ``"state-feedback"`` zero (its generator is driven by x and u, not by an
        output-injection term).
    W : (r, n_w) ndarray
        ``ρ_o = W w_o`` (31); ``W = Y B1 + V D2`` for (48). In discrete time (the plant's
        ``dt > 0``) ``W w_o = ρ_1`` is the pattern coordinate one sample after the impulse,
        and ``ρ_o = Λ⁻¹ W w_o`` (see :meth:`rho_o`).
    Z : (n_z, r) ndarray
        ``Z = C1 X + D1 U`` (12).
    P, Q, K, F : ndarray or None
        𝒫, 𝒬, 𝒦, 𝓕 of (47), when the route computes them. ``"lmi"`` returns in P and K
        the LMI's 𝒫̄ = Q⁻¹ ⪰ 𝒫 and H Q⁻¹ of (46), and None for Q and F;
        ``"state-feedback"`` returns None for Q and F.
    controller : control.StateSpace
        The controller from y to u (from x to u for ``"state-feedback"``), with named
        states: ``xhat[i], xi[j]`` for (48), ``q[i], xi[j]`` for (10), ``eta[j]`` for
        Corollary 1. For a discrete plant, the discrete (48d) with the plant's ``dt``,
        whose ``D`` is the direct term.
    closed_loop_poles : ndarray
        The closed-loop eigenvalues.
    Y_cl : (r, n + n_K) ndarray
        Left Λ-eigenvectors of the closed loop with ``Y_cl X_cl = I``; for any initial
        state ``ρ_o = W w_o + Y_cl col(x(0), x_K(0))``.
    residuals : Mapping[str, float]
        Relative residual of every equation solved, and of the self-checks.
    verification : str
        ``"structure"`` (cheap, Appendix D) or ``"full"`` (independent ``transient_cost``).
    details : Mapping[str, float]
        Route-specific numbers, e.g. ``cost_dual``, ``lmi_gap``, or ``cost_h2`` (the
        standard H2 cost ϱ(0, 0), the scale against which cost errors are measured).
    accuracy : float
        A bound on ``|cost − true cost of the returned controller| / |cost|``, relative to
        the cost itself (:mod:`patterngen.design.accuracy`; an absolute floor
        1e-12·ϱ(0, 0), which matters only where γ* = 0 is possible: a cost below it is
        zero to working accuracy, and ``summary()`` states its absolute error). Above
        1e-6 the design issued a ConditioningWarning.
    xu : Problem1Report or None
        With ``xu="optimal"``: what the search over the solution set of (9) found
        (:class:`~patterngen.design.problem1.Problem1Report`); None otherwise.
    robustness : RobustnessReport or None
        With ``robust_to``: the first-order drift of the pattern modes along each
        direction, robust and nominal, and the price of robustness
        (:class:`~patterngen.design.theorem2.robust.RobustnessReport`); None otherwise.
    """

    plant: GeneralizedPlant
    pattern: TargetPattern
    method: str
    cost: float
    X: np.ndarray
    U: np.ndarray
    Y: np.ndarray
    V: np.ndarray
    Vtilde: np.ndarray
    W: np.ndarray
    Z: np.ndarray
    P: np.ndarray | None
    Q: np.ndarray | None = None
    K: np.ndarray | None
    F: np.ndarray | None = None
    controller: object
    closed_loop_poles: np.ndarray
    Y_cl: np.ndarray
    residuals: Mapping[str, float]
    verification: str = "full"
    details: Mapping[str, float] = field(default_factory=dict)
    accuracy: float = float("nan")
    xu: object | None = None
    robustness: object | None = None

    def rho_o(self, w_o=None, *, x0=None, controller_state0=None) -> np.ndarray:
        """The steady-state coordinate ρ_o of (11) after an impulse ``w_o δ(t)``.

        ``ρ_o = W w_o + Y_cl col(x(0), x_K(0))``; for (48), ``x_K = col(x̂, ξ)`` and this is
        Theorem 2's ``ρ_o = (Y B1 + V D2) w_o + Y (x(0) − x̂(0)) + ξ(0)``. In discrete time,
        with an impulse ``w(0) = w_o``, ``ρ_o = Λ⁻¹ W w_o + Y_cl col(x(0), x_K(0))``, so that
        the steady state is ``ξ_o(k) = Λ^k ρ_o`` (Λ is invertible by Assumption 1).

        Examples
        --------
        >>> from patterngen.examples import double_integrator
        >>> import patterngen as pg
        >>> res = pg.design(*double_integrator()[:2])
        >>> res.rho_o([1.0, 0.0]).shape
        (1,)
        """
        n, nk = self.plant.n, self.Y_cl.shape[1] - self.plant.n
        w = np.zeros(self.plant.n_w) if w_o is None else np.asarray(w_o, float).reshape(-1)
        x = np.zeros(n) if x0 is None else np.asarray(x0, float).reshape(n)
        xk = (
            np.zeros(nk)
            if controller_state0 is None
            else np.asarray(controller_state0, float).reshape(nk)
        )
        impulse = self.W @ w
        if self.plant.discrete:  # ρ_1 = W w_o = Λ ρ_o
            impulse = np.linalg.solve(self.pattern.Lam, impulse)
        return impulse + self.Y_cl @ np.concatenate([x, xk])

    def steady_state(self, t, rho_o) -> dict[str, np.ndarray]:
        """The target trajectory (11): x → X ξ_o, u → U ξ_o, z → Z ξ_o with ξ_o = e^{Λt}ρ_o.

        Returns a dict with arrays of shape ``(len(t), ·)`` under ``"xi", "x", "u", "z"``
        and, when Π is given, ``"p"``. In discrete time ``ξ_o = Λ^k ρ_o`` at the samples
        ``t = k dt``.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.plant.discrete:
            k = sample_indices(t, self.plant.dt)
            xi = power_trajectory(self.pattern.Lam, k, rho_o)  # ξ_o(k) = Λ^k ρ_o
        else:
            xi = exp_trajectory(self.pattern.Lam, t, rho_o)  # ξ_o = e^{Λt} ρ_o (11)
        out = {"t": t, "xi": xi, "x": xi @ self.X.T, "u": xi @ self.U.T, "z": xi @ self.Z.T}
        if self.pattern.Pi is not None:
            out["p"] = xi @ self.pattern.Pi.T
        return out

    def closed_loop(self):
        """The closed loop as a named python-control ``StateSpace`` from w to (z, y, u[, p]).

        Built by ``control.interconnect`` of :meth:`GeneralizedPlant.to_statespace` and
        :attr:`controller`, connected by signal name (``u[l]`` from the controller into
        the plant, ``y[k]`` from the plant into the controller). Inputs are ``w[i]``;
        outputs ``z[i]``, ``y[k]``, ``u[l]`` and, when the plant has ``Cp``, ``p[j]``
        (``p = Cp x + Dp u``); states ``x[i]`` of the plant, then the controller's own
        (``xhat[i]``, ``xi[j]`` for (48)). Its A matrix is
        :func:`patterngen.analysis.closed_loop`'s. For ``"state-feedback"`` the
        measurement is the state (``y = x``, Corollary 1). Every python-control tool
        applies: ``control.impulse_response(res.closed_loop(), T, input="w[0]")``,
        ``control.bode_plot``, ``.poles()``.

        Returns
        -------
        control.StateSpace
            Named ``"closed loop"``; continuous time.

        Examples
        --------
        >>> import patterngen as pg
        >>> from patterngen.examples import double_integrator
        >>> res = pg.design(*double_integrator())
        >>> cl = res.closed_loop()
        >>> cl.input_labels, cl.output_labels
        (['w[0]', 'w[1]'], ['z[0]', 'z[1]', 'y[0]', 'u[0]', 'p[0]'])
        >>> cl.state_labels
        ['x[0]', 'x[1]', 'xhat[0]', 'xhat[1]', 'xi[0]']
        """
        import control

        plant = self.plant
        if self.method == "state-feedback":
            plant = state_feedback_plant(self.plant)
        P = plant.to_statespace()
        if plant.Cp is not None:  # append p = Cp x + Dp u to the plant's outputs
            P = control.ss(
                P.A,
                P.B,
                np.vstack([P.C, plant.Cp]),
                np.vstack([P.D, np.hstack([np.zeros((plant.n_p, plant.n_w)), plant.Dp])]),
                inputs=P.input_labels,
                outputs=[*P.output_labels, *(f"p[{j}]" for j in range(plant.n_p))],
                states=P.state_labels,
                name="plant",
            )
        Kc = self.controller
        ys = [f"y[{k}]" for k in range(plant.n_y)]
        us = [f"u[{k}]" for k in range(plant.n_u)]
        states = [str(s) for s in getattr(Kc, "state_labels", [])]
        if len(states) != Kc.nstates or set(states) & set(P.state_labels):
            states = [f"xK[{i}]" for i in range(Kc.nstates)]
        K = control.ss(Kc.A, Kc.B, Kc.C, Kc.D, inputs=ys, outputs=us, states=states, name="K")
        ws = [f"w[{i}]" for i in range(plant.n_w)]
        zs = [f"z[{i}]" for i in range(plant.n_z)]
        ps = [f"p[{j}]" for j in range(plant.n_p)]
        return control.interconnect(
            [P, K],
            inplist=ws,
            outlist=[*zs, *ys, *us, *ps],
            inputs=ws,
            outputs=[*zs, *ys, *us, *ps],
            states=[*P.state_labels, *states],
            name="closed loop",
        )

    def _headline(self) -> tuple[str, ...]:
        return (
            f"method={self.method!r}",
            f"cost={self.cost:.10g}",
            f"accuracy={self.accuracy:.1e}",
            f"n={self.plant.n}",
            f"r={self.pattern.r}",
            f"dt={self.plant.dt!r}",
        )

    def summary(self) -> str:
        """A readable multi-line summary (what ``patterngen design`` prints)."""
        worst = max(self.residuals.values(), default=0.0)
        spectral = self.closed_loop_poles
        slowness = np.abs(spectral) if self.plant.discrete else spectral.real
        transient = spectral[np.argsort(-slowness)][self.pattern.r :]
        lam = np.sort_complex(self.pattern.eigenvalues())
        optimal = self.method not in ("regulator", "separation")  # the baselines are not
        when = f", discrete time dt = {self.plant.dt}" if self.plant.discrete else ""
        lines = [
            f"patterngen design ({self.method}): n = {self.plant.n}, n_u = {self.plant.n_u}, "
            f"n_y = {self.plant.n_y}, n_w = {self.plant.n_w}, r = {self.pattern.r}{when}",
            f"  optimal transient cost  gamma* = {self.cost:.10g}"
            if optimal
            else f"  transient cost          gamma  = {self.cost:.10g}",
        ]
        lines += [f"  {k:22s} = {v:.10g}" for k, v in self.details.items()]
        lines += [
            f"  controller states       {self.controller.nstates} "
            f"({_state_groups(self.controller)})",
            f"  slowest transient pole  {_fmt(transient[0]) if transient.size else '-'}",
            f"  pattern poles           {', '.join(_fmt(z) for z in lam)}",
            f"  worst residual          {worst:.2e}  ({self.verification} verification)",
            accuracy_line(self.cost, self.accuracy, cost_floor(self.details.get("cost_h2"))),
        ]
        if self.xu is not None:
            lines.append(self.xu.summary())
        if self.robustness is not None:
            lines.append(self.robustness.summary())
        return "\n".join(lines)


_STATE_SYMBOLS = {"xhat": "x̂", "xi": "ξ", "eta": "η"}


def _state_groups(controller) -> str:
    """``"x̂: 4, ξ: 2"`` from state labels such as ``xhat[0]``, ``xi[1]``, ``q[0]``."""
    counts: dict[str, int] = {}
    for label in getattr(controller, "state_labels", []):
        name = label.split("[")[0]
        counts[name] = counts.get(name, 0) + 1
    return ", ".join(f"{_STATE_SYMBOLS.get(k, k)}: {v}" for k, v in counts.items())


def _fmt(z) -> str:
    z = complex(z)
    return f"{z.real:.6g}" if abs(z.imag) < 1e-12 else f"{z.real:.6g}{z.imag:+.6g}j"


def generator_fields(plant, X, U, Y, V, Vtilde, W) -> dict[str, np.ndarray]:
    """The pattern fields of a :class:`DesignResult` (read-only), with ``Z = C1 X + D1 U`` (12)."""
    Z = plant.C1 @ X + plant.D1 @ U  # (12)
    named = {"X": X, "U": U, "Y": Y, "V": V, "Vtilde": Vtilde, "W": W, "Z": Z}
    return {k: frozen(v) for k, v in named.items()}


def loop_fields(admissibility) -> dict[str, np.ndarray]:
    """``closed_loop_poles`` (pattern, then transient) and ``Y_cl`` from an admissibility check."""
    adm = admissibility
    poles = np.concatenate([adm.pattern_eigenvalues, adm.transient_eigenvalues])
    return {"closed_loop_poles": frozen(poles), "Y_cl": frozen(adm.Y_cl)}
