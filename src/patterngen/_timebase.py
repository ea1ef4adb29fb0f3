"""The time base ``dt`` of plants, patterns and controllers, in python-control's meaning.

``dt = 0`` is continuous time; ``dt > 0`` is discrete time with sampling period ``dt``;
``dt = True`` is discrete time with an unspecified period. (python-control's ``dt = None``,
"either", is read as continuous, the library's default.) Two time bases agree when both
are continuous, or both discrete with equal periods (``True`` agrees with any period).
"""

from __future__ import annotations

import math

from .errors import TimebaseError

__all__ = [
    "describe",
    "is_discrete",
    "require_continuous",
    "require_same_timebase",
    "same_timebase",
    "validate_dt",
]

#: Relative difference below which two sampling periods are the same.
PERIOD_RTOL = 1e-9


def validate_dt(dt, name: str = "dt") -> float | bool:
    """Return ``dt`` normalized: ``0.0``, a positive finite float, or ``True``.

    Examples
    --------
    >>> validate_dt(None), validate_dt(0.01), validate_dt(True)
    (0.0, 0.01, True)
    """
    if dt is None or dt is False:
        return 0.0
    if dt is True:
        return True
    try:
        value = float(dt)
    except (TypeError, ValueError) as e:
        raise TimebaseError(
            f"{name} should be 0 (continuous), a sampling period > 0 or True, got {dt!r}"
        ) from e
    if not math.isfinite(value) or value < 0:
        raise TimebaseError(
            f"{name} should be 0 (continuous), a sampling period > 0 or True, got {dt!r}"
        )
    return value


def is_discrete(dt) -> bool:
    """Whether ``dt`` (already validated) is a discrete time base."""
    return dt is True or (dt is not None and dt is not False and float(dt) > 0)


def same_timebase(a, b) -> bool:
    """Whether two validated time bases agree (module docstring)."""
    if not is_discrete(a) or not is_discrete(b):
        return not is_discrete(a) and not is_discrete(b)
    if a is True or b is True:
        return True
    return abs(float(a) - float(b)) <= PERIOD_RTOL * max(float(a), float(b))


def describe(dt) -> str:
    """``"continuous time"``, ``"discrete time (dt = 0.01)"`` or ``"discrete time"``."""
    if not is_discrete(dt):
        return "continuous time"
    return "discrete time" if dt is True else f"discrete time (dt = {float(dt):g})"


def require_continuous(plant, route: str) -> None:
    """Raise :class:`TimebaseError` if ``plant`` is discrete: ``route`` is continuous-only."""
    if is_discrete(plant.dt):
        raise TimebaseError(
            f"the {route} is not available in discrete time (the plant has "
            f"dt = {plant.dt}); use method='riccati' (or 'auto'), the discrete Theorem 2"
        )


def require_same_timebase(plant, pattern) -> None:
    """Raise :class:`TimebaseError` unless ``plant`` and ``pattern`` share their time base."""
    if not same_timebase(plant.dt, pattern.dt):
        raise TimebaseError(
            f"the plant is {describe(plant.dt)} but the pattern is {describe(pattern.dt)}; "
            "build both with the same dt (pg.c2d discretizes a continuous pair)"
        )
