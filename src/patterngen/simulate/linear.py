"""Exact simulation of the linear closed loop (1) + LTI controller under impulses.

Between impulses w = 0 and the closed loop ``ẋ_cl = A_cl x_cl`` (``x_cl = col(x, x_K)``,
from :func:`patterngen.analysis.closed_loop`) is propagated exactly on a uniform grid by
``x_cl(t + Δt) = e^{A_cl Δt} x_cl(t)`` with one matrix exponential; an impulse
``w_o δ(t − t_k)`` adds ``B_cl w_o`` to the closed-loop state (``B_cl`` contains
``B_K D2 w_o``, the controller's jump through the measurement). No ODE solver is involved,
so the result is exact up to rounding, at any step size. A discrete plant and controller
(``dt > 0``) are iterated at their samples instead (:mod:`patterngen.simulate.discrete`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg as sla

from .._arrays import frozen
from .._inputs import GRID_RTOL, controller_state_names, impulse_list, initial_state, time_grid
from ..analysis import closed_loop
from ..errors import DimensionError
from ..problem.pattern import TargetPattern
from ..problem.plant import GeneralizedPlant
from .result import Simulation, SteadyState
from .steady import closed_loop_eigenvectors, predict_steady_state

__all__ = ["simulate_linear"]


def simulate_linear(
    plant: GeneralizedPlant,
    controller,
    t,
    *,
    impulses=(),
    x0=None,
    controller_state0=None,
    pattern: TargetPattern | None = None,
    X=None,
    eigenvectors=None,
) -> Simulation:
    """Simulate ``plant`` (1) with an LTI ``controller`` (y to u) under impulses, exactly.

    Parameters
    ----------
    plant : GeneralizedPlant
    controller : control.StateSpace, dict or (A, B, C, D) tuple
        Any LTI controller from y to u with the plant's time base (see
        :func:`patterngen.analysis.controller_arrays`). For a discrete plant the loop is
        iterated at its samples (:func:`~patterngen.simulate.discrete.simulate_discrete`:
        the grid step must be dt, an impulse is one sample w(k) = w_o).
    t : (N,) array_like
        Uniform, increasing sample times (e.g. ``np.linspace(0, 25, 2501)``).
    impulses : sequence of (t_k, w_o)
        Impulses ``w(t) = Σ w_o δ(t − t_k)`` with ``t[0] ≤ t_k ≤ t[-1]``; ``t_k`` need not be
        on the grid. ``w_o`` is in the units of the plant's input w (for the
        cart–pendulum, :func:`~patterngen.systems.cart_pendulum.impulse`). Sensor noise is
        zero between impulses.
    x0, controller_state0 : array_like, optional
        Initial plant and controller states (zeros by default).
    pattern : TargetPattern, optional
        If given, the predicted steady state (11) of every segment is returned in
        ``targets``, from the closed loop's own Λ-eigenstructure (:func:`check_admissible`).
    X : (n, r) array_like, optional
        The state pattern; fixes the normalization of ρ_o (use the design's X). When X
        does not have full column rank (e.g. Table I (ii)), part of ρ_o is invisible in x
        and its normalization is not unique; pass ``eigenvectors`` to fix it.
    eigenvectors : (X_cl, Y_cl), optional
        The closed loop's Λ-eigenvectors (``A_cl X_cl = X_cl Λ``, ``Y_cl A_cl = Λ Y_cl``,
        ``Y_cl X_cl = I``), e.g. :func:`eigenvectors_48`; checked, then used instead of
        :func:`check_admissible` so that ``rho_o`` is in their coordinates.

    Returns
    -------
    Simulation
        ``method == "expm"``.

    Raises
    ------
    DimensionError, NonFiniteError
        Bad shapes or values of the controller, ``x0``, ``controller_state0`` or an impulse.
    SimulationError
        If ``t`` is not a uniform increasing grid or an impulse lies outside it.
    AdmissibilityError
        If ``pattern`` is given and the controller is not admissible (no target exists),
        or ``eigenvectors`` are not Λ-eigenvectors of this closed loop.

    Examples
    --------
    The sliding block of Section II-B comes to rest where the optimal controller chose:

    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> res = pg.design(plant, pattern, X=X, U=U)
    >>> sim = simulate_linear(plant, res.controller, np.linspace(0, 20, 201),
    ...                       impulses=[(0.0, [1.0, 0.0])], pattern=pattern, X=X)
    >>> bool(np.isclose(sim.x[-1, 0], sim.target.x[-1, 0], atol=1e-4))
    True
    >>> bool(np.allclose(sim.target.rho_o, res.rho_o([1.0, 0.0])))
    True
    """
    if not isinstance(plant, GeneralizedPlant):
        raise DimensionError(f"plant should be a GeneralizedPlant, got {type(plant).__name__}")
    if plant.discrete:
        from .discrete import simulate_discrete

        return simulate_discrete(
            plant, controller, t, impulses=impulses, x0=x0, controller_state0=controller_state0,
            pattern=pattern, X=X, eigenvectors=eigenvectors,
        )  # fmt: skip
    cl = closed_loop(plant, controller)
    t, dt = time_grid(t)
    imps = impulse_list(impulses, plant.n_w, t)
    n, N = plant.n, cl.A.shape[0]
    z = np.concatenate(
        [initial_state(x0, n, "x0"), initial_state(controller_state0, N - n, "controller_state0")]
    )
    A, B = cl.A, cl.B
    Phi = sla.expm(A * dt)  # exact discretization: x_cl(t + Δt) = e^{A_cl Δt} x_cl(t)
    snap = GRID_RTOL * dt
    Z = np.empty((t.size, N))
    starts: list[tuple[float, np.ndarray]] = []  # (t_k, x_cl(t_k⁺)) of each segment
    k = 0
    while k < len(imps) and imps[k][0] <= t[0] + snap:
        z = z + B @ imps[k][1]  # an impulse adds B_cl w_o
        k += 1
    starts.append((float(t[0]), z.copy()))
    Z[0] = z
    for i in range(1, t.size):
        tau = t[i - 1]
        while k < len(imps) and imps[k][0] <= t[i] + snap:
            tk = t[i] if imps[k][0] >= t[i] - snap else imps[k][0]
            if tk > tau:
                z = (Phi if (tau == t[i - 1] and tk == t[i]) else sla.expm(A * (tk - tau))) @ z
                tau = tk
            z = z + B @ imps[k][1]
            k += 1
            if starts[-1][0] == tk:
                starts[-1] = (float(tk), z.copy())
            else:
                starts.append((float(tk), z.copy()))
        if tau < t[i]:
            z = (Phi if tau == t[i - 1] else sla.expm(A * (t[i] - tau))) @ z
        Z[i] = z
    if pattern is None and eigenvectors is not None:
        raise DimensionError("eigenvectors need the pattern (for Λ); pass pattern= as well")
    targets = ()
    if pattern is not None:
        Xcl, Ycl = closed_loop_eigenvectors(plant, pattern, controller, X, eigenvectors, cl.A)
        targets = _targets(pattern, Xcl[:n], Ycl, t, starts, cl.Cu @ Xcl)
    return Simulation(
        t=frozen(t),
        x=frozen(Z[:, :n]),
        x_K=frozen(Z[:, n:]),
        u=frozen(Z @ cl.Cu.T),
        y=frozen(Z @ cl.Cy.T),
        impulses=imps,
        targets=targets,
        method="expm",
        message=f"exact discretization, {t.size} samples, {len(imps)} impulse(s)",
        z=frozen(Z @ cl.C.T),  # z = C1 x + D1 u (regular part)
        p=None if cl.H is None else frozen(Z @ cl.H.T),  # p = Cp x + Dp u
        n_w=plant.n_w,
        controller_states=controller_state_names(controller, N - n),
    )


def _targets(pattern, Xp, Ycl, t, starts, Xu) -> tuple[SteadyState, ...]:
    """ρ_o = Y_cl x_cl(t_k⁺) per segment (eq. (7) from the state after the jump).

    ``Xu = C_u X_cl`` maps ξ_o to the target input (U for (48)).
    """
    out = []
    for tk, zk in starts:
        ss = predict_steady_state(pattern.Lam, Xp, Ycl @ zk, t, t_k=tk)
        out.append(dataclasses.replace(ss, u=frozen(ss.xi @ Xu.T)))
    return tuple(out)
