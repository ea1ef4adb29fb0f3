"""The interconnection of the plant (1) with an LTI controller ``u = K̊ y``.

The algebra is the same in discrete time (``x⁺`` for ``ẋ``); a controller must have the
plant's time base.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import as_matrix
from ..errors import DimensionError, TimebaseError
from ..linalg.rounding import rss, sum_noise
from ..problem.plant import GeneralizedPlant
from ..timebase import describe, same_timebase, validate_dt

__all__ = ["ClosedLoop", "closed_loop", "controller_arrays"]


def controller_arrays(controller, plant: GeneralizedPlant) -> tuple[np.ndarray, ...]:
    """Return ``(A_K, B_K, C_K, D_K)`` of a controller from y to u, validated against ``plant``.

    ``controller`` may be a python-control ``StateSpace`` (with the plant's ``dt``), a
    mapping with keys ``"A", "B", "C", "D"``, or a 4-tuple (both taken in the plant's time
    base). A static gain has ``A_K`` of shape (0, 0).

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> plant, *_ = double_integrator()
    >>> [M.shape for M in controller_arrays(([[-1.0]], [[1.0]], [[-2.0]], [[0.0]]), plant)]
    [(1, 1), (1, 1), (1, 1), (1, 1)]
    """
    discrete = getattr(plant, "discrete", False)  # duck-typed sizes objects are continuous
    if hasattr(controller, "A") and hasattr(controller, "dt"):
        if not discrete and controller.dt not in (0, None):
            raise TimebaseError(
                f"the controller is discrete-time (dt = {controller.dt}); "
                "plant (1) is continuous-time"
            )
        if discrete and not same_timebase(plant.dt, validate_dt(controller.dt)):
            raise TimebaseError(
                f"the controller is {describe(validate_dt(controller.dt))} but the plant is "
                f"{describe(plant.dt)}; discretize the controller at the plant's period"
            )
        mats = (controller.A, controller.B, controller.C, controller.D)
    elif isinstance(controller, dict):
        missing = [k for k in "ABCD" if k not in controller]
        if missing:
            raise DimensionError(f"controller is missing the matrices {missing} (needs A, B, C, D)")
        mats = tuple(controller[k] for k in "ABCD")
    else:
        try:
            mats = tuple(controller)
        except TypeError as e:
            raise DimensionError(
                "controller should be a StateSpace, a dict or an (A, B, C, D) tuple"
            ) from e
        if len(mats) != 4:
            raise DimensionError(f"controller tuple has {len(mats)} entries, expected (A, B, C, D)")
    if np.size(mats[0]) == 0:  # a static gain u = D_K y
        Ak, Bk, Ck = np.zeros((0, 0)), np.zeros((0, plant.n_y)), np.zeros((plant.n_u, 0))
    else:
        Ak = as_matrix(mats[0], "controller A")
        nk = Ak.shape[0]
        if Ak.shape != (nk, nk):
            raise DimensionError(f"matrix controller A should be square, got shape {Ak.shape}")
        Bk = as_matrix(
            mats[1],
            "controller B",
            (nk, plant.n_y),
            hint="the controller's input is y, so B has n_y columns",
        )
        Ck = as_matrix(
            mats[2],
            "controller C",
            (plant.n_u, nk),
            hint="the controller's output is u, so C has n_u rows",
        )
    Dk = as_matrix(mats[3], "controller D", (plant.n_u, plant.n_y))
    return Ak, Bk, Ck, Dk


@dataclass(frozen=True)
class ClosedLoop:
    """The closed loop ``ẋ_cl = A x_cl + B w`` (``x_cl⁺`` in discrete time), ``z = C x_cl + D w``,
    ``p = H x_cl``.

    The state is ``x_cl = col(x, x_K)`` (plant first, Definition 1). ``H`` is None when
    the plant has no ``Cp``; ``u = Cu x_cl + Du w`` and ``y = Cy x_cl + Dy w``.
    ``A_noise`` is the rounding noise of the computed entries of A
    (:mod:`patterngen.linalg.rounding`), for the accuracy of the evaluator; ``parts`` the
    plant's B2, C2 and the controller's (A_K, B_K, C_K, D_K) that A is made of.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    H: np.ndarray | None
    Cu: np.ndarray
    Du: np.ndarray
    Cy: np.ndarray
    Dy: np.ndarray
    n: int
    A_noise: np.ndarray | None = None
    parts: tuple | None = None


def closed_loop(plant: GeneralizedPlant, controller) -> ClosedLoop:
    """Interconnect ``plant`` and ``controller`` (from y to u), eq. (1) with ``u = K̊ y``."""
    Ak, Bk, Ck, Dk = controller_arrays(controller, plant)
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    nk = Ak.shape[0]
    Cy = np.hstack([C2, np.zeros((plant.n_y, nk))])
    Dy = D2
    Cu = np.hstack([Dk @ C2, Ck])  # u = C_K x_K + D_K y
    Du = Dk @ D2
    Acl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    Bcl = np.vstack([B1 + B2 @ Dk @ D2, Bk @ D2])
    Ccl = np.hstack([C1, np.zeros((plant.n_z, nk))]) + D1 @ Cu
    Dcl = D1 @ Du
    H = None
    if plant.Cp is not None:
        H = np.hstack([plant.Cp, np.zeros((plant.n_p, nk))]) + plant.Dp @ Cu
    B2Dk = B2 @ Dk
    noise = np.block(
        [
            [sum_noise(A, rss(B2Dk, C2), rss(B2, Dk) @ np.abs(C2)), sum_noise(rss(B2, Ck))],
            [sum_noise(rss(Bk, C2)), np.zeros((nk, nk))],
        ]
    )
    parts = (B2, C2, Ak, Bk, Ck, Dk)
    return ClosedLoop(Acl, Bcl, Ccl, Dcl, H, Cu, Du, Cy, Dy, plant.n, noise, parts)
