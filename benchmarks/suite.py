"""The benchmarks. Each returns (rows, markdown table); ratios are measured in one run."""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_limits

import patterngen as pg
from patterngen.linalg import backends as cb
from patterngen.linalg import care
from patterngen.linalg.riccati import choose_backend
from patterngen.systems.chain import oscillator_chain

from .harness import fit_exponent, paired, peak_bytes, timed
from .naive import naive_design

REPS = {50: 7, 100: 7, 200: 5, 400: 3, 800: 2, 1600: 1}


def chain(n: int):
    """The scalable test system at state dimension n (r = 4, n_u = n_y = n/10)."""
    return oscillator_chain(n // 2, stride=5)


def regular_chain(n: int):
    """The chain with non-identity weights and both cross terms (a regular plant).

    D1 → D1·diag(0.5 … 2) and C1 += D1·K_c (so D1ᵀD1 ≠ I, D1ᵀC1 ≠ 0); measurement noise of
    intensity 0.01 … 1 per sensor with B1 += L_c D2 (D2D2ᵀ ≠ I, B1D2ᵀ ≠ 0); seeded.
    """
    plant, pattern = chain(n)
    rng = np.random.default_rng(n)
    nu, ny = plant.n_u, plant.n_y
    Su = np.diag(rng.uniform(0.5, 2.0, nu))
    Sy = np.diag(rng.uniform(0.1, 1.0, ny))
    Kc = 0.1 * rng.standard_normal((nu, plant.n))
    Lc = 0.1 * rng.standard_normal((plant.n, ny))
    regular = pg.GeneralizedPlant(
        A=plant.A,
        B1=plant.B1 + Lc @ Sy @ plant.D2,
        B2=plant.B2,
        C1=plant.C1 + plant.D1 @ Kc,
        D1=plant.D1 @ Su,
        C2=plant.C2,
        D2=Sy @ plant.D2,
        Cp=plant.Cp,
        Dp=plant.Dp,
    )
    return regular, pattern


def _two_cares(plant, backend):
    """The design's two Riccati equations (47), one after the other, as the design poses
    them (normalized signals, cross terms when present)."""
    from patterngen.problem.normalize import regular_form

    f = regular_form(plant)
    p = f.plant
    S_c, S_f = f.cross_terms
    care(p.A, p.B2, p.C1.T @ p.C1, None, S_c, backend=backend)
    care(p.A.T, p.C2.T, p.B1 @ p.B1.T, None, S_f, backend=backend)


def _two_raw(plant, backend):
    A, B1, B2, C1, C2 = plant.A, plant.B1, plant.B2, plant.C1, plant.C2
    cb.solve(backend, A, B2, C1.T @ C1)
    cb.solve(backend, A.T, C2.T, B1 @ B1.T)


def design_vs_riccati(ns, system=chain):
    """design(...) against the two Riccati solves it performs, same back end."""
    rows = []
    for n in ns:
        plant, pattern = system(n)
        backend = choose_backend(n)
        pg.design(plant, pattern)  # warm-up (imports, caches)
        with threadpool_limits(1):
            pair = paired(
                lambda: pg.design(plant, pattern, riccati_backend=backend),
                lambda: _two_cares(plant, backend),
                REPS.get(n, 1),
            )
            raw = timed(lambda: _two_raw(plant, backend))
            peak = peak_bytes(lambda: pg.design(plant, pattern, riccati_backend=backend))
        rows.append(
            dict(
                n=n,
                backend=backend,
                t_design=np.median(pair.a),
                t_cares=np.median(pair.b),
                t_raw=raw,
                ratio=pair.ratio,
                spread=pair.spread,
                cell=pair.cell(),
                raw_ratio=np.median(pair.a) / raw,
                peak=peak,
                peak_per_n2=peak / n**2,
            )
        )
    lines = [
        "| n | back end | design [s] | 2 × care() [s] | design / 2 care() (median [min, max]) "
        "| 2 × raw solve [s] | design / raw | peak memory | bytes / n² |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['backend']} | {r['t_design']:.3f} | {r['t_cares']:.3f} | "
            f"{r['cell']} | {r['t_raw']:.3f} | {r['raw_ratio']:.3f} | "
            f"{r['peak'] / 2**20:.1f} MiB | {r['peak_per_n2']:.0f} |"
        )
    return rows, "\n".join(lines)


def fast_vs_scipy(ns):
    """The same design with the automatic (fast) back end and with scipy's CARE."""
    rows = []
    for n in ns:
        plant, pattern = chain(n)
        fast = choose_backend(n)
        with threadpool_limits(1):
            pair = paired(
                lambda: pg.design(plant, pattern, riccati_backend=fast),
                lambda: pg.design(plant, pattern, riccati_backend="scipy"),
                max(1, REPS.get(n, 1) - 1),
            )
        a = pg.design(plant, pattern, riccati_backend=fast)
        b = pg.design(plant, pattern, riccati_backend="scipy")
        rows.append(
            dict(
                n=n,
                backend=fast,
                t_fast=np.median(pair.a),
                t_scipy=np.median(pair.b),
                speedup=1 / pair.ratio,
                cell=pair.cell(),
                cost_rel=abs(a.cost - b.cost) / b.cost,
            )
        )
    lines = [
        "| n | fast back end | design, fast [s] | design, scipy [s] | speed-up | "
        "fast / scipy (median [min, max]) | cost agreement |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['backend']} | {r['t_fast']:.3f} | {r['t_scipy']:.3f} | "
            f"{r['speedup']:.1f}× | {r['cell']} | {r['cost_rel']:.1e} |"
        )
    return rows, "\n".join(lines)


def versus_h2syn(ns):
    """(X, U) = (0, 0) design (the standard H2 controller) against python-control's h2syn."""
    try:
        import control
        import slycot  # noqa: F401
    except ImportError:
        return [], "_skipped: slycot is not installed (python-control's h2syn needs it)_"
    rows = []
    for n in ns:
        plant, _ = chain(n)
        pattern = pg.TargetPattern([[0.0]])
        X, U = np.zeros((plant.n, 1)), np.zeros((plant.n_u, 1))
        P = plant.to_statespace()
        with threadpool_limits(1):
            pair = paired(
                lambda: pg.design(plant, pattern, X=X, U=U),
                lambda: control.h2syn(P, plant.n_y, plant.n_u),
                REPS.get(n, 1),
            )
        ours = pg.design(plant, pattern, X=X, U=U).cost
        K = control.h2syn(P, plant.n_y, plant.n_u)
        cl = P.lft(K)
        stable = bool(np.all(np.linalg.eigvals(cl.A).real < 0))
        theirs = float(control.norm(cl, 2) ** 2) if stable else float("inf")
        rows.append(
            dict(
                n=n,
                t_ours=np.median(pair.a),
                t_h2syn=np.median(pair.b),
                cell=pair.cell(),
                stable=stable,
                cost_rel=abs(ours - theirs) / ours if stable else float("inf"),
            )
        )
    lines = [
        "| n | patterngen [s] | h2syn [s] | ours / h2syn (median [min, max]) | "
        "h2syn closed loop stable | cost agreement |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['t_ours']:.3f} | {r['t_h2syn']:.3f} | {r['cell']} | "
            f"{r['stable']} | {r['cost_rel']:.1e} |"
        )
    return rows, "\n".join(lines)


def versus_naive(ns):
    """The library's design against the naive Kronecker/KKT route (benchmarks/naive.py).

    Two pairs per size: the design with scipy's CARE (the naive route's own solver, so the
    ratio isolates everything but the CAREs) and the design as a user gets it (``auto``).
    """
    rows = []
    for n in ns:
        plant, pattern = chain(n)
        res = pg.design(plant, pattern)
        reps = max(1, REPS.get(n, 1) - 1)

        def naive():
            return naive_design(plant, pattern, res.X, res.U)

        with threadpool_limits(1):
            same = paired(lambda: pg.design(plant, pattern, riccati_backend="scipy"), naive, reps)
            auto = paired(lambda: pg.design(plant, pattern), naive, reps)
        cost, _, _, kkt = naive()
        rows.append(
            dict(
                n=n,
                t_ours=np.median(same.a),
                t_auto=np.median(auto.a),
                t_naive=np.median(same.b + auto.b),
                cell=same.cell(),
                cell_auto=auto.cell(),
                kkt_mib=kkt / 2**20,
                cost_rel=abs(cost - res.cost) / res.cost,
            )
        )
    lines = [
        "| n | naive [s] | patterngen, scipy CARE [s] | ours (scipy) / naive | "
        f"patterngen, auto ({choose_backend(ns[-1])}) [s] | ours (auto) / naive | "
        "naive KKT matrix | cost agreement |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['t_naive']:.3f} | {r['t_ours']:.3f} | {r['cell']} | "
            f"{r['t_auto']:.3f} | {r['cell_auto']} | {r['kkt_mib']:.0f} MiB | "
            f"{r['cost_rel']:.1e} |"
        )
    return rows, "\n".join(lines)


def backends_by_size(ns, scipy_max=800):
    """One verified care() per back end and size: the evidence for ``AUTO_SCIPY_BELOW``."""
    rows = []
    for n in ns:
        plant, _ = chain(n)
        A, B2, C1 = plant.A, plant.B2, plant.C1
        row = {"n": n}
        with threadpool_limits(1):
            for backend in cb.available():
                if backend == "scipy" and n > scipy_max:
                    continue
                reps = 3 if n <= 200 else 1
                ts = [
                    timed(lambda backend=backend: care(A, B2, C1.T @ C1, backend=backend))
                    for _ in range(reps)
                ]
                row[backend] = float(np.median(ts))
        row["auto"] = choose_backend(n)
        rows.append(row)
    names = cb.available()
    lines = [
        "| n | " + " | ".join(f"{b} [s]" for b in names) + " | fastest | auto picks |",
        "|---|" + "---|" * (len(names) + 2),
    ]
    for r in rows:
        got = {b: r[b] for b in names if b in r}
        lines.append(
            f"| {r['n']} | "
            + " | ".join(f"{r[b]:.3f}" if b in r else "—" for b in names)
            + f" | {min(got, key=got.get)} | {r['auto']} |"
        )
    return rows, "\n".join(lines)


def threading(n: int = 400, reps: int = 3):
    """Each back end with BLAS limited to 1 thread against 2 threads (the raw solver)."""
    plant, _ = chain(n)
    A, B2, C1 = plant.A, plant.B2, plant.C1
    rows = []
    for backend in cb.available():

        def run(k, backend=backend):
            with threadpool_limits(k):
                cb._solve(backend, A, B2, C1.T @ C1, None, None)

        pair = paired(lambda run=run: run(1), lambda run=run: run(2), reps)
        rows.append(
            dict(backend=backend, t1=np.median(pair.a), t2=np.median(pair.b), cell=pair.cell())
        )
    lines = [
        f"n = {n}, one CARE, raw back end",
        "",
        "| back end | 1 thread [s] | 2 threads [s] | 1 / 2 threads (median [min, max]) |",
        "|---|---|---|---|",
    ]
    lines += [f"| {r['backend']} | {r['t1']:.3f} | {r['t2']:.3f} | {r['cell']} |" for r in rows]
    return rows, "\n".join(lines)


def exponents(design_rows, scipy_rows):
    """Fitted log–log exponents over n ≥ 200."""
    out = {}
    big = [r for r in design_rows if r["n"] >= 200]
    if len(big) >= 2:
        out["design (auto back end)"] = fit_exponent(
            [r["n"] for r in big], [r["t_design"] for r in big]
        )
        out["2 × care() (auto back end)"] = fit_exponent(
            [r["n"] for r in big], [r["t_cares"] for r in big]
        )
    big = [r for r in scipy_rows if r["n"] >= 200]
    if len(big) >= 2:
        out["design (scipy back end)"] = fit_exponent(
            [r["n"] for r in big], [r["t_scipy"] for r in big]
        )
    return out
