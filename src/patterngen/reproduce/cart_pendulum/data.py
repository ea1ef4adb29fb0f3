"""The cart–pendulum experiments of Section V: the data behind Figs. 3–7.

* :func:`fig3` — Section V-B: the six patterns of Table I, linear plant (51), optimal
  controller (48), ``d(t) = δ(t)``.
* :func:`replanning` — Section V-C (Figs. 4, 5): pattern (1, 0, 1), ``ħ_x = 100``,
  ``d(t) = 0.6δ(t) + 5δ(t − 11)``; optimal (Y, V) against the classical regulator
  (Y, V) = (0, 0) started at ``ξ(0) = Y B1 w_o``; and the optimal controller for ``ħ_x = 3``.
* :func:`nonlinear_augmentation` — Section V-D (Figs. 6, 7): the nonlinear plant (50),
  pattern (1, 1, 0), ``ħ_x = 100``, ``d(t) = 0.6δ(t) − 0.4δ(t − 7)``; the linear optimal
  controller against its augmentation (54) with ``μ₁ = 100, μ₂ = 0, v_o = 0`` and
  ``a_o = √(ρ_o1² + ρ_o2²)``, ``ρ_o = Y B1 w_o``.

Everything returned is a frozen dataclass; :func:`summary` condenses the three into the
numbers the paper states (a plain dict, which the CLI writes as ``summary.json``).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Section V.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ...design import DesignResult, design
from ...design.theorem2.controller import controller_48
from ...generators import HopfBlock, PatternGenerator, RateBlock, augment
from ...simulate import (
    Simulation,
    SteadyState,
    eigenvectors_48,
    predict_steady_state,
    simulate_linear,
    simulate_nonlinear,
)
from ...systems import cart_pendulum as cp
from ...systems import cart_pendulum_nonlinear as cpn

__all__ = [
    "FPS",
    "ROMAN",
    "Fig3",
    "NonlinearAugmentation",
    "Replanning",
    "Run",
    "fig3",
    "measured_offset",
    "nonlinear_augmentation",
    "replanning",
    "summary",
    "theta_amplitude",
]

#: Snapshot rate of Figs. 3, 4, 6 [frames/s].
FPS = 5
#: Table I categories in the order of Fig. 3 (top row c_o = 0, bottom row c_o = 1).
ROMAN = ("i", "ii", "iii", "iv", "v", "vi")
PAPER = cp.CartPendulum()


@dataclass(frozen=True, eq=False)
class Run:
    """One closed-loop run.

    Attributes
    ----------
    label : str
        The paper's panel label, e.g. ``"(ii)"``.
    title : str
        What was simulated, e.g. ``"optimal (Y, V), ħ_x = 100"``.
    params : CartPendulum
    c : tuple of float
        ``(c_o, c_1, c_2)`` of the (X, U) family.
    design : DesignResult
        The Theorem 2 design the controller comes from.
    cost : float or None
        The optimal cost γ* of that design (None for a non-optimal controller).
    sim : Simulation
    """

    label: str
    title: str
    params: cp.CartPendulum
    c: tuple[float, float, float]
    design: DesignResult
    cost: float | None
    sim: Simulation


@dataclass(frozen=True, eq=False)
class Fig3:
    """Fig. 3: ``runs[name]`` for the Table I categories; ``offsets[name]`` is o_c (c₁ = 0).

    Both are read-only mappings keyed by the category names ``"i"`` … ``"vi"``.
    """

    runs: Mapping[str, Run]
    offsets: Mapping[str, float]


@dataclass(frozen=True, eq=False)
class Replanning:
    """Figs. 4 and 5 (Section V-C).

    Attributes
    ----------
    optimal, regulator, optimal_soft : Run
        (i) optimal ħ_x = 100, (ii) regulator (Y, V) = (0, 0) ħ_x = 100, (iii) optimal ħ_x = 3.
    target : SteadyState
        The optimal controller's target (11) after the first impulse (black in Fig. 5).
    offsets : dict
        ``{"optimal": (o_c after 1st, after 2nd), "regulator": (…), "optimal_soft": (…)}``
        predicted from ρ_o after each impulse via (52).
    measured : Mapping
        The same offsets measured from the simulation as the mean of ``x_c + ℓ_o θ`` over
        the last full period before the next impulse / the end.
    impulse_times : tuple of float
    """

    optimal: Run
    regulator: Run
    optimal_soft: Run
    target: SteadyState
    offsets: Mapping[str, tuple[float, ...]]
    measured: Mapping[str, tuple[float, ...]]
    impulse_times: tuple


@dataclass(frozen=True, eq=False)
class NonlinearAugmentation:
    """Figs. 6 and 7 (Section V-D).

    Attributes
    ----------
    linear, hopf : Run
        The linear optimal controller (48) and its augmentation (54), on the plant (50).
    a_o : float
        √(ρ_o1² + ρ_o2²) with ρ_o = Y B1 w_o, w_o = impulse(0.6) (the paper: 0.132).
    target : SteadyState
        The linear optimal controller's target (11) after the first impulse (black, Fig. 7).
    linear_fall_time, hopf_fall_time : float or None
        When |θ| reached π/2 (:data:`~patterngen.systems.cart_pendulum_nonlinear.FALL_ANGLE`).
    hopf_theta_amplitude : float
        Half the peak-to-peak θ of the augmented loop over the last ``window`` seconds.
    window : float
    """

    linear: Run
    hopf: Run
    a_o: float
    target: SteadyState
    linear_fall_time: float | None
    hopf_fall_time: float | None
    hopf_theta_amplitude: float
    window: float


def _grid(t_final: float, dt: float) -> np.ndarray:
    return np.linspace(0.0, t_final, round(t_final / dt) + 1)


def _impulses(pairs, p):
    return [(float(tk), cp.impulse(d, p)) for tk, d in pairs]


def fig3(p: cp.CartPendulum = PAPER, *, dt: float = 0.02, d: float = 1.0) -> Fig3:
    """Fig. 3: each Table I pattern, optimal (48), linear plant (51), ``d(t) = d·δ(t)``.

    The run lasts 11 s when c₁ = 0 and 8 s otherwise, as in the paper. (Six designs; the
    test suite checks the paper's statements on the result.)
    """
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    runs, offsets = {}, {}
    for name in ROMAN:
        c = cp.TABLE_I[name]
        res = design(plant, pattern, *cp.regulator_solution(c, p))
        t = _grid(11.0 if c[1] == 0 else 8.0, dt)
        sim = simulate_linear(
            plant,
            res.controller,
            t,
            impulses=_impulses([(0.0, d)], p),
            pattern=pattern,
            eigenvectors=eigenvectors_48(res.X, res.Y),  # Theorem 2's ρ_o
        )
        runs[name] = Run(
            f"({name})", f"(c_o, c_1, c_2) = {tuple(int(v) for v in c)}", p, c, res, res.cost, sim
        )
        if c[1] == 0:
            offsets[name] = cp.motion_parameters(c, sim.target.rho_o).o_c  # o_c of (52)
    return Fig3(MappingProxyType(runs), MappingProxyType(offsets))


def measured_offset(sim: Simulation, p: cp.CartPendulum, t_end: float) -> float:
    """Mean of ``x_c + ℓ_o θ`` over the last full period 2π/ω before ``t_end`` (exclusive).

    In the steady motion (52) with c₁ = 0, ``x_c + ℓ_o θ = o_c`` at every instant.

    Examples
    --------
    >>> p = cp.CartPendulum()
    >>> t = np.linspace(0.0, 10.0, 501)
    >>> th = 0.1 * np.cos(p.omega * t)
    >>> x = np.column_stack([th, 0 * t, 1.5 - p.ell_o * th, 0 * t])
    >>> sim = Simulation(t, x, np.zeros((t.size, 0)), 0 * t[:, None], 0 * t[:, None], (), (), "")
    >>> round(measured_offset(sim, p, 10.0), 9)
    1.5
    """
    period = 2 * np.pi / p.omega
    sel = (sim.t >= t_end - period) & (sim.t < t_end - 1e-9)
    return float(np.mean(sim.x[sel, 2] + p.ell_o * sim.x[sel, 0]))


def replanning(
    p: cp.CartPendulum = PAPER,
    *,
    c=(1.0, 0.0, 1.0),
    h_x: float = 100.0,
    h_x_soft: float = 3.0,
    impulses=((0.0, 0.6), (11.0, 5.0)),
    t_final: float = 25.0,
    dt: float = 0.02,
) -> Replanning:
    """Figs. 4 and 5: trajectory replanning by feedback to the pattern generator (V-C)."""
    t = _grid(t_final, dt)
    w1 = cp.impulse(impulses[0][1], p)

    def optimal(params, label, title):
        plant, pattern = cp.linear_plant(params), cp.pattern(params)
        res = design(plant, pattern, *cp.regulator_solution(c, params))
        sim = simulate_linear(
            plant,
            res.controller,
            t,
            impulses=_impulses(impulses, params),
            pattern=pattern,
            eigenvectors=eigenvectors_48(res.X, res.Y),
        )
        return Run(label, title, params, c, res, res.cost, sim)

    hard = p.with_weights(h_x=h_x)
    opt = optimal(hard, "(i)", f"optimal (Y, V), ħ_x = {h_x:g}")
    res, plant, pattern = opt.design, cp.linear_plant(hard), cp.pattern(hard)
    # the classical regulator: (Y, V) = (0, 0) in (48), i.e. Ṽ = 0, same 𝒦 and 𝓕
    reg_ctrl = controller_48(
        plant, pattern, res.X, res.U, res.K, res.F, np.zeros_like(res.Vtilde), name="regulator"
    )
    xi0 = res.Y @ plant.B1 @ w1  # ξ(0) = Y B1 w_o: the same target after the first impulse
    reg_sim = simulate_linear(
        plant,
        reg_ctrl,
        t,
        impulses=_impulses(impulses, hard),
        controller_state0=np.concatenate([np.zeros(plant.n), xi0]),
        pattern=pattern,
        eigenvectors=eigenvectors_48(res.X, np.zeros_like(res.Y)),  # Ṽ = 0 ⇒ Y = 0: ρ = ξ
    )
    reg = Run("(ii)", f"regulator (Y, V) = (0, 0), ħ_x = {h_x:g}", hard, c, res, None, reg_sim)
    soft = optimal(p.with_weights(h_x=h_x_soft), "(iii)", f"optimal (Y, V), ħ_x = {h_x_soft:g}")
    t_k = tuple(float(tk) for tk, _ in impulses)
    ends = [*t_k[1:], t[-1] + dt]
    offsets, measured = {}, {}
    for key, run in (("optimal", opt), ("regulator", reg), ("optimal_soft", soft)):
        offsets[key] = tuple(cp.motion_parameters(c, s.rho_o).o_c for s in run.sim.targets)
        measured[key] = tuple(measured_offset(run.sim, run.params, te) for te in ends)
    return Replanning(
        opt,
        reg,
        soft,
        opt.sim.targets[0],
        MappingProxyType(offsets),
        MappingProxyType(measured),
        t_k,
    )


def theta_amplitude(sim: Simulation, window: float) -> float:
    """Half the peak-to-peak θ over the last ``window`` seconds of ``sim``.

    Examples
    --------
    >>> t = np.linspace(0.0, 10.0, 1001)
    >>> sim = Simulation(t, np.column_stack([0.2 * np.sin(2 * t), 0 * t, 0 * t, 0 * t]),
    ...                  np.zeros((t.size, 0)), 0 * t[:, None], 0 * t[:, None], (), (), "")
    >>> round(theta_amplitude(sim, 3.0), 4)
    0.2
    """
    th = sim.x[sim.t >= sim.t[-1] - window, 0]
    return float((th.max() - th.min()) / 2)


def nonlinear_augmentation(
    p: cp.CartPendulum = PAPER,
    *,
    c=(1.0, 1.0, 0.0),
    h_x: float = 100.0,
    impulses=((0.0, 0.6), (7.0, -0.4)),
    mu_1: float = 100.0,
    mu_2: float = 0.0,
    v_o: float = 0.0,
    t_final: float = 20.0,
    dt: float = 0.02,
    window: float = 3.0,
) -> NonlinearAugmentation:
    """Figs. 6 and 7: the nonlinear plant with the linear and the augmented controller (V-D).

    Both runs stop if the pendulum falls (|θ| = π/2), detected by a ``solve_ivp`` event.
    """
    params = p.with_weights(h_x=h_x)
    plant, pattern = cp.linear_plant(params), cp.pattern(params)
    res = design(plant, pattern, *cp.regulator_solution(c, params))
    w1 = cp.impulse(impulses[0][1], params)
    rho = res.W @ w1  # ρ_o = Y B1 w_o (D2 w_o = 0)
    a_o = float(np.hypot(rho[0], rho[1]))
    gen = PatternGenerator([HopfBlock(params.omega, mu_1, a_o), RateBlock(mu_2, v_o)])  # (54)
    nl = cpn.nonlinear_plant(params)
    t = _grid(t_final, dt)
    imps = _impulses(impulses, params)
    runs = []
    for label, title, ctrl in (
        ("(i)", "linear optimal controller (48)", res.controller),
        ("(ii)", f"nonlinear generator (54), μ₁ = {mu_1:g}", augment(res.controller, gen)),
    ):
        sim = simulate_nonlinear(nl, ctrl, t, impulses=imps, stop=cpn.fall_event)
        runs.append(Run(label, title, params, c, res, res.cost, sim))
    lin, hopf = runs
    target = predict_steady_state(pattern.Lam, res.X, rho, t)  # (11) after the 1st impulse
    return NonlinearAugmentation(
        lin,
        hopf,
        a_o,
        target,
        lin.sim.stopped_at,
        hopf.sim.stopped_at,
        theta_amplitude(hopf.sim, window),
        window,
    )


def summary(f3: Fig3, rp: Replanning, na: NonlinearAugmentation) -> dict:
    """The numbers of Section V as a JSON-ready dict (costs in the plant's units)."""

    def offsets(key):
        (p1, p2), (m1, m2) = rp.offsets[key], rp.measured[key]
        return {
            "first": p1,
            "second": p2,
            "measured_first": m1,
            "measured_second": m2,
        }

    return {
        "paper": "Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Section V",
        "costs": {name: float(f3.runs[name].cost) for name in ROMAN},
        "offsets_fig3": {name: float(v) for name, v in f3.offsets.items()},
        "a_o": na.a_o,
        "replanning": {
            "pattern": list(rp.optimal.c),
            "h_x": rp.optimal.params.h_x,
            "impulse_times": list(rp.impulse_times),
            "optimal": offsets("optimal"),
            "regulator": offsets("regulator"),
            "optimal_h_x_soft": offsets("optimal_soft"),
            "cost_optimal": float(rp.optimal.cost),
            "cost_optimal_h_x_soft": float(rp.optimal_soft.cost),
        },
        "nonlinear": {
            "pattern": list(na.linear.c),
            "fall_angle": float(cpn.FALL_ANGLE),
            "linear_fell": na.linear_fall_time is not None,
            "linear_fall_time": na.linear_fall_time,
            "hopf_fell": na.hopf_fall_time is not None,
            "hopf_theta_amplitude": na.hopf_theta_amplitude,
            "hopf_amplitude_window": na.window,
        },
    }
