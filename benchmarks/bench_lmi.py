"""Benchmark: the LMI route (Theorem 1) against the Riccati route (Theorem 2).

    python benchmarks/bench_lmi.py [--max-n 40] [--seed 0]

For each n in SIZES (stopping after the first size whose LMI design takes over a minute)
one random plant satisfying Assumption 3 is designed by both routes, side by side in the
same process, a few times; we print the median wall time of each route, the median of the
per-run ratios, and the relative agreement of the two verified costs. BLAS runs on one
thread (threadpoolctl) and so does Clarabel (``max_threads=1``), so the ratio compares
algorithms, not thread counts.

The plants: a normal A (a random rotation of 2 × 2 blocks a ± bi, one unstable pair with
a = 0.5, the other a in [−2, −0.2], b in [0.5, 3]), n_u = n_y = 2, B1 and C1 of full rank
n, D1, D2 as Assumption 3 requires, and the oscillation pattern Λ = [[0, 1], [−1, 0]] with
(X, U) a random solution of (9). With A = G/√n (G standard normal) instead, the H2 cost
grew from 1e2 (n = 4) to 1e14 (n = 24) and Clarabel failed at n = 24: the benchmark would
measure conditioning, not size. ``run(max_n)`` returns the rows as dicts.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import scipy.linalg as sla

import patterngen as pg

SIZES = (4, 8, 12, 16, 24, 32, 40)
#: Stop after the first size whose LMI design takes longer than this [s].
LMI_TIME_LIMIT = 60.0
#: Repeat each size while the total time stays under this budget [s] (at least once).
REPEAT_BUDGET = 20.0
MAX_REPEATS = 5
#: Clarabel's own (faer) threads are not governed by threadpoolctl.
ONE_THREAD = {"max_threads": 1}


def random_problem(n: int, seed: int):
    """(plant, pattern, X, U) as described in the module docstring."""
    rng = np.random.default_rng([seed, n])
    nu = ny = 2
    blocks = []  # a normal A = Oa blockdiag(...) Oaᵀ: one unstable pair, the rest stable
    for k in range(n // 2):
        a = 0.5 if k == 0 else -rng.uniform(0.2, 2.0)
        b = rng.uniform(0.5, 3.0)
        blocks.append(np.array([[a, b], [-b, a]]))
    if n % 2:
        blocks.append(np.array([[-rng.uniform(0.2, 2.0)]]))
    Oa = np.linalg.qr(rng.standard_normal((n, n)))[0]
    A = Oa @ sla.block_diag(*blocks) @ Oa.T
    B2 = rng.standard_normal((n, nu))
    C2 = rng.standard_normal((ny, n))
    Ow = np.linalg.qr(rng.standard_normal((n + ny, n + ny)))[0]
    Oz = np.linalg.qr(rng.standard_normal((n + nu, n + nu)))[0]
    B1 = np.hstack([rng.standard_normal((n, n)), np.zeros((n, ny))]) @ Ow
    D2 = np.hstack([np.zeros((ny, n)), np.eye(ny)]) @ Ow
    C1 = Oz @ np.vstack([rng.standard_normal((n, n)), np.zeros((nu, n))])
    D1 = Oz @ np.vstack([np.zeros((n, nu)), np.eye(nu)])
    plant = pg.GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2)
    pattern = pg.TargetPattern([[0.0, 1.0], [-1.0, 0.0]])
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


def bench_size(n: int, seed: int = 0) -> dict:
    """Time both routes on one plant of order n; see the module docstring."""
    plant, pattern, X, U = random_problem(n, seed)
    t_ric, t_lmi, ratios = [], [], []
    started = time.perf_counter()
    while True:
        t0 = time.perf_counter()
        ric = pg.design(plant, pattern, X=X, U=U, method="riccati")
        t1 = time.perf_counter()
        try:
            lmi = pg.design(plant, pattern, X=X, U=U, method="lmi", solver_options=ONE_THREAD)
        except pg.PatterngenError as e:  # reported, not hidden: the row says why
            t2 = time.perf_counter()
            return {
                "n": n,
                "runs": 1,
                "riccati_s": t1 - t0,
                "lmi_s": t2 - t1,
                "ratio": (t2 - t1) / (t1 - t0),
                "cost_riccati": ric.cost,
                "cost_lmi": float("nan"),
                "rel_cost_diff": float("nan"),
                "lmi_gap": float("nan"),
                "lmi_solves": 0,
                "error": f"{type(e).__name__}: {e}",
            }
        t2 = time.perf_counter()
        t_ric.append(t1 - t0)
        t_lmi.append(t2 - t1)
        ratios.append((t2 - t1) / (t1 - t0))
        elapsed = time.perf_counter() - started
        if len(t_lmi) >= MAX_REPEATS or elapsed + (t2 - t0) > REPEAT_BUDGET:
            break
    return {
        "n": n,
        "runs": len(t_lmi),
        "riccati_s": statistics.median(t_ric),
        "lmi_s": statistics.median(t_lmi),
        "ratio": statistics.median(ratios),
        "cost_riccati": ric.cost,
        "cost_lmi": lmi.cost,
        "rel_cost_diff": abs(lmi.cost - ric.cost) / ric.cost,
        "lmi_gap": lmi.details["lmi_gap"],
        "lmi_solves": int(lmi.details["lmi_solves"]),
        "error": "",
    }


def run(max_n: int = max(SIZES), seed: int = 0, *, verbose: bool = False) -> list[dict]:
    """Benchmark every size up to ``max_n``; returns one dict per size (keys as printed)."""
    from threadpoolctl import threadpool_limits

    rows = []
    with threadpool_limits(1):
        for n in (s for s in SIZES if s <= max_n):
            row = bench_size(n, seed)
            rows.append(row)
            if verbose:
                print(_format(row), flush=True)
            if row["lmi_s"] > LMI_TIME_LIMIT:
                if verbose:
                    print(f"# stopped: the LMI took {row['lmi_s']:.0f} s > {LMI_TIME_LIMIT:.0f} s")
                break
    return rows


def singular_problem(n: int, seed: int = 0):
    """:func:`random_problem` made singular: z does not see u₁ (D1's first column is zero)
    and y₁ is measured without noise (D2's first row is zero)."""
    plant, pattern, X, U = random_problem(n, seed)
    D1, D2 = plant.D1.copy(), plant.D2.copy()
    D1[:, 0] = 0.0
    D2[0, :] = 0.0
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "C2")}
    return pg.GeneralizedPlant(**kw, D1=D1, D2=D2), pattern, X, U


def singular_timing(max_n: int = 24, seed: int = 0, *, verbose: bool = False) -> list[dict]:
    """Wall time of the LMI route on :func:`singular_problem` for n in SIZES ≤ max_n (one
    run each, one thread), stopping after the first size over LMI_TIME_LIMIT. The basis
    of ``design.lmi.AUTO_MAX_N``."""
    import warnings

    from threadpoolctl import threadpool_limits

    rows = []
    with threadpool_limits(1):
        for n in (s for s in SIZES if s <= max_n):
            plant, pattern, X, U = singular_problem(n, seed)
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
                try:
                    res = pg.design(
                        plant, pattern, X=X, U=U, method="lmi", solver_options=ONE_THREAD
                    )
                    row = {"n": n, "lmi_gap": res.details["lmi_gap"], "error": ""}
                    row["lmi_solves"] = int(res.details["lmi_solves"])
                except pg.PatterngenError as e:
                    row = {
                        "n": n,
                        "lmi_gap": float("nan"),
                        "lmi_solves": 0,
                        "error": type(e).__name__,
                    }
            row["lmi_s"] = time.perf_counter() - t0
            rows.append(row)
            if verbose:
                print(row, flush=True)
            if row["lmi_s"] > LMI_TIME_LIMIT:
                break
    return rows


def table(max_n: int = max(SIZES)):
    """(rows, markdown table) for ``python -m benchmarks``."""
    rows = run(max_n)
    lines = [
        "| n | runs | Riccati [s] | LMI [s] | LMI / Riccati | cost agreement | lmi_gap | "
        "LMI solves |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r["error"]:
            lines.append(f"| {r['n']} | — | — | — | — | — | — | FAILED: {r['error']} |")
            continue
        lines.append(
            f"| {r['n']} | {r['runs']} | {r['riccati_s']:.4f} | {r['lmi_s']:.3f} | "
            f"{r['ratio']:.0f} | {r['rel_cost_diff']:.1e} | {r['lmi_gap']:.1e} | "
            f"{r['lmi_solves']} |"
        )
    if rows and rows[-1]["lmi_s"] > LMI_TIME_LIMIT:
        lines += [
            "",
            f"Stopped: the LMI route took more than {LMI_TIME_LIMIT:.0f} s at n = {rows[-1]['n']}.",
        ]
    return rows, "\n".join(lines)


HEADER = (
    f"{'n':>3} {'runs':>4} {'riccati [s]':>12} {'lmi [s]':>10} {'lmi/riccati':>12} "
    f"{'|Δcost|/cost':>13} {'lmi_gap':>9} {'solves':>6}"
)


def _format(row: dict) -> str:
    return (
        f"{row['n']:>3} {row['runs']:>4} {row['riccati_s']:>12.4f} {row['lmi_s']:>10.3f} "
        f"{row['ratio']:>12.0f} {row['rel_cost_diff']:>13.1e} {row['lmi_gap']:>9.1e} "
        f"{row['lmi_solves']:>6}" + (f"  FAILED: {row['error']}" if row["error"] else "")
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-n", type=int, default=max(SIZES), help="largest plant order")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--singular", action="store_true", help="time singular plants only")
    args = parser.parse_args(argv)
    if args.singular:
        singular_timing(args.max_n, args.seed, verbose=True)
        return
    import clarabel
    import cvxpy

    print("# patterngen: LMI route (Theorem 1, cvxpy + Clarabel) vs Riccati route (Theorem 2)")
    print(
        f"# patterngen {pg.__version__}, cvxpy {cvxpy.__version__}, clarabel "
        f"{clarabel.__version__}, numpy {np.__version__}"
    )
    print("# BLAS/LAPACK limited to 1 thread (threadpoolctl.threadpool_limits(1)), and")
    print("# Clarabel's own linear algebra too (solver_options={'max_threads': 1});")
    print("# times are medians over 'runs' designs of the same plant, the ratio is the median")
    print("# of per-run ratios measured side by side; costs are the verified costs.")
    print(HEADER)
    run(args.max_n, args.seed, verbose=True)


if __name__ == "__main__":
    main()
