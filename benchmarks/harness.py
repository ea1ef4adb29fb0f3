"""Timing harness: interleaved pairs, ratio statistics, machine description."""

from __future__ import annotations

import gc
import os
import platform
import statistics
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy
from threadpoolctl import threadpool_info


@dataclass
class Pair:
    """Two timings measured alternately; ``ratio`` = a / b per repetition."""

    a: list[float]
    b: list[float]

    @property
    def ratios(self) -> list[float]:
        return [x / y for x, y in zip(self.a, self.b, strict=True)]

    @property
    def ratio(self) -> float:
        return statistics.median(self.ratios)

    @property
    def spread(self) -> tuple[float, float]:
        r = self.ratios
        return min(r), max(r)

    def cell(self) -> str:
        lo, hi = self.spread
        return f"{self.ratio:.3f} [{lo:.3f}, {hi:.3f}]" if len(self.a) > 1 else f"{self.ratio:.3f}"


def timed(f: Callable[[], object]) -> float:
    gc.collect()
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def paired(fa: Callable[[], object], fb: Callable[[], object], reps: int) -> Pair:
    """Alternate a, b (order flipped every repetition, to cancel drift of a noisy machine)."""
    a, b = [], []
    for i in range(reps):
        if i % 2 == 0:
            a.append(timed(fa))
            b.append(timed(fb))
        else:
            b.append(timed(fb))
            a.append(timed(fa))
    return Pair(a, b)


def peak_bytes(f: Callable[[], object]) -> int:
    """Peak traced allocation of ``f`` (numpy reports its buffers to tracemalloc)."""
    gc.collect()
    tracemalloc.start()
    try:
        f()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def machine() -> str:
    """A short description of this machine and the numerical stack."""
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    blas = ", ".join(sorted({f"{d['internal_api']} {d.get('version')}" for d in threadpool_info()}))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"{platform.node()}: {cpu}, {os.cpu_count()} logical cores, Python "
        f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"BLAS: {blas}; load average at start {load:.2f}"
    )


def fit_exponent(ns, ts) -> float:
    """Least-squares slope of log t against log n."""
    x, y = np.log(np.asarray(ns, float)), np.log(np.asarray(ts, float))
    return float(np.polyfit(x, y, 1)[0])
