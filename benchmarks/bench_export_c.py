"""``python -m benchmarks.bench_export_c``: the exported C step, timed and checked.

For the oscillator chain (n = 2N states, N/2 forces and sensors, sampled at 50 ms) it
exports the discrete Theorem 2 controller, compiles it (``-O2``, the strict flags) with a
timing driver, and reports side by side in one run: nanoseconds per ``NAME_step`` with
random measurements and with zero measurements (their ratio ≈ 1: the time does not depend
on the data), the flops per step, and numpy's recursion per step for scale (one thread).
Then, over random sampled-data designs (tests/test_export_c.py's generator), the largest
``max|u_C − u_numpy| / max|u|`` on random measurements.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import patterngen as pg
from patterngen.systems.chain import oscillator_chain

TIMER = r"""#include <stdio.h>
#include <time.h>
#include "ctl.h"
int main(void)
{
    static double ys[1024][CTL_NY];
    ctl_state s;
    double u[CTL_NU], acc = 0.0;
    long k, reps = 200000;
    int i, pass;
    unsigned long seed = 12345;
    for (k = 0; k < 1024; ++k)
        for (i = 0; i < CTL_NY; ++i) {
            seed = seed * 6364136223846793005UL + 1442695040888963407UL;
            ys[k][i] = (double)(seed >> 11) / 9007199254740992.0 - 0.5;
        }
    for (pass = 0; pass < 2; ++pass) {
        clock_t t0;
        ctl_init(&s);
        t0 = clock();
        for (k = 0; k < reps; ++k) {
            ctl_step(&s, ys[k & 1023], u);
            acc += u[0];
            if ((k & 1023) == 1023) ctl_init(&s); /* keep the state bounded */
        }
        printf("%.1f ", 1e9 * (double)(clock() - t0) / CLOCKS_PER_SEC / (double)reps);
        for (k = 0; k < 1024; ++k)
            for (i = 0; i < CTL_NY; ++i) ys[k][i] = 0.0;
    }
    printf("%g\n", acc * 0.0);
    return 0;
}
"""


def time_chain(N: int, cc: str) -> dict:
    plant, pattern = oscillator_chain(N, stride=2)
    res = pg.design(*pg.c2d(plant, pattern, 0.05))
    with tempfile.TemporaryDirectory() as tmp:
        out = pg.export_c(res, Path(tmp) / "ctl.c")
        (Path(tmp) / "timer.c").write_text(TIMER)
        flags = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-O2"]
        subprocess.run([cc, *flags, "ctl.c", "timer.c", "-o", "timer"], cwd=tmp, check=True)
        ns_random, ns_zero, _ = subprocess.run(
            ["./timer"], cwd=tmp, capture_output=True, text=True, check=True
        ).stdout.split()
    K = res.controller
    A, B, C, D = (np.asarray(M) for M in (K.A, K.B, K.C, K.D))
    Y = np.random.default_rng(0).standard_normal((2000, B.shape[1]))
    x = np.zeros(A.shape[0])
    t0 = time.perf_counter()
    for y in Y:
        _ = C @ x + D @ y
        x = A @ x + B @ y
    numpy_ns = 1e9 * (time.perf_counter() - t0) / len(Y)
    return {"n": plant.n, "nx": out.sizes["nx"], "flops": sum(out.flops),
            "random": float(ns_random), "zero": float(ns_zero), "numpy": numpy_ns}  # fmt: skip


def main() -> int:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        print("no C compiler: nothing to measure")
        return 0
    with threadpool_limits(1):
        print("| n | NX | flops/step | C ns/step (random y) | C ns/step (y = 0) | ratio |"
              " numpy ns/step | numpy / C |")  # fmt: skip
        print("|---|---|---|---|---|---|---|---|")
        for N in (4, 10, 20, 40):
            r = time_chain(N, cc)
            print(f"| {r['n']} | {r['nx']} | {r['flops']} | {r['random']:.0f} | {r['zero']:.0f} "
                  f"| {r['random'] / r['zero']:.2f} | {r['numpy']:.0f} "
                  f"| {r['numpy'] / r['random']:.1f} |")  # fmt: skip
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from cbuild import compile_driver, recursion, run_driver
    from conftest import PATTERN_KINDS, random_lam, random_plant

    worst, count, overflow = 0.0, 0, 0
    rng = np.random.default_rng(1)
    while count < 50:
        n, nu, ny = int(rng.integers(2, 6)), int(rng.integers(1, 3)), int(rng.integers(1, 4))
        Lam = random_lam(rng, str(rng.choice(PATTERN_KINDS)))
        T = float(rng.uniform(0.02, 0.5))
        try:
            pd, patd = pg.c2d(random_plant(rng, n, nu, ny), pg.TargetPattern(Lam), T)
            sol = pg.solve_regulator(pd, patd)
            X, U = sol.point(rng.standard_normal(sol.dimension))
            res = pg.design(pd, patd, X=X, U=U)
        except pg.PatterngenError:
            continue  # a refused design has nothing to export
        K = res.controller
        Y = rng.standard_normal((200, ny))
        with np.errstate(all="ignore"):
            u = recursion(K.A, K.B, K.C, K.D, Y)
        if not np.all(np.isfinite(u)):
            overflow += 1  # the controller alone is unstable: 200 steps overflow
            continue
        with tempfile.TemporaryDirectory() as tmp:
            pg.export_c(res, Path(tmp) / "ctl.c")
            u_c = run_driver(compile_driver(Path(tmp), "ctl"), Y)
        worst = max(worst, float(np.max(np.abs(u_c - u)) / np.max(np.abs(u))))
        count += 1
    print(f"\n{count} random sampled-data designs, 200 random measurements each, sanitized "
          f"build: max |u_C - u_numpy| / max|u| = {worst:.2e} ({overflow} more skipped: "
          "their controller alone overflows in 200 steps)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
