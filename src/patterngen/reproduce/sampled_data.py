"""Sampled-data cart–pendulum: the discrete optimum against discretized continuous designs.

The plant (51) with the parameters (53) is sampled by :func:`patterngen.c2d` (ZOH, cost
scalings, ``Λ_d = e^{ΛT}``) at T = 5 … 200 ms, and three controllers run on it:

* ``"discrete"`` — the discrete Theorem 2 (:mod:`patterngen.design.theorem2`) for the
  sampled problem, with (X, U) recomputed in discrete time (:func:`sampled_regulator_solution`);
* ``"zoh"``, ``"tustin"`` — the continuous optimal controller (48) for the same Table I
  category, discretized by python-control's ``c2d`` (zero-order hold, bilinear).

For each loop: whether it is admissible for the sampled pattern
(:func:`patterngen.check_admissible`), the pattern frequency error ``|arg λ̂/T − ω|/ω`` of
its oscillation modes and the largest growth/decay rate ``|ln|λ̂||/T`` [1/s] of its r
pattern modes (both zero when admissible), and its transient cost. A loop that is not
admissible has no cost (5); we report the H2 norm² of its part without its own pattern
modes (``"own-mode cost"``: the closed-loop eigenvalues matched to eig(Λ_d) split off as
Λ's are in (4)), which is what the designer sees as transient, and ∞ when another mode is
not inside the unit circle (an unstable loop).

(X, U) in discrete time (why not the continuous X): the Table I (X, U) do not solve
``X Λ_d = A_d X + B2d U`` (a held input cannot follow ``U e^{Λt}``). (9) separates along the
blocks of Λ = diag(Λ₁, Λ₂). The rigid-body block needs no input (U₂ = 0), so its X₂ solves
the discrete equation exactly (``e^{AT}X₂ = X₂e^{Λ₂T}``); the oscillation block is recomputed
from the same Π for the output p = θ, ``Π₁ = [c_o, 0]`` (θ's amplitude and phase in
Table I), and x_c then oscillates with the sampled plant's own ratio to θ, which tends to
−ℓ_o as T → 0.

``python -m patterngen.reproduce.sampled_data docs/sampled_data`` writes
``sampled_data.png`` and ``sampled_data.md`` (the table) there.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg as sla

from ..analysis import check_admissible, closed_loop, transient_cost
from ..design import design
from ..problem.discretize import c2d
from ..problem.pattern import TargetPattern
from ..problem.plant import GeneralizedPlant
from ..problem.regulator import solve_regulator
from ..systems import cart_pendulum as cp

__all__ = [
    "PERIODS",
    "Comparison",
    "Loop",
    "comparison",
    "figure",
    "loop_report",
    "markdown_table",
    "sampled_problem",
    "sampled_regulator_solution",
    "write_docs",
]

#: The sampling periods of the comparison [s].
PERIODS = (0.005, 0.01, 0.02, 0.05, 0.1, 0.2)
#: The Table I category compared (oscillation about a free offset, the pattern of Sec. V-C).
CATEGORY = "v"
PAPER = cp.CartPendulum()
CONTROLLERS = ("discrete", "zoh", "tustin")


def sampled_regulator_solution(c, T: float, p: cp.CartPendulum = PAPER):
    """(X_d, U_d) solving the discrete (9) for the Table I category ``c`` (module docstring)."""
    X, U = cp.regulator_solution(c, p)
    plant_d, pattern_d = c2d(cp.linear_plant(p), cp.pattern(p), T)
    X_d, U_d = X.copy(), U.copy()  # rigid-body block (columns 3, 4): exact, U₂ = 0
    co = X[0, 0]
    if co != 0:  # oscillation block from p = θ, Π₁ = [c_o, 0]
        theta = GeneralizedPlant(*plant_d.matrices, Cp=[[1.0, 0.0, 0.0, 0.0]], dt=T)
        osc = TargetPattern(pattern_d.Lam[:2, :2], [[co, 0.0]], dt=T)
        sol = solve_regulator(theta, osc)
        X_d[:, :2], U_d[:, :2] = sol.X, sol.U
    return X_d, U_d


def sampled_problem(c, T: float, p: cp.CartPendulum = PAPER):
    """(plant_d, pattern_d, X_d, U_d): the sampled cart–pendulum for Table I category ``c``."""
    plant_d, pattern_d = c2d(cp.linear_plant(p), cp.pattern(p), T)
    return (plant_d, pattern_d, *sampled_regulator_solution(c, T, p))


@dataclass(frozen=True)
class Loop:
    """One sampled loop of the comparison.

    Attributes
    ----------
    admissible : bool
        Definition 1 for the sampled pattern (check_admissible).
    cost : float
        The transient cost if admissible, else the own-mode cost (module docstring).
    frequency_error : float
        ``max |arg λ̂/T − ω| / ω`` over the loop's oscillation modes λ̂ (the closed-loop
        eigenvalues matched to those of Λ_d).
    rate : float
        ``max |ln|λ̂|| / T`` over its r pattern modes [1/s]: how fast the "pattern" decays
        or grows.
    """

    admissible: bool
    cost: float
    frequency_error: float
    rate: float


@dataclass(frozen=True)
class Comparison:
    """The comparison table: ``loops[name][i]`` is the loop of ``name`` at ``periods[i]``.

    ``continuous_cost`` is the continuous optimum γ* (Theorem 2) of the same category.
    """

    category: str
    periods: tuple[float, ...]
    continuous_cost: float
    loops: dict


def loop_report(plant_d, pattern_d, controller, X, omega: float) -> Loop:
    """Admissibility, frequency error, pattern-mode rate and (own-mode) cost of one loop.

    The loop's pattern modes λ̂ are the closed-loop eigenvalues matched one to one to the
    eigenvalues of Λ_d (nearest first); the cost is ``inf`` when another mode is not inside
    the unit circle (the loop is unstable).
    """
    from scipy.optimize import linear_sum_assignment

    T = float(plant_d.dt)
    report = check_admissible(plant_d, pattern_d, controller, X=X)
    cl = closed_loop(plant_d, controller)
    eigs = np.linalg.eigvals(cl.A)
    target = pattern_d.eigenvalues()
    rows, cols = linear_sum_assignment(np.abs(eigs[:, None] - target[None, :]))
    lam = eigs[rows]  # λ̂, matched to eig(Λ_d)
    osc = lam[np.abs(target[cols].imag) > 1e-12]
    ferr = float(np.max(np.abs(np.abs(np.angle(osc)) / T - omega)) / omega) if osc.size else 0.0
    rate = float(np.max(np.abs(np.log(np.abs(lam)))) / T)
    rest = np.delete(eigs, rows)
    if report.admissible:
        cost = float(transient_cost(plant_d, pattern_d, controller, X=X).cost)
    elif rest.size and np.max(np.abs(rest)) >= 1.0:
        cost = float("inf")  # a transient mode on or outside the unit circle
    else:
        cost = _own_mode_cost(cl, lam)
    return Loop(bool(report.admissible), cost, ferr, rate)


def _own_mode_cost(cl, lam) -> float:
    """H2 norm² of the loop without the modes ``lam`` (ordered Schur + Sylvester, discrete)."""
    r = lam.size
    tol = 1e-6 * max(1.0, float(np.max(np.abs(lam))))

    def chosen(re, im):
        return bool(np.min(np.abs(complex(re, im) - lam)) <= tol)

    S, Q, sdim = sla.schur(cl.A, output="real", sort=chosen)
    if sdim != r:
        return float("nan")
    S11, S12, S22 = S[:r, :r], S[:r, r:], S[r:, r:]
    Zs = sla.solve_sylvester(S11, -S22, -S12)
    b, c = Q.T @ cl.B, cl.C @ Q
    Bs, Cs = b[r:], c[:, :r] @ Zs + c[:, r:]
    W = sla.solve_discrete_lyapunov(S22, Bs @ Bs.T)
    return float(np.trace(Cs @ W @ Cs.T) + np.sum(cl.D * cl.D))


def comparison(periods=PERIODS, c: str = CATEGORY, p: cp.CartPendulum = PAPER) -> Comparison:
    """The three controllers on the sampled cart–pendulum at every period (module docstring)."""
    import control

    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    X, U = cp.regulator_solution(c, p)
    cont = design(plant, pattern, X=X, U=U)
    loops: dict[str, list[Loop]] = {k: [] for k in CONTROLLERS}
    for T in periods:
        plant_d, pattern_d, X_d, U_d = sampled_problem(c, T, p)
        res = design(plant_d, pattern_d, X=X_d, U=U_d, verify="full")
        loops["discrete"].append(loop_report(plant_d, pattern_d, res.controller, X_d, p.omega))
        for method in ("zoh", "tustin"):
            K = control.c2d(cont.controller, T, method=method)
            loops[method].append(loop_report(plant_d, pattern_d, K, X_d, p.omega))
    return Comparison(c, tuple(periods), float(cont.cost), {k: tuple(v) for k, v in loops.items()})


def markdown_table(cmp: Comparison) -> str:
    """The comparison as a markdown table (costs in 10⁶, as in Fig. 3; ∞: unstable loop)."""
    head = (
        "| T [ms] | discrete optimum γ* | rel. to continuous γ* "
        "| ZOH of (48): cost | adm. | freq. error | pattern rate [1/s] "
        "| Tustin of (48): cost | adm. | freq. error | pattern rate [1/s] |\n"
        "|---:|---:|---:|---:|:---:|---:|---:|---:|:---:|---:|---:|"
    )
    rows = []
    for i, T in enumerate(cmp.periods):
        d, z, t = (cmp.loops[k][i] for k in CONTROLLERS)
        rel = (d.cost - cmp.continuous_cost) / cmp.continuous_cost
        cells = [f"{T * 1e3:g}", _fmt(d.cost), f"{rel:+.1e}"]
        for lp in (z, t):
            adm = "yes" if lp.admissible else "no"
            cells += [_fmt(lp.cost), adm, f"{lp.frequency_error:.1e}", f"{lp.rate:.2g}"]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join([head, *rows])


def _fmt(cost: float) -> str:
    return f"{cost / 1e6:.4f}" if np.isfinite(cost) else "∞ (unstable)"


def figure(cmp: Comparison):
    """Cost, pattern-frequency error and pattern-mode rate against T (a Figure)."""
    from matplotlib.figure import Figure

    T = np.array(cmp.periods) * 1e3
    fig = Figure(figsize=(13.0, 4.0), dpi=110, layout="constrained")
    ax1, ax2, ax3 = fig.subplots(1, 3)
    style = {
        "discrete": dict(color="C0", marker="o", label="discrete Theorem 2 (optimal)"),
        "zoh": dict(color="C1", marker="s", ls="--", label="(48) discretized, ZOH"),
        "tustin": dict(color="C2", marker="^", ls=":", label="(48) discretized, Tustin"),
    }
    finite = [lp.cost for k in CONTROLLERS for lp in cmp.loops[k] if np.isfinite(lp.cost)]
    top = 1.08 * max(finite) / 1e6  # where an unstable loop (cost ∞) is marked
    for j, k in enumerate(CONTROLLERS):
        loops = cmp.loops[k]
        ax1.plot(T, [lp.cost / 1e6 for lp in loops], **style[k])
        if k != "discrete":
            ax2.loglog(T, [lp.frequency_error for lp in loops], **style[k])
            ax3.loglog(T, [lp.rate for lp in loops], **style[k])
        unstable = [t for t, lp in zip(T, loops, strict=True) if not np.isfinite(lp.cost)]
        if unstable:
            ax1.plot(unstable, [top * (1 + 0.03 * j)] * len(unstable), ls="none", marker="x",
                     ms=8, color=style[k]["color"])  # fmt: skip
    ax1.axhline(cmp.continuous_cost / 1e6, color="k", lw=0.8, label="continuous optimum γ*")
    ax1.set_xscale("log")
    ax1.set_title(f"Table I ({cmp.category}): transient cost (× at top: unstable)", fontsize=10)
    ax1.set_ylabel("cost [10⁶] (own-mode cost if not admissible)")
    ax1.legend(fontsize=8)
    ax2.set_title("pattern frequency error |ω̂ − ω|/ω (optimum: 0)", fontsize=10)
    ax3.set_title("pattern modes' |ln|λ̂||/T [1/s] (optimum: 0)", fontsize=10)
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    for ax in (ax1, ax2, ax3):
        ax.set_xlabel("sampling period T [ms]")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xticks(T)  # the periods themselves, as plain numbers
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    return fig


def write_docs(out: str | Path = "docs/sampled_data") -> tuple[Path, Path]:
    """Write ``sampled_data.png`` and ``sampled_data.md`` into ``out``; return their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cmp = comparison()
    png, md = out / "sampled_data.png", out / "sampled_data.md"
    figure(cmp).savefig(png)
    d = cmp.loops["discrete"]
    md.write_text(
        "# Sampled-data cart–pendulum: discrete optimum against discretized (48)\n\n"
        f"Table I category ({cmp.category}), parameters (53); continuous optimum "
        f"γ* = {cmp.continuous_cost / 1e6:.4f}·10⁶. Costs in 10⁶ (discrete cost with the "
        "c2d cost scalings); a loop that is not admissible is given its own-mode cost "
        "(see `patterngen.reproduce.sampled_data`). Every discrete-optimal loop is admissible "
        f"with frequency error ≤ {max(lp.frequency_error for lp in d):.0e} and pattern-mode "
        f"rate ≤ {max(lp.rate for lp in d):.0e} 1/s.\n\n"
        f"![cost and frequency error against T](sampled_data.png)\n\n{markdown_table(cmp)}\n\n"
        "Regenerate with `python -m patterngen.reproduce.sampled_data docs/sampled_data`.\n",
        encoding="utf-8",
    )
    return png, md


if __name__ == "__main__":  # pragma: no cover
    for path in write_docs(sys.argv[1] if len(sys.argv) > 1 else "docs/sampled_data"):
        print(path)
