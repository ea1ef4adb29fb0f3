"""Animation of the Fig. 6/7 scenario: both controllers on the nonlinear plant, side by side.

:func:`fig6_7_animation` returns the figure (on an Agg canvas) and a frame-update
function; the caller writes the frames (the CLI feeds them to matplotlib's
``PillowWriter`` for ``fig6_7.gif``, one full draw per frame — ``FuncAnimation.save``
would draw each frame twice). The camera follows
each cart; the tick marks on the track show the travel, and the mass leaves a short
trail.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Section V-D, Figs. 6 and 7.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from .data import FPS, NonlinearAugmentation
from .figures import CART, COLORS, MASS

__all__ = ["Frames", "fig6_7_animation"]

HALF_VIEW = 7.0  # half-width of the camera window [m]
TRAIL = 2.0  # length of the mass trail [s]


@dataclass(frozen=True, eq=False)
class Frames:
    """An animation as a figure plus ``update(k)``, which redraws it for frame ``k``.

    Attributes
    ----------
    fig : matplotlib.figure.Figure
    update : callable
        ``update(k)`` for ``0 ≤ k < frame_count`` changes the artists for frame k.
    frame_count : int
    fps : float
        Frames per second of *simulated* time.
    """

    fig: Figure
    update: Callable[[int], object]
    frame_count: int
    fps: float

    def to_funcanimation(self, *, interval_ms: float = 100.0) -> FuncAnimation:
        """A ``FuncAnimation`` (for notebooks; slower to save than a writer loop)."""
        return FuncAnimation(
            self.fig, self.update, frames=self.frame_count, interval=interval_ms, repeat=False
        )


def fig6_7_animation(
    na: NonlinearAugmentation, *, fps: float = FPS, size=(9.0, 3.0), dpi: float = 80
) -> Frames:
    """The Fig. 6/7 runs as an animation, one frame every ``1/fps`` seconds of simulated time.

    The camera follows each cart, so the position is printed in each panel rather than on
    a moving axis (which would make every frame re-typeset its tick labels).

    Returns
    -------
    Frames
        Write it with ``PillowWriter``: ``with w.saving(fr.fig, path, dpi)``, then
        ``fr.update(k); w.grab_frame()`` for every k.
    """
    runs = (na.linear, na.hopf)
    t_end = max(r.sim.t[-1] for r in runs)
    times = np.arange(0.0, t_end + 1e-9, 1.0 / fps)
    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    colors = (COLORS["linear"], COLORS["hopf"])
    titles = ("(i) linear optimal controller (48)", "(ii) with nonlinear generator (54)")
    state = []
    for ax, run, color, title in zip(axes, runs, colors, titles, strict=True):
        ell = run.params.ell
        track = np.arange(np.floor(run.sim.x[:, 2].min()) - 10, run.sim.x[:, 2].max() + 10)
        ax.plot(track, np.full_like(track, -CART), "|", color="0.4", ms=6)
        ax.axhline(-CART, color="0.4", lw=1.0)
        ax.axvline(0.0, color=COLORS["initial"], lw=2, alpha=0.8)
        cart = Rectangle((0, -CART), CART, CART, facecolor="white", edgecolor="black", lw=1.5)
        mass = Circle((0, ell), MASS, facecolor=color, edgecolor="black")
        ax.add_patch(cart)
        ax.add_patch(mass)
        (rod,) = ax.plot([], [], color="black", lw=2)
        (trail,) = ax.plot([], [], color=color, lw=1, alpha=0.6)
        ax.set_ylim(-CART - 0.5, ell + 1.0)
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(title, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([0, ell])
        state.append((ax, run, cart, mass, rod, trail))
    axes[0].set_ylabel("height [m]")
    fig.suptitle(
        "Nonlinear plant (50), pattern (1, 1, 0), $d(t) = 0.6\\,\\delta(t) - 0.4\\,\\delta(t - 7)$"
        "\ncamera follows the cart; track ticks every 1 m, blue bar = initial position",
        fontsize=9,
    )

    def update(k):
        tk = times[k]
        for ax, run, cart, mass, rod, trail in state:
            sim, ell = run.sim, run.params.ell
            i = min(int(np.searchsorted(sim.t, tk - 1e-9)), sim.t.size - 1)
            xc, th = sim.x[i, 2], sim.x[i, 0]
            xm, ym = xc + ell * np.sin(th), ell * np.cos(th)
            cart.set_x(xc - CART / 2)
            mass.center = (xm, ym)
            rod.set_data([xc, xm], [0.0, ym])
            tr = (sim.t >= sim.t[i] - TRAIL) & (sim.t <= sim.t[i])
            trail.set_data(sim.x[tr, 2] + ell * np.sin(sim.x[tr, 0]), ell * np.cos(sim.x[tr, 0]))
            ax.set_xlim(xc - HALF_VIEW, xc + HALF_VIEW)
            fell = sim.stopped and tk >= sim.stopped_at
            text = f"t = {tk:4.1f} s   x_c = {xc:5.2f} m   θ = {th:+.2f} rad"
            if fell:
                text = f"t = {tk:4.1f} s   fell (|θ| = π/2) at t = {sim.stopped_at:.1f} s"
            ax.set_xlabel(text, color="tab:red" if fell else "black", fontsize=9)
        return []

    update(0)
    fig.canvas.draw()  # lay out once with the constrained engine, then freeze the layout
    fig.set_layout_engine("none")
    return Frames(fig, update, int(times.size), float(fps))
