"""The controller (48d) as the C code prints it, and the Python recursions it must reproduce.

What is exported is exactly ``result.controller`` of the discrete Theorem 2 (Ludeke &
Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 2 in sampled data,
:mod:`patterngen.design.theorem2`): the discrete ``StateSpace`` from y to u with the
plant's dt, states ``x = col(x̂, ξ)``, whose D is the direct term of (48d) — the matrices
``A, B, C, D`` that ``patterngen design SPEC --json`` prints under ``"controller"``. The
step is the recursion

    u_k = C x_k + D y_k,        x_{k+1} = A x_k + B y_k,

:func:`controller_recursion` in Python. A plain discrete ``StateSpace`` is exported too
(any discrete LTI controller, e.g. one with D = 0), without the design's description.

Single precision: :func:`float_error` runs the loop with the controller in float32 (numpy;
matrices, state and arithmetic rounded to binary32, the plant in float64) and in float64
on a fixed deterministic sequence — the closed-loop response to the impulse
``w_0 = (1, …, 1)/√n_w`` at k = 0 — and measures ``max |u_f − u_d| / max |u_d|``. It also
checks the float loop: the transient eigenvalues of the closed loop with the
binary32-rounded matrices must stay inside the unit circle (else the export is refused),
and it reports how far the pattern eigenvalues moved, which sets how fast the pattern's
amplitude and phase drift in float over long runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...design.result import DesignResult
from ...errors import ExportError

__all__ = [
    "FloatError",
    "Realization",
    "closed_loop_run",
    "controller_recursion",
    "float_error",
    "realization",
    "require_sampled",
]

#: Samples over which the float error is measured: until the transient has decayed by
#: this factor, within [FLOAT_STEPS_MIN, FLOAT_STEPS_MAX].
FLOAT_DECAY = 1e-8
FLOAT_STEPS_MIN, FLOAT_STEPS_MAX = 200, 20000
#: Samples of the controller-alone sequence for a plain StateSpace (no plant known).
FLOAT_STEPS_OPEN = 500


@dataclass(frozen=True, eq=False)
class Realization:
    """The four matrices of the step, its period, and the design they came from (if any)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    result: DesignResult | None

    @property
    def sizes(self) -> dict[str, int]:
        """``nx``, ``ny``, ``nu``."""
        return {"nx": self.A.shape[0], "ny": self.B.shape[1], "nu": self.C.shape[0]}


def require_sampled(plant) -> None:
    """Refuse a continuous plant (one line: give ``dt``, the sampled-data optimum)."""
    if not plant.discrete:
        raise ExportError(
            "cannot export a continuous design (dt = 0) as sampled-data C code: give the "
            "sampling period 'dt' in the spec (pg.c2d in Python) to get the sampled-data "
            "optimum (the discrete Theorem 2); a continuous controller is never "
            "discretized silently"
        )


def realization(obj) -> Realization:
    """The exported matrices of a discrete Theorem 2 design or a discrete ``StateSpace``.

    Raises
    ------
    ExportError
        A continuous design or system (one line: give ``dt``), an unspecified period
        (``dt = True``), a route other than the discrete Theorem 2, non-finite or empty
        matrices.
    """
    result = obj if isinstance(obj, DesignResult) else None
    if result is not None:
        require_sampled(result.plant)
        if result.method != "riccati":
            raise ExportError(
                f"only the discrete Theorem 2 controller (48d) is exported; this design's "
                f"method is {result.method!r}"
            )
        sys, dt = result.controller, result.plant.dt
    elif all(hasattr(obj, k) for k in ("A", "B", "C", "D", "dt")):
        sys, dt = obj, obj.dt
        if dt in (None, 0, False):
            raise ExportError(
                "cannot export a continuous StateSpace (dt = 0) as sampled-data C code: "
                "design with 'dt' in the spec (the sampled-data optimum), or discretize it "
                "yourself (control.c2d)"
            )
    else:
        raise ExportError(
            f"export_c takes a DesignResult of the discrete Theorem 2 or a discrete "
            f"control.StateSpace, got {type(obj).__name__}"
        )
    if dt is True:
        raise ExportError(
            "the design's sampling period is unspecified (dt = True); give dt as a number "
            "of seconds: the firmware runs at a period, and the header states it"
        )
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (sys.A, sys.B, sys.C, sys.D))
    nx, ny, nu = A.shape[0], B.shape[1], C.shape[0]
    if min(nx, ny, nu) == 0 or A.shape != (nx, nx) or D.shape != (nu, ny):
        raise ExportError(
            f"the controller should have at least one state, input and output, with A n x n, "
            f"B n x n_y, C n_u x n, D n_u x n_y; got shapes {A.shape}, {B.shape}, {C.shape}, "
            f"{D.shape}"
        )
    for k, M in zip("ABCD", (A, B, C, D), strict=True):
        if not np.all(np.isfinite(M)):
            raise ExportError(f"the controller matrix {k} holds NaN or Inf")
    return Realization(A, B, C, D, float(dt), result)


def controller_recursion(A, B, C, D, Y, *, dtype=np.float64, x0=None, hopf=None) -> np.ndarray:
    """The Python twin of ``NAME_step``: u for the measurements ``Y`` (one row per sample).

    ``u_k = C x_k + D y_k``, then ``x_{k+1} = A x_k + B y_k`` (plus the Hopf correction of
    :class:`.hopf.DiscreteHopf` when given), from ``x_0 = 0``, in ``dtype`` throughout.

    Examples
    --------
    >>> controller_recursion([[0.5]], [[1.0]], [[2.0]], [[0.0]], [[1.0], [0.0], [0.0]]).ravel()
    array([0., 2., 1.])
    """
    A, B, C, D = (np.asarray(M, dtype=dtype) for M in (A, B, C, D))
    Y = np.atleast_2d(np.asarray(Y, dtype=float)).astype(dtype)
    x = np.zeros(A.shape[0], dtype) if x0 is None else np.asarray(x0, dtype).copy()
    U = np.empty((Y.shape[0], C.shape[0]), dtype)
    for k, y in enumerate(Y):
        U[k] = C @ x + D @ y  # u_k = C x_k + D y_k
        xn = A @ x + B @ y  # x_{k+1} = A x_k + B y_k
        if hopf is not None:
            hopf.apply(xn, x, A)
        x = xn
    return U


@dataclass(frozen=True, eq=False)
class LoopRun:
    """A closed-loop run of the sampled plant with the controller (one row per sample)."""

    x: np.ndarray
    x_K: np.ndarray
    y: np.ndarray
    u: np.ndarray


def closed_loop_run(
    plant, real: Realization, steps: int, *, w0=None, x0=None, controller_state0=None,
    dtype=np.float64, hopf=None,
) -> LoopRun:  # fmt: skip
    """The sampled plant ``x⁺ = Ax + B1w + B2u``, ``y = C2x + D2w`` in float64, in closed loop
    with the step in ``dtype`` (y is rounded to ``dtype`` on its way in); ``w(0) = w0``.
    """
    A, B1, B2, C2, D2 = plant.A, plant.B1, plant.B2, plant.C2, plant.D2
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=dtype) for M in (real.A, real.B, real.C, real.D))
    x = np.zeros(plant.n) if x0 is None else np.asarray(x0, dtype=float).reshape(plant.n)
    nk = Ak.shape[0]
    xk = np.zeros(nk, dtype) if controller_state0 is None else np.asarray(controller_state0, dtype)
    w_first = np.zeros(plant.n_w) if w0 is None else np.asarray(w0, dtype=float).reshape(-1)
    out = {k: np.empty((steps, m)) for k, m in (("x", plant.n), ("x_K", nk), ("y", plant.n_y))}
    out["u"] = np.empty((steps, plant.n_u))
    for k in range(steps):
        w = w_first if k == 0 else np.zeros(plant.n_w)
        y = C2 @ x + D2 @ w
        yk = y.astype(dtype)
        u = Ck @ xk + Dk @ yk  # u_k = C x_k + D y_k
        xn = Ak @ xk + Bk @ yk  # x_{k+1} = A x_k + B y_k
        if hopf is not None:
            hopf.apply(xn, xk, Ak)
        out["x"][k], out["x_K"][k], out["y"][k], out["u"][k] = x, xk, y, u
        x = A @ x + B1 @ w + B2 @ u.astype(float)
        xk = xn
    return LoopRun(**out)


@dataclass(frozen=True)
class FloatError:
    """The measured single-precision error of an export (module docstring).

    Attributes
    ----------
    relative : float
        ``max |u_f − u_d| / max |u_d|`` over the test sequence.
    steps : int
        Its length in samples.
    sequence : str
        What the test sequence is.
    eigenvalue_shift : float or None
        Largest move of a pattern eigenvalue of the closed loop when the controller's
        matrices are rounded to binary32 (None without a plant).
    transient_radius : float or None
        Spectral radius of the float loop's transient modes (below 1; None without a plant).
    """

    relative: float
    steps: int
    sequence: str
    eigenvalue_shift: float | None = None
    transient_radius: float | None = None


def float_error(real: Realization, hopf=None) -> FloatError:
    """Measure the float32 export against float64 (module docstring); refuse an unstable one."""
    res = real.result
    if res is None:
        y0 = np.ones(real.sizes["ny"]) / math.sqrt(real.sizes["ny"])
        Y = np.zeros((FLOAT_STEPS_OPEN, y0.size))
        Y[0] = y0
        u_d = controller_recursion(real.A, real.B, real.C, real.D, Y)
        u_f = controller_recursion(real.A, real.B, real.C, real.D, Y, dtype=np.float32)
        what = "the controller's response to y_0 = (1, ..., 1)/sqrt(n_y) at k = 0 (no plant)"
        return FloatError(_relative(u_f, u_d), FLOAT_STEPS_OPEN, what)
    plant, r = res.plant, res.pattern.r
    shift, radius = _float_spectrum(res, real)
    if radius >= 1.0:
        raise ExportError(
            f"in single precision the closed loop is unstable: rounding the controller to "
            f"float moves a transient eigenvalue to |lambda| = {radius:.6g} >= 1; export "
            f"with c_type='double'"
        )
    moduli = np.sort(np.abs(res.closed_loop_poles))[::-1][r:]
    rho = float(moduli[0]) if moduli.size else 0.0
    steps = FLOAT_STEPS_MIN if rho <= 0 else math.ceil(math.log(FLOAT_DECAY) / math.log(rho))
    if hopf is not None:
        steps = max(steps, hopf.settling_steps(FLOAT_DECAY))
    steps = int(min(max(steps, FLOAT_STEPS_MIN), FLOAT_STEPS_MAX))
    w0 = np.ones(plant.n_w) / math.sqrt(plant.n_w)
    run_d = closed_loop_run(plant, real, steps, w0=w0, hopf=hopf)
    run_f = closed_loop_run(plant, real, steps, w0=w0, dtype=np.float32, hopf=hopf)
    what = "the closed-loop response to the impulse w_0 = (1, ..., 1)/sqrt(n_w) at k = 0"
    return FloatError(_relative(run_f.u, run_d.u), steps, what, shift, radius)


def _relative(u_f, u_d) -> float:
    scale = float(np.max(np.abs(u_d)))
    diff = float(np.max(np.abs(np.asarray(u_f, dtype=float) - u_d)))
    return diff / scale if scale > 0 else diff


def _float_spectrum(res: DesignResult, real: Realization) -> tuple[float, float]:
    """(largest pattern-eigenvalue move, transient spectral radius) of the float loop."""
    p = res.plant
    Ak, Bk, Ck, Dk = (np.asarray(M, np.float32).astype(float) for M in (real.A, real.B, real.C,
                                                                         real.D))  # fmt: skip
    A_cl = np.block([[p.A + p.B2 @ Dk @ p.C2, p.B2 @ Ck], [Bk @ p.C2, Ak]])  # u = C_K x_K + D_K y
    eigs = np.linalg.eigvals(A_cl)
    lam = res.pattern.eigenvalues()
    dist = np.min(np.abs(eigs[:, None] - lam[None, :]), axis=1)
    order = np.argsort(dist)  # the r closed-loop eigenvalues nearest Λ's are the pattern's
    r = lam.size
    shift = float(np.max(dist[order[:r]]))
    rest = np.abs(eigs[order[r:]])
    return shift, float(np.max(rest)) if rest.size else 0.0
