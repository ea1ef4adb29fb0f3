"""Simulation of a nonlinear plant in closed loop with a (possibly nonlinear) controller.

The plant is a :class:`~patterngen.problem.nonlinear.NonlinearPlant` ``ẋ = f(t, x, u)``
with impulse jumps ``x⁺ = J(x⁻, w_o)``; the controller is LTI (``ẋ_K = A_K x_K + B_K y``,
``u = C_K x_K + D_K y``) or a :class:`~patterngen.generators.GeneratorController` (the
pattern generator (54)). Between impulses the closed loop is integrated with scipy's
``solve_ivp``, piecewise from one impulse time to the next. At an impulse
``w_o δ(t − t_k)`` the measurement ``y = C2 x + D2 w`` carries the impulse ``D2 w_o δ``,
so the controller state jumps by ``B_K D2 w_o`` while the plant jumps by ``J``. (A
controller feed-through ``D_K D2 w_o ≠ 0`` would put an impulse into u; it is refused.)
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .._arrays import frozen
from .._inputs import GRID_RTOL, controller_state_names, impulse_list, initial_state, time_grid
from ..analysis import controller_arrays
from ..errors import DimensionError, SimulationError
from ..generators import GeneratorController
from ..problem.nonlinear import NonlinearPlant
from ..problem.plant import GeneralizedPlant
from .result import Simulation

__all__ = ["simulate_nonlinear"]


def simulate_nonlinear(
    plant,
    controller,
    t,
    *,
    impulses=(),
    x0=None,
    controller_state0=None,
    stop=None,
    method: str = "RK45",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_step: float = np.inf,
) -> Simulation:
    """Simulate a nonlinear plant with a controller under impulses, with ``solve_ivp``.

    Parameters
    ----------
    plant : NonlinearPlant or GeneralizedPlant
        A GeneralizedPlant is simulated as :meth:`NonlinearPlant.from_linear`.
    controller : control.StateSpace, dict, (A, B, C, D) tuple or GeneratorController
        From y to u.
    t : (N,) array_like
        Uniform, increasing sample times.
    impulses : sequence of (t_k, w_o)
        As in :func:`simulate_linear`.
    x0, controller_state0 : array_like, optional
        Initial states (zeros by default).
    stop : callable ``stop(t, x) -> float``, optional
        A terminal event on the plant state: integration ends where it crosses zero
        (e.g. :func:`~patterngen.systems.cart_pendulum_nonlinear.fall_event`). The
        samples end at the last grid time before the event; ``stopped_at`` records it.
        The event is watched between impulses, not across a jump.
    method, rtol, atol, max_step
        Passed to ``solve_ivp``.

    Returns
    -------
    Simulation
        ``targets`` is empty: Theorem 2's prediction holds for the linear plant only.

    Raises
    ------
    DimensionError, NonFiniteError
        Bad shapes or values of the controller, initial states, impulses, or a ``rhs``
        that returns the wrong shape.
    SimulationError
        Bad time grid or impulse time, an impulse with ``D_K D2 w_o ≠ 0``, or a failed
        integration.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> res = pg.design(plant, pattern, X=X, U=U)
    >>> t = np.linspace(0, 10, 101)
    >>> a = simulate_nonlinear(plant, res.controller, t, impulses=[(0.0, [1.0, 0.0])])
    >>> from patterngen.simulate import simulate_linear
    >>> b = simulate_linear(plant, res.controller, t, impulses=[(0.0, [1.0, 0.0])])
    >>> bool(np.allclose(a.x, b.x, atol=1e-6))
    True
    """
    if isinstance(plant, GeneralizedPlant):
        plant = NonlinearPlant.from_linear(plant)
    if not isinstance(plant, NonlinearPlant):
        raise DimensionError(
            f"plant should be a NonlinearPlant or GeneralizedPlant, got {type(plant).__name__}"
        )
    if isinstance(controller, GeneratorController):
        Ak, Bk, Ck, Dk = controller.A, controller.B, controller.C, controller.D
        if Bk.shape[1] != plant.n_y or Ck.shape[0] != plant.n_u:
            raise DimensionError(
                f"controller maps {Bk.shape[1]} measurements to {Ck.shape[0]} inputs; the "
                f"plant has n_y = {plant.n_y} and n_u = {plant.n_u}"
            )
        correction = controller.correction
    else:
        Ak, Bk, Ck, Dk = controller_arrays(controller, plant)
        correction = None
    t, dt = time_grid(t)
    imps = impulse_list(impulses, plant.n_w, t)
    n, nk = plant.n, Ak.shape[0]
    x = initial_state(x0, n, "x0")
    xk = initial_state(controller_state0, nk, "controller_state0")
    C2, D2 = plant.C2, plant.D2
    for k, (_, w) in enumerate(imps):
        if np.linalg.norm(Dk @ D2 @ w) > 1e-12 * max(1.0, np.linalg.norm(w)):
            raise SimulationError(
                f"impulses[{k}]: D_K D2 w_o ≠ 0 puts an impulse into u, which a nonlinear "
                "plant's jump map does not model"
            )
    _check_rhs(plant, t[0], x, Ck @ xk + Dk @ (C2 @ x))

    def field(tt, z):
        xp, xc = z[:n], z[n:]
        y = C2 @ xp
        u = Ck @ xc + Dk @ y
        dxk = Ak @ xc + Bk @ y
        if correction is not None:
            dxk = dxk + correction(xc)  # O(ξ)ξ − Λξ of (54)
        return np.concatenate([np.asarray(plant.rhs(tt, xp, u), dtype=float), dxk])

    events = None
    if stop is not None:

        def event(tt, z):
            return float(stop(tt, z[:n]))

        event.terminal = True
        events = [event]

    snap = GRID_RTOL * dt
    bounds = sorted({float(t[0]), *(tk for tk, _ in imps), float(t[-1])})
    z = np.concatenate([x, xk])
    T, Zs, stopped_at, k = [], [], None, 0
    for a, b in zip(bounds[:-1], [*bounds[1:-1], None], strict=True):
        while k < len(imps) and imps[k][0] <= a + snap:
            w = imps[k][1]
            z = np.concatenate([plant.jump(z[:n], w), z[n:] + Bk @ (D2 @ w)])  # jumps
            k += 1
        b_end = float(t[-1]) if b is None else b
        last = b is None
        sel = (t >= a - snap) & ((t <= b_end + snap) if last else (t < b_end - snap))
        t_eval = np.unique(np.concatenate([np.clip(t[sel], a, b_end), [b_end]]))
        sol = solve_ivp(
            field,
            (a, b_end),
            z,
            method=method,
            t_eval=t_eval,
            events=events,
            rtol=rtol,
            atol=atol,
            max_step=max_step,
        )
        if sol.status == -1:
            raise SimulationError(f"integration failed on [{a:g}, {b_end:g}]: {sol.message}")
        keep = sol.t <= (b_end + snap if last else b_end - snap)
        T.append(sol.t[keep])
        Zs.append(sol.y.T[keep])
        if sol.status == 1:
            stopped_at = float(sol.t_events[0][0])
            break
        z = sol.y[:, -1]
    tt = np.concatenate(T)
    Z = np.concatenate(Zs, axis=0)
    if stopped_at is None:
        for _, w in imps[k:]:  # impulses at the final time: the last sample is after them
            Z[-1] = np.concatenate([plant.jump(Z[-1, :n], w), Z[-1, n:] + Bk @ (D2 @ w)])
    Y = Z[:, :n] @ C2.T
    U = Z[:, n:] @ Ck.T + Y @ Dk.T
    msg = (
        f"stopped by the stop event at t = {stopped_at:.6g}"
        if stopped_at is not None
        else f"integrated to t = {tt[-1]:.6g}"
    )
    return Simulation(
        t=frozen(tt),
        x=frozen(Z[:, :n]),
        x_K=frozen(Z[:, n:]),
        u=frozen(U),
        y=frozen(Y),
        impulses=imps,
        targets=(),
        method=f"solve_ivp:{method}",
        stopped_at=stopped_at,
        message=msg,
        n_w=plant.n_w,
        controller_states=controller_state_names(controller, nk),
    )


def _check_rhs(plant: NonlinearPlant, t0: float, x: np.ndarray, u: np.ndarray) -> None:
    try:
        f = np.asarray(plant.rhs(t0, x, u), dtype=float)
    except Exception as e:  # a user callable: name it in the message
        raise SimulationError(f"plant rhs(t, x, u) failed at t = {t0:g}: {e}") from e
    if f.shape != (plant.n,):
        raise DimensionError(f"plant rhs(t, x, u) returned shape {f.shape}, expected ({plant.n},)")
    j = np.asarray(plant.jump(x, np.zeros(plant.n_w)), dtype=float)
    if j.shape != (plant.n,):
        raise DimensionError(f"plant jump(x, w_o) returned shape {j.shape}, expected ({plant.n},)")
