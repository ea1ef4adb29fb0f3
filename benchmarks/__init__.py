"""patterngen benchmark suite: ``python -m benchmarks`` (or ``make bench``).

Timings are ratios measured side by side in one process, with BLAS pinned to one thread
(threadpoolctl) unless a benchmark says otherwise; see harness.py.
"""
