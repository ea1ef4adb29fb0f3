"""``make soak`` (``python -m benchmarks.soak [--count N] [--seed S]``): random problems.

Each problem is drawn as a user might write one: n = 2 … 12, n_u, n_y = 1 … 3, every
pattern kind of tests/conftest (oscillations, constants, Jordan ramps, mixtures, double
oscillations), normalized plants and regular plants with weights and cross terms, the
pattern's spectrum planted into A in a third of the draws (spec(A) ∩ spec(Λ) ≠ ∅), and in
a tenth a mode of A made nearly uncontrollable from u (its row of B2 in the modal basis
scaled by δ = 10^-1 … 10^-4; ``--hard`` takes δ = 10^-4 … 10^-6, where an unstable such
mode makes ‖𝒫‖ ~ 1e13 and double precision cannot resolve the Riccati equation — the
design then refuses, naming the residual); (X, U) a random point of the regulator
solution set.

Every returned cost is checked against ``transient_cost`` of the returned controller, and
where they differ by more than 1e-5 of the cost, against a second design with scipy's
Riccati solver (the reference). Outcomes:

* ``right``: returned without a warning; the evaluation agrees to 1e-5 of the cost;
* ``warned``: returned with a ConditioningWarning, and the extended-precision γ*
  (tests/precise.py) shows the cost really uncertain (error > 1e-8 of it), within the
  stated accuracy;
* ``false warning``: warned, although the cost is right to 1e-8 of γ*;
* ``flagged``: warned, and the reference does not converge either (not judged);
* ``refused: <Error>``: an exception, by class and the start of its message;
* ``wrong``: returned without a warning, and both the evaluation and the reference
  contradict it by more than 1e-5 of the cost; or warned with a stated accuracy that
  does not cover the error against γ*;
* ``unresolved``: returned without a warning, the evaluation disagrees by > 1e-5 but the
  reference agrees (the evaluator's own accuracy, ``rounding_bound``, is reported).

The counts are printed and written into benchmarks/RESULTS.md between soak markers.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from threadpoolctl import threadpool_limits

import patterngen as pg
from patterngen.design.accuracy import cost_floor

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import precise
from conftest import PATTERN_KINDS, random_lam, random_plant, random_regular_plant

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- soak: begin -->", "<!-- soak: end -->"
TOL = 1e-5
RIGHT_TO = 1e-8  # "the cost is right": the line between a warning and a false one (issue 17)


def draw(seed: int, hard: bool = False):
    """One random problem ``(plant, pattern, X, U, tags)``."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 13))
    nu, ny = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    kind = PATTERN_KINDS[int(rng.integers(len(PATTERN_KINDS)))]
    Lam = random_lam(rng, kind)
    share = rng.random() < 1 / 3
    regular = rng.random() < 1 / 2
    make = random_regular_plant if regular else random_plant
    plant = make(rng, n, nu, ny, share=Lam if share else None)
    tags = [kind, "shared" if share else "", "regular" if regular else "normalized"]
    w, V = sla.eig(plant.A)
    k = int(rng.integers(n))
    simple = np.min(np.abs(np.delete(w, k) - w[k]), initial=np.inf) > 1e-6 * (1 + abs(w[k]))
    if rng.random() < 0.1 and simple and np.linalg.cond(V) < 1e8:  # one mode nearly
        # uncontrollable from u (a simple eigenvalue: the modal split of a Jordan block
        # is not defined, and weakening "it" makes the whole block uncontrollable)
        left = np.linalg.inv(V)[k]  # left eigenvector of mode k
        delta = 10.0 ** -(rng.uniform(4, 6) if hard else rng.uniform(1, 4))
        part = np.outer(V[:, k], left @ plant.B2)  # B2's component along mode k
        part = 2 * part.real if abs(w[k].imag) > 0 else part.real  # with its conjugate
        B2 = plant.B2 - (1 - delta) * part  # ℓ_k B2 → δ ℓ_k B2
        kw = {m: getattr(plant, m) for m in ("A", "B1", "C1", "D1", "C2", "D2")}
        plant = pg.GeneralizedPlant(**kw, B2=B2)
        tags.append("weakly controllable")
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U, ",".join(t for t in tags if t)


def one(seed: int, hard: bool = False) -> tuple[str, str]:
    """``(outcome, detail)`` for the problem of ``seed``."""
    try:
        plant, pattern, X, U, tags = draw(seed, hard)
    except pg.PatterngenError as e:
        return "skipped: generator", f"{type(e).__name__}: {e}"[:120]
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = pg.design(plant, pattern, X=X, U=U)
    except pg.PatterngenError as e:
        return f"refused: {type(e).__name__}", f"{seed} {tags}: {str(e)[:100]}"
    flagged = any(issubclass(w.category, pg.errors.ConditioningWarning) for w in caught)
    if flagged:
        return judge_warning(res, seed, tags)
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    scale = max(abs(res.cost), cost_floor(res.details.get("cost_h2")))
    if tc.cost is not None and abs(tc.cost - res.cost) <= TOL * scale:
        return "right", ""
    try:
        ref = pg.design(plant, pattern, X=X, U=U, riccati_backend="scipy").cost
    except pg.PatterngenError:
        ref = np.nan
    if abs(ref - res.cost) <= TOL * scale:
        rb = tc.admissibility.rounding_bound
        return "unresolved", f"{seed} {tags}: tc {tc.cost} vs {res.cost} (tc bound {rb:.1e})"
    return "wrong", f"{seed} {tags}: cost {res.cost!r}, tc {tc.cost!r}, scipy {ref!r}"


def judge_warning(res, seed: int, tags: str) -> tuple[str, str]:
    """A warned design against the extended-precision γ* (tests/precise.py): ``warned``
    when its cost really is uncertain (true error above ``RIGHT_TO``), ``false warning``
    when it is right to that, ``wrong`` when the stated accuracy does not cover the error,
    ``flagged`` when the reference does not converge either (or this platform has no
    extended precision)."""
    detail = f"{seed} {tags}"
    if not precise.AVAILABLE:
        return "flagged", detail
    try:
        ref, _ = precise.gamma_star(res.plant, res.pattern, res.X, res.U)
    except (precise.ReferenceError, np.linalg.LinAlgError, ValueError):
        return "flagged", detail
    scale = max(abs(ref), cost_floor(res.details.get("cost_h2")))
    true = abs(res.cost - ref) / scale
    detail += f": true error {true:.1e}, stated {res.accuracy:.1e}"
    return warning_verdict(true, res.accuracy, "wrong"), detail


def warning_verdict(true: float, accuracy: float, uncovered: str) -> str:
    """A warned design with true relative error ``true``: ``uncovered`` when the stated
    accuracy is below it, else ``warned`` or — right to ``RIGHT_TO`` — ``false warning``."""
    if true > accuracy:
        return uncovered
    return "false warning" if true <= RIGHT_TO else "warned"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.soak", description=__doc__)
    ap.add_argument("--count", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=20261215)
    ap.add_argument("--results", type=Path, default=HERE / "RESULTS.md")
    ap.add_argument("--hard", action="store_true", help="δ = 1e-4 … 1e-6 (see the docstring)")
    args = ap.parse_args(argv)
    seeds = np.random.default_rng(args.seed).integers(0, 2**31 - 1, args.count)
    counts: collections.Counter = collections.Counter()
    examples: dict[str, list[str]] = collections.defaultdict(list)
    start = time.perf_counter()
    with threadpool_limits(1):
        for k, seed in enumerate(seeds):
            outcome, detail = one(int(seed), args.hard)
            counts[outcome] += 1
            if detail and len(examples[outcome]) < 5:
                examples[outcome].append(detail)
            if (k + 1) % 500 == 0:
                print(f"[{time.perf_counter() - start:6.0f} s] {k + 1}: {dict(counts)}", flush=True)
    seconds = time.perf_counter() - start
    text = report(counts, examples, args, seconds)
    print(text)
    write(args.results, text)
    return 0 if counts["wrong"] == 0 else 1


def report(counts, examples, args, seconds) -> str:
    total = sum(counts.values())
    lines = [
        "## Soak: random problems, every returned cost checked independently",
        "",
        f"`make soak` (`python -m benchmarks.soak --count {args.count} --seed {args.seed}`), "
        f"{seconds:.0f} s; see benchmarks/soak.py for the draws and the outcomes.",
        "",
        "| outcome | count | share |",
        "|---|---|---|",
    ]
    for outcome, c in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])):
        lines.append(f"| {outcome} | {c} | {100 * c / total:.2f} % |")
    for outcome, ex in sorted(examples.items()):
        if outcome != "right":
            lines += ["", f"{outcome}, e.g.:", ""] + [f"* `{e}`" for e in ex]
    return "\n".join(lines)


def write(path: Path, text: str, begin: str = BEGIN, end: str = END) -> None:
    """Put ``text`` between the markers ``begin``/``end`` of RESULTS.md (appended when absent)."""
    old = path.read_text() if path.exists() else ""
    block = f"{begin}\n{text}\n{end}"
    if begin in old and end in old:
        new = old[: old.index(begin)] + block + old[old.index(end) + len(end) :]
    else:
        new = old.rstrip() + "\n\n" + block + "\n"
    path.write_text(new)


if __name__ == "__main__":
    sys.exit(main())
