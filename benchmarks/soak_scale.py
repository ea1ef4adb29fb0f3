"""``make soak`` at scale (``python -m benchmarks.soak_scale [--count N] [--seed S]``).

Plants as a user would write them, n = 20 … 200, continuous time and sampled data: A =
randn/√n shifted by a random σ (some unstable modes), n_u = n_y = n_w = 5–20 % of n, a
*regular, unnormalized* plant (D1 = [0; R_u^{1/2}], D2 = [0, R_y^{1/2}] with
R^{1/2} = I + 0.3·randn, weights on z scaled by 10^U(−1, 2)), every pattern kind of
tests/conftest (oscillations, constants, Jordan ramps, mixtures), and (X, U) as a user has
them: a random U and X from (9), ``X Λ − A X = B2 U`` (no Cp, so nothing is normalized
for the user). Every outcome is judged against an extended-precision reference γ*
(tests/precise.py: Newton/Hewer refinement of the Riccati equations and of the least
squares in ``longdouble``), *not* against the library:

* ``right``: returned without a warning, and |cost − γ*| ≤ accuracy·|cost|;
* ``warned``: returned with a ConditioningWarning and the cost really is uncertain
  (|cost − γ*| > 1e-8 |γ*|);
* ``false warning``: warned, but |cost − γ*| ≤ 1e-8 |γ*|;
* ``refused``: an exception, and the reference does not converge either;
* ``false refusal``: refused although the reference converges — counted against us even
  when double precision could not have resolved the cost (an upper bound);
* ``silent error``: returned with |cost − γ*| > accuracy·|cost| (the stated accuracy does
  not cover the error), warned or not;
* ``no reference``: returned, but the reference did not converge (not judged).

Beside the counts: the stated accuracy over the true error (how pessimistic), median and
worst. The table is written into benchmarks/RESULTS.md between soak-scale markers.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import patterngen as pg

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import precise
from scale_plants import draw

from .harness import machine
from .soak import warning_verdict, write

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- soak-scale: begin -->", "<!-- soak-scale: end -->"


def one(seed: int) -> tuple[str, str, float]:
    """``(outcome, detail, accuracy / true error)`` for the problem of ``seed``."""
    plant, pattern, X, U, tag = draw(seed)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = pg.design(plant, pattern, X=X, U=U)
        error = None
    except pg.PatterngenError as e:
        res, error = None, e
    try:
        ref, _ = precise.gamma_star(plant, pattern, X, U)
    except (precise.ReferenceError, np.linalg.LinAlgError, ValueError) as e:
        ref, why = None, f"{type(e).__name__}: {str(e)[:60]}"
    if res is None:
        if ref is None:
            return "refused", f"{seed} {tag}: {type(error).__name__} (no reference: {why})", np.nan
        msg = f"{seed} {tag}: {type(error).__name__}: {str(error)[:90]} (reference {ref:.6g})"
        return "false refusal", msg, np.nan
    if ref is None:
        return "no reference", f"{seed} {tag}: {why}", np.nan
    true = abs(res.cost - ref) / abs(ref)
    ratio = res.accuracy / max(true, np.finfo(float).eps)
    warned = any(issubclass(w.category, pg.errors.ConditioningWarning) for w in caught)
    detail = f"{seed} {tag}: true error {true:.1e}, stated {res.accuracy:.1e}"
    if warned:
        return warning_verdict(true, res.accuracy, "silent error"), detail, ratio
    return ("silent error" if true > res.accuracy else "right"), detail, ratio


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.soak_scale", description=__doc__)
    ap.add_argument("--count", type=int, default=120)
    ap.add_argument("--seed", type=int, default=20261217)
    ap.add_argument("--results", type=Path, default=HERE / "RESULTS.md")
    args = ap.parse_args(argv)
    if not precise.AVAILABLE:
        print("soak_scale: numpy.longdouble is no more precise than double here; skipped")
        return 0
    seeds = np.random.default_rng(args.seed).integers(0, 2**31 - 1, args.count)
    counts: collections.Counter = collections.Counter()
    examples: dict[str, list[str]] = collections.defaultdict(list)
    ratios: list[float] = []
    start = time.perf_counter()
    with threadpool_limits(1):
        for k, seed in enumerate(seeds):
            outcome, detail, ratio = one(int(seed))
            counts[outcome] += 1
            if np.isfinite(ratio):
                ratios.append(ratio)
            if len(examples[outcome]) < 5:
                examples[outcome].append(detail)
            if (k + 1) % 10 == 0:
                print(f"[{time.perf_counter() - start:6.0f} s] {k + 1}: {dict(counts)}", flush=True)
    text = report(counts, examples, ratios, args, time.perf_counter() - start)
    print(text)
    write(args.results, text, BEGIN, END)
    return 0 if counts["silent error"] == 0 else 1


def report(counts, examples, ratios, args, seconds) -> str:
    total = sum(counts.values())
    lines = [
        "## Soak at scale: n = 20 … 200, judged against an extended-precision reference",
        "",
        f"`python -m benchmarks.soak_scale --count {args.count} --seed {args.seed}` (part of "
        f"`make soak`), {seconds:.0f} s, one BLAS thread; see benchmarks/soak_scale.py.",
        "",
        f"Machine: {machine()}.",
        "",
        "| outcome | count | share |",
        "|---|---|---|",
    ]
    order = ("right", "warned", "false warning", "refused", "false refusal", "silent error")
    for outcome in (*order, *sorted(set(counts) - set(order))):
        c = counts.get(outcome, 0)
        lines.append(f"| {outcome} | {c} | {100 * c / max(total, 1):.1f} % |")
    if ratios:
        r = np.array(ratios)
        lines += [
            "",
            f"Stated accuracy / true error over the {r.size} judged designs: median "
            f"{np.median(r):.3g}, 90th percentile {np.percentile(r, 90):.3g}, worst (largest) "
            f"{r.max():.3g}, smallest {r.min():.3g} (≥ 1: covering; true errors below "
            "eps are counted as eps).",
        ]
    for outcome, ex in sorted(examples.items()):
        lines += ["", f"{outcome}, e.g.:", ""] + [f"* `{e}`" for e in ex]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
