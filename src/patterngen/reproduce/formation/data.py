"""The heterogeneous-formation showcase: the data behind ``patterngen demo formation``.

N agents of :mod:`patterngen.systems.formation` (different masses and damping, force
inputs, noisy position sensors) must move as a travelling wave with a free centre. Here:

* the Theorem 2 design (48), ``verify="full"``, against the classical regulator
  (Section V-C) and the separation-principle controller (Section IV-B);
* :func:`rephasing` — an impulse on agent 0 at t = 0 starts the wave, an impulse on agent
  N/2 mid-run moves ρ_o; after it *all* agents re-phase autonomously to the new steady
  state (11) ``ξ_o = e^{Λt}ρ_o``, ``ρ_o = W w_o + Y_cl x_cl(t_k⁻)`` (31). The phase of every
  agent is fitted late in each segment; ``phase_error_deg`` is the worst deviation of a
  neighbour's lag from 2π/N after the re-phasing;
* a Monte Carlo robustness study with every mass ±10 % and a sweep of γ* over ω (Dask);
* :func:`scaling` — design time against its two Riccati solves for N = 10 … 400
  (n = 2N up to 800), within a time budget: sizes that would not fit are skipped and the
  reason recorded.

Everything returned is a frozen dataclass; :func:`summary` and :func:`spec_mapping` turn
it into plain dicts (``summary.json``, ``spec.json``).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from ...design import DesignResult, baseline, design, uncertainty_directions
from ...design.theorem2.riccati import riccati_pair
from ...parallel import RobustnessResult, SweepResult, open_engine, robustness, sweep
from ...simulate import Simulation, simulate_linear
from ...systems import formation as fm

__all__ = [
    "FormationDemo",
    "Rephasing",
    "Scaling",
    "mass_sampler",
    "rephasing",
    "run",
    "scaling",
    "spec_mapping",
    "summary",
]

#: Sizes of the scaling table (n = 2N).
SCALING_SIZES = (10, 25, 50, 100, 200, 400)
#: Exponent of the time prediction of :func:`scaling`: the work is O(n³), measured with BLAS
#: pinned to one thread (N = 200 → 400: 6.9 s → 50 s, 7.3×); unpinned, on the loaded
#: machine, the same step was seen to take 21×.
PREDICT_POWER = 3
#: Fitting window for the phases: this many periods at the end of a segment.
FIT_PERIODS = 3


def mass_sampler(f: fm.Formation, spread: float, rng) -> object:
    """The formation with every mass multiplied by U(1 − spread, 1 + spread)."""
    m = np.asarray(f.masses) * rng.uniform(1 - spread, 1 + spread, f.N)
    return fm.linear_plant(f.with_masses(m))


@dataclass(frozen=True, eq=False)
class Rephasing:
    """The re-phasing run.

    Attributes
    ----------
    sim : Simulation
        With ``targets``: the steady state (11) of each segment.
    impulses : tuple of (t_k, agent, force)
    rho : tuple of ndarray
        ρ_o after each impulse, ``Y_cl x_cl(t_k⁺) = W w_o + Y_cl x_cl(t_k⁻)`` (31), with
        the closed loop's Λ-eigenvectors normalized by the design's X.
    windows : tuple of (t0, t1)
        The fitting window of each segment.
    phases, amplitudes, offsets : tuple of ndarray
        Per segment, the fitted ``q_i ≈ β_i + α_i sin(ωt + φ_i)``.
    lags_deg : tuple of ndarray
        Per segment, the measured lag φ_i − φ_{i+1} of each neighbour pair [deg].
    phase_error_deg : float
        max |lag − 360/N| after the last impulse.
    prediction_error : float
        Relative deviation of the last segment's fitted wave from Π e^{Λt}ρ_o.
    """

    sim: Simulation
    impulses: tuple
    rho: tuple
    windows: tuple
    phases: tuple
    amplitudes: tuple
    offsets: tuple
    lags_deg: tuple
    phase_error_deg: float
    prediction_error: float


@dataclass(frozen=True)
class Scaling:
    """Design time against its two Riccati solves, one process, sequentially.

    ``rows``: dicts ``{N, n, design_seconds, riccati_seconds, cost}``; ``skipped``:
    ``{N: reason}``.
    """

    rows: tuple
    skipped: dict


@dataclass(frozen=True, eq=False)
class FormationDemo:
    """Everything ``patterngen demo formation`` shows (see the module docstring)."""

    formation: fm.Formation
    design: DesignResult
    regulator: DesignResult
    separation: DesignResult
    rephasing: Rephasing
    robustness: RobustnessResult
    sweep: SweepResult
    scaling: Scaling
    engine: str
    robust: tuple | None = None  # (design robust_to every ∂/∂m_i, its RobustnessResult)


def rephasing(f: fm.Formation, res: DesignResult, *, kick: float = 3.0) -> Rephasing:
    """Start the wave with an impulse on agent 0, then kick agent N/2 mid-run."""
    poles = res.closed_loop_poles
    sigma = -float(np.sort(poles.real)[::-1][res.pattern.r])  # slowest transient decay
    period = 2 * np.pi / f.omega
    settle = 12.0 / sigma
    t_mid = round(settle + FIT_PERIODS * period + 1.0)
    t_end = 2 * t_mid
    t = np.linspace(0.0, t_end, int(t_end / period * 60) + 1)
    kicks = ((0.0, 0, 1.0), (float(t_mid), f.N // 2, kick))
    imps = [(tk, fm.impulse(f, agent, force)) for tk, agent, force in kicks]
    sim = simulate_linear(res.plant, res.controller, t, impulses=imps, pattern=res.pattern, X=res.X)
    rho = [seg.rho_o for seg in sim.targets]  # ρ_o = Y_cl x_cl(t_k⁺) = W w_o + Y_cl x_cl(t_k⁻)
    windows, ph, amp, off, lags = [], [], [], [], []
    N = f.N
    for end in (float(t_mid), float(t_end)):
        w0 = end - FIT_PERIODS * period
        sel = (t >= w0) & (t < end - 1e-9)
        fit = fm.phase_fit(t[sel], sim.x[sel, :N], f.omega)
        windows.append((w0, end))
        ph.append(fit["phase"])
        amp.append(fit["amplitude"])
        off.append(fit["offset"])
        lags.append(np.degrees(np.angle(np.exp(1j * (fit["phase"][:-1] - fit["phase"][1:])))))
    err = float(np.max(np.abs(lags[-1] - 360.0 / N)))
    target = sim.targets[-1]
    sel = (target.t >= windows[-1][0]) & (target.t < windows[-1][1])
    q_sim = sim.x[np.isin(sim.t, target.t[sel]), :N]
    q_pred = target.x[sel, :N]
    pred = float(np.linalg.norm(q_sim - q_pred) / np.linalg.norm(q_pred - q_pred.mean(0)))
    return Rephasing(
        sim,
        kicks,
        tuple(rho),
        tuple(windows),
        tuple(ph),
        tuple(amp),
        tuple(off),
        tuple(lags),
        err,
        pred,
    )


def scaling(
    sizes=SCALING_SIZES, *, budget: float = 60.0, seed: int = 0, log: Callable | None = None
) -> Scaling:
    """Time ``design`` and ``riccati_pair`` (its two Riccati solves) for each N in turn.

    A size whose predicted time would end past ``budget`` seconds is skipped, with the
    reason. The prediction scales the last measured time by (n/n_last)^PREDICT_POWER: the
    work is O(n³) and the table runs with BLAS pinned to one thread (with two threads on a
    busy 2-core machine N = 200 → 400 was seen to take 21×, not 8×).
    """
    rows, skipped, spent, last = [], {}, 0.0, None
    with threadpool_limits(limits=1):  # as in benchmarks/: a shared 2-core machine
        for N in sizes:
            if last is not None:
                guess = last[1] * (N / last[0]) ** PREDICT_POWER
                if spent + guess > budget:
                    skipped[N] = (
                        f"skipped: predicted {guess:.0f} s (n^{PREDICT_POWER} from N = {last[0]}) "
                        f"would exceed the {budget:.0f} s left of the demo's budget"
                    )
                    continue
            fresh = fm.problem(N, seed=seed)[0]  # its own object: no cached checks shared
            plant, pat, X, U = fm.problem(N, seed=seed)
            t0 = time.perf_counter()
            riccati_pair(fresh)  # the two Riccati solves (47), as the design makes them
            t1 = time.perf_counter()
            res = design(plant, pat, X=X, U=U)
            t2 = time.perf_counter()
            rows.append(
                {
                    "N": N,
                    "n": 2 * N,
                    "design_seconds": t2 - t1,
                    "riccati_seconds": t1 - t0,
                    "cost": res.cost,
                }
            )
            spent += t2 - t0
            last = (N, t2 - t0)
            if log is not None:
                log(f"N = {N} (n = {2 * N}): design {t2 - t1:.2f} s, Riccati pair {t1 - t0:.2f} s")
    return Scaling(tuple(rows), skipped)


def run(
    agents: int = 6,
    *,
    seed: int = 0,
    workers: int | None = 2,
    samples: int = 200,
    spread: float = 0.10,
    omegas: str = "0.2:3.0:24",
    scaling_max: int = 400,
    budget: float = 105.0,
    log: Callable | None = None,
) -> FormationDemo:
    """The whole showcase; ``budget`` [s] bounds the run (the scaling table adapts)."""
    start = time.perf_counter()
    say = log or (lambda message: None)
    f = fm.formation(agents, seed=seed)
    plant, pat, X, U = fm.linear_plant(f), fm.pattern(f), *fm.regulator_solution(f)
    say(f"designing for {agents} agents (n = {plant.n}): Theorem 2 and the two baselines")
    res = design(plant, pat, X=X, U=U, verify="full")
    dirs = uncertainty_directions(functools.partial(_plant_with, f), np.asarray(f.masses))
    robust_res = design(plant, pat, X=X, U=U, verify="full", robust_to=dirs)  # issue 19
    reg = baseline(plant, pat, X=X, U=U, kind="regulator")
    sep = baseline(plant, pat, X=X, U=U, kind="separation")
    say("simulating: an impulse on agent 0, then on agent N/2 mid-run")
    rp = rephasing(f, res)
    build = functools.partial(fm.problem, agents, seed=seed)
    with open_engine(workers=workers) as engine:
        say(
            f"robustness ({samples} plants, masses ±{100 * spread:.0f} %) and ω sweep on "
            f"{engine.description}"
        )
        rob, rob_robust = (
            robustness(
                design,
                functools.partial(mass_sampler, f, spread),
                samples,
                engine.client,
                workers=0 if engine.client is None else None,
                seed=seed,
            )
            for design in (res, robust_res)
        )
        sw = sweep(
            build,
            {"omega": omegas},
            client=engine.client,
            workers=0 if engine.client is None else None,
        )
        where = engine.description
    left = budget - (time.perf_counter() - start) - 15.0  # 15 s for the figures and files
    sizes = tuple(N for N in SCALING_SIZES if N <= scaling_max)
    say(f"scaling table N = {sizes[0]} … {sizes[-1]} within {max(left, 0):.0f} s")
    sc = scaling(sizes, budget=max(left, 0.0), seed=seed, log=say)
    return FormationDemo(f, res, reg, sep, rp, rob, sw, sc, where, (robust_res, rob_robust))


def summary(demo: FormationDemo) -> dict:
    """The numbers of the showcase (``summary.json``)."""
    f, rp = demo.formation, demo.rephasing
    rho = [r.tolist() for r in rp.rho]

    def wave(r):  # ρ = (α sin τ, α cos τ, β): amplitude α·a, phase τ, offset β
        return {
            "amplitude": math.hypot(r[0], r[1]) * f.amplitude,
            "phase_deg": math.degrees(math.atan2(r[0], r[1])),
            "offset": r[2],
        }

    return {
        "agents": f.N,
        "n": 2 * f.N,
        "omega": f.omega,
        "masses": list(f.masses),
        "damping": list(f.damping),
        "cost_optimal": demo.design.cost,
        "cost_regulator": demo.regulator.cost,
        "cost_separation": demo.separation.cost,
        "phase_lag_deg_target": 360.0 / f.N,
        "phase_lags_deg": [lag.tolist() for lag in rp.lags_deg],
        "phase_error_deg": rp.phase_error_deg,
        "rephasing": {
            "impulses": [{"t": tk, "agent": a, "force": u} for tk, a, u in rp.impulses],
            "rho_o": rho,
            "predicted": [wave(r) for r in rho],
            "measured_amplitude": [float(np.mean(a)) for a in rp.amplitudes],
            "measured_offset": [float(np.mean(o)) for o in rp.offsets],
            "prediction_error": rp.prediction_error,
            "windows": [list(w) for w in rp.windows],
        },
        "robustness": demo.robustness.to_dict(),
        "robust_design": None
        if demo.robust is None
        else _robust_row(*demo.robust, demo.robustness),
        "sweep": {
            "omega": [r.values[0] for r in demo.sweep.rows],
            "cost": [None if math.isnan(r.cost) else r.cost for r in demo.sweep.rows],
            "errors": [r.error for r in demo.sweep.rows if r.error],
        },
        "scaling": {str(r["N"]): r["design_seconds"] for r in demo.scaling.rows},
        "scaling_detail": list(demo.scaling.rows),
        "scaling_skipped": {str(k): v for k, v in demo.scaling.skipped.items()},
        "engine": demo.engine,
    }


def _plant_with(f, masses):
    return fm.linear_plant(f.with_masses(masses))


def _robust_row(res: DesignResult, rob: RobustnessResult, nominal: RobustnessResult) -> dict:
    """The robust design (``robust_to`` every ∂/∂m_i) on the same sampled plants, and the
    fraction of them whose pattern persists (pattern error < 5 %), robust and nominal."""

    def persist(r):
        return float(np.mean(np.array([s.pattern_error for s in r.samples]) < 0.05))

    return {
        "cost": res.cost,
        "price": res.robustness.price,
        "fraction_persistent": persist(rob),
        "fraction_persistent_nominal": persist(nominal),
        "robustness": rob.to_dict(),
    }


def spec_mapping(demo: FormationDemo) -> dict:
    """The exact plant, Λ, Π and (X, U) of the design in the spec format of
    :mod:`patterngen.io.spec` (``patterngen design spec.json`` recomputes the cost)."""
    p, res = demo.design.plant, demo.design
    out = {k: getattr(p, k).tolist() for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2", "Cp", "Dp")}
    out.update(
        Lam=res.pattern.Lam.tolist(), Pi=res.pattern.Pi.tolist(), X=res.X.tolist(), U=res.U.tolist()
    )
    return out
