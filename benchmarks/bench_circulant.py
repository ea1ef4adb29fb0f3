"""Rings of identical agents: design time through the block DFT against N, beside the dense route.

``python -m benchmarks.bench_circulant [--max-n N] [--out DIR]`` prints the table and
writes ``circulant_scaling.png``; the suite (``python -m benchmarks``) includes the table.

System: :func:`patterngen.circulant.mass_spring_ring` (m = 2 states per agent, springs to
both neighbours, force input, noisy position sensor), pattern
``pg.travelling_wave(N, 1.0, wave_number=1)``, the default ``verify="structure"``. BLAS
is pinned to one thread (threadpoolctl). Every ratio t(N) / t(10³) is measured side by
side in this process, the two designs alternating (order flipped every repetition): the
median and, in brackets, the smallest and largest ratio. The peak memory is the largest
traced allocation of one design (numpy reports its buffers to tracemalloc). The dense
route ``pg.design(ring.dense(), wave)`` runs on the same small rings (``DENSE_SIZES``, a size
skipped when n³ predicts more than ``DENSE_BUDGET`` seconds), once each after a warm-up,
beside the circulant design (the best of three), and the two costs are compared.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import patterngen as pg
from patterngen.circulant import mass_spring_ring

from .harness import paired, peak_bytes, timed

HERE = Path(__file__).resolve().parent
#: Ring sizes of the circulant route and of the dense route.
SIZES = (1_000, 10_000, 100_000, 1_000_000)
DENSE_SIZES = (10, 25, 50, 100, 200)
#: Seconds the dense route may take per size (the next size is predicted by n³).
DENSE_BUDGET = 60.0
#: The issue's target: t(10⁵) / t(10³) at most this.
TARGET_RATIO = 150.0


def _problem(N: int):
    return mass_spring_ring(N), pg.travelling_wave(N, 1.0, wave_number=1)


def _design(N: int):
    ring, wave = _problem(N)
    return pg.design(ring, wave)


def table(sizes=SIZES, dense_sizes=DENSE_SIZES, reps: int = 3):
    """``(rows, markdown)``: circulant rows, then dense rows (``route`` says which)."""
    rows = []
    with threadpool_limits(1):
        base = 1_000
        _design(base)  # warm up imports and caches
        for N in sizes:
            k = reps if N <= 100_000 else 1
            pair = paired(lambda N=N: _design(N), lambda: _design(base), k)
            res = _design(N)
            peak = peak_bytes(lambda N=N: _design(N))
            rows.append({
                "route": "circulant", "N": N, "n": 2 * N, "seconds": float(np.median(pair.a)),
                "ratio": pair.cell(), "ratio_median": pair.ratio, "cost": res.cost,
                "accuracy": res.accuracy, "peak_MB": peak / 2**20,
            })  # fmt: skip
        predicted = 0.0
        ring, wave = _problem(dense_sizes[0])
        pg.design(ring.dense(), wave)  # warm up: the first dense design starts a CARE helper
        for N in dense_sizes:
            if predicted > DENSE_BUDGET:
                rows.append({"route": "dense", "N": N, "n": 2 * N, "skipped": predicted})
                continue
            ring, wave = _problem(N)
            dense = ring.dense()
            seconds = timed(lambda dense=dense, wave=wave: pg.design(dense, wave))
            d = pg.design(dense, wave)
            c = pg.design(ring, wave)
            circ = min(timed(lambda ring=ring, wave=wave: pg.design(ring, wave)) for _ in range(3))
            rows.append({
                "route": "dense", "N": N, "n": 2 * N, "seconds": seconds, "circulant": circ,
                "cost_gap": abs(d.cost - c.cost) / d.cost, "accuracy": d.accuracy,
            })  # fmt: skip
            predicted = seconds * (dense_sizes[min(dense_sizes.index(N) + 1, len(dense_sizes) - 1)]
                                   / N) ** 3  # fmt: skip
    return rows, _markdown(rows)


def _markdown(rows) -> str:
    circ = [r for r in rows if r["route"] == "circulant"]
    dense = [r for r in rows if r["route"] == "dense"]
    lines = [
        "Ring of N mass–spring–damper agents (m = 2, n = 2N), travelling wave k = 1; "
        "`pg.design(ring, wave)` through the block DFT, one BLAS thread.",
        "",
        "| N | n | design [s] | t(N) / t(10³) (median [min, max]) | peak memory [MB] | "
        "MB per 10⁴ agents | accuracy |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['N']:,} | {r['n']:,} | {r['seconds']:.3f} | {r['ratio']} | {r['peak_MB']:.1f} | "
        f"{r['peak_MB'] / r['N'] * 1e4:.2f} | {r['accuracy']:.1e} |"
        for r in circ
    ]
    by = {r["N"]: r for r in circ}
    if 100_000 in by:
        ratio = by[100_000]["ratio_median"]
        verdict = "meets" if ratio <= TARGET_RATIO else "misses"
        lines += ["", f"t(10⁵) / t(10³) = {ratio:.1f} ({verdict} the target ≤ {TARGET_RATIO:g})."]
    lines += [
        "",
        "The dense route `pg.design(ring.dense(), wave)` on the same rings (two n × n CAREs):",
        "",
        "| N | n | dense design [s] | circulant design [s] | dense / circulant | "
        "relative cost difference | dense accuracy |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in dense:
        if "skipped" in r:
            lines.append(f"| {r['N']} | {r['n']} | skipped (predicted {r['skipped']:.0f} s) "
                         "| | | | |")  # fmt: skip
            continue
        lines.append(
            f"| {r['N']} | {r['n']} | {r['seconds']:.3f} | {r['circulant']:.4f} | "
            f"{r['seconds'] / r['circulant']:.0f} | {r['cost_gap']:.1e} | {r['accuracy']:.1e} |"
        )
    return "\n".join(lines)


def plot(rows, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    circ = [r for r in rows if r["route"] == "circulant"]
    dense = [r for r in rows if r["route"] == "dense" and "seconds" in r]
    fig = Figure(figsize=(6.4, 4.6), layout="constrained")
    ax = fig.subplots()
    pts = sorted([(r["N"], r["seconds"]) for r in circ] + [(r["N"], r["circulant"]) for r in dense])
    N = np.array([p[0] for p in pts], dtype=float)
    t = np.array([p[1] for p in pts])
    ax.loglog(N, t, "o-", label="circulant route (block DFT)")
    if dense:
        ax.loglog([r["N"] for r in dense], [r["seconds"] for r in dense], "s-",
                  color="tab:red", label="dense route (two n × n CAREs)")  # fmt: skip
        Nd = np.array([r["N"] for r in dense], dtype=float)
        ax.loglog(Nd, dense[-1]["seconds"] * (Nd / Nd[-1]) ** 3, "r:", lw=0.8, label="∝ N³")
    big = N >= 1000
    ax.loglog(N[big], t[-1] * N[big] / N[-1], "k:", lw=0.8, label="∝ N")
    ax.set(xlabel="agents N (m = 2 states each)", ylabel="design time [s], 1 BLAS thread",
           title="Ring of identical agents: Theorem 2 through the block DFT")  # fmt: skip
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    path = out / "circulant_scaling.png"
    fig.savefig(path, dpi=120)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_circulant", description=__doc__)
    ap.add_argument("--max-n", type=int, default=SIZES[-1], help="largest number of agents")
    ap.add_argument("--out", type=Path, default=HERE, help="directory for the figure")
    args = ap.parse_args(argv)
    start = time.time()
    rows, text = table(sizes=tuple(N for N in SIZES if N <= args.max_n))
    print(text)
    print(f"\nwrote {plot(rows, args.out)} ({time.time() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
