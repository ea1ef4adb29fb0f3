"""Robust pattern generation where it matters (issue 19): the nominal optimum against the
robust one, each controller fixed and run on perturbed plants.

* **formation** (:mod:`patterngen.systems.formation`, 6 agents): every mass m_i within
  ±10 %; the robust design is ``robust_to`` the N directions ∂/∂m_i
  (:func:`patterngen.uncertainty_directions`);
* **cart–pendulum** (51), (53), ħ_x = 100, Table I (vi): the pendulum mass m within ±10 %,
  robust to ∂/∂m; with the paper's one sensor (the cart position) and with the pendulum
  angle measured too (:func:`cart_pendulum_plant`);
* the same cart–pendulum controllers on the **nonlinear plant** (50), as they are and with
  the generator (54) in place of Λ (a_o from each design's own ρ_o = W w_o).

Linear measures, through :func:`patterngen.robustness` (definitions there) and the closed
loop of every sampled plant: ``persist`` — the fraction whose steady-state pattern error
(late after an impulse) is below ``PERSIST`` = 5 %; the admissible fraction
(Definition 1: the modes exactly eig(Λ) *and* Π exact); the frequency error
``max |Im λ_cl − Im μ| / |Im μ|`` over Λ's oscillatory eigenvalues μ; the mode drift. The
nonlinear runs report, per mass: whether the pendulum fell, the late pattern error
(the state against ``{X e^{Λt} ρ}``), the late frequency and amplitude of θ.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment, minimize_scalar

from ...analysis import closed_loop
from ...design import DesignResult, baseline, design, uncertainty_directions
from ...generators import HopfBlock, PatternGenerator, RateBlock, augment
from ...parallel import RobustnessResult, robustness
from ...parallel.tradeoff import robust_tradeoff
from ...problem.nonlinear import NonlinearPlant
from ...problem.plant import GeneralizedPlant
from ...simulate import Simulation, simulate_nonlinear
from ...systems import cart_pendulum as cp
from ...systems import cart_pendulum_nonlinear as cpn
from ...systems import formation as fm

__all__ = [
    "PERSIST",
    "Case",
    "LinearStudy",
    "NonlinearRun",
    "RobustDemo",
    "cart_pendulum_case",
    "cart_pendulum_plant",
    "formation_case",
    "nonlinear_case",
    "pendulum_designs",
    "pendulum_tradeoff",
    "run",
    "summary",
]

#: A pattern persists when its steady-state pattern error is below this.
PERSIST = 0.05
#: The cart–pendulum of the showcase: (53) with ħ_x = 100 (Figs. 6–7), Table I (vi).
PENDULUM = cp.CartPendulum(h_x=100.0)


@dataclass(frozen=True, eq=False)
class LinearStudy:
    """One design, fixed, on sampled linear plants."""

    design: DesignResult
    robustness: RobustnessResult
    frequency_error: np.ndarray

    @property
    def persist(self) -> float:
        """Fraction of the sampled plants whose pattern error is below PERSIST."""
        e = np.array([s.pattern_error for s in self.robustness.samples], dtype=float)
        return float(np.mean(e < PERSIST))

    def to_dict(self) -> dict:
        """Plain numbers."""
        rob = self.robustness
        fe = self.frequency_error[np.isfinite(self.frequency_error)]
        q = (lambda v: [float(np.quantile(v, p)) for p in (0.05, 0.5, 0.95)]) if fe.size else None
        return {
            "cost": self.design.cost,
            "fraction_persistent": self.persist,
            "fraction_admissible": rob.fraction("admissible"),
            "fraction_transient_stable": rob.fraction("transient_stable"),
            "frequency_error_q05_q50_q95": None if q is None else q(fe),
            "mode_drift": rob.to_dict()["mode_drift"],
            "pattern_error": rob.to_dict()["pattern_error"],
        }


@dataclass(frozen=True, eq=False)
class Case:
    """A system designed twice, nominal and robust, and both studied on the same plants.

    ``regulator_cost``: the classical regulator ((Y, V) = (0, 0), Section V-C), whose open-
    loop generator keeps the modes in place too, at a cost.
    """

    system: str
    parameters: tuple[str, ...]
    spread: float
    nominal: LinearStudy
    robust: LinearStudy
    regulator_cost: float

    def to_dict(self) -> dict:
        """Plain numbers (summary.json)."""
        rep = self.robust.design.robustness
        return {
            "system": self.system,
            "uncertain": list(self.parameters),
            "spread": self.spread,
            "samples": len(self.nominal.robustness.samples),
            "nominal": self.nominal.to_dict(),
            "robust": self.robust.to_dict(),
            "regulator_cost": self.regulator_cost,
            "price": rep.price,
            "constraints": rep.constraints,
            "free_parameters": rep.free_parameters,
        }


def _study(res, sampler, samples, workers, seed) -> LinearStudy:
    rob = robustness(res, sampler, samples, workers=workers, seed=seed)
    streams = np.random.SeedSequence(seed).spawn(samples)  # the plants robustness sampled
    fe = np.array([_frequency_error(res, sampler(np.random.default_rng(s))) for s in streams])
    return LinearStudy(res, rob, fe)


def _frequency_error(res, plant) -> float:
    """max |Im λ_cl − Im μ| / |Im μ| over the oscillatory eigenvalues μ of Λ (NaN if none)."""
    eigs = np.linalg.eigvals(closed_loop(plant, res.controller).A)
    lam = res.pattern.eigenvalues()
    D = np.abs(eigs[:, None] - lam[None, :])
    i, j = linear_sum_assignment(D)
    osc = np.abs(lam[j].imag) > 1e-9
    if not np.any(osc):
        return float("nan")
    return float(np.max(np.abs(eigs[i][osc].imag - lam[j][osc].imag) / np.abs(lam[j][osc].imag)))


def formation_case(
    agents: int = 6, *, seed: int = 0, spread: float = 0.10, samples: int = 200, workers=0
) -> Case:
    """The formation, every mass ±``spread``: nominal and robust to ∂/∂m_i."""
    from ..formation import mass_sampler

    f = fm.formation(agents, seed=seed)
    plant, pattern, X, U = fm.linear_plant(f), fm.pattern(f), *fm.regulator_solution(f)
    names = [f"m{i}" for i in range(agents)]
    model = functools.partial(_formation_plant, f)
    dirs = uncertainty_directions(model, np.asarray(f.masses), names=names)
    nom = design(plant, pattern, X=X, U=U, verify="full")
    rob = design(plant, pattern, X=X, U=U, verify="full", robust_to=dirs)
    sampler = functools.partial(mass_sampler, f, spread)
    reg = baseline(plant, pattern, X=X, U=U, kind="regulator")
    return Case(
        f"formation, {agents} agents",
        tuple(names),
        spread,
        _study(nom, sampler, samples, workers, seed),
        _study(rob, sampler, samples, workers, seed),
        reg.cost,
    )


def _formation_plant(f, masses):
    return fm.linear_plant(f.with_masses(masses))


def cart_pendulum_plant(p: cp.CartPendulum = PENDULUM, sensors: int = 1) -> GeneralizedPlant:
    """The plant (51); with ``sensors=2`` the pendulum angle θ is measured too, with the
    same unit noise as the cart position (w = (d/ħ_d, v_x, v_θ))."""
    P = cp.linear_plant(p)
    if sensors == 1:
        return P
    if sensors != 2:
        raise ValueError(f"sensors should be 1 or 2, got {sensors!r}")
    return GeneralizedPlant(
        A=P.A,
        B1=np.hstack([P.B1, np.zeros((4, 1))]),
        B2=P.B2,
        C1=P.C1,
        D1=P.D1,
        C2=np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]]),  # y = (x_c, θ) + noise
        D2=np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
    )


def _pendulum_plant(sensors, p, m):
    return cart_pendulum_plant(p.with_weights(m=m), sensors)


def _mass_sampler(sensors, p, spread, rng):
    return _pendulum_plant(sensors, p, p.m * rng.uniform(1 - spread, 1 + spread))


def pendulum_designs(sensors: int = 1, p: cp.CartPendulum = PENDULUM, c="vi"):
    """``(nominal, robust, regulator)`` designs of the cart–pendulum, robust to ∂/∂m."""
    plant, pattern = cart_pendulum_plant(p, sensors), cp.pattern(p)
    X, U = cp.regulator_solution(c, p)
    dirs = uncertainty_directions(functools.partial(_pendulum_plant, sensors, p), p.m, ["m"])
    nom = design(plant, pattern, X=X, U=U, verify="full")
    rob = design(plant, pattern, X=X, U=U, verify="full", robust_to=dirs)
    return nom, rob, baseline(plant, pattern, X=X, U=U, kind="regulator")


def cart_pendulum_case(
    *, sensors: int = 1, spread: float = 0.10, samples: int = 100, workers=0, seed: int = 0
) -> Case:
    """The cart–pendulum, the pendulum mass ±``spread``: nominal and robust to ∂/∂m."""
    p = PENDULUM
    nom, rob, reg = pendulum_designs(sensors, p)
    sampler = functools.partial(_mass_sampler, sensors, p, spread)
    where = "cart position" if sensors == 1 else "cart position and pendulum angle"
    return Case(
        f"cart–pendulum (vi), measuring the {where}",
        ("m",),
        spread,
        _study(nom, sampler, samples, workers, seed),
        _study(rob, sampler, samples, workers, seed),
        reg.cost,
    )


@dataclass(frozen=True, eq=False)
class NonlinearRun:
    """One controller on the nonlinear cart–pendulum with pendulum mass ``mass``.

    ``pattern_error``: the state on the last ``window`` seconds against {X e^{Λt} ρ}
    (relative least squares); ``frequency``, ``amplitude``: of θ on that window (NaN
    frequency when θ does not oscillate); ``a_o``: the amplitude the generator (54)
    regulates to (the linear design's own, ρ_o = W w_o).
    """

    design: str
    controller: str
    mass: float
    fell_at: float | None
    pattern_error: float
    frequency: float
    amplitude: float
    a_o: float
    sim: Simulation

    @property
    def persists(self) -> bool:
        """Did not fall and the pattern error is below PERSIST."""
        return self.fell_at is None and self.pattern_error < PERSIST

    def to_dict(self) -> dict:
        """Plain numbers: every field but the simulation, and ``persists``."""
        plain = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "sim"}
        return {**plain, "persists": self.persists}


def nonlinear_case(
    *,
    sensors: int = 2,
    masses=(0.9, 1.1),
    t_final: float = 30.0,
    window: float = 8.0,
    dt: float = 0.02,
    impulse: float = 0.6,
    mu_1: float = 100.0,
    controllers=("(48)", "(54)"),
) -> tuple[NonlinearRun, ...]:
    """The nominal and robust cart–pendulum designs on the nonlinear plant (50) with the
    pendulum mass ``m·masses``, as they are and with the generator (54) (Section V-D:
    μ₁ = 100, μ₂ = 0), after an impulse ``d = impulse·δ(t)``."""
    p = PENDULUM
    nom, rob, _ = pendulum_designs(sensors, p)
    t = np.arange(0.0, t_final + dt / 2, dt)
    w_o = np.zeros(2 if sensors == 1 else 3)
    w_o[0] = impulse / p.h_d  # SPEC-NOTES §2
    runs = []
    for label, res in (("nominal", nom), ("robust", rob)):
        rho = res.W @ w_o
        a_o = float(np.hypot(rho[0], rho[1]))
        gen = PatternGenerator([HopfBlock(p.omega, mu_1, a_o), RateBlock(0.0, 0.0)])  # (54)
        for scale in masses:
            q = p.with_weights(m=p.m * scale)
            lin = cart_pendulum_plant(q, sensors)
            nl = NonlinearPlant(
                rhs=functools.partial(_rhs, q),
                jump=functools.partial(_jump, q),
                C2=lin.C2,
                D2=lin.D2,
                n_u=1,
                name="cart–pendulum (50)",
            )
            ctrls = {"(48)": res.controller, "(54)": augment(res.controller, gen)}
            for name in controllers:
                ctrl = ctrls[name]
                sim = simulate_nonlinear(nl, ctrl, t, impulses=[(0.0, w_o)], stop=cpn.fall_event)
                runs.append(_measure(label, name, scale * p.m, sim, res, p.omega, a_o, window))
    return tuple(runs)


def _rhs(p, t, x, u):
    return cpn.rhs(t, x, u, p)


def _jump(p, x, w_o):
    return cpn.impulse_jump(x, w_o, p)


def _measure(label, name, mass, sim, res, omega, a_o, window) -> NonlinearRun:
    if sim.stopped_at is not None:
        nan = float("nan")
        return NonlinearRun(label, name, mass, float(sim.stopped_at), nan, nan, nan, a_o, sim)
    sel = sim.t >= sim.t[-1] - window
    t, x = sim.t[sel] - sim.t[sel][0], sim.x[sel]
    Lam, X = res.pattern.Lam, np.asarray(res.X)
    G = np.array([X @ sla.expm(Lam * tk) for tk in t])  # (k, n, r): X e^{Λt}
    A_ls, b_ls = G.reshape(-1, Lam.shape[0]), x.reshape(-1)
    rho, *_ = np.linalg.lstsq(A_ls, b_ls, rcond=None)
    err = float(np.linalg.norm(A_ls @ rho - b_ls) / max(np.linalg.norm(b_ls), 1e-300))
    th = x[:, 0]
    amp = float((th.max() - th.min()) / 2)
    freq = _frequency(t, th, omega) if amp > 1e-6 else float("nan")
    return NonlinearRun(label, name, mass, None, err, freq, amp, a_o, sim)


def _frequency(t, th, omega) -> float:
    """The ω' of the least-squares fit θ ≈ a sin ω't + b cos ω't + c, near ω."""

    def residual(w):
        G = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
        return float(np.linalg.norm(G @ np.linalg.lstsq(G, th, rcond=None)[0] - th))

    grid = np.linspace(0.7 * omega, 1.3 * omega, 61)
    w0 = grid[np.argmin([residual(w) for w in grid])]
    step = grid[1] - grid[0]
    return float(minimize_scalar(residual, bounds=(w0 - step, w0 + step), method="bounded").x)


def pendulum_tradeoff(sensors: int = 1, p: cp.CartPendulum = PENDULUM, c="vi"):
    """:func:`patterngen.robust_tradeoff` of the cart–pendulum along ∂/∂m."""
    plant, pattern = cart_pendulum_plant(p, sensors), cp.pattern(p)
    X, U = cp.regulator_solution(c, p)
    dirs = uncertainty_directions(functools.partial(_pendulum_plant, sensors, p), p.m, ["m"])
    return robust_tradeoff(plant, pattern, dirs, X=X, U=U)


@dataclass(frozen=True, eq=False)
class RobustDemo:
    """Everything the showcase shows: linear cases, trade-off curves, nonlinear runs."""

    cases: tuple[Case, ...]
    curves: dict
    runs: tuple[NonlinearRun, ...]


def run(
    *,
    samples: int = 200,
    pendulum_samples: int = 100,
    masses=(0.9, 0.95, 1.0, 1.05, 1.1),
    controllers=("(48)", "(54)"),
    workers=0,
) -> RobustDemo:
    """The whole showcase (the gallery example runs it smaller)."""
    cases = (
        formation_case(samples=samples, workers=workers),
        cart_pendulum_case(sensors=1, samples=pendulum_samples, workers=workers),
        cart_pendulum_case(sensors=2, samples=pendulum_samples, workers=workers),
    )
    curves = {k: pendulum_tradeoff(k) for k in (1, 2)}
    runs = nonlinear_case(sensors=2, masses=masses, controllers=controllers)
    return RobustDemo(cases, curves, runs)


def summary(demo: RobustDemo) -> dict:
    """The numbers of the showcase (summary.json)."""
    return {
        "persist_threshold": PERSIST,
        "linear": [c.to_dict() for c in demo.cases],
        "tradeoff": {f"cart–pendulum, {k} sensor(s)": v.rows() for k, v in demo.curves.items()},
        "nonlinear": [r.to_dict() for r in demo.runs],
    }
