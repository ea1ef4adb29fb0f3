"""The figure of the robust-design showcase, from :mod:`patterngen.reproduce.robust.data`."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .data import PENDULUM, PERSIST, RobustDemo

__all__ = ["robust_figure"]

COLORS = {"nominal": "tab:blue", "robust": "tab:green"}


def robust_figure(demo: RobustDemo) -> Figure:
    """Three panels: the formation's pattern error on the sampled plants (nominal against
    robust), the cart–pendulum's price of robustness (cost against first-order drift along
    ``robust_weight``), and the late θ frequency on the nonlinear cart–pendulum with the
    generator (54) against the pendulum mass."""
    fig = Figure(figsize=(13.5, 4.2), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    _pattern_errors(a, demo.cases[0])
    _tradeoff(b, demo.curves)
    _frequencies(c, demo.runs)
    return fig


def _pattern_errors(ax, case) -> None:
    floor = 1e-9
    for label, study in (("nominal", case.nominal), ("robust", case.robust)):
        e = np.array([s.pattern_error for s in study.robustness.samples], dtype=float)
        e = np.maximum(e[np.isfinite(e)], floor)
        bins = np.logspace(np.log10(floor), 0, 46)
        ax.hist(
            e,
            bins=bins,
            color=COLORS[label],
            alpha=0.7,
            label=f"{label}: γ = {study.design.cost:.4g}, {100 * study.persist:.0f} % persist",
        )
    ax.axvline(PERSIST, color="k", ls="--", lw=1)
    ax.text(PERSIST, ax.get_ylim()[1] * 0.95, " 5 %", va="top", fontsize=8)
    ax.set_xscale("log")
    ax.set_xlabel("steady-state pattern error (late, after an impulse)")
    ax.set_ylabel("sampled plants")
    n = len(case.nominal.robustness.samples)
    ax.set_title(f"{case.system}: {n} plants, masses ±{100 * case.spread:.0f} %", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")


def _tradeoff(ax, curves) -> None:
    left = min(float(np.min(c.drift[np.isfinite(c.weights)])) for c in curves.values()) / 10
    for k, curve in curves.items():
        finite = np.isfinite(curve.weights)
        ratio = curve.cost / curve.cost_nominal
        line = ax.plot(
            curve.drift[finite], ratio[finite], "o-", ms=3, label=f"{k} sensor(s): μ swept"
        )
        if finite[-1]:  # no constrained end point
            continue
        ax.plot(left, ratio[-1], "*", ms=12, color=line[0].get_color(),
                label=f"{k} sensor(s): drift 0 (constrained), {ratio[-1]:.3g}× γ*")  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("first-order drift √Σ(dλ/dm)² [1/(s·kg)] (stars: exactly 0)")
    ax.set_ylabel("cost / nominal optimum γ*")
    ax.set_title("cart–pendulum, uncertain pendulum mass:\nthe price of robustness", fontsize=10)
    ax.legend(fontsize=8)


def _frequencies(ax, runs) -> None:
    omega = PENDULUM.omega
    for label in ("nominal", "robust"):
        sel = [r for r in runs if r.design == label and r.controller == "(54)"]
        if not sel:
            sel = [r for r in runs if r.design == label]
        m = np.array([r.mass for r in sel])
        f = np.array([r.frequency for r in sel])
        ax.plot(m, f, "o-", color=COLORS[label], label=f"{label} design, {sel[0].controller}")
    ax.axhline(omega, color="k", ls="--", lw=1, label=f"ω = {omega:g} rad/s")
    ax.set_xlabel("pendulum mass m [kg] (design: 1 kg)")
    ax.set_ylabel("late frequency of θ [rad/s]")
    ax.set_title("nonlinear cart–pendulum (50), generator (54),\nθ and x_c measured", fontsize=10)
    ax.legend(fontsize=8)
