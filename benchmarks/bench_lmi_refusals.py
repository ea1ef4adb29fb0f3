"""Benchmark: how often the LMI route (Theorem 1) refuses, and how far from optimal it returns.

    python -m benchmarks.bench_lmi_refusals [--per-class 30]

Three classes of seeded random plants, n = 2 … 6, n_u, n_y ∈ {1, 2}, the patterns of
tests/conftest.py (oscillation, constant, Jordan block, the cart–pendulum's mixture, in
turn) and (X, U) a random solution of (9):

* ``normalized``: Assumption 3 holds (the construction of tests/conftest.py's
  ``random_plant``: B1 = [B₀ 0]O_w, D2 = [0 I]O_w, C1 = O_z[C₀; 0], D1 = O_z[0; I]);
* ``regular``: dense random D1 (full column rank, D1ᵀD1 ≠ I, D1ᵀC1 ≠ 0) and D2 (full row
  rank, B1D2ᵀ ≠ 0);
* ``singular``: as ``regular`` with the first column of D1 zeroed (an input z does not
  see), the first row of D2 zeroed (a noise-free measurement), or both, in turn.

For every plant the route is run once (one BLAS thread, ``max_threads=1`` for Clarabel).
A row per class counts the designs returned and the refusals by exception, and gives the
median and largest ``lmi_gap`` of the returned designs, the number that came with a
ConditioningWarning, that were backed off (``lmi_backoff > 0``), that came from Lemma 4
(``lmi_lemma4``) and whose verified cost is below the LMI optimum β (``lmi_bound_ok = 0``:
β is then no lower bound), and the median and largest wall time. Only the public API is used, so
the same script measures any version of the library (``PYTHONPATH=<other>/src``).
``table()`` returns ``(rows, markdown)`` for ``python -m benchmarks``.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from collections import Counter

import numpy as np
import scipy.linalg as sla

import patterngen as pg

CLASSES = ("normalized", "regular", "singular")
KINDS = ("oscillation", "constant", "jordan", "mixture")
PER_CLASS = 30
ONE_THREAD = {"max_threads": 1}
#: Details recorded when the library reports them (NaN for versions that do not).
DETAILS = ("lmi_backoff", "lmi_lemma4", "lmi_bound_ok")


def _lam(rng, kind):
    w = float(rng.uniform(0.3, 3.0))
    osc = np.array([[0.0, w], [-w, 0.0]])
    return {
        "oscillation": osc,
        "constant": np.zeros((1, 1)),
        "jordan": np.array([[0.0, 1.0], [0.0, 0.0]]),
        "mixture": sla.block_diag(osc, [[0.0, 1.0], [0.0, 0.0]]),
    }[kind]


def _orthogonal(rng, k):
    q, r = np.linalg.qr(rng.standard_normal((k, k)))
    return q * np.sign(np.diag(r))


def problem(cls: str, index: int):
    """(plant, pattern, X, U, label) of plant ``index`` of class ``cls`` (seeded)."""
    rng = np.random.default_rng([20240611, CLASSES.index(cls), index])
    n, nu, ny = int(rng.integers(2, 7)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    kind = KINDS[index % len(KINDS)]
    Lam = _lam(rng, kind)
    A = rng.standard_normal((n, n))
    B2, C2 = rng.standard_normal((n, nu)), rng.standard_normal((ny, n))
    if cls == "normalized":
        nwp = nzp = max(1, n // 2)
        Ow, Oz = _orthogonal(rng, nwp + ny), _orthogonal(rng, nzp + nu)
        B1 = np.hstack([rng.standard_normal((n, nwp)), np.zeros((n, ny))]) @ Ow
        D2 = np.hstack([np.zeros((ny, nwp)), np.eye(ny)]) @ Ow
        C1 = Oz @ np.vstack([rng.standard_normal((nzp, n)), np.zeros((nu, n))])
        D1 = Oz @ np.vstack([np.zeros((nzp, nu)), np.eye(nu)])
        which = ""
    else:
        nw, nz = n // 2 + ny, n // 2 + nu
        B1, D2 = rng.standard_normal((n, nw)), rng.standard_normal((ny, nw))
        C1, D1 = rng.standard_normal((nz, n)), rng.standard_normal((nz, nu))
        which = ("D1", "D2", "D1,D2")[index % 3] if cls == "singular" else ""
        if "D1" in which:
            D1[:, 0] = 0.0
        if "D2" in which:
            D2[0, :] = 0.0
    plant = pg.GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2)
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    label = f"n={n} nu={nu} ny={ny} {kind}" + (f" singular {which}" if which else "")
    return plant, pattern, X, U, label


def run_one(cls: str, index: int) -> dict:
    """Design plant ``index`` of ``cls``; the outcome as a dict."""
    plant, pattern, X, U, label = problem(cls, index)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = pg.design(plant, pattern, X=X, U=U, method="lmi", solver_options=ONE_THREAD)
            outcome, gap, note = "returned", float(res.details["lmi_gap"]), ""
            extra = {k: float(res.details.get(k, np.nan)) for k in DETAILS}
        except pg.errors.PatterngenError as e:
            outcome, gap, note = type(e).__name__, float("nan"), str(e)
            extra = dict.fromkeys(DETAILS, np.nan)
    warned = any(issubclass(w.category, pg.errors.ConditioningWarning) for w in caught)
    return {
        "class": cls,
        "index": index,
        "label": label,
        "outcome": outcome,
        "lmi_gap": gap,
        "warned": warned,
        "seconds": time.perf_counter() - t0,
        "note": note,
        **extra,
    }


def run(per_class: int = PER_CLASS, *, verbose: bool = False) -> list[dict]:
    """Every plant of every class; one dict per plant."""
    from threadpoolctl import threadpool_limits

    rows = []
    with threadpool_limits(1):
        for cls in CLASSES:
            for index in range(per_class):
                row = run_one(cls, index)
                rows.append(row)
                if verbose:
                    print(
                        f"{cls:>10} {index:>3} {row['label']:<40} {row['outcome']:<20} "
                        f"gap {row['lmi_gap']:.1e} {'W' if row['warned'] else ' '} "
                        f"{row['seconds']:.2f} s  {row['note'][:90]}",
                        flush=True,
                    )
    return rows


def summarize(rows: list[dict]) -> list[dict]:
    """One summary dict per class (the table's rows)."""
    out = []
    for cls in CLASSES:
        mine = [r for r in rows if r["class"] == cls]
        if not mine:
            continue
        ok = [r for r in mine if r["outcome"] == "returned"]
        gaps = [r["lmi_gap"] for r in ok]
        secs = [r["seconds"] for r in mine]
        out.append(
            {
                "class": cls,
                "plants": len(mine),
                "returned": len(ok),
                "refused": dict(Counter(r["outcome"] for r in mine if r["outcome"] != "returned")),
                "gap_median": statistics.median(gaps) if gaps else float("nan"),
                "gap_max": max(gaps) if gaps else float("nan"),
                "warned": sum(r["warned"] for r in ok),
                "backed_off": _count(ok, "lmi_backoff", lambda v: v > 0),
                "lemma4": _count(ok, "lmi_lemma4", lambda v: v > 0),
                "not_a_bound": _count(ok, "lmi_bound_ok", lambda v: v == 0),
                "s_median": statistics.median(secs),
                "s_max": max(secs),
            }
        )
    return out


def _count(rows, key, test):
    """How many rows pass ``test`` on ``key``; NaN if the library did not report it."""
    values = [r[key] for r in rows if not np.isnan(r[key])]
    return sum(bool(test(v)) for v in values) if values else float("nan")


def table(per_class: int = PER_CLASS):
    """(rows, markdown table) for ``python -m benchmarks``."""
    summary = summarize(run(per_class))
    lines = [
        "| class | plants | returned | refused (by exception) | median lmi_gap | max lmi_gap "
        "| with ConditioningWarning | backed off | Lemma 4 | β not a bound "
        "| median / max time [s] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        refused = ", ".join(f"{k} {v}" for k, v in sorted(s["refused"].items())) or "—"
        lines.append(
            f"| {s['class']} | {s['plants']} | {s['returned']} | {refused} | "
            f"{s['gap_median']:.1e} | {s['gap_max']:.1e} | {s['warned']} | "
            f"{_n(s['backed_off'])} | {_n(s['lemma4'])} | {_n(s['not_a_bound'])} | "
            f"{s['s_median']:.2f} / {s['s_max']:.2f} |"
        )
    return summary, "\n".join(lines)


def _n(value) -> str:
    return "—" if isinstance(value, float) and np.isnan(value) else str(value)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-class", type=int, default=PER_CLASS)
    args = parser.parse_args(argv)
    print(f"# patterngen {pg.__version__} from {pg.__file__}")
    rows = run(args.per_class, verbose=True)
    print()
    print(_markdown(summarize(rows)))


def _markdown(summary):
    lines = []
    for s in summary:
        lines.append(
            f"{s['class']:>10}: {s['returned']}/{s['plants']} returned, refused {s['refused']}, "
            f"lmi_gap median {s['gap_median']:.1e} max {s['gap_max']:.1e}, "
            f"{s['warned']} warned, backed off {_n(s['backed_off'])}, Lemma 4 "
            f"{_n(s['lemma4'])}, β not a bound {_n(s['not_a_bound'])}, "
            f"time median {s['s_median']:.2f} s max {s['s_max']:.2f} s"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
