"""Validation of simulation inputs: time grid, impulses, initial states (validate once)."""

from __future__ import annotations

import numpy as np

from .errors import DimensionError, NonFiniteError, SimulationError

#: Relative spacing tolerance for a grid to count as uniform, and for snapping an impulse
#: time onto a grid point.
GRID_RTOL = 1e-9


def time_grid(t) -> tuple[np.ndarray, float]:
    """Return ``(t, dt)`` for a strictly increasing, uniform, finite 1-D grid."""
    try:
        t = np.array(t, dtype=float)
    except (TypeError, ValueError) as e:
        raise SimulationError(f"t should be a 1-D array of times: {e}") from e
    if t.ndim != 1 or t.size < 2:
        raise SimulationError(f"t should be a 1-D grid of at least 2 times, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise NonFiniteError("t has a non-finite entry")
    steps = np.diff(t)
    dt = float(steps.mean())
    if dt <= 0 or np.any(steps <= 0):
        raise SimulationError("t should be strictly increasing")
    tol = GRID_RTOL * dt + 16 * np.finfo(float).eps * float(np.abs(t).max())
    if np.max(np.abs(steps - dt)) > tol:
        raise SimulationError(
            f"t should be a uniform grid (np.linspace); its steps range over "
            f"[{steps.min():.6g}, {steps.max():.6g}]"
        )
    return t, dt


def impulse_list(
    impulses,
    n_w: int,
    t: np.ndarray,
    hint: str = "w_o is the impulse of the plant's input w, not of a physical force",
) -> tuple[tuple[float, np.ndarray], ...]:
    """Sorted ``((t_k, w_o), …)`` with ``t[0] ≤ t_k ≤ t[-1]`` and ``w_o`` of length n_w.

    ``hint`` ends the message of a wrong length (what w_o is, for the caller's plant).
    """
    out = []
    for k, item in enumerate(impulses or ()):
        try:
            tk, w = item
        except (TypeError, ValueError) as e:
            raise SimulationError(f"impulses[{k}] should be a pair (t_k, w_o), got {item!r}") from e
        try:
            tk = float(tk)
            w = np.array(w, dtype=float).reshape(-1)
        except (TypeError, ValueError) as e:
            raise SimulationError(f"impulses[{k}] could not be read as (time, vector): {e}") from e
        if w.size != n_w:
            raise DimensionError(
                f"impulses[{k}] has w_o of length {w.size}, expected n_w = {n_w} ({hint})"
            )
        if not (np.isfinite(tk) and np.all(np.isfinite(w))):
            raise NonFiniteError(f"impulses[{k}] has a non-finite entry")
        span = GRID_RTOL * max(1.0, abs(t[-1]))
        if tk < t[0] - span or tk > t[-1] + span:
            raise SimulationError(
                f"impulses[{k}] at t = {tk:g} lies outside the grid [{t[0]:g}, {t[-1]:g}]"
            )
        w.setflags(write=False)
        tk = min(max(tk, float(t[0])), float(t[-1]))
        j = int(np.argmin(np.abs(t - tk)))
        if abs(t[j] - tk) <= GRID_RTOL * (t[1] - t[0]):
            tk = float(t[j])  # snap onto the grid point it is meant to be
        out.append((tk, w))
    out.sort(key=lambda item: item[0])
    return tuple(out)


def initial_state(value, n: int, name: str) -> np.ndarray:
    """A length-n initial state (zeros when None)."""
    if value is None:
        return np.zeros(n)
    try:
        v = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as e:
        raise DimensionError(f"{name} could not be read as a vector: {e}") from e
    if v.size != n:
        raise DimensionError(f"{name} has {v.size} entries, expected {n}")
    if not np.all(np.isfinite(v)):
        raise NonFiniteError(f"{name} has a non-finite entry")
    return v


def controller_state_names(controller, nk: int) -> tuple[str, ...]:
    """The controller's state names (a StateSpace's ``state_labels``, a dict's ``"states"``),
    or ``()`` when it has none of the right number."""
    names = tuple(str(s) for s in getattr(controller, "state_labels", ()) or ())
    if not names and isinstance(controller, dict):
        names = tuple(str(s) for s in controller.get("states", ()) or ())
    return names if len(names) == nk else ()
