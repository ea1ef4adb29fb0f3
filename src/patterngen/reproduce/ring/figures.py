"""The figures of the ring showcase (:mod:`.showcase`); each function returns a Figure.

Built with matplotlib's object-oriented API (no pyplot, no global backend), like
:mod:`patterngen.plotting`; the caller saves them.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ... import plotting as pc
from .data import RingShowcase, rephasing

__all__ = ["figures", "locality_figure", "rephasing_figure", "scaling_figure", "wave_figure"]

#: Largest number of agents drawn as rows of a space–time picture.
MAX_ROWS = 400


def _before_target(demo: RingShowcase) -> np.ndarray:
    """p of the steady state before the push, Π e^{Λt} ρ_0, on every sample."""
    sim = demo.sim
    rho = sim.targets[0][1]
    w = demo.omega
    xi = np.stack([rho[0] * np.cos(w * sim.t) + rho[1] * np.sin(w * sim.t),
                   -rho[0] * np.sin(w * sim.t) + rho[1] * np.cos(w * sim.t)], axis=1)  # fmt: skip
    return xi @ sim.Pi.T  # e^{Λt} = [[cos, sin], [−sin, cos]] for Λ = [[0, ω], [−ω, 0]]


def wave_figure(demo: RingShowcase) -> Figure:
    """The whole ring in space–time, and the deviation from the old wave around the push."""
    from matplotlib.colors import SymLogNorm

    sim, N = demo.sim, demo.N
    fig = Figure(figsize=(10.5, 4.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    step = max(1, math.ceil(N / MAX_ROWS))
    rows = np.arange(0, N, step)
    im = ax1.imshow(sim.p[:, rows].T, aspect="auto", origin="lower", cmap="RdBu_r",
                    vmin=-1.2, vmax=1.2, extent=(sim.t[0], sim.t[-1], 0, N),
                    interpolation="nearest")  # fmt: skip
    ax1.axvline(demo.push_time, color="k", lw=0.8, ls=":")
    every = f" (every {step}th)" if step > 1 else ""
    ax1.set(xlabel="time t [s]", ylabel="agent i", title=f"all {N} agents: p_i(t){every}")
    fig.colorbar(im, ax=ax1, shrink=0.85, label="position p_i (colours clipped at ±1.2)")
    half = min(MAX_ROWS // 2, N // 2)
    near = (demo.push_agent + np.arange(-half, half + 1)) % N
    dev = (sim.p - _before_target(demo))[:, near]
    lim = float(np.abs(dev).max()) or 1.0
    small = max(rephasing(demo)["relative_change"], 1e-12)
    norm = SymLogNorm(linthresh=small, vmin=-lim, vmax=lim)
    im2 = ax2.imshow(dev.T, aspect="auto", origin="lower", cmap="PuOr_r", norm=norm,
                     extent=(sim.t[0], sim.t[-1], -half - 0.5, half + 0.5),
                     interpolation="nearest")  # fmt: skip
    ax2.set(xlabel="time t [s]", ylabel=f"agent i − {demo.push_agent}",
            title="p_i − (the wave before the push), symmetric log scale")  # fmt: skip
    fig.colorbar(im2, ax=ax2, shrink=0.85, label="deviation")
    fig.suptitle(
        f"{N} identical agents on a ring, travelling wave k = {demo.wave_number}, "
        f"ω = {demo.omega:g} rad/s\nagent {demo.push_agent} pushed at t = {demo.push_time:g} s: "
        "a local transient, and the whole wave re-phases"
    )
    return fig


def rephasing_figure(demo: RingShowcase) -> Figure:
    """The pushed agent and its neighbour; far agents converge onto the re-phased wave."""
    sim, N = demo.sim, demo.N
    before = _before_target(demo)
    ts, after = sim.target_p()
    moved = rephasing(demo)
    fig = Figure(figsize=(10.5, 4.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for color, i, name in (("tab:red", demo.push_agent, "pushed agent"),
                           ("tab:orange", (demo.push_agent + 1) % N, "its neighbour")):  # fmt: skip
        ax1.plot(sim.t, sim.p[:, i], color=color, lw=1.3, label=f"{name} ({i})")
        ax1.plot(sim.t, before[:, i], color=color, lw=0.8, ls=":")
    pc.mark_impulses(ax1, [demo.push_time])
    ax1.set(xlabel="time t [s]", ylabel="position p_i",
            title="near the push (dotted: the wave before it)")  # fmt: skip
    ax1.legend(fontsize=8, loc="upper right")
    keep = sim.t >= ts[0]
    for color, i in (("tab:blue", 0), ("tab:green", N // 4), ("tab:purple", (3 * N) // 4)):
        ax2.plot(sim.t, sim.p[:, i] - before[:, i], color=color, lw=1.2, label=f"agent {i}")
        ax2.plot(ts, after[:, i] - before[keep, i], color="k", lw=0.8, ls="--")
    pc.mark_impulses(ax2, [demo.push_time])
    ax2.set(xlabel="time t [s]", ylabel="p_i − (the wave before)",
            title="far agents: onto the re-phased wave (dashed)")  # fmt: skip
    ax2.legend(fontsize=8, loc="upper left")
    fig.suptitle(
        f"Re-phasing after one push among {N} agents: the wave shifts by "
        f"{moved['phase_shift_deg']:.3g}° and its amplitude by a factor "
        f"{moved['amplitude_ratio']:.6g} (ρ_o = ξ + Y(x − x̂) at the push)"
    )
    return fig


def locality_figure(demo: RingShowcase) -> Figure:
    """How local can the controller be: gain decay, and the truncated controllers' cost."""
    rep = demo.locality
    fig = Figure(figsize=(10.0, 4.2), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    d = rep.decay
    for decay, style, gain in ((d.K, "o-", "K"), (d.F, "s-", "F")):
        label = rf"$\|\mathcal{{{gain}}}_o\| \,/\, \|\mathcal{{{gain}}}_0\|$"
        ax1.semilogy(d.distance, np.maximum(decay, 1e-17), style, ms=3, label=label)
    rates = f"e^(−{d.rate_K:.2f}|o|) and e^(−{d.rate_F:.2f}|o|)"
    ax1.set(xlabel="distance |o| between agents", ylabel="relative block norm",
            title=f"the gains decay like {rates}")  # fmt: skip
    ax1.legend(fontsize=9)
    ms = [row["neighbours"] for row in rep.rows]
    excess = [np.nan if row["cost"] is None else max(row["ratio"] - 1, 1e-16) for row in rep.rows]
    ax2.semilogy(ms, excess, "o-", color="tab:green")
    for m, row in zip(ms, rep.rows, strict=True):
        if not row["admissible"]:
            ax2.axvline(m, color="tab:red", lw=0.8, ls="--")
    ax2.set(xlabel="neighbours kept ±m", ylabel="γ / γ* − 1 (exact)",
            title=f"controller truncated to ±m neighbours (N = {demo.locality_N})")  # fmt: skip
    return fig


def scaling_figure(demo: RingShowcase) -> Figure:
    """Design time against N (this process)."""
    fig = Figure(figsize=(5.6, 4.0), layout="constrained")
    ax = fig.subplots()
    n = np.array([row[0] for row in demo.scaling], dtype=float)
    s = np.array([row[1] for row in demo.scaling])
    ax.loglog(n, s, "o-", label="design through the block DFT")
    ax.loglog(n, s[-1] * n / n[-1], "k:", lw=0.8, label="∝ N")
    ax.set(xlabel="agents N", ylabel="design time [s]", title="ring design time")
    ax.legend(fontsize=9)
    return fig


def figures(demo: RingShowcase) -> dict[str, Figure]:
    """Every figure of ``demo formation --ring N``, by file name."""
    return {
        "ring_wave.png": wave_figure(demo),
        "ring_rephasing.png": rephasing_figure(demo),
        "ring_locality.png": locality_figure(demo),
        "ring_scaling.png": scaling_figure(demo),
    }
