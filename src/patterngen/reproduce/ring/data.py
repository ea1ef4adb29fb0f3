"""The ring showcase: the data behind ``patterngen demo formation --ring N`` and plot_ring.

N identical mass–spring–damper agents on a ring (:func:`.ring.mass_spring_ring`) must move
as a travelling wave (:func:`.plant.travelling_wave`). Here:

* the design through the block DFT (``verify="full"``: every LQG loop by its own Lyapunov
  equation and the pattern loop by :func:`patterngen.transient_cost`), timed;
* a simulation through the same transform (:func:`.simulate.simulate_ring`): the ring
  starts on the wave (ρ_o = (0, 1)), one agent — N/2 — is pushed mid-run (an impulse of
  its disturbance force), the disturbance spreads and decays, and the whole wave re-phases
  to the new steady state (11) ``Π e^{Λ(t − t_k)} ρ_o`` with ρ_o = ξ + Y(x − x̂) at the
  push; ``phase_shift_deg`` and ``amplitude_ratio`` say by how much;
* the locality study (:func:`.locality.locality`) at ``locality_N`` agents: the decay of
  ‖𝒦_o‖, ‖𝓕_o‖ with the distance and the exact cost and admissibility of the controller
  truncated to ±m neighbours;
* design time against N, 10² … N, in this process.

:func:`summary` turns the result into a plain dict (``ring_summary.json``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ...circulant.locality import LocalityReport, locality
from ...circulant.plant import travelling_wave
from ...circulant.result import CirculantDesignResult
from ...circulant.ring import mass_spring_ring
from ...circulant.simulate import RingSimulation, agent_impulse, simulate_ring
from ...design import design

__all__ = ["RingShowcase", "rephasing", "run", "summary"]

#: Neighbour counts of the locality table.
NEIGHBOURS = (0, 1, 2, 3, 4, 6, 8)


@dataclass(frozen=True, eq=False)
class RingShowcase:
    """Everything the ring showcase shows (module docstring)."""

    N: int
    omega: float
    wave_number: int
    result: CirculantDesignResult
    design_seconds: float
    sim: RingSimulation
    sim_seconds: float
    push_agent: int
    push: float
    push_time: float
    locality: LocalityReport
    locality_N: int
    scaling: tuple[tuple[int, float], ...]


def run(
    N: int,
    *,
    omega: float = 1.0,
    wave_number: int = 1,
    push: float = 30.0,
    push_time: float = 20.0,
    t_end: float = 80.0,
    samples: int = 801,
    locality_N: int = 60,
    log: Callable[[str], None] | None = None,
) -> RingShowcase:
    """Run the showcase for a ring of N agents (module docstring)."""
    say = log or (lambda message: None)
    wave = travelling_wave(N, omega, wave_number=wave_number)
    ring = mass_spring_ring(N)
    say(f"designing the ring of N = {N} agents (n = {ring.n}) through the block DFT")
    start = time.perf_counter()
    res = design(ring, wave, verify="full")
    design_seconds = time.perf_counter() - start
    say(f"simulating a push on agent {N // 2} through the same transform")
    t = np.linspace(0.0, t_end, samples)
    start = time.perf_counter()
    sim = simulate_ring(
        res, t, rho0=[0.0, 1.0], impulses=[(push_time, agent_impulse(ring, N // 2, [push, 0.0]))]
    )
    sim_seconds = time.perf_counter() - start
    say(f"locality: truncated controllers at N = {locality_N}, priced exactly")
    small = design(mass_spring_ring(locality_N), travelling_wave(locality_N, omega, wave_number))
    report = locality(small, neighbours=NEIGHBOURS)
    sizes = [n for n in (100, 1000, 10_000, 100_000) if n < N] + [N]
    scaling = []
    for n in sizes:
        say(f"design time at N = {n}")
        begin = time.perf_counter()
        design(mass_spring_ring(n), travelling_wave(n, omega, wave_number=wave_number))
        scaling.append((n, time.perf_counter() - begin))
    return RingShowcase(
        N=N, omega=float(omega), wave_number=int(wave_number), result=res,
        design_seconds=design_seconds, sim=sim, sim_seconds=sim_seconds, push_agent=N // 2,
        push=float(push), push_time=float(push_time), locality=report, locality_N=locality_N,
        scaling=tuple(scaling),
    )  # fmt: skip


def _phase(rho) -> float:
    """The phase τ of ``α sin(ωt + τ)`` for ξ = e^{Λt}ρ (ρ = α(sin τ, cos τ))."""
    return math.atan2(float(rho[0]), float(rho[1]))


def rephasing(demo: RingShowcase) -> dict[str, float]:
    """How the push moved the wave: ρ_o after it against the old wave's e^{Λ t_k} ρ_0.

    The targets are ``(t_k, ρ_o)`` with ``p → Π e^{Λ(t − t_k)} ρ_o``; the wave before the
    push, continued to t_k, has the coordinate ``e^{Λ t_k} ρ_0``. Returns the phase shift
    [deg] of the wave, its amplitude ratio and ‖Δρ‖ relative to ‖ρ‖.
    """
    sim = demo.sim
    (t0, rho0), (tk, rho1) = sim.targets[0], sim.targets[-1]
    old = sla.expm(sim.Lam * (tk - t0)) @ rho0
    shift = math.degrees(math.remainder(_phase(rho1) - _phase(old), 2 * math.pi))
    return {
        "phase_shift_deg": shift,
        "amplitude_ratio": float(np.linalg.norm(rho1) / np.linalg.norm(old)),
        "relative_change": float(np.linalg.norm(rho1 - old) / np.linalg.norm(old)),
    }


def summary(demo: RingShowcase) -> dict:
    """The showcase as plain numbers (``ring_summary.json``)."""
    res, sim = demo.result, demo.sim
    (_, rho0), (_, rho1) = sim.targets[0], sim.targets[-1]
    moved = rephasing(demo)
    ts, target = sim.target_p()
    late = ts >= ts[-1] - 2 * math.pi / demo.omega
    settled = float(np.abs(sim.p[-late.sum() :] - target[late]).max())
    return {
        "agents": demo.N,
        "n": res.plant.n,
        "omega": demo.omega,
        "wave_number": demo.wave_number,
        "cost_optimal": res.cost,
        "cost_lqg": res.details["cost_h2"],
        "accuracy": res.accuracy,
        "cost_independent": res.details.get("cost_independent"),
        "support": list(res.support),
        "design_seconds": round(demo.design_seconds, 3),
        "simulation_seconds": round(demo.sim_seconds, 3),
        "samples": int(sim.t.size),
        "push": {"agent": demo.push_agent, "time": demo.push_time, "force_impulse": demo.push},
        "rho_start": [float(v) for v in rho0],
        "rho_after_push": [float(v) for v in rho1],
        **moved,
        "final_deviation_from_target": settled,
        "locality": {
            "agents": demo.locality_N,
            "decay_rate_K": demo.locality.decay.rate_K,
            "decay_rate_F": demo.locality.decay.rate_F,
            "rows": [
                {k: (v if not isinstance(v, float) else float(v)) for k, v in row.items()}
                for row in demo.locality.rows
            ],
        },
        "scaling": {str(n): round(s, 4) for n, s in demo.scaling},
    }
