"""Figures 3–7 of Section V from the data of :mod:`patterngen.reproduce.cart_pendulum.data`.

Every function returns a ``matplotlib.figure.Figure`` built with the object-oriented API
(no pyplot, no global backend); the caller saves it (the CLI writes PNG files). A
snapshot draws the cart as a square, the rod as a line and the point mass as a circle,
five frames per second, later frames darker, as in the paper's Figs. 3, 4 and 6.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Figs. 3–7.
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from ... import plotting
from .data import FPS, ROMAN, Fig3, NonlinearAugmentation, Replanning, Run

__all__ = [
    "COLORS",
    "draw_cart_pendulum",
    "fig3",
    "fig4",
    "fig5",
    "fig6",
    "fig7",
    "frame_indices",
    "snapshot_panel",
]

#: Line colours of the paper: optimal blue, regulator red, linear green, target black.
COLORS = {
    **plotting.COLORS,
    "linear": "tab:green",
    "hopf": "tab:blue",
    "target": "black",
    "initial": "tab:blue",
    "offset": "tab:red",
    "new_offset": "tab:purple",
}
CART = 0.9  # side of the cart square [m] (drawing only; the model has no cart size)
MASS = 0.32  # radius of the point-mass circle [m]


def frame_indices(t: np.ndarray, fps: float = FPS) -> np.ndarray:
    """Indices of the samples at multiples of ``1/fps`` (the snapshot frames)."""
    k = t * fps
    return np.flatnonzero(np.abs(k - np.round(k)) < 1e-6 * fps)


def draw_cart_pendulum(ax, x_c, theta, ell, *, colors, alpha=1.0, zorder=2):
    """Draw cart–pendulum configurations ``(x_c[i], θ[i])`` with per-frame ``colors``."""
    x_c, theta = np.atleast_1d(x_c), np.atleast_1d(theta)
    xm, ym = x_c + ell * np.sin(theta), ell * np.cos(theta)
    carts = [Rectangle((xc - CART / 2, -CART), CART, CART) for xc in x_c]
    masses = [Circle((a, b), MASS) for a, b in zip(xm, ym, strict=True)]
    rods = np.stack([np.stack([x_c, np.zeros_like(x_c)], 1), np.stack([xm, ym], 1)], 1)
    kw = {"alpha": alpha, "zorder": zorder}
    ax.add_collection(
        PatchCollection(carts, facecolors="white", edgecolors=colors, linewidths=1.0, **kw)
    )
    ax.add_collection(LineCollection(rods, colors=colors, linewidths=1.2, **kw))
    ax.add_collection(
        PatchCollection(masses, facecolors=colors, edgecolors=colors, linewidths=0.5, **kw)
    )


def _frame_colors(n: int, base=(0.0, 0.0, 0.0)):
    """Light grey (early) to ``base`` (late); the last frame fully opaque."""
    s = np.linspace(0.0, 1.0, max(n, 1)) ** 1.5
    rgb = (1 - s)[:, None] * 0.78 + s[:, None] * np.asarray(base)[None, :]
    alpha = 0.35 + 0.5 * s
    alpha[-1] = 1.0
    return np.column_stack([rgb, alpha])


def snapshot_panel(ax, run: Run, *, bars=(), xlim=None, fps: float = FPS, stop_note=True):
    """Snapshots of ``run`` on ``ax`` at ``fps`` frames/s, with vertical ``bars``.

    ``bars`` is a sequence of ``(x, colour, label)``: vertical lines from the track to
    above the pendulum (the paper's initial-position and offset bars).
    """
    sim, ell = run.sim, run.params.ell
    idx = frame_indices(sim.t, fps)
    draw_cart_pendulum(ax, sim.x[idx, 2], sim.x[idx, 0], ell, colors=_frame_colors(idx.size))
    top = ell + 1.0
    for x, color, label in bars:
        ax.plot([x, x], [-CART, top], color=color, lw=2.6, alpha=0.85, zorder=5, label=label)
    lo = np.min(sim.x[idx, 2] + ell * np.minimum(np.sin(sim.x[idx, 0]), 0)) - 1.5
    hi = np.max(sim.x[idx, 2] + ell * np.maximum(np.sin(sim.x[idx, 0]), 0)) + 1.5
    ax.set_xlim(xlim if xlim is not None else (lo, hi))
    ax.set_ylim(-CART - 0.4, top + 0.6)
    ax.axhline(-CART, color="0.35", lw=1.0, zorder=1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_yticks([0, ell])
    if sim.stopped and stop_note:
        ax.text(
            0.99,
            0.95,
            f"falls (|θ| = π/2) at t = {sim.stopped_at:.1f} s",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=9,
            color="tab:red",
        )


def _strip_size(lo, hi, ell, rows, width=14.0):
    """Figure size for ``rows`` equal-aspect snapshot strips spanning [lo, hi] metres."""
    height_m = ell + 1.6 + CART + 0.4
    return width, rows * (0.92 * width * height_m / (hi - lo) + 0.45) + 1.2


def _span(run: Run) -> tuple[float, float]:
    x, th, ell = run.sim.x[:, 2], run.sim.x[:, 0], run.params.ell
    return float(np.min(x + ell * np.minimum(np.sin(th), 0))), float(
        np.max(x + ell * np.maximum(np.sin(th), 0))
    )


def _state_panels(fig: Figure, rows, impulse_times):
    """θ (top) and x_c (bottom) of each ``(simulation, color key, width, style, label)``.

    A run that stopped (the pendulum fell) is marked with a cross; returns both axes.
    """
    axes = fig.subplots(2, 1, sharex=True)
    for ax, j, name, unit in zip(axes, (0, 2), ("θ", "$x_c$"), ("rad", "m"), strict=True):
        for sim, key, lw, ls, label in rows:
            ax.plot(sim.t, sim.x[:, j], color=COLORS[key], lw=lw, ls=ls, label=label)
            if getattr(sim, "stopped_at", None) is not None:
                ax.plot(sim.t[-1], sim.x[-1, j], "x", color=COLORS[key], ms=9, mew=2)
        plotting.mark_impulses(ax, impulse_times)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(alpha=0.3)
    return axes


def fig3(data: Fig3) -> Figure:
    """Fig. 3: the six patterns of Table I (top row c_o = 0, bottom row c_o = 1)."""
    spans = {name: _span(data.runs[name]) for name in ROMAN}
    cols = [
        (min(spans[a][0], spans[b][0]) - 1.5, max(spans[a][1], spans[b][1]) + 1.5)
        for a, b in (("i", "iv"), ("ii", "v"), ("iii", "vi"))
    ]
    widths = [hi - lo for lo, hi in cols]
    fig = Figure(figsize=(16, 6.0), layout="constrained")
    axes = fig.subplots(2, 3, gridspec_kw={"width_ratios": widths})
    for k, name in enumerate(ROMAN):
        run = data.runs[name]
        ax = axes[k // 3, k % 3]
        bars = [(0.0, COLORS["initial"], "initial cart position")]
        if name in data.offsets:
            bars.append((data.offsets[name], COLORS["offset"], "cart offset $o_c$"))
        snapshot_panel(ax, run, bars=bars, xlim=cols[k % 3])
        c = tuple(int(v) for v in run.c)
        ax.set_title(f"({name})  {c}", fontsize=11, loc="left")
        ax.set_title(f"{run.cost / 1e6:.2f}", fontsize=12, fontweight="bold", loc="right")
        if k // 3 == 1:
            ax.set_xlabel("horizontal position [m]")
        if k % 3 == 0:
            ax.set_ylabel("height [m]")
    plotting.figure_legend(fig, axes[0, 1])
    p = data.runs["i"].params
    fig.suptitle(
        "Fig. 3 — linear plant (51), optimal controller (48), $d(t) = \\delta(t)$, "
        f"$\\hbar_x = {p.h_x:g}$, $\\hbar_d = {p.h_d:g}$; panels $(c_o, c_1, c_2)$ of "
        "Table I; bold: optimal cost $\\gamma_*$ in units of $10^6$\n"
        "snapshots 5 frames/s (darker = later) over $0 \\leq t \\leq 11$ s when $c_1 = 0$, "
        "$0 \\leq t \\leq 8$ s otherwise",
        fontsize=11,
    )
    return fig


def fig4(rp: Replanning) -> Figure:
    """Fig. 4: snapshot strips (i) optimal ħ_x = 100, (ii) regulator, (iii) optimal ħ_x = 3."""
    runs = (rp.optimal, rp.regulator, rp.optimal_soft)
    lo = min(_span(r)[0] for r in runs) - 1.5
    hi = max(_span(r)[1] for r in runs) + 1.5
    fig = Figure(figsize=_strip_size(lo, hi, rp.optimal.params.ell, 3), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    keys = ("optimal", "regulator", "optimal_soft")
    titles = (
        "(i) autonomous control with optimal (Y, V); $\\hbar_x = 100$",
        "(ii) classical regulation with (Y, V) = (0, 0); $\\hbar_x = 100$",
        "(iii) autonomous control with optimal (Y, V); $\\hbar_x = 3$",
    )
    for ax, run, key, title in zip(axes, runs, keys, titles, strict=True):
        first, second = rp.offsets[key]
        bars = [
            (0.0, COLORS["initial"], "initial cart position"),
            (first, COLORS["offset"], "offset $o_c$ after 1st impulse"),
        ]
        if abs(second - first) > 0.05:
            bars.append((second, COLORS["new_offset"], "new offset $o_c$ after 2nd impulse"))
        snapshot_panel(ax, run, bars=bars, xlim=(lo, hi))
        ax.set_title(
            f"{title}:  $o_c$ = {first:.2f} m, then {second:.2f} m", fontsize=10, loc="left"
        )
        ax.set_ylabel("height [m]")
    plotting.figure_legend(fig, axes[0])
    axes[-1].set_xlabel("horizontal position [m]")
    t1 = rp.impulse_times[1]
    fig.suptitle(
        "Fig. 4 — linear plant (51), pattern $(c_o, c_1, c_2) = (1, 0, 1)$, "
        f"$d(t) = 0.6\\,\\delta(t) + 5\\,\\delta(t - {t1:g})$, $0 \\leq t \\leq 25$ s\n"
        "snapshots 5 frames/s (darker = later)",
        fontsize=11,
    )
    return fig


def fig5(rp: Replanning) -> Figure:
    """Fig. 5: θ(t) and x_c(t), optimal (blue) vs regulator (red), target (11) in black."""
    fig = Figure(figsize=(11, 6.4), layout="constrained")
    rows = (
        (rp.target, "target", 1.2, "--", "target (11) after the 1st impulse"),
        (rp.regulator.sim, "regulator", 1.4, "-", "regulator, (Y, V) = (0, 0)"),
        (rp.optimal.sim, "optimal", 1.4, "-", "optimal (Y, V)"),
    )
    ax_th, ax_x = _state_panels(fig, rows, rp.impulse_times)
    (o1, o2), (_, r2) = rp.offsets["optimal"], rp.offsets["regulator"]
    first = f"$o_c$ after the 1st impulse: {o1:.2f} m (regulator after the 2nd: {r2:.2f} m)"
    second = f"new $o_c$ of the optimal controller after the 2nd impulse: {o2:.2f} m"
    for level, key, label in ((o1, "offset", first), (o2, "new_offset", second)):
        ax_x.axhline(level, color=COLORS[key], lw=0.9, ls="-.", label=label)
    handles, labels = ax_th.get_legend_handles_labels()
    more = ax_x.get_legend_handles_labels()
    plotting.figure_legend(
        fig, ax_th, ncol=2, handles=handles + more[0][-2:], labels=labels + more[1][-2:]
    )
    ax_x.set_xlabel("time t [s]")
    ax_x.set_xlim(rp.optimal.sim.t[0], rp.optimal.sim.t[-1])
    ax_th.set_title(
        "Fig. 5 — linear plant (51), pattern (1, 0, 1), $\\hbar_x = 100$, "
        "$d(t) = 0.6\\,\\delta(t) + 5\\,\\delta(t - 11)$ (impulses dotted)",
        fontsize=11,
    )
    return fig


def fig6(na: NonlinearAugmentation) -> Figure:
    """Fig. 6: snapshot strips of the nonlinear plant, (i) linear (48) and (ii) with (54)."""
    runs = (na.linear, na.hopf)
    lo = min(_span(r)[0] for r in runs) - 1.5
    hi = max(_span(r)[1] for r in runs) + 1.5
    fig = Figure(figsize=_strip_size(lo, hi, na.linear.params.ell, 2), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    titles = (
        "(i) linear optimal controller (48)",
        f"(ii) nonlinear pattern generator (54): $\\mu_1 = 100$, $\\mu_2 = 0$, "
        f"$a_o = {na.a_o:.3f}$, $v_o = 0$",
    )
    for ax, run, title in zip(axes, runs, titles, strict=True):
        snapshot_panel(
            ax, run, bars=[(0.0, COLORS["initial"], "initial cart position")], xlim=(lo, hi)
        )
        end = run.sim.stopped_at if run.sim.stopped else run.sim.t[-1]
        ax.set_title(f"{title};  shown $0 \\leq t \\leq {end:.1f}$ s", fontsize=10, loc="left")
        ax.set_ylabel("height [m]")
    axes[-1].set_xlabel("horizontal position [m]")
    plotting.figure_legend(fig, axes[0])
    fig.suptitle(
        "Fig. 6 — nonlinear plant (50), pattern $(c_o, c_1, c_2) = (1, 1, 0)$, "
        "$\\hbar_x = 100$, $d(t) = 0.6\\,\\delta(t) - 0.4\\,\\delta(t - 7)$, "
        "$0 \\leq t \\leq 20$ s\nsnapshots 5 frames/s (darker = later)",
        fontsize=11,
    )
    return fig


def fig7(na: NonlinearAugmentation) -> Figure:
    """Fig. 7: θ(t), x_c(t) on the nonlinear plant: linear (green), with (54) (blue), target."""
    fig = Figure(figsize=(11, 6.4), layout="constrained")
    tg, lin, hopf = na.target, na.linear.sim, na.hopf.sim
    rows = (
        (tg, "target", 1.1, "--", "target (11) of (48) after the 1st impulse"),
        (lin, "linear", 1.4, "-", "(i) linear optimal controller (48)"),
        (hopf, "hopf", 1.4, "-", "(ii) with nonlinear generator (54)"),
    )
    ax_th, ax_x = _state_panels(fig, rows, [tk for tk, _ in hopf.impulses])
    for sign in (1, -1):
        ax_th.axhline(
            sign * na.a_o,
            color="0.3",
            lw=0.9,
            ls=":",
            label=f"prescribed amplitude $\\pm a_o = \\pm{na.a_o:.3f}$" if sign > 0 else None,
        )
    ax_th.set_ylim(-0.45, 0.45)
    if lin.stopped:
        ax_th.text(
            lin.t[-1] - 0.25,
            -0.42,
            f"(i) falls: |θ| = π/2 at t = {lin.stopped_at:.1f} s (off scale)",
            ha="right",
            va="bottom",
            fontsize=9,
            color=COLORS["linear"],
            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8},
        )
    plotting.figure_legend(fig, ax_th, ncol=2)
    ax_x.set_xlabel("time t [s]")
    ax_x.set_xlim(0.0, hopf.t[-1])
    ax_th.set_title(
        "Fig. 7 — nonlinear plant (50), pattern (1, 1, 0), $\\hbar_x = 100$, "
        "$d(t) = 0.6\\,\\delta(t) - 0.4\\,\\delta(t - 7)$ (impulses dotted)",
        fontsize=11,
    )
    return fig
