"""Linear closed-loop simulation against python-control's ``forced_response``.

Same closed loop (the oscillator chain with its Theorem 2 controller), same uniform time
grid, same impulse (as the initial state B_cl w_o); BLAS pinned to one thread.
"""

from __future__ import annotations

import control
import numpy as np
from threadpoolctl import threadpool_limits

import patterngen as pg
from patterngen.simulate import simulate_linear
from patterngen.systems.chain import oscillator_chain

from .harness import paired


def table(sizes=(20, 100, 200), steps=(2001, 20001)):
    rows = []
    for n in sizes:
        plant, pattern = oscillator_chain(n // 2)
        res = pg.design(plant, pattern)
        cl = pg.closed_loop(plant, res.controller)
        sys_cl = control.ss(
            cl.A, np.zeros((cl.A.shape[0], 1)), np.eye(cl.A.shape[0]), np.zeros((cl.A.shape[0], 1))
        )
        w0 = np.zeros(plant.n_w)
        w0[0] = 1.0
        for m in steps:
            t = np.linspace(0.0, 50.0, m)
            x0 = cl.B @ w0

            def ours(t=t):
                return simulate_linear(plant, res.controller, t, impulses=[(0.0, w0)])

            def theirs(t=t, x0=x0):
                return control.forced_response(sys_cl, T=t, X0=x0, U=0.0)

            with threadpool_limits(1):
                pair = paired(ours, theirs, 3)
            a = ours().x
            b = np.asarray(theirs().states).T[:, : plant.n]
            rows.append(
                dict(
                    n=plant.n,
                    steps=m,
                    t_ours=np.median(pair.a),
                    t_theirs=np.median(pair.b),
                    cell=pair.cell(),
                    diff=float(np.max(np.abs(a - b)) / np.max(np.abs(b))),
                )
            )
    lines = [
        "| n (plant) | samples | simulate_linear [s] | forced_response [s] | "
        "ours / theirs (median [min, max]) | max relative difference |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['n']} | {r['steps']} | {r['t_ours']:.4f} | {r['t_theirs']:.4f} | "
        f"{r['cell']} | {r['diff']:.1e} |"
        for r in rows
    ]
    return rows, "\n".join(lines)
