"""Simulation of a discrete closed loop (a plant and controller with dt > 0) under impulses.

The loop ``x_cl(k+1) = A_cl x_cl(k) + B_cl w(k)`` (from
:func:`patterngen.analysis.closed_loop`) is iterated at the samples; an impulse
``(t_k, w_o)`` is the sample ``w(k) = w_o`` at ``t_k = k·dt`` (a Kronecker delta), zero
elsewhere. Samples are taken *before* w(k) acts on the state, and ``u(k)``, ``y(k)``
include their direct parts ``D_K D2 w(k)``, ``D2 w(k)`` (finite numbers, unlike the
continuous impulses). After an impulse at sample k_j the loop converges to
``x(k) → X Λ^{k − k_j} ρ_o`` with ``ρ_o = Y_cl x_cl(k_j) + Λ⁻¹ Y_cl B_cl w_o``
(:mod:`patterngen.timebase`).
"""

from __future__ import annotations

import numpy as np

from .._arrays import frozen
from .._inputs import GRID_RTOL, impulse_list, initial_state, time_grid
from ..analysis import closed_loop
from ..errors import SimulationError
from .result import Simulation
from .steady import closed_loop_eigenvectors, predict_steady_state_discrete

__all__ = ["simulate_discrete"]


def simulate_discrete(
    plant, controller, t, *, impulses=(), x0=None, controller_state0=None, pattern=None,
    X=None, eigenvectors=None,
) -> Simulation:  # fmt: skip
    """Simulate a discrete ``plant`` with a discrete ``controller``; see :func:`simulate_linear`.

    ``t`` must be a uniform grid whose step is the plant's ``dt`` (any step when dt is
    True); every impulse time must be one of its samples. ``method == "discrete"``.

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.simulate import simulate_linear
    >>> pd, patd = pg.c2d(*pg.examples.double_integrator()[:2], 0.1)
    >>> res = pg.design(pd, patd)
    >>> sim = simulate_linear(pd, res.controller, np.arange(0, 300) * 0.1,
    ...                       impulses=[(0.0, [1.0, 0.0])], pattern=patd, X=res.X)
    >>> bool(np.allclose(sim.target.rho_o, res.rho_o([1.0, 0.0])))
    True
    >>> bool(abs(sim.x[-1, 0] - sim.target.x[-1, 0]) < 1e-6)
    True
    """
    cl = closed_loop(plant, controller)
    t, step = time_grid(t)
    if plant.dt is not True and abs(step - plant.dt) > GRID_RTOL * plant.dt:
        raise SimulationError(
            f"a discrete loop is simulated at its samples: the grid step {step:g} should be "
            f"the plant's dt = {plant.dt:g} (e.g. np.arange(N) * dt)"
        )
    imps = impulse_list(impulses, plant.n_w, t)
    n, N = plant.n, cl.A.shape[0]
    W = np.zeros((t.size, plant.n_w))
    for tk, w in imps:
        k = int(np.argmin(np.abs(t - tk)))
        if abs(t[k] - tk) > GRID_RTOL * step:
            raise SimulationError(
                f"an impulse at t = {tk:g} is not a sample of the discrete loop (dt = {step:g})"
            )
        W[k] += w
    z = np.concatenate(
        [initial_state(x0, n, "x0"), initial_state(controller_state0, N - n, "controller_state0")]
    )
    Z = np.empty((t.size, N))
    for k in range(t.size):
        Z[k] = z
        z = cl.A @ z + cl.B @ W[k]  # x_cl(k+1) = A_cl x_cl(k) + B_cl w(k)
    targets = ()
    if pattern is not None:
        Xcl, Ycl = closed_loop_eigenvectors(plant, pattern, controller, X, eigenvectors, cl.A)
        starts = [0, *sorted({int(np.argmin(np.abs(t - tk))) for tk, _ in imps} - {0})]
        targets = tuple(
            predict_steady_state_discrete(
                pattern.Lam,
                Xcl[:n],
                Ycl @ Z[k] + np.linalg.solve(pattern.Lam, Ycl @ cl.B @ W[k]),  # ρ_o
                t[k:],
                t_k=float(t[k]),
            )
            for k in starts
        )
    return Simulation(
        t=frozen(t),
        x=frozen(Z[:, :n]),
        x_K=frozen(Z[:, n:]),
        u=frozen(Z @ cl.Cu.T + W @ cl.Du.T),
        y=frozen(Z @ cl.Cy.T + W @ cl.Dy.T),
        impulses=imps,
        targets=targets,
        method="discrete",
        message=f"discrete loop, {t.size} samples, {len(imps)} impulse(s)",
    )
