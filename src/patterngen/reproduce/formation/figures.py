"""The figures of ``patterngen demo formation``, from :mod:`patterngen.reproduce.formation.data`.

Generic panels come from :mod:`patterngen.plotting`; only the wave snapshots and
the scaling plot are formation-specific. Each function returns a matplotlib Figure.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ... import plotting as pc
from .data import FormationDemo

__all__ = ["figures"]


def trajectories(demo: FormationDemo) -> Figure:
    """Every agent's position, the steady state (11) of each segment dashed, the kicks."""
    rp, N = demo.rephasing, demo.formation.N
    sim = rp.sim
    ends = [seg.t_k for seg in sim.targets[1:]] + [np.inf]
    targets = []
    for seg, end in zip(sim.targets, ends, strict=True):  # each until the next impulse
        keep = seg.t < end
        targets.append((seg.t[keep], seg.x[keep, :N]))
    events = [(tk, f"impulse {u:g} N·s on agent {a}") for tk, a, u in rp.impulses]
    return pc.time_responses(
        sim.t,
        sim.x[:, :N],
        labels=[f"q{i} [m]" for i in range(N)],
        targets=targets,
        events=events,
        title=f"{N} heterogeneous agents, travelling wave at ω = {demo.formation.omega:g} "
        "rad/s with a free centre: all re-phase after the kick",
    )


def rephasing(demo: FormationDemo) -> Figure:
    """Space–time picture of the positions, and the measured neighbour lags."""
    rp, f = demo.rephasing, demo.formation
    sim, N = rp.sim, f.N
    fig = Figure(figsize=(10.5, 4.0), layout="constrained")
    ax, bx = fig.subplots(1, 2, width_ratios=[1.3, 1])
    q = sim.x[:, :N]
    lim = float(np.max(np.abs(q - q[-1].mean())))
    im = ax.pcolormesh(
        sim.t,
        np.arange(N),
        (q - q[-1].mean()).T,
        cmap="RdBu_r",
        vmin=-lim,
        vmax=lim,
        shading="nearest",
    )
    fig.colorbar(im, ax=ax, label="q_i − final centre [m]", pad=0.01)
    for tk, a, _ in rp.impulses:
        ax.axvline(tk, color="k", lw=0.8, ls="--")
        ax.annotate(
            f"kick agent {a}",
            (tk, N - 0.5),
            xytext=(3, -12),
            textcoords="offset points",
            fontsize=8,
        )
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("agent i")
    ax.set_yticks(np.arange(N))
    ax.set_title("space–time: the wave's crests travel from agent to agent", fontsize=10)
    pairs = np.arange(N - 1)
    for lag, color, lab in zip(
        rp.lags_deg, ("tab:gray", "tab:blue"), ("before", "after"), strict=True
    ):
        bx.plot(
            pairs + 0.5,
            lag,
            "s",
            color=color,
            ms=7,
            mfc="none" if lab == "before" else color,
            label=f"measured, {lab} the kick",
        )
    bx.axhline(360 / N, color="k", ls="--", lw=1, label=f"target 2π/N = {360 / N:g}°")
    bx.set_xticks(pairs + 0.5, [f"{i}→{i + 1}" for i in pairs])
    bx.set_xlabel("neighbour pair")
    bx.set_ylabel("phase lag φ_i − φ_{i+1} [deg]")
    span = max(1.0, float(np.max(np.abs(np.concatenate(rp.lags_deg) - 360 / N))) * 3)
    bx.set_ylim(360 / N - span, 360 / N + span)
    bx.set_title(f"worst deviation after the kick: {rp.phase_error_deg:.1e}°", fontsize=10)
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8)
    return fig


def scaling(demo: FormationDemo) -> Figure:
    """Design time and its two Riccati solves against n, log–log, with an n³ guide."""
    rows, skipped = demo.scaling.rows, demo.scaling.skipped
    fig = Figure(figsize=(6.5, 4.2), layout="constrained")
    ax = fig.subplots()
    n = np.array([r["n"] for r in rows], dtype=float)
    td = np.array([r["design_seconds"] for r in rows])
    tr = np.array([r["riccati_seconds"] for r in rows])
    ax.loglog(n, td, "o-", label="pg.design (Theorem 2, verified)")
    ax.loglog(n, tr, "s--", label="its two Riccati solves (47)")
    if n.size:
        ax.loglog(n, td[-1] * (n / n[-1]) ** 3, ":", color="gray", label="∝ n³")
    for N in skipped:
        ax.axvline(2 * N, color="tab:red", lw=0.8, alpha=0.6)
    if skipped:
        ax.text(
            0.02,
            0.95,
            f"skipped (time budget): N = {', '.join(map(str, skipped))}",
            transform=ax.transAxes,
            fontsize=8,
            color="tab:red",
            va="top",
        )
    from matplotlib.ticker import NullFormatter

    ticks = sorted({*n.astype(int).tolist(), *(2 * N for N in skipped)})
    ax.set_xticks(ticks, [str(t) for t in ticks])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("state dimension n = 2N")
    ax.set_ylabel("wall time [s]")
    ax.set_title("design time of the formation, one process", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    return fig


def figures(demo: FormationDemo) -> dict[str, Figure]:
    """``{file name: Figure}`` of the demo."""
    costs = {
        "optimal": demo.design.cost,
        "separation": demo.separation.cost,
        "regulator": demo.regulator.cost,
    }
    return {
        "trajectories.png": trajectories(demo),
        "rephasing.png": rephasing(demo),
        "costs.png": pc.cost_comparison(
            costs, title=f"{demo.formation.N} agents: optimal (48) vs the baselines"
        ),
        "sweep.png": pc.sweep_figure(
            demo.sweep, title=f"optimal cost against the wave frequency ({demo.sweep.engine})"
        ),
        "robustness.png": pc.robustness_figure(
            demo.robustness,
            title=f"every mass ±10 %: {demo.robustness.headline()}",
        ),
        "scaling.png": scaling(demo),
    }
