"""Uncertainty directions: what ``robust_to`` holds, validated, and made from a model.

A direction is the derivative of the plant with respect to one uncertain parameter (a
mass, a stiffness), restricted to the matrices that move the closed loop's pattern modes:
``{"A": δA, "B2": δB2, "C2": δC2}`` (any subset; a missing key is zero). Perturbations of
B1, C1, D1, D2 do not enter the closed-loop A matrix, so they cannot move the modes
(:mod:`patterngen.design.theorem2.robust`).

:func:`uncertainty_directions` differentiates a user's parametric model ``θ ↦ plant`` at
θ₀. **Step rule.** Complex step where the model accepts complex input:
``∂M/∂θ_k = Im M(θ₀ + i h e_k) / h`` with ``h = 1e-20 · max(1, |θ_k|)`` — no subtraction,
so no cancellation, and a truncation error O(h²) far below rounding: the derivative is
exact to working precision. Central differences otherwise:
``(M(θ₀ + h e_k) − M(θ₀ − h e_k)) / (2h)`` with ``h = eps^{1/3} · max(1, |θ_k|)`` (≈ 6e-6,
made exactly representable), which balances the O(h²) truncation against the O(eps/h)
rounding: a relative error of about eps^{2/3} ≈ 4e-11 for a smooth model. A model that
returns a :class:`~patterngen.GeneralizedPlant` (always real) gets central differences;
so does one whose complex-step derivative comes out exactly zero while central
differences do not (the model dropped the imaginary part). Each returned
:class:`Direction` records the method used.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .._arrays import frozen
from ..errors import DimensionError, NonFiniteError, RobustnessError
from .plant import GeneralizedPlant

__all__ = ["KEYS", "Direction", "uncertainty_directions", "validate_directions"]

#: The matrices a direction may perturb (the others cannot move the pattern modes).
KEYS = ("A", "B2", "C2")
#: Complex-step size relative to max(1, |θ_k|).
COMPLEX_STEP = 1e-20
#: Central-difference step relative to max(1, |θ_k|): eps^{1/3}.
CENTRAL_STEP = float(np.finfo(float).eps) ** (1.0 / 3.0)


@dataclass(frozen=True, eq=False)
class Direction(Mapping):
    """One uncertainty direction: a mapping with the keys ``"A"``, ``"B2"``, ``"C2"``.

    Attributes
    ----------
    A, B2, C2 : ndarray
        δA (n × n), δB2 (n × n_u), δC2 (n_y × n): the derivative of the plant's matrices
        with respect to the parameter (zero where it does not enter).
    name : str
        The parameter's name, for reports.
    method : str
        ``"complex-step"``, ``"central"`` (from :func:`uncertainty_directions`) or
        ``"given"``.

    Examples
    --------
    >>> d = Direction(np.eye(1), np.zeros((1, 1)), np.zeros((1, 1)), name="k")
    >>> sorted(d), d.name, float(d["A"][0, 0])
    (['A', 'B2', 'C2'], 'k', 1.0)
    """

    A: np.ndarray
    B2: np.ndarray
    C2: np.ndarray
    name: str = ""
    method: str = "given"

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in KEYS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(KEYS)

    def __len__(self) -> int:
        return len(KEYS)

    def __repr__(self) -> str:
        norms = ", ".join(f"‖δ{k}‖ = {np.linalg.norm(getattr(self, k)):.3g}" for k in KEYS)
        return f"Direction({self.name!r}: {norms}; {self.method})"


def validate_directions(plant: GeneralizedPlant, robust_to, *, source: str = "robust_to"):
    """Check ``robust_to`` against ``plant``; return a tuple of :class:`Direction`.

    Parameters
    ----------
    plant : GeneralizedPlant
    robust_to : sequence of mapping
        Each a mapping with any of the keys ``"A"``, ``"B2"``, ``"C2"`` (arrays of the
        plant's shapes) and optionally ``"name"``; a :class:`Direction` is one.
    source : str
        How the messages name the list (``"SPEC f.json: robust_to"``).

    Raises
    ------
    RobustnessError
        Not a list of mappings, an unknown key, or a direction that is zero.
    DimensionError
        A matrix of the wrong shape (the message names it and both shapes).
    NonFiniteError
        NaN or inf in a direction.

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> plant = double_integrator()[0]
    >>> d, = validate_directions(plant, [{"A": [[0.0, 0.0], [-1.0, 0.0]]}])
    >>> d.name, d.B2.shape
    ('robust_to[0]', (2, 1))
    >>> validate_directions(plant, [{"B1": [[1.0]]}])
    Traceback (most recent call last):
    ...
    patterngen.errors.RobustnessError: robust_to[0]: unknown key(s) ['B1']; a direction has \
the keys A, B2, C2 (perturbations of B1, C1, D1, D2 do not move the pattern modes)
    """
    if isinstance(robust_to, Mapping) or isinstance(robust_to, (str, bytes)):
        raise RobustnessError(
            f"{source} should be a list of directions (mappings with keys A, B2, C2), got "
            f"a single {type(robust_to).__name__}; wrap it in a list"
        )
    try:
        entries = list(robust_to)
    except TypeError:
        raise RobustnessError(
            f"{source} should be a list of directions (mappings with keys A, B2, C2), got "
            f"{type(robust_to).__name__}"
        ) from None
    shapes = {"A": (plant.n, plant.n), "B2": (plant.n, plant.n_u), "C2": (plant.n_y, plant.n)}
    out = []
    for k, entry in enumerate(entries):
        where = f"{source}[{k}]"
        if not isinstance(entry, Mapping):
            raise RobustnessError(
                f"{where} should be a mapping with keys A, B2, C2, got {type(entry).__name__}"
            )
        unknown = sorted((str(key) for key in entry if key not in (*KEYS, "name")), key=str)
        if unknown:
            raise RobustnessError(
                f"{where}: unknown key(s) {unknown}; a direction has the keys A, B2, C2 "
                "(perturbations of B1, C1, D1, D2 do not move the pattern modes)"
            )
        name = str(getattr(entry, "name", "") or entry.get("name", "") or f"robust_to[{k}]")
        mats = {key: _matrix(entry.get(key), f"{where}[{key!r}]", shapes[key]) for key in KEYS}
        if not any(np.any(M) for M in mats.values()):
            raise RobustnessError(
                f"{where} ({name}) is zero in A, B2 and C2: it constrains nothing; leave it out"
            )
        method = getattr(entry, "method", "given") if isinstance(entry, Direction) else "given"
        out.append(Direction(mats["A"], mats["B2"], mats["C2"], name=name, method=method))
    return tuple(out)


def _matrix(value, where: str, shape: tuple[int, int]) -> np.ndarray:
    """``value`` (None: zeros) as a read-only matrix of ``shape``, ``where`` naming it."""
    M = np.zeros(shape) if value is None else value
    try:
        M = np.array(M, dtype=float)
    except (TypeError, ValueError) as e:
        raise DimensionError(f"{where} could not be read as a real matrix: {e}") from e
    if M.shape != shape:
        raise DimensionError(
            f"{where} has shape {M.shape}, the plant's {where.rsplit('[', 1)[1][1:-2]} is {shape}"
        )
    if not np.all(np.isfinite(M)):
        i, j = (int(v) for v in np.argwhere(~np.isfinite(M))[0])
        raise NonFiniteError(f"{where} has a non-finite entry [{i}, {j}] = {M[i, j]}")
    return frozen(M)


def uncertainty_directions(
    plant_of,
    theta0,
    names: Sequence[str] | None = None,
    *,
    method: str = "complex-step",
    step=None,
) -> tuple[Direction, ...]:
    """Differentiate a parametric plant ``θ ↦ plant`` into one direction per parameter.

    Parameters
    ----------
    plant_of : callable
        ``plant_of(θ)`` returns a :class:`~patterngen.GeneralizedPlant` or a mapping
        holding at least ``"A"``, ``"B2"``, ``"C2"`` (arrays). It receives θ in the form of
        ``theta0``: a float, a 1-D array, or a dict of named floats.
    theta0 : float, (k,) array_like or mapping of str to float
        The nominal parameters.
    names : sequence of str, optional
        For a mapping ``theta0``: the keys to differentiate (default all). Otherwise the
        labels of the k parameters (default ``theta[i]``, or ``theta`` for a float).
    method : {"complex-step", "central"}
        ``"complex-step"`` (default) where ``plant_of`` accepts complex input, central
        differences otherwise; ``"central"`` always central differences (step rule in the
        module docstring).
    step : float or sequence of float, optional
        The step h instead of the rule (absolute, per parameter or one for all).

    Returns
    -------
    tuple of Direction
        In parameter order, each named.

    Raises
    ------
    RobustnessError
        A parameter that does not enter A, B2 or C2 (its derivative is zero), or
        ``plant_of``'s output lacks one of them.

    Examples
    --------
    >>> import numpy as np
    >>> def model(p):  # a mass m and a spring k: x = (q, q̇), u a force, y = q
    ...     m, k = p["m"], p["k"]
    ...     return {"A": np.array([[0, 1], [-k / m, -0.1 / m]]),
    ...             "B2": np.array([[0], [1 / m]]), "C2": np.array([[1.0, 0.0]])}
    >>> dm, = uncertainty_directions(model, {"m": 2.0, "k": 1.0}, names=["m"])
    >>> dm.name, dm.method, np.round(dm["B2"].ravel(), 12).tolist()  # ∂(1/m)/∂m = −1/m²
    ('m', 'complex-step', [0.0, -0.25])
    """
    if method not in ("complex-step", "central"):
        raise ValueError(f"method should be 'complex-step' or 'central', got {method!r}")
    named = isinstance(theta0, Mapping)
    if named:
        keys = list(theta0) if names is None else list(names)
        missing = [k for k in keys if k not in theta0]
        if missing:
            raise RobustnessError(f"names {missing} are not parameters of theta0 {list(theta0)}")
        base = {k: float(v) for k, v in theta0.items()}
        values = [base[k] for k in keys]
        labels = [str(k) for k in keys]
    else:
        scalar = np.ndim(theta0) == 0
        values = [float(v) for v in np.atleast_1d(np.asarray(theta0, dtype=float))]
        default = ["theta"] if scalar else [f"theta[{i}]" for i in range(len(values))]
        labels = default if names is None else [str(v) for v in names]
        if len(labels) != len(values):
            raise RobustnessError(f"{len(labels)} names for {len(values)} parameters in theta0")
    steps = _steps(step, len(values))

    def evaluate(i, value):
        if named:
            arg = {**base, keys[i]: value}
        elif scalar:
            arg = value
        else:
            arg = np.array(values, dtype=complex if isinstance(value, complex) else float)
            arg[i] = value
        return _matrices(plant_of(arg), labels[i])

    out = []
    for i, (label, t) in enumerate(zip(labels, values, strict=True)):
        used, D = None, None
        if method == "complex-step":
            h = COMPLEX_STEP * max(1.0, abs(t)) if steps is None else steps[i]
            D = _complex_step(evaluate, i, t, h)
            used = "complex-step" if D is not None else None
        if used is None or not any(np.any(M) for M in D.values()):
            h = CENTRAL_STEP * max(1.0, abs(t)) if steps is None else steps[i]
            h = (t + h) - t  # exactly representable
            hi, lo = evaluate(i, t + h), evaluate(i, t - h)
            D = {k: (hi[k] - lo[k]) / (2 * h) for k in KEYS}
            used = "central"
        if not any(np.any(M) for M in D.values()):
            raise RobustnessError(
                f"parameter {label!r} does not enter A, B2 or C2 (its derivative is zero): "
                "perturbations of B1, C1, D1, D2 do not move the pattern modes; leave it out"
            )
        for k, M in D.items():
            if not np.all(np.isfinite(M)):
                raise NonFiniteError(
                    f"the derivative of {k} with respect to {label!r} is not finite"
                )
        out.append(Direction(*(frozen(D[k]) for k in KEYS), name=label, method=used))
    return tuple(out)


def _steps(step, k):
    if step is None:
        return None
    s = np.broadcast_to(np.asarray(step, dtype=float), (k,))
    if not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"step should be positive and finite, got {step!r}")
    return [float(v) for v in s]


def _complex_step(evaluate, i, t, h):
    """``{key: Im M(θ + ih)/h}``, or None when the model does not take complex input."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", np.exceptions.ComplexWarning)
            M = evaluate(i, complex(t, h))
    except Exception:  # the model refuses complex input (TypeError, ValueError, ...)
        return None
    if isinstance(M, _RealOnly):
        return None
    return {k: np.imag(M[k]) / h for k in KEYS}


def _matrices(value, label):
    """``{A, B2, C2}`` arrays (complex kept) of a model's output; None for a real-only plant."""
    if isinstance(value, GeneralizedPlant):
        return _RealOnly({k: np.asarray(getattr(value, k)) for k in KEYS})
    if not isinstance(value, Mapping):
        raise RobustnessError(
            f"plant_of({label}) returned {type(value).__name__}; it should return a "
            "GeneralizedPlant or a mapping with A, B2, C2"
        )
    missing = [k for k in KEYS if k not in value]
    if missing:
        raise RobustnessError(f"plant_of({label}) returned a mapping without {missing}")
    mats = {}
    for k in KEYS:
        M = np.asarray(value[k])
        if not np.issubdtype(M.dtype, np.number):
            M = np.asarray(M, dtype=complex)
        mats[k] = np.atleast_2d(M)
    return mats


class _RealOnly(dict):
    """A GeneralizedPlant's matrices: real by construction, so no complex step."""
