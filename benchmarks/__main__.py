"""``python -m benchmarks [--quick] [--max-n N]``: run the suite, write RESULTS.md and a plot."""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

from . import bench_care_pair, suite
from .harness import machine

HERE = Path(__file__).resolve().parent


def _optional(module: str, func: str, *args):
    """Run a benchmark that lives with another feature, if that feature is installed."""
    try:
        mod = importlib.import_module(module)
    except ImportError as e:
        return [], f"_skipped: {module} not available ({e})_"
    return getattr(mod, func)(*args)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    ap.add_argument("--quick", action="store_true", help="sizes up to 400 only (a few minutes)")
    ap.add_argument("--max-n", type=int, default=1600, help="largest state dimension")
    ap.add_argument("--out", type=Path, default=HERE, help="directory for RESULTS.md")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    top = min(args.max_n, 400 if args.quick else 1600)
    ns = [n for n in (50, 100, 200, 400, 800, 1600) if n <= top]
    started = time.time()
    sections = []

    def step(title, fn, *a):
        print(f"[{time.time() - started:6.0f} s] {title} ...", file=sys.stderr, flush=True)
        rows, table = fn(*a)
        sections.append((title, table))
        print(table, flush=True)
        return rows

    head = machine()
    print(head, file=sys.stderr)
    step("Riccati back ends, one verified CARE (the choice of `auto`)", suite.backends_by_size, ns)
    d_rows = step("Design against its two Riccati solves", suite.design_vs_riccati, ns)
    step(
        "A regular plant (weights D1ᵀD1 ≠ I, D2D2ᵀ ≠ I, both cross terms) against its two "
        "Riccati solves",
        suite.design_vs_riccati,
        [n for n in ns if 200 <= n <= 800],
        suite.regular_chain,
    )
    step(
        "The two Riccati solves concurrently: the helper's data transfer",
        bench_care_pair.transfer,
        [n for n in ns if n >= 100],
    )
    step(
        "The two Riccati solves concurrently: the crossover (care_pair alone)",
        bench_care_pair.crossover,
        [10, 20, 30, 40, 60, 80, 100, 150, 200],
    )
    step(
        "The two Riccati solves concurrently: design against its two CAREs in one process",
        bench_care_pair.design,
        [n for n in ns if n >= 100],
    )
    s_rows = step(
        "Fast Riccati back end against scipy's CARE (whole design)",
        suite.fast_vs_scipy,
        [n for n in ns if n <= min(top, 800)],
    )
    step(
        "Standard H2 ((X, U) = (0, 0)) against python-control's h2syn",
        suite.versus_h2syn,
        [n for n in ns if n <= 400],
    )
    step("Against the naive Kronecker/KKT route", suite.versus_naive, [n for n in ns if n <= 800])
    step("BLAS threads: 1 against 2", suite.threading, 400 if top >= 400 else top)
    step(
        "Riccati route against the LMI route (n ≤ 40, until it takes over a minute)",
        lambda: _optional("benchmarks.bench_lmi", "table", 40 if not args.quick else 12),
    )
    step("LMI refusals and gaps", lambda: _optional("benchmarks.bench_lmi_refusals", "table"))
    step(
        "Problem 1 (xu='optimal') against the min-norm (X, U) and a 64-start reference",
        lambda: _optional("benchmarks.bench_problem1", "table", 40 if not args.quick else 10),
    )
    step(
        "Linear closed-loop simulation against python-control's forced_response",
        lambda: _optional("benchmarks.bench_sim", "table"),
    )
    step(
        "Rings of identical agents through the block DFT against the dense route",
        lambda: _optional(
            "benchmarks.bench_circulant",
            "table",
            tuple(
                N
                for N in (1_000, 10_000, 100_000, 1_000_000)
                if N <= (10_000 if args.quick else 10**6)
            ),
        ),
    )
    exps = suite.exponents(d_rows, s_rows)
    plot = _plot(d_rows, s_rows, exps, args.out)
    elapsed = time.time() - started
    _write(args.out / "RESULTS.md", head, sections, exps, plot, elapsed, args)
    print(f"wrote {args.out / 'RESULTS.md'} ({elapsed:.0f} s)", file=sys.stderr)
    return 0


def _plot(d_rows, s_rows, exps, out: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    if d_rows:
        n = [r["n"] for r in d_rows]
        ax.loglog(n, [r["t_design"] for r in d_rows], "o-", label="design (auto back end)")
        ax.loglog(n, [r["t_cares"] for r in d_rows], "s--", label="its two care() calls")
    if s_rows:
        ax.loglog(
            [r["n"] for r in s_rows],
            [r["t_scipy"] for r in s_rows],
            "^-",
            label="design with scipy's CARE",
        )
    for name, p in exps.items():
        ax.plot([], [], " ", label=f"slope {p:.2f}: {name}")
    ax.set_xlabel("state dimension n (r = 4, $n_u = n_y = n/10$)")
    ax.set_ylabel("wall time [s], 1 BLAS thread")
    ax.set_title("patterngen Theorem 2 design: scaling on the oscillator chain")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / "scaling.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path.name


def _write(path: Path, head, sections, exps, plot, elapsed, args):
    lines = [
        "# patterngen benchmark results",
        "",
        "Generated by `python -m benchmarks"
        + (" --quick" if args.quick else "")
        + f"` in {elapsed:.0f} s. Do not edit by hand.",
        "",
        f"Machine: {head}.",
        "",
        "Method: every ratio is measured side by side in one process, the two sides "
        "alternating (order flipped every repetition); the table gives the median ratio "
        "and, in brackets, the smallest and largest per-repetition ratio — the suite's "
        "own noise estimate. BLAS is pinned to one thread with threadpoolctl except in "
        "the threading table. Test system: `patterngen.systems.chain.oscillator_chain`"
        " (n = 2N masses, every 5th actuated and measured, r = 4: a travelling wave at "
        "ω = 0.7 plus a drift; A shares the double eigenvalue 0 with Λ).",
        "",
    ]
    for title, table in sections:
        lines += [f"## {title}", "", table, ""]
    if exps:
        lines += ["## Fitted scaling exponents (n ≥ 200)", ""]
        lines += [f"* {k}: t ∝ n^{v:.2f}" for k, v in exps.items()]
        lines += ["", f"![scaling]({plot})", ""]
    soak = _soak_block(path)  # `make soak` writes its own section; keep it
    path.write_text("\n".join(lines) + (f"\n{soak}\n" if soak else ""))


def _soak_block(path: Path) -> str:
    from .soak import BEGIN, END

    old = path.read_text() if path.exists() else ""
    if BEGIN in old and END in old:
        return old[old.index(BEGIN) : old.index(END) + len(END)]
    return ""


if __name__ == "__main__":
    sys.exit(main())
