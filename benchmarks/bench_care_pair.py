"""The two Riccati equations of a design solved concurrently (linalg/care_pair.py).

``python -m benchmarks.bench_care_pair [--max-n N] [--reps K]`` prints three tables; the
suite (``python -m benchmarks``) puts them in RESULTS.md.

1. transfer: one round trip of a CareProblem (A, B, Q) to the helper process and back,
   the data cost of the concurrent path (pickle + pipe, both ways);
2. crossover: ``care_pair`` concurrent against sequential on the chain's pair, the
   evidence for ``CONCURRENT_MIN_N``;
3. design: ``pg.design`` (automatic schedule, helper warm) against its two ``care()``
   solves one after the other in one process — the goal of issue 11 (≤ 0.6 at n = 800
   and 1600) — and the first design of a process (helper cold, waited for), the evidence
   for ``COLD_START_MIN_N``.

Every ratio is measured side by side, the two sides alternating; BLAS has one thread in
both processes. The machine has 2 cores shared with other users, so each row gives the
1-minute load average before and after it: at a load above ~1 the second core is busy
elsewhere and no overlap can show.

Measured (2-core Xeon VM, SLICOT, load average 1.2–1.5 from other users; medians
[min, max]; the full tables are in RESULTS.md):

* transfer: 0.67 ms at n = 100, 5.5 ms at 400, 23 ms at 800, 167 ms [90, 195] at 1600
  (82 MiB both ways);
* crossover (care_pair alone, helper warm): 0.84 [0.66, 1.05] at n = 10, 0.65 at 20,
  0.60 at 40, 0.55 at 60, 0.53–0.54 from 100 to 200: CONCURRENT_MIN_N = 20;
* design / 2 care(): 0.71 at n = 100, 0.58 at 200, 0.75 at 400 (noisy: [0.57, 0.76]),
  0.556 [0.555, 0.572] at 800 (CPU ratio 0.552); first design of a process, helper
  cold: 2.2 at 200, 0.80 at 400, 0.68 at 800: COLD_START_MIN_N = 400.
* n = 1600 first measured 4.1: the design's cheap accuracy bound (1.8e-8) was above the
  old threshold 1e-8 for the independent transient_cost, which took 410 s of the 482 s
  (profile). The check now runs only where the bound would warn (accuracy.LOOSE).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import gc
import os
import statistics
import time

from threadpoolctl import threadpool_limits

import patterngen as pg
from patterngen.linalg import worker
from patterngen.linalg.care_pair import CareProblem, care_pair

from .harness import Pair, machine, timed
from .suite import _two_cares, chain


@contextlib.contextmanager
def _forced():
    """PATTERNGEN_CARE_WORKERS=1 for the duration (the design has no option of its own)."""
    old = os.environ.get(worker.ENV)
    os.environ[worker.ENV] = "1"
    try:
        yield
    finally:
        if old is None:
            del os.environ[worker.ENV]
        else:
            os.environ[worker.ENV] = old


def _load() -> str:
    return f"{os.getloadavg()[0]:.2f}"


def _pair_of(n: int) -> tuple[CareProblem, CareProblem]:
    p, _ = chain(n)
    return (
        CareProblem(p.A, p.B2, p.C1.T @ p.C1, name="LQR"),
        CareProblem(p.A.T, p.C2.T, p.B1 @ p.B1.T, name="Kalman"),
    )


def _warm() -> None:
    care_pair(*_pair_of(20), concurrent=True)  # start the helper and wait for it


def transfer(ns, reps: int = 5):
    """Round trip of one CareProblem to the helper and back (nothing solved)."""
    _warm()
    rows = []
    for n in ns:
        first, _ = _pair_of(n)
        ts = [timed(lambda: worker.run((copy.copy, (first,)), (len, ((),)), wait=True))]
        ts += [timed(lambda: worker.run((copy.copy, (first,)), (len, ((),)), wait=True))
               for _ in range(reps - 1)]  # fmt: skip
        mib = 2 * sum(a.nbytes for a in (first.A, first.B, first.Q)) / 2**20
        rows.append(dict(n=n, mib=mib, t=statistics.median(ts), lo=min(ts), hi=max(ts)))
    lines = [
        "| n | data both ways | round trip [ms] (median [min, max]) |",
        "|---|---|---|",
    ]
    lines += [
        f"| {r['n']} | {r['mib']:.1f} MiB | {1e3 * r['t']:.2f} "
        f"[{1e3 * r['lo']:.2f}, {1e3 * r['hi']:.2f}] |"
        for r in rows
    ]
    return rows, "\n".join(lines)


def _interleaved(fa, fb, reps: int):
    """``_run`` of a and b alternately, order flipped every repetition: two lists."""
    a, b = [], []
    for i in range(reps):
        for side in (0, 1) if i % 2 == 0 else (1, 0):
            (a if side == 0 else b).append(_run(fa if side == 0 else fb))
    return a, b


def _pairs(conc, seq) -> tuple[Pair, Pair]:
    """Wall ratio, and the CPU ratio max(CPU here, CPU helper) / CPU sequential."""
    wall = Pair([r[0] for r in conc], [r[0] for r in seq])
    return wall, Pair([max(r[1], r[2]) for r in conc], [r[1] for r in seq])


def crossover(ns, reps: int = 15):
    """care_pair on the chain's pair: concurrent (helper warm) against sequential."""
    _warm()
    rows = []
    for n in ns:
        first, second = _pair_of(n)
        load0 = _load()
        with threadpool_limits(1):
            conc, seq = _interleaved(
                lambda: care_pair(first, second, concurrent=True),
                lambda: care_pair(first, second, concurrent=False),
                reps,
            )
        wall, cpu = _pairs(conc, seq)
        rows.append(dict(n=n, wall=wall, cpu=cpu, load=f"{load0}–{_load()}"))
    lines = [
        "| n | concurrent [ms] | sequential [ms] | concurrent / sequential | "
        "max CPU / CPU sequential | load average |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['n']} | {1e3 * statistics.median(r['wall'].a):.2f} | "
        f"{1e3 * statistics.median(r['wall'].b):.2f} | {r['wall'].cell()} | "
        f"{r['cpu'].cell()} | {r['load']} |"
        for r in rows
    ]
    return rows, "\n".join(lines)


REPS = {100: 7, 200: 5, 400: 3, 800: 3, 1600: 2}


def _helper_cpu() -> float:
    """CPU seconds the helper's main thread has used so far (0 if there is none)."""
    pid = worker.status().pid
    if pid is None:
        return 0.0
    with open(f"/proc/{pid}/schedstat") as fh:  # ns on the CPU (/proc/pid/stat: 10 ms ticks)
        return int(fh.read().split()[0]) * 1e-9


def _run(f) -> tuple[float, float, float]:
    """(wall, CPU here, CPU in the helper) of one call."""
    gc.collect()
    h, c, t = _helper_cpu(), time.process_time(), time.perf_counter()
    f()
    t, c, h = time.perf_counter() - t, time.process_time() - c, _helper_cpu() - h
    return t, c, h


def design(ns, reps: dict[int, int] | None = None, cold_max: int = 800):
    """pg.design (auto schedule) against its two care() solves in one process.

    Besides wall times, each repetition records the CPU time of this process and of the
    helper: ``max(CPU here, CPU helper) / CPU sequential`` is what the wall ratio would be
    with both cores free, a check that does not depend on the other users' load.
    """
    reps = REPS if reps is None else reps
    rows = []
    for n in ns:
        plant, pattern = chain(n)
        k = reps.get(n, 1)
        with threadpool_limits(1):
            cold = None
            if n <= cold_max:  # the first design of a process: the helper starts during it
                cold = Pair([], [])
                for _ in range(max(1, k - 1)):
                    worker.shutdown()
                    with _forced():
                        cold.a.append(timed(lambda: pg.design(plant, pattern)))
                    cold.b.append(timed(lambda: _two_cares(plant, "slicot")))
            _warm()  # the helper running (and waited for)
            load0 = _load()
            conc, seq = _interleaved(
                lambda: pg.design(plant, pattern), lambda: _two_cares(plant, "slicot"), k
            )
        wall, cpu = _pairs(conc, seq)
        med = [statistics.median(x) for x in zip(*conc, strict=True)]
        rows.append(dict(n=n, wall=wall, cpu=cpu, med=med, cold=cold, load=f"{load0}–{_load()}"))
    lines = [
        "| n | 2 × care() [s] | design [s] | design / 2 care() (median [min, max]) | "
        "CPU: design here, helper; 2 × care() [s] | max CPU / CPU 2 × care() | "
        "first design, helper cold / 2 care() | load average |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        w, c, m = r["wall"], r["cpu"], r["med"]
        lines.append(
            f"| {r['n']} | {statistics.median(w.b):.3f} | {statistics.median(w.a):.3f} | "
            f"{w.cell()} | {m[1]:.2f}, {m[2]:.2f}; {statistics.median(c.b):.2f} | "
            f"{c.cell()} | {r['cold'].cell() if r['cold'] else '—'} | {r['load']} |"
        )
    return rows, "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_care_pair")
    ap.add_argument("--max-n", type=int, default=800)
    ap.add_argument("--min-n", type=int, default=100)
    ap.add_argument("--reps", type=int, default=None, help="repetitions of every design row")
    ap.add_argument("--only", choices=("transfer", "crossover", "design"), default=None)
    args = ap.parse_args(argv)
    print(machine())
    ns = [n for n in (100, 200, 400, 800, 1600) if args.min_n <= n <= args.max_n]
    if args.only in (None, "transfer"):
        print(transfer([n for n in (100, 400, 800, 1600) if n <= args.max_n])[1], flush=True)
    if args.only in (None, "crossover"):
        print(crossover([10, 20, 30, 40, 60, 80, 100, 150, 200])[1], flush=True)
    if args.only in (None, "design"):
        reps = None if args.reps is None else dict.fromkeys(ns, args.reps)
        print(design(ns, reps)[1], flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
