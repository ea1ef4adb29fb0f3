"""Problem 1 (``xu="optimal"``) against the min-norm (X, U) and a 64-start reference.

Random regular multi-input plants (tests/conftest's generator, n = 3 … 7, n_u = 2 … 3,
every pattern kind, Π on one output): the cost ratio min-norm / optimal, whether the
default search (≥ 16 starts, more until two interior end points agree, ≤ 64) reaches the
best of 64 plain random-start L-BFGS runs, the starts it used, and its wall time.

``python -m benchmarks.bench_problem1`` prints the table.
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import scipy.optimize as so
from threadpoolctl import threadpool_limits

import patterngen as pg
from patterngen.design.problem1 import gamma_star
from patterngen.design.theorem2.pipeline import prepare

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import random_lam, random_regular_plant

KINDS = ("oscillation", "mixture", "double-oscillation", "constant", "jordan")


def problem(seed):
    rng = np.random.default_rng(1000 + seed)
    n, nu, ny = int(rng.integers(3, 8)), int(rng.integers(2, 4)), int(rng.integers(1, 3))
    Lam = random_lam(rng, KINDS[seed % 5])
    plant = random_regular_plant(rng, n, nu, ny, Cp_rows=1, share=Lam if seed % 3 == 0 else None)
    return plant, pg.TargetPattern(Lam, rng.standard_normal((1, Lam.shape[0])))


def reference(plant, pattern, starts=64):
    """The best of ``starts`` L-BFGS runs from random points (radii 0.1 … 100 × scale)."""
    setup = prepare(plant, pattern)
    sol = pg.solve_regulator(plant, pattern, K=setup.pair.K)
    if sol.dimension == 0:
        return gamma_star(setup, sol.X, sol.U)[0]
    scale = max(1.0, float(np.sqrt(np.sum(sol.X**2) + np.sum(sol.U**2))))

    def f(theta):
        X, U = sol.point(theta)
        v, GX, GU = gamma_star(setup, X, U)
        return v, np.tensordot(sol.X_basis, GX, 2) + np.tensordot(sol.U_basis, GU, 2)

    rng = np.random.default_rng(7)
    best = np.inf
    for _ in range(starts):
        d = rng.standard_normal(sol.dimension)
        theta0 = scale * 10 ** rng.uniform(-1, 2) * d / np.linalg.norm(d)
        best = min(best, so.minimize(f, theta0, jac=True, method="L-BFGS-B").fun)
    return best


def table(count=40):
    rows = []
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
        for seed in range(count):
            plant, pattern = problem(seed)
            t = time.perf_counter()
            res = pg.design(plant, pattern, xu="optimal")
            seconds = time.perf_counter() - t
            ref = reference(plant, pattern)
            rows.append(
                dict(
                    ratio=res.xu.cost_min_norm / res.cost,
                    vs_ref=(res.cost - ref) / abs(ref),
                    starts=len(res.xu.starts),
                    seconds=seconds,
                    unbounded=res.xu.unbounded,
                )
            )
    ratios = [r["ratio"] for r in rows]
    worse = [r for r in rows if r["vs_ref"] > 1e-8]
    lines = [
        "| plants | min-norm / optimal cost: median [min, max] | worse than the 64-start "
        "reference by > 1e-8 | starts used: median [max] | seconds: median [max] | "
        "infimum at ‖X‖ → ∞ |",
        "|---|---|---|---|---|---|",
        f"| {len(rows)} | {statistics.median(ratios):.3g} [{min(ratios):.3g}, {max(ratios):.3g}]"
        f" | {len(worse)} | {statistics.median(r['starts'] for r in rows):.0f} "
        f"[{max(r['starts'] for r in rows)}] | {statistics.median(r['seconds'] for r in rows):.2f}"
        f" [{max(r['seconds'] for r in rows):.2f}] | {sum(r['unbounded'] for r in rows)} |",
    ]
    return rows, "\n".join(lines)


if __name__ == "__main__":
    print(table(int(sys.argv[1]) if len(sys.argv) > 1 else 40)[1])
