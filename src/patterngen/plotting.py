"""Generic figures: time responses, sweeps, robustness histograms, cost comparisons.

Every function returns a ``matplotlib.figure.Figure`` built with the object-oriented API
(no pyplot, no global backend); the caller saves it. Nothing here knows a particular
system: the showcases (:mod:`patterngen.reproduce.cart_pendulum.figures`,
:mod:`patterngen.reproduce.formation.figures`), ``patterngen sweep`` and ``patterngen
simulate`` draw with these.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "COLORS",
    "cost_comparison",
    "figure_legend",
    "mark_impulses",
    "response_figure",
    "robustness_figure",
    "simulation_figure",
    "sweep_figure",
    "time_responses",
]

#: Colours of the controllers compared throughout.
COLORS = {"optimal": "tab:blue", "separation": "tab:orange", "regulator": "tab:red"}


def mark_impulses(ax, times, *, color: str = "0.5", ls: str = ":") -> None:
    """Thin vertical lines at the impulse times (behind the data)."""
    for tk in times:
        ax.axvline(tk, color=color, lw=0.8, ls=ls, zorder=0)


def figure_legend(fig, ax, *, ncol: int = 3, handles=None, labels=None) -> None:
    """One legend for the whole figure, below the panels, from ``ax``'s labelled artists."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=9, frameon=False)


def time_responses(
    t: np.ndarray,
    signals: np.ndarray,
    *,
    labels: Sequence[str],
    targets: Sequence[tuple[np.ndarray, np.ndarray]] = (),
    events: Sequence[tuple[float, str]] = (),
    ylabel: str = "",
    xlabel: str = "time t [s]",
    title: str = "",
    max_panels: int = 8,
) -> Figure:
    """Several signals against time, one panel each, with their steady state dashed.

    Parameters
    ----------
    t : (T,) ndarray
    signals : (T, k) ndarray
        Column j is drawn in panel j (at most ``max_panels``; more are spread evenly).
    labels : sequence of str
        One per column, shown in each panel.
    targets : sequence of (t_seg, values)
        Steady-state segments (e.g. (11) after each impulse), ``values`` of shape
        ``(len(t_seg), k)``; drawn dashed black.
    events : sequence of (time, text)
        Vertical lines (e.g. impulses) with a label in the first panel.
    ylabel, xlabel, title : str

    Examples
    --------
    >>> t = np.linspace(0, 1, 11)
    >>> fig = time_responses(t, np.c_[t, -t], labels=["a", "b"], ylabel="x [m]")
    >>> len(fig.axes)
    2
    """
    signals = np.asarray(signals).reshape(len(t), -1)
    k = signals.shape[1]
    cols = np.unique(np.linspace(0, k - 1, min(k, max_panels)).round().astype(int))
    fig = Figure(figsize=(8.5, 1.15 * len(cols) + 1.2), layout="constrained")
    axes = fig.subplots(len(cols), 1, sharex=True, squeeze=False)[:, 0]
    for ax, j in zip(axes, cols, strict=True):
        ax.plot(t, signals[:, j], color="tab:blue", lw=1.2, label="simulated")
        for n, (ts, vals) in enumerate(targets):
            vals = np.asarray(vals).reshape(len(ts), -1)
            ax.plot(ts, vals[:, j], "k--", lw=0.9, label="steady state (11)" if n == 0 else None)
        for te, _ in events:
            ax.axvline(te, color="tab:red", lw=0.8, alpha=0.7)
        ax.set_ylabel(labels[j], rotation=0, ha="right", va="center")
        ax.grid(alpha=0.3)
    for te, text in events:
        axes[0].annotate(
            text,
            (te, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, 3),
            textcoords="offset points",
            fontsize=8,
            color="tab:red",
            va="bottom",
        )
    axes[0].legend(
        loc="upper left", fontsize=8, ncols=2, bbox_to_anchor=(0.0, 1.55 if events else 1.3)
    )
    axes[-1].set_xlabel(xlabel)
    if ylabel:
        fig.supylabel(ylabel, fontsize=10)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def sweep_figure(result, *, title: str = "", cost_label: str = "optimal cost γ*") -> Figure:
    """Cost against the swept parameter(s) of a :class:`~patterngen.SweepResult`.

    One parameter: a line, refused points marked ✕ on the axis. Two or more: one line per
    value of the other parameters (up to 8; more are shown as a scatter against the first).
    A logarithmic grid gets a logarithmic axis; costs spanning over two decades a
    logarithmic cost axis.
    """
    names = result.names
    vals = np.array([r.values for r in result.rows], dtype=float).reshape(len(result.rows), -1)
    cost = np.array([r.cost for r in result.rows], dtype=float)
    ok = np.isfinite(cost)
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.subplots()
    x = vals[:, 0]
    others = [tuple(v) for v in vals[:, 1:]]
    groups = list(dict.fromkeys(others))
    if len(groups) <= 8:
        for g in groups:
            sel = np.array([o == g for o in others])
            lab = ", ".join(
                f"{n[:-1]} × {v:.3g}" if n.endswith("*") else f"{n} = {v:.3g}"
                for n, v in zip(names[1:], g, strict=True)
            )
            m = sel & ok
            ax.plot(x[m], cost[m], "o-", ms=3, lw=1.2, label=lab or None)
    else:
        sc = ax.scatter(x[ok], cost[ok], c=vals[ok, 1], s=12, cmap="viridis")
        fig.colorbar(sc, ax=ax, label=names[1])
    if (~ok).any():
        lo = np.nanmin(cost) if ok.any() else 1.0
        ax.plot(
            x[~ok],
            np.full((~ok).sum(), lo),
            "x",
            color="tab:red",
            ms=7,
            mew=1.5,
            label=f"refused ({(~ok).sum()})",
        )
    if result.parameters[0].log:
        ax.set_xscale("log")
    if ok.sum() > 1 and np.nanmin(cost[ok]) > 0 and np.nanmax(cost) / np.nanmin(cost[ok]) > 100:
        ax.set_yscale("log")
    ax.set_xlabel(f"{names[0][:-1]} scaled by" if names[0].endswith("*") else names[0])
    ax.set_ylabel(cost_label)
    ax.grid(alpha=0.3, which="both")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.set_title(title or f"{len(result.rows)}-point sweep ({result.engine})", fontsize=10)
    return fig


def cost_comparison(costs: dict[str, float], *, title: str = "", unit: str = "") -> Figure:
    """Bars of the transient cost of several controllers, values printed on the bars."""
    fig = Figure(figsize=(5.5, 3.6), layout="constrained")
    ax = fig.subplots()
    names = list(costs)
    v = [costs[n] for n in names]
    bars = ax.bar(names, v, color=[COLORS.get(n, "tab:gray") for n in names])
    for b, val in zip(bars, v, strict=True):
        ax.annotate(
            f"{val:.4g}",
            (b.get_x() + b.get_width() / 2, val),
            ha="center",
            va="bottom",
            fontsize=9,
            xytext=(0, 2),
            textcoords="offset points",
        )
    ax.set_ylabel(f"transient cost γ = ‖F_s‖²₂ (H2){unit}")
    ax.set_ylim(0, max(v) * 1.15)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    return fig


def robustness_figure(result, *, title: str = "") -> Figure:
    """Histograms of a :class:`~patterngen.RobustnessResult`: the transient cost (admissible
    samples, nominal marked; omitted when none is admissible), the steady-state pattern
    error, the pattern-mode drift and the pattern's growth (+) / decay (−) rate."""
    cost = np.array([s.cost for s in result.samples], dtype=float)
    err = np.array([s.pattern_error for s in result.samples], dtype=float)
    drift = np.array([s.mode_drift for s in result.samples], dtype=float)
    rate = np.array([s.pattern_rate for s in result.samples], dtype=float)
    panels = [
        (err, "steady-state pattern error (relative)", result.nominal_pattern_error, True),
        (drift, "pattern-mode drift max|λ − eig Λ| [1/s]", None, True),
        (rate, "pattern growth (+) / decay (−) rate [1/s]", 0.0, False),
    ]
    if np.isfinite(cost).any():
        panels.insert(
            0, (cost, "transient cost γ (admissible samples)", result.nominal_cost, False)
        )
    fig = Figure(figsize=(3.6 * len(panels), 3.6), layout="constrained")
    axes = fig.subplots(1, len(panels))
    for ax, (data, label, nominal, log) in zip(axes, panels, strict=True):
        d = data[np.isfinite(data)]
        bins = 25
        if log and d.size and (d > 0).all() and d.max() / d.min() > 50:
            bins = np.geomspace(d.min(), d.max(), 25)
            ax.set_xscale("log")
        ax.hist(d, bins=bins, color="tab:blue", alpha=0.8)
        if nominal is not None and np.isfinite(nominal):
            ax.axvline(nominal, color="k", ls="--", lw=1, label=f"nominal plant ({nominal:.2g})")
            ax.legend(fontsize=8)
        ax.set_xlabel(label, fontsize=9)
        ax.set_ylabel("samples")
        ax.grid(alpha=0.3)
    note = "" if np.isfinite(cost).any() else " — γ undefined: no sample admissible (Def. 1)"
    fig.suptitle((title or result.headline()) + note, fontsize=10)
    return fig


def response_figure(
    t: np.ndarray,
    groups: Sequence[tuple],
    *,
    impulses: Sequence[float] = (),
    title: str = "",
    xlabel: str = "time t [s]",
    max_legend: int = 10,
) -> Figure:
    """Groups of signals against time, one panel per group, steady states dashed.

    Parameters
    ----------
    t : (T,) ndarray
    groups : sequence of ``(ylabel, values, labels, segments)``
        ``values`` of shape ``(T, k)`` with ``k`` signal ``labels``, drawn in one panel
        in distinct colours; ``segments`` is a sequence of ``(t_seg, values_seg)`` (the
        predicted steady state (11) of each impulse, until the next), drawn dashed in the
        signal's colour.
    impulses : sequence of float
        Impulse times, marked by dotted vertical lines.
    title, xlabel : str
    max_legend : int
        Legend entries per panel (further signals are drawn but not listed).

    Examples
    --------
    >>> t = np.linspace(0, 1, 11)
    >>> fig = response_figure(t, [("y", np.c_[t], ["y[0]"], [(t, np.c_[0 * t])])])
    >>> len(fig.axes)
    1
    """
    fig = Figure(figsize=(8.5, 2.3 * len(groups) + 1.0), layout="constrained")
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    cycle = [f"C{k}" for k in range(10)]
    for ax, (ylabel, values, labels, segments) in zip(axes, groups, strict=True):
        values = np.asarray(values).reshape(len(t), -1)
        for j in range(values.shape[1]):
            color = cycle[j % len(cycle)]
            ax.plot(
                t, values[:, j], color=color, lw=1.3, label=labels[j] if j < max_legend else None
            )
            for ts, vals in segments:
                vals = np.asarray(vals).reshape(len(ts), -1)
                ax.plot(ts, vals[:, j], color=color, lw=1.0, ls="--", alpha=0.9)
        if any(len(ts) for ts, _ in segments):
            ax.plot([], [], color="0.2", lw=1.0, ls="--", label="steady state (11)")
        if len(impulses) and ax is axes[0]:
            ax.plot([], [], color="0.5", lw=0.8, ls=":", label="impulse")
        mark_impulses(ax, impulses)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right", ncols=min(4, values.shape[1] + 1))
    axes[-1].set_xlabel(xlabel)
    axes[-1].set_xlim(t[0], t[-1])
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def simulation_figure(sim, plant, *, title: str = "") -> Figure:
    """The outputs and inputs of a linear simulation, with the steady state (11) dashed.

    Panels: the pattern output p (when the plant has ``Cp``), the measured output y and
    the control input u of ``sim`` (a :class:`~patterngen.simulate.Simulation` of
    ``plant``); the predicted steady state of every segment (``sim.targets``, from
    :func:`~patterngen.simulate.simulate_linear` with ``pattern=``) until the next
    impulse, dashed; impulse times dotted. This is the ``response.png`` of ``patterngen
    simulate``.
    """
    t = sim.t
    ends = [seg.t_k for seg in sim.targets[1:]] + [np.inf] * bool(sim.targets)
    segs: dict[str, list] = {"p": [], "y": [], "u": []}
    for seg, end in zip(sim.targets, ends, strict=True):
        keep = seg.t < end
        ts, xs = seg.t[keep], seg.x[keep]
        us = None if seg.u is None else seg.u[keep]
        segs["y"].append((ts, xs @ plant.C2.T))  # y = C2 x between impulses (w = 0)
        if us is not None:
            segs["u"].append((ts, us))
            if plant.Cp is not None:
                segs["p"].append((ts, xs @ plant.Cp.T + us @ plant.Dp.T))  # p = Cp x + Dp u
    groups = []
    if sim.p is not None:
        groups.append(("pattern output p", sim.p, _names("p", sim.p), segs["p"]))
    groups.append(("measured output y", sim.y, _names("y", sim.y), segs["y"]))
    groups.append(("control input u", sim.u, _names("u", sim.u), segs["u"]))
    impulses = [tk for tk, _ in sim.impulses]
    return response_figure(t, groups, impulses=impulses, title=title)


def _names(prefix: str, values: np.ndarray) -> list[str]:
    return [f"{prefix}[{i}]" for i in range(np.asarray(values).shape[1])]
